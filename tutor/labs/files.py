"""The learner's lab files: in the user data directory, written atomically, reset with a backup.

``<user data dir>/rl-tutor/labs/NAME.py`` (``RL_TUTOR_LABS`` moves the folder, for tests). The
files are the learner's work: an upgrade of the tutor never rewrites them, ``tutor progress
--reset`` leaves them alone, and ``reset`` keeps the old file beside the new one.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

from algorithms.rundir.atomic import write_atomic

if TYPE_CHECKING:
    from tutor.labs.catalog import Lab

ENV = "RL_TUTOR_LABS"


def atomic_write_text(path: Path, text: str) -> None:
    """The learner's file written so that an editor or a check sees the old file or the new
    one, never half of it (the run directories' atomic writer, with the folder made first)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    write_atomic(path, text.encode("utf-8"))


def labs_dir() -> Path:
    if os.environ.get(ENV):
        return Path(os.environ[ENV]).expanduser()
    from platformdirs import user_data_dir

    return Path(user_data_dir("rl-tutor", appauthor=False)) / "labs"


def editor_command() -> list[str] | None:
    """$VISUAL or $EDITOR as a command line (None if neither is set)."""
    import shlex

    text = os.environ.get("VISUAL") or os.environ.get("EDITOR")
    return shlex.split(text) if text and text.strip() else None


def path_of(lab: Lab) -> Path:
    return labs_dir() / lab.file_name


def ensure(lab: Lab) -> Path:
    """The learner's file, first made from the lab's template if there is none."""
    path = path_of(lab)
    if not path.exists():
        atomic_write_text(path, lab.template())
    return path


def read(lab: Lab) -> str:
    return ensure(lab).read_text(encoding="utf-8")


def write(lab: Lab, text: str) -> Path:
    """Replace the learner's file with ``text`` (atomically: the old file or the new, never half)."""
    path = path_of(lab)
    atomic_write_text(path, text)
    return path


def started(lab: Lab) -> bool:
    """True once the learner's file differs from the template."""
    path = path_of(lab)
    return path.exists() and path.read_text(encoding="utf-8") != lab.template()


def backup_path(path: Path) -> Path:
    n = 1
    while True:
        candidate = path.with_name(f"{path.stem}.backup-{n}{path.suffix}")
        if not candidate.exists():
            return candidate
        n += 1


def reset(lab: Lab) -> Path | None:
    """Start the lab over from its template; the old file is kept as ``NAME.backup-N.py``
    (returned), unless it was the untouched template (None)."""
    path = path_of(lab)
    backup = None
    if path.exists():
        old = path.read_text(encoding="utf-8")
        if old != lab.template():
            backup = backup_path(path)
            atomic_write_text(backup, old)
    atomic_write_text(path, lab.template())
    return backup
