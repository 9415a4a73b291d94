"""The files through which a UI steers and watches a training process in the run directory.

* ``control.json``: ``{"pause": bool, "stop": bool, "save": n}``, written by the UI, read by the
  worker between updates: pause waits, stop ends the run after the current update as Ctrl-C does
  headless, and a new ``save`` number writes the latest parameters to checkpoint.npz;
* ``live.txt``: the latest frame of the env acting with the policy being trained;
* ``worker.log``: the worker process's own output (it has no terminal).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

CONTROL = "control.json"
LIVE_FRAME = "live.txt"
LOG = "worker.log"


def read_control(run_dir: Path) -> dict[str, Any]:
    """The UI's requests ({} when there are none or the file is being replaced)."""
    try:
        data = json.loads((Path(run_dir) / CONTROL).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def write_control(run_dir: Path, **changes: Any) -> dict[str, Any]:
    """Update control.json atomically with ``changes``; returns the new requests."""
    from algorithms.rundir.atomic import write_json_atomic

    control = {**read_control(run_dir), **changes}
    Path(run_dir).mkdir(parents=True, exist_ok=True)
    write_json_atomic(Path(run_dir) / CONTROL, control)
    return control
