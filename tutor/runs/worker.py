"""The training process behind the Train screen: one run, written to its run directory.

The UI starts it as its own process (``python -m tutor.runs.worker SPEC``, in a new session, at
a lower CPU priority), so a run survives the UI: quit and it trains on; open the tutor again and
the Train screen re-attaches by reading the same run directory. Everything travels through that
directory (``algorithms.rundir``):

* the worker writes what every run writes (config.json, metrics.jsonl, summary.json, params.npz,
  best.npz), and besides ``live.txt``: the latest frame of the env acting with the policy being
  trained, rewritten every ``frame_every`` seconds;
* the UI steers it with ``control.json`` (``{"pause": bool, "stop": bool, "save": n}``), read
  between updates: pause waits, stop ends the run after the current update as Ctrl-C does
  headless, and a new ``save`` number writes the latest parameters to checkpoint.npz (and
  ``checkpoint`` into summary.json). SIGINT stops it too.
"""

from __future__ import annotations

import contextlib
import os
import sys
import time
from pathlib import Path
from typing import Any

from algorithms.rundir.control import CONTROL, LIVE_FRAME, LOG, read_control
from tutor.runs.spec import RunSpec

#: The worker's CPU priority relative to the UI: compiling XLA must not starve the terminal.
NICENESS = 10


def main(argv: list[str] | None = None) -> int:
    """Entry point: ``python -m tutor.runs.worker SPEC_JSON``."""
    args = sys.argv[1:] if argv is None else argv
    spec = RunSpec.from_json(args[0])
    run_dir = Path(spec.out)
    run_dir.mkdir(parents=True, exist_ok=True)
    _quiet(run_dir / LOG)
    with contextlib.suppress(OSError):
        os.nice(NICENESS)
    from algorithms import trainer

    try:
        train(spec, run_dir)
    except trainer.TrainingFailed:
        return 1  # summary.json holds the reason
    except KeyboardInterrupt:
        return 130
    return 0


def _quiet(log: Path) -> None:
    """This process has no terminal: its output (JAX's warnings, a traceback) goes to a log file
    in the run directory."""
    fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
    for target in (1, 2):
        os.dup2(fd, target)
    os.close(fd)
    sys.stdout = sys.stderr = open(log, "a", buffering=1, encoding="utf-8")  # noqa: SIM115


def train(spec: RunSpec, run_dir: Path) -> Any:
    """Train ``spec`` into ``run_dir`` with the UI's controls; returns the final RunState."""
    from algorithms import rundir, trainer

    if spec.setup:
        _set_up(spec, run_dir)
    viewer = _FrameMaker(spec) if spec.frame_every > 0 else None
    state = {"control_mtime": 0.0, "control": {}, "saved": 0, "last_frame": 0.0, "params": None}

    def control() -> dict[str, Any]:
        try:
            mtime = (run_dir / CONTROL).stat().st_mtime
        except OSError:
            return state["control"]
        if mtime != state["control_mtime"]:
            state["control_mtime"], state["control"] = mtime, read_control(run_dir)
        return state["control"]

    def handle_save(run_state: Any) -> None:
        wanted = int(control().get("save", 0))
        if wanted <= state["saved"]:
            return
        state["saved"] = wanted
        if state["params"] is not None:
            params, step = state["params"]
            rundir.save_params(run_dir / rundir.CHECKPOINT, params)
            run_state.checkpoint = {"step": step, "request": wanted}
        else:
            run_state.checkpoint = {"step": 0, "request": wanted}
        writer_summary()

    def on_event(event: Any, run_state: Any) -> None:
        snapshot = getattr(event, "params", None)
        if snapshot is not None:
            state["params"] = (snapshot, event.step)
            if viewer is not None:
                viewer.update_params(snapshot)
        handle_save(run_state)
        now = time.monotonic()
        if viewer is not None and now - state["last_frame"] >= spec.frame_every:
            state["last_frame"] = now
            text = viewer.frame()
            if text:
                rundir.write_atomic(run_dir / LIVE_FRAME, text.encode("utf-8"))
        while control().get("pause") and not control().get("stop"):
            time.sleep(0.1)
            handle_save(run_state)  # a save asked for while paused is written at once

    def should_stop() -> bool:
        return bool(control().get("stop"))

    writer_summary = lambda: None  # noqa: E731  replaced once the trainer has its writer

    def on_start(writer: Any) -> None:
        nonlocal writer_summary
        writer_summary = writer.write_summary

    return trainer.train_run(spec.algo, spec.env_id, spec.config, run_dir, on_event=on_event,
                             should_stop=should_stop, label=spec.label,
                             experiment=spec.experiment, on_start=on_start, group=spec.group,
                             eval_episodes=spec.eval_episodes)


def _set_up(spec: RunSpec, run_dir: Path) -> None:
    """Call the spec's ``setup`` hook; if it fails, the run ends at once with status "error" and
    the reason, as any failed run does."""
    import importlib

    from algorithms import rundir, trainer

    module, _, name = spec.setup.partition(":")
    try:
        getattr(importlib.import_module(module), name)(spec)
    except Exception as exc:  # a hook may run a learner's file: anything can happen there
        writer = rundir.RunWriter(run_dir, spec.algo, spec.env_id, spec.config, spec.label,
                                  spec.experiment)
        message = " ".join(str(exc).split()) or type(exc).__name__
        writer.close("error", message)
        raise trainer.TrainingFailed(message) from exc


class _FrameMaker:
    """Plays the env with the latest policy the trainer shared (``common.episodes``), a few steps
    per frame, episode after episode."""

    def __init__(self, spec: RunSpec) -> None:
        self.spec = spec
        self.policy = None
        self.env = None
        self.episode = None  # the episode being played: a play_episode generator
        self.episode_seed = 0

    def update_params(self, params: dict[str, Any]) -> None:
        from algorithms import interface

        module = interface.load_algorithm(self.spec.algo)
        self.policy = module.make_policy(params, self.spec.env_id, self.spec.config)

    def act(self, obs):
        return self.policy(obs) if self.policy is not None else self.env.action_space.sample()

    def frame(self) -> str:
        from algorithms.common.envs import make_env
        from algorithms.common.episodes import play_episode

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
            if self.episode is None:
                self.episode = play_episode(self.env, self.act, self.episode_seed)
                self.episode_seed += 1
            step = next(self.episode, None)
            if step is None or step.done:
                self.episode = None
                break
        text = self.env.render()
        label = "policy being trained" if self.policy is not None else "random actions (no policy yet)"
        return f"{text}\n  acting: {label}" if isinstance(text, str) else ""


if __name__ == "__main__":
    raise SystemExit(main())
