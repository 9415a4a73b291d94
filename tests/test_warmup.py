"""Compiling while the learner reads: the Train form's run is compiled in the background into
JAX's persistent cache, and the run the form then starts loads every program from it."""

from __future__ import annotations

import json
import time

import pytest

from algorithms import rundir
from tutor.runs.warmup import Warmer, spec_key
from tutor.tui.app import TutorApp
from tutor.tui.screens.train import TrainScreen


@pytest.fixture
def fresh(tmp_path, monkeypatch):
    monkeypatch.setenv("RL_TUTOR_WARMUP", "1")
    monkeypatch.setenv("RL_TUTOR_RUNS", str(tmp_path / "runs"))
    monkeypatch.setenv("RL_TUTOR_JAX_CACHE", str(tmp_path / "jax"))  # empty: nothing compiled
    monkeypatch.setenv("RL_TUTOR_EXECUTABLE_CACHE", "1")  # whole programs too (conftest: off)
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))  # the executables' own key
    monkeypatch.setattr(TutorApp, "WARM_DEFAULT_AFTER", 3600.0)
    monkeypatch.setattr("tutor.runs.warmup.DEBOUNCE_SECONDS", 0.2)
    return tmp_path


async def wait_for(pilot, condition, timeout=240.0):
    start = time.monotonic()
    while time.monotonic() - start < timeout and not condition():
        await pilot.pause(0.3)
    return condition()


async def test_the_run_the_form_starts_finds_its_programs_compiled(fresh):
    app = TutorApp(progress_path=fresh / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("t")
        await pilot.pause()
        form = app.screen
        form.query_one("#steps").value = "512"
        form.query_one("#knob-hidden_sizes").value = "16,16"
        await pilot.pause(0.5)
        wanted = spec_key(form.spec())
        assert await wait_for(pilot, lambda: wanted in app.warmer.done), "never compiled"
        # another seed and another evaluation change no compiled program: nothing to compile again
        form.query_one("#seed").value = "3"
        form.query_one("#knob-eval_every").value = "256"
        await pilot.pause(0.5)
        assert spec_key(form.spec()) == wanted and not app.warmer.running
        await pilot.press("f5")
        await pilot.pause()
        screen = app.screen
        assert isinstance(screen, TrainScreen)
        session = screen.entries[0]
        assert await wait_for(pilot, lambda: not session.running)
        summary = rundir.read_summary(session.run_dir)
        assert summary["status"] == "budget", summary.get("message")
        # nothing compiled: the update and its probe load whole from the background's files
        assert summary["compile_cache"]["misses"] == 0 and summary["compile_cache"]["saved"] == 0
        assert summary["compile_cache"]["loaded"] >= 2
        recorded = json.loads((session.run_dir / "config.json").read_text(encoding="utf-8"))
        assert recorded["config"]["seed"] == 3 and recorded["config"]["eval_every"] == 256


def test_the_warmer_gives_way_to_training_and_waits_for_the_settings_to_settle(monkeypatch):
    class Queue:
        parallel = 2

        def __init__(self):
            self.live = []

        def training(self):
            return self.live

        def waiting(self):
            return []

    started = []
    monkeypatch.setattr("tutor.runs.warmup.start", lambda spec, marker=None: started.append(spec)
                        or _Alive())
    monkeypatch.setattr("tutor.runs.warmup.DEBOUNCE_SECONDS", 0.05)
    monkeypatch.setenv("RL_TUTOR_WARMUP", "1")
    from tutor.runs.warmup import default_spec

    queue = Queue()
    warmer = Warmer(queue)
    warmer.want(default_spec())
    warmer.tend()
    assert started == []  # the settings just changed: wait for them to stay put
    time.sleep(0.06)
    queue.live = ["a", "b"]  # both CPUs train
    warmer.tend()
    assert started == []
    queue.live = ["a"]
    warmer.tend()
    assert len(started) == 1 and warmer.running
    queue.live = ["a", "b"]  # a second run starts: the compile makes way
    warmer.tend()
    assert not warmer.running
    # the settings the form opens on compile at once, without waiting for them to settle
    queue.live = []
    warmer.want(default_spec(), at_once=True)
    warmer.tend()
    assert len(started) == 2 and warmer.running


class _Alive:
    pid = 0
    returncode = None

    def poll(self):
        return self.returncode

    def wait(self, timeout=None):
        self.returncode = -9
        return self.returncode


def test_a_run_started_while_its_programs_compile_waits_for_them(monkeypatch, tmp_path):
    # the learner presses F5 before the background compile is done: the run stays queued (no
    # second compile on the other CPU) and starts the moment the compile ends
    from algorithms.config import parse_config
    from mini_envs.catalog import CARTPOLE
    from tutor.runs.queue import RunQueue
    from tutor.runs.session import TrainingSession
    from tutor.runs.spec import RunSpec

    monkeypatch.setenv("RL_TUTOR_WARMUP", "1")
    monkeypatch.setattr("tutor.runs.warmup.DEBOUNCE_SECONDS", 0.0)
    compile_process = _Alive()
    monkeypatch.setattr("tutor.runs.warmup.start", lambda spec, marker=None: compile_process)
    started = []
    monkeypatch.setattr(TrainingSession, "start", lambda self: started.append(self))
    queue = RunQueue(parallel=2)
    warmer = Warmer(queue)
    queue.wait_for = warmer.compiling
    spec = RunSpec("ppo", CARTPOLE, parse_config("ppo", steps=512), out=str(tmp_path / "run"))
    warmer.want(spec)
    warmer.tend()
    assert warmer.running
    warmer.started([spec])
    (session,) = queue.submit([spec])
    assert session.waiting and started == []  # held for the compile
    warmer.tend()
    assert warmer.running  # no run trains: the compile goes on
    compile_process.returncode = 0  # done
    warmer.tend()
    queue.tend()
    assert started == [session] and spec_key(spec) in warmer.done
