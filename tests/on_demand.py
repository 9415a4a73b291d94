"""A module fixture's costly values, each made the first time a test asks for it.

The suite runs in two worker processes, and a module-scoped fixture runs once in each worker that
gets one of the module's tests. A fixture that trains four runs up front therefore trains all four
twice; with this, each worker trains only the runs its own tests read."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


class OnDemand(dict):
    def __init__(self, make: Callable[[Any], Any]):
        super().__init__()
        self._make = make

    def __missing__(self, key):
        self[key] = value = self._make(key)
        return value
