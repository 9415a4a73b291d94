"""Compiling while the learner reads: a run's programs are compiled into JAX's persistent cache in
a background process at the lowest CPU priority, before the run is started, so the run that
follows loads them instead of compiling (its first update comes seconds sooner).

``Warmer`` is the UI's side: the Train form asks for the run it describes (``want``): at once
for the settings it opens on, and a second after the last change of its algorithm, env or knobs
for the others, the warmer starts ``python -m tutor.runs.warmup SPEC`` for it (unless every CPU
trains already), and the app's timer ``tend``-s it. ``main`` is that process: ``algorithms.trainer.compile_run`` goes as far as the
first update and stops, writing nothing but the cache. The home screen warms the default PPO run
on the cart-pole once per version of the algorithms' code.
"""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from tutor.runs.queue import RunQueue
    from tutor.runs.spec import RunSpec

#: Seconds the form's settings must stay put before their program is compiled.
DEBOUNCE_SECONDS = 1.0
#: Set to 0 to compile nothing in the background (the tests do, but for the one about it).
ENV_VARIABLE = "RL_TUTOR_WARMUP"
#: The compiling process's niceness: below the UI (0) and below training runs (10).
NICENESS = 19


def spec_key(spec: Any) -> str:
    """What decides the compiled programs: the algorithm, the env and every knob that reaches
    them (``program_part``: not the seed, nor the evaluation and probe cadences, nor the budget
    of an algorithm whose programs never see it, so a learner who changes only those on the form
    keeps the compile under way)."""
    from algorithms.config import config_to_dict
    from algorithms.config.fields import program_part

    return json.dumps([spec.algo, spec.env_id, config_to_dict(program_part(spec.config))],
                      sort_keys=True)


def code_version() -> str:
    """A digest of the algorithms' source: a new version compiles new programs."""
    from algorithms.common.jax_setup import code_hash

    return code_hash()[:12]


class Warmer:
    """At most one compiling process at a time, for the last run asked for."""

    def __init__(self, queue: RunQueue) -> None:
        self.queue = queue
        self.process: subprocess.Popen | None = None
        self.key = ""  # what the process compiles
        self.done: set[str] = set()  # compiled by this app's processes
        self._wanted: tuple[str, Any] | None = None
        self._since = 0.0
        self.on_done = None  # called with the spec key when a compile ends well (tests, markers)

    def want(self, spec: RunSpec, marker: Path | None = None, at_once: bool = False) -> None:
        """The learner is looking at this run: compile it once the settings stay put (then
        touch ``marker``, if given). ``at_once``: no waiting for the settings to settle (the
        form just opened on them: the run most learners start)."""
        if os.environ.get(ENV_VARIABLE, "1") == "0":
            return
        key = spec_key(spec)
        if key in self.done or (key == self.key and self.running):
            self._wanted = None
            return
        self._wanted = (key, spec, marker)
        self._since = time.monotonic() - (DEBOUNCE_SECONDS if at_once else 0.0)

    def want_default(self) -> None:
        """The default PPO run on the cart-pole, once per version of the algorithms' code."""
        marker = default_marker()
        if not marker.exists() and self._wanted is None and not self.running:
            self.want(default_spec(), marker)

    @property
    def running(self) -> bool:
        return self.process is not None and self.process.poll() is None

    def cpus_free(self) -> bool:
        """No compiling while every CPU trains: a running training needs them."""
        return len(self.queue.training()) < self.queue.parallel

    def tend(self) -> None:
        """Notice a compile that ended; start the one wanted; give way to training."""
        if self.process is not None and self.process.poll() is not None:
            if self.process.returncode == 0:
                self.done.add(self.key)
                if self.on_done is not None:
                    self.on_done(self.key)
            self.process, self.key = None, ""
        if self.running and not self.cpus_free() and not any(
                self.compiling(s) for s in self.queue.waiting()):
            self.stop()  # training needs every CPU, and no run waits for this compile
        if self._wanted is None or time.monotonic() - self._since < DEBOUNCE_SECONDS:
            return
        if not self.cpus_free():
            return  # asked again once a CPU is free
        key, spec, marker = self._wanted
        self._wanted = None
        if key in self.done:
            return
        self.stop()  # the settings changed: the old program is not the one wanted now
        self.process = start(spec, marker)
        self.key = key

    def started(self, specs: list) -> None:
        """Runs are queued now. A compile of one of them goes on: the run waits for it (the
        queue asks ``compiling``) and then loads its programs; a compile wanted for one of them
        is not needed any more (the run compiles what it needs)."""
        keys = {spec_key(s) for s in specs}
        if self._wanted is not None and self._wanted[0] in keys:
            self._wanted = None

    def compiling(self, session: Any) -> bool:
        """Whether ``session``'s run should wait: its programs are being compiled right now."""
        return (self.running and session.spec is not None
                and spec_key(session.spec) == self.key)

    def stop(self) -> None:
        if self.running:
            import signal

            if self.process.pid > 0:  # its own session: the process and anything it started
                with contextlib.suppress(OSError):
                    os.killpg(self.process.pid, signal.SIGKILL)
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.process.wait(timeout=5)
        self.process, self.key = None, ""


def start(spec: RunSpec, marker: Path | None = None) -> subprocess.Popen:
    env = dict(os.environ)
    repo = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = repo + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    marked = [str(marker)] if marker is not None else []
    return subprocess.Popen([sys.executable, "-m", "tutor.runs.warmup", spec.to_json(), *marked],
                            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True, env=env)


def default_spec() -> RunSpec:
    """The run `tutor train ppo` and the Train form start with nothing changed."""
    from algorithms.config import parse_config
    from mini_envs.catalog import CARTPOLE
    from tutor.runs.spec import RunSpec

    return RunSpec("ppo", CARTPOLE, parse_config("ppo", env_id=CARTPOLE), out="")


def default_marker() -> Path:
    """The file that says the default PPO cart-pole run of this code version is compiled."""
    from algorithms.common.jax_setup import cache_directory

    return cache_directory() / f"warmed-ppo-cartpole-{code_version()}"


def main(argv: list[str] | None = None) -> int:
    """``python -m tutor.runs.warmup SPEC_JSON [MARKER]``: compile the spec's run, then touch
    MARKER if given."""
    args = sys.argv[1:] if argv is None else argv
    with contextlib.suppress(OSError):
        os.nice(NICENESS)
    from algorithms import trainer
    from tutor.runs.spec import RunSpec

    spec = RunSpec.from_json(args[0])
    trainer.compile_run(spec.algo, spec.env_id, spec.config)
    if len(args) > 1:
        Path(args[1]).parent.mkdir(parents=True, exist_ok=True)
        Path(args[1]).touch()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
