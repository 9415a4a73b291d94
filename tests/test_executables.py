"""The compiled-program cache on disk (algorithms/common/executables.py): a warm run loads what a
cold one saved and learns bit for bit the same; a file it cannot verify is never unpickled."""

from __future__ import annotations

import dataclasses
import os
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from algorithms.common import executables
from algorithms.config import parse_config
from algorithms.config.fields import program_part
from mini_envs.catalog import CARTPOLE
from mini_envs.catalog import CARTPOLE_CONTINUOUS as CONTINUOUS

TINY_PPO = ["num_envs=2", "num_steps=64", "hidden_sizes=8", "update_epochs=2",
            "num_minibatches=2", "probe_every=1"]
TINY_TD3 = ["hidden_sizes=8", "batch_size=16", "warmup_steps=50", "update_every=25",
            "buffer_size=500", "probe_every=1"]


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("RL_TUTOR_JAX_CACHE", str(tmp_path / "jax"))
    monkeypatch.setenv(executables.ENV_VARIABLE, "1")  # the suite runs with it off (conftest)
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "data"))  # this test's own key
    executables._secret.cache_clear()
    executables.on_disk.cache_clear()
    executables.SOURCES.clear()
    yield tmp_path / "jax" / "executables"
    executables._secret.cache_clear()
    executables.on_disk.cache_clear()


def train(algo, env_id, settings, steps):
    """A fresh process's view: nothing compiled in memory, only what is on disk."""
    from algorithms.common.jax_setup import configure_jax
    from algorithms.interface import load_algorithm

    configure_jax()
    executables.on_disk.cache_clear()
    config = parse_config(algo, settings, steps=steps, env_id=env_id)
    events = list(load_algorithm(algo).train(config, env_id))
    updates = [e.metrics for e in events if e.kind == "update"]
    return events[-1].params, updates


def sources(name):
    return executables.SOURCES.get(name, [])


def same(a, b):
    (params_a, metrics_a), (params_b, metrics_b) = a, b
    assert params_a.keys() == params_b.keys()
    for key in params_a:
        np.testing.assert_array_equal(params_a[key], params_b[key], err_msg=key)
    assert metrics_a == metrics_b


@pytest.mark.parametrize(("algo", "env_id", "settings", "steps"), [
    ("ppo", CARTPOLE, TINY_PPO, 512), ("td3", CONTINUOUS, TINY_TD3, 150)])
def test_a_warm_run_loads_what_the_cold_one_saved_and_learns_the_same(
        cache, monkeypatch, algo, env_id, settings, steps):
    update = f"algorithms.{algo}.update"
    cold = train(algo, env_id, settings, steps)
    assert sources(update) == ["saved"]
    assert any(p.name.startswith(update) for p in cache.iterdir())
    warm = train(algo, env_id, settings, steps)
    assert sources(update) == ["saved", "loaded"]
    same(cold, warm)
    for path in cache.glob(f"{update}-*.exe"):  # pruned, or an edit to the code: compiled
        path.unlink()  # afresh (JAX's cache kept no copy, which would not serialize) and saved
    same(cold, train(algo, env_id, settings, steps))
    assert sources(update)[-1] == "saved"
    monkeypatch.setenv(executables.ENV_VARIABLE, "0")  # off: the plain jax.jit call
    same(cold, train(algo, env_id, settings, steps))
    assert sources(update)[-1] == "jit"


