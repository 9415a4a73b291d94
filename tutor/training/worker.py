"""The training process: runs one algorithm through the trainer and streams its events to the UI.

Started with the ``spawn`` start method (JAX compilation holds the GIL and would freeze a UI
thread; a forked JAX is unsafe). Messages on the queue are plain tuples of JSON-ready values:

* ``("started", {"run_dir": ...})``
* ``("event", event_json)`` for each trainer event (``interface.event_to_json``)
* ``("frame", {"step": n, "text": ansi})`` a frame of the env acting with the current policy
* ``("done", summary_dict)`` when the run ends, however it ends (budget, stopped, nan)
* ``("error", {"message": ...})`` if it could not start or crashed

* ``("saved", {"path": ..., "step": n})`` after a save request wrote ``checkpoint.npz``

Control is three events shared with the UI: ``pause`` (the worker waits between updates while it is
set), ``stop`` (the trainer stops after the current update and keeps everything written) and
``save`` (write the latest parameter snapshot to ``checkpoint.npz`` in the run directory now).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class RunSpec:
    """What to train: the algorithm, the env and its validated Config (``algorithms.config``), as
    ``tutor train`` or the Train form built it. The Config itself crosses to the process."""

    algo: str
    env_id: str
    config: Any
    out: str | None = None  # run directory; default: a new one under the user's data dir
    label: str = ""
    frame_every: float = 0.5  # seconds between env frames (0 = none)

    def title(self) -> str:
        return self.label or f"{self.algo} {self.env_id.split('/')[-1]}"


def worker_main(spec: RunSpec, queue: Any, pause: Any, stop: Any, save: Any = None) -> None:
    """Entry point of the training process (must stay importable without side effects)."""
    _silence_terminal()
    try:
        _run(spec, queue, pause, stop, save)
    except BaseException as exc:  # the UI must hear about any failure, then the process ends
        queue.put(("error", {"message": f"{type(exc).__name__}: {exc}"}))
        raise SystemExit(1) from None


def _silence_terminal() -> None:
    """The UI owns the terminal: send this process's own output (JAX's warnings) to /dev/null.
    Everything the UI needs travels on the queue."""
    import os
    import sys

    devnull = os.open(os.devnull, os.O_WRONLY)
    for fd in (1, 2):
        os.dup2(devnull, fd)
    os.close(devnull)
    sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - lives as long as the process
    sys.stderr = sys.stdout


def _run(spec: RunSpec, queue: Any, pause: Any, stop: Any, save: Any) -> None:
    from pathlib import Path

    from algorithms import interface, rundir, trainer

    config = spec.config
    run_dir = Path(spec.out) if spec.out else rundir.new_run_dir(spec.algo, spec.env_id)
    queue.put(("started", {"run_dir": str(run_dir)}))
    viewer = _FrameMaker(spec, config) if spec.frame_every > 0 else None
    last_frame = 0.0
    latest: dict[str, Any] = {}

    def on_event(event: Any, _state: Any) -> None:
        nonlocal last_frame
        queue.put(("event", interface.event_to_json(event)))
        snapshot = getattr(event, "params", None)
        if snapshot is not None:
            latest.update(params=snapshot, step=event.step)
            if viewer is not None:
                viewer.update_params(snapshot)
        if save is not None and save.is_set():
            save.clear()
            if "params" in latest:
                path = run_dir / rundir.CHECKPOINT
                rundir.save_params(path, latest["params"])
                queue.put(("saved", {"path": str(path), "step": latest["step"]}))
            else:
                queue.put(("saved", {"path": "", "step": 0}))
        now = time.monotonic()
        if viewer is not None and now - last_frame >= spec.frame_every:
            last_frame = now
            text = viewer.frame()
            if text:
                queue.put(("frame", {"step": event.step, "text": text}))
        while pause.is_set() and not stop.is_set():
            time.sleep(0.05)

    try:
        state = trainer.train_run(spec.algo, spec.env_id, config, run_dir, on_event=on_event,
                                  should_stop=stop.is_set, handle_sigint=False)
    except trainer.TrainingFailed as exc:
        queue.put(("error", {"message": str(exc)}))
        return
    queue.put(("done", dataclasses.asdict(state)))


class _FrameMaker:
    """Steps a render env with the latest policy the trainer shared, one frame per call."""

    def __init__(self, spec: RunSpec, config: Any) -> None:
        self.spec = spec
        self.config = config
        self.policy = None
        self.env = None
        self.obs = None
        self.episode_seed = 0

    def update_params(self, params: dict[str, Any]) -> None:
        from algorithms import interface

        module = interface.load_algorithm(self.spec.algo)
        self.policy = module.make_policy(params, self.spec.env_id, self.config)

    def frame(self) -> str:
        import numpy as np

        from algorithms.common.envs import make_env

        if self.env is None:
            try:
                self.env = make_env(self.spec.env_id, render_mode="ansi")
            except Exception:  # an env without ansi rendering simply has no live view
                self.env = False
        if not self.env:
            return ""
        # advance about as many env steps as real time passed, so the view moves at real speed
        fps = self.env.metadata.get("render_fps", 50)
        for _ in range(max(1, min(25, round(self.spec.frame_every * fps)))):
            if self.obs is None:
                self.obs, _ = self.env.reset(seed=self.episode_seed)
                self.episode_seed += 1
            if self.policy is not None:
                action = self.policy(np.asarray(self.obs))
            else:
                action = self.env.action_space.sample()
            self.obs, _, terminated, truncated, _ = self.env.step(action)
            if terminated or truncated:
                self.obs = None
                break
        text = self.env.render()
        label = "policy being trained" if self.policy is not None else "random actions (no policy yet)"
        return f"{text}\n  acting: {label}" if isinstance(text, str) else ""
