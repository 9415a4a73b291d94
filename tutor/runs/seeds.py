"""Seed groups: one setting trained on several seeds side by side, the one way the tutor builds
them (`tutor train --seeds`, the Train form's "seeds 0-4", a chapter's experiment on several seeds).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from tutor.runs.spec import RunSpec


def seed_group(spec: RunSpec, seeds: list[int], root: Path | None = None,
               group: str = "") -> list[RunSpec]:
    """``spec`` once per seed, each in a new run directory under ``root`` (the spec's own
    directory for the first seed if it has one), all in one group: ``group``, or the first run's
    name with ``-seeds``. A spec with a label gets `` s<seed>`` after it (without one, each run's
    label is made from its Config, seed included). The Train screen draws a group as its spread; `tutor train --seeds`
    writes ``<group>.group.json`` beside the runs."""
    from algorithms.rundir import new_run_dir

    dirs = [Path(spec.out)] if spec.out else []
    dirs += [new_run_dir(spec.algo, root=root) for _ in seeds[len(dirs):]]
    group = group or f"{dirs[0].name}-seeds"
    return [dataclasses.replace(spec, config=dataclasses.replace(spec.config, seed=seed),
                                out=str(out), group=group,
                                label=f"{spec.label} s{seed}" if spec.label else "")
            for seed, out in zip(seeds, dirs, strict=True)]