def test_a_file_it_cannot_verify_is_deleted_unread_and_the_run_goes_on(cache, monkeypatch):
    first = train("ppo", CARTPOLE, TINY_PPO, 256)
    (update,) = cache.glob("algorithms.ppo.update-*.exe")
    data = update.read_bytes()
    unpickled = []
    real_loads = pickle.loads
    monkeypatch.setattr(pickle, "loads", lambda b, **k: unpickled.append(bytes(b)) or real_loads(b, **k))
    for broken in (data[:-1] + bytes([data[-1] ^ 1]),  # one bit of the body
                   data[: len(data) // 2],  # truncated
                   b"garbage",
                   executables.MAGIC + b"\0" * 32 + pickle.dumps(("key", b"", None, None))):
        update.write_bytes(broken)
        same(first, train("ppo", CARTPOLE, TINY_PPO, 256))
        assert not any(broken.endswith(body) for body in unpickled)  # the probe's file is read
        assert sources("algorithms.ppo.update")[-1] == "saved"  # compiled again, saved anew
        assert update.read_bytes() != broken


def test_a_key_others_can_read_turns_the_cache_off(cache, tmp_path):
    key = executables.key_path()
    assert key.is_relative_to(tmp_path / "data")
    train("ppo", CARTPOLE, TINY_PPO, 128)
    assert key.stat().st_mode & 0o777 == 0o600 and len(key.read_bytes()) == 32
    os.chmod(key, 0o644)
    executables._secret.cache_clear()
    train("ppo", CARTPOLE, TINY_PPO, 128)
    assert sources("algorithms.ppo.update")[-1] == "jit"


def test_another_config_is_another_program(cache):
    train("ppo", CARTPOLE, TINY_PPO, 128)
    train("ppo", CARTPOLE, [*TINY_PPO, "clip_eps=0.1"], 128)
    assert sources("algorithms.ppo.update") == ["saved", "saved"]
    assert len(list(cache.glob("algorithms.ppo.update-*.exe"))) == 2
    train("ppo", CARTPOLE, [*TINY_PPO, "seed=3"], 128)  # the seed is not program: the same file
    assert sources("algorithms.ppo.update")[-1] == "loaded"


class _Captured(Exception):
    pass


def _first_update_args(monkeypatch, algo, env_id, settings):
    """The arguments the loop passes to the algorithm's update on its first call."""
    from algorithms.common import offpolicy, onpolicy
    from algorithms.interface import load_algorithm

    seen = {}

    def capture(jitted, statics=2):
        def call(*args):
            if jitted.__name__ == "update":
                seen["args"] = args
                raise _Captured
            return jitted(*args)
        return call

    monkeypatch.setattr(onpolicy, "on_disk", capture)
    monkeypatch.setattr(offpolicy, "on_disk", capture)
    config = parse_config(algo, settings, steps=100_000, env_id=env_id)
    with pytest.raises(_Captured):
        list(load_algorithm(algo).train(config, env_id))
    return load_algorithm(algo).update, seen["args"]


ON_TINY = ["num_envs=2", "num_steps=16", "hidden_sizes=8"]
OFF_TINY = ["hidden_sizes=8", "batch_size=8", "warmup_steps=20", "update_every=20"]


@pytest.mark.parametrize("algo", ["reinforce", "npg", "trpo", "ppo", "ddpg", "td3", "sac"])
def test_the_knobs_said_not_to_reach_a_program_do_not(monkeypatch, algo):
    """``program_part`` drops the seed, the evaluation and probe cadences and (but for PPO) the
    budget from the key of a compiled program; here is the proof that the lowered update is the
    same without them, and that PPO's budget does reach its update (the annealed α)."""
    from algorithms.config.fields import knob_of

    env_id = CARTPOLE if algo in ("reinforce", "npg", "trpo", "ppo") else CONTINUOUS
    update, args = _first_update_args(monkeypatch, algo, env_id,
                                      ON_TINY if env_id == CARTPOLE else OFF_TINY)
    *dynamic, config, spec = args
    neutral = [f.name for f in dataclasses.fields(config) if not knob_of(f).program]
    assert set(neutral) >= {"seed", "eval_every", "eval_episodes", "probe_every"}
    assert ("total_steps" in neutral) == (algo != "ppo")
    other = dataclasses.replace(config, **{name: getattr(config, name) + 7 for name in neutral})
    assert other != config and program_part(other) == program_part(config)
    program = update.lower(*dynamic, config, spec).as_text()
    assert update.lower(*dynamic, other, spec).as_text() == program
    if algo == "ppo":
        longer = dataclasses.replace(config, total_steps=2 * config.total_steps)
        assert update.lower(*dynamic, longer, spec).as_text() != program


@settings(max_examples=60)
@given(st.binary(max_size=300), st.booleans())
def test_fuzz_no_file_but_one_this_user_signed_is_unpickled(tmp_path_factory, data, magic):
    path = tmp_path_factory.mktemp("exe") / "f.exe"
    path.write_bytes((executables.MAGIC if magic else b"") + data)
    unpickled = []
    real_loads = pickle.loads
    try:
        pickle.loads = lambda b, **k: unpickled.append(b) or real_loads(b, **k)
        assert executables._load(path, "key", b"k" * 32) is None
    finally:
        pickle.loads = real_loads
    assert unpickled == [] and not path.exists()


def test_a_learners_code_in_place_neither_loads_nor_saves_a_program(cache, monkeypatch, tmp_path):
    """A lab swaps the learner's function in where the library's update looks it up: the key
    cannot see that, so the learner's run must not load the library's program (it would train
    the library's code) nor save its own under the library's key (the next library run would
    train the learner's: that it saves nothing is what keeps the library's file the library's)."""
    import jax

    from algorithms import ppo
    from tutor.labs import training
    from tutor.labs.catalog import lab

    monkeypatch.setattr(executables, "_BYPASSED", [])
    settings = [s for s in TINY_PPO if not s.startswith("probe_every")] + ["probe_every=0"]
    library = train("ppo", CARTPOLE, settings, 256)
    assert executables.counts() == {"loaded": 0, "saved": 1}  # the update (no probes)
    saved = sorted(p.name for p in cache.iterdir())
    path = tmp_path / "debug_gae.py"
    path.write_text(lab("debug-gae").template())  # the planted bug: a different update
    real = ppo.rollout_samples
    try:
        training.install("debug-gae", path)  # what the learner's worker does before training
        jax.clear_caches()
        assert not executables.enabled()
        learner = train("ppo", CARTPOLE, settings, 256)
    finally:
        ppo.rollout_samples = real
        executables._BYPASSED.clear()
        jax.clear_caches()
    assert executables.counts() == {"loaded": 0, "saved": 1}  # nothing loaded, nothing saved
    assert sorted(p.name for p in cache.iterdir()) == saved
    assert any(not np.array_equal(learner[0][k], library[0][k]) for k in library[0])


def test_a_labs_check_with_its_functions_in_place_bypasses_the_cache(monkeypatch):
    from tutor.labs.checks.harness import replaced

    monkeypatch.setattr(executables, "_BYPASSED", [])
    monkeypatch.setenv(executables.ENV_VARIABLE, "1")
    assert executables.enabled()
    with replaced({}, clear=False):
        assert not executables.enabled()
    assert not executables.enabled()  # for the rest of the process: its traces may be stale
