"""What one training run is to train: the ``RunSpec`` every part of the tutor starts runs from.

The Train form, ``tutor train``, the chapters' experiments and ``tutor lab train`` build one; the
run queue starts a worker process with its JSON (``tutor.runs.worker``). No imports from the
rest of the tutor: every room below the UI can build a spec.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class RunSpec:
    """What to train: the algorithm, the env and its validated Config (``algorithms.config``), as
    ``tutor train`` or the Train form built it, and the run directory it goes to."""

    algo: str
    env_id: str
    config: Any
    out: str
    label: str = ""
    experiment: str = ""  # the chapter experiment it belongs to, if any
    frame_every: float = 0.5  # seconds between env frames (0 = none)
    group: str = ""  # the seed group it belongs to (tutor train --seeds), if any
    eval_episodes: int = 10  # deterministic episodes of the final evaluation
    lab: str = ""  # a code lab whose functions replace the library's
    lab_file: str = ""  # the learner's file for that lab
    #: "module:function" the worker calls with this spec before training (a code lab's puts the
    #: learner's functions in place); if it raises, the run ends with status "error" and the
    #: exception's message
    setup: str = ""

    def title(self) -> str:
        """The run's label: the one given, or the one ``rundir.run_label`` derives."""
        from algorithms.rundir import run_label

        return self.label or run_label(self.algo, self.env_id, self.config)

    def to_json(self) -> str:
        from algorithms.config import config_to_dict

        return json.dumps({"algo": self.algo, "env_id": self.env_id, "out": self.out,
                           "config": config_to_dict(self.config), "label": self.label,
                           "experiment": self.experiment, "frame_every": self.frame_every,
                           "group": self.group, "eval_episodes": self.eval_episodes,
                           "lab": self.lab, "lab_file": self.lab_file, "setup": self.setup})

    @classmethod
    def from_json(cls, text: str) -> RunSpec:
        from algorithms.config import config_from_dict

        data = json.loads(text)
        return cls(data["algo"], data["env_id"], config_from_dict(data["algo"], data["config"]),
                   data["out"], data.get("label", ""), data.get("experiment", ""),
                   float(data.get("frame_every", 0.5)), data.get("group", ""),
                   int(data.get("eval_episodes", 10)), data.get("lab", ""),
                   data.get("lab_file", ""), data.get("setup", ""))
