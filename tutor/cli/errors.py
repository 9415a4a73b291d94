"""The CLI's error for bad input: one line naming the option and the rule, exit code 2.

Its own module so every command module can raise it without importing the root app.
"""

from __future__ import annotations

# typer (>= 0.26, as pinned) carries its own copy of click; its exceptions are the ones raised
from typer._click import exceptions as click_exceptions


class InputError(click_exceptions.UsageError):
    """Bad input from the user: shown as one line naming the option and the rule, exit code 2."""

    def __init__(self, option: str, rule: str) -> None:
        self.option = option
        self.rule = rule
        super().__init__(f"{option}: {rule}" if option else rule)
