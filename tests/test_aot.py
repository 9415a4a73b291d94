"""The on-disk cache of compiled updates (algorithms/common/aot.py): what it loads must compute
exactly what a fresh compile computes, and anything wrong with it must fall back to a plain jit."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from algorithms.common import aot

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def folder(tmp_path, monkeypatch):
    monkeypatch.delenv("RL_TUTOR_EXECUTABLE_CACHE", raising=False)
    previous = aot._DIRECTORY
    aot.set_directory(tmp_path / "executables")
    yield tmp_path / "executables"
    aot.set_directory(previous)


def _update(state, x):
    # a small stand-in for an update: a pytree in, a pytree out
    w, b = state
    y = jnp.tanh(x @ w + b)
    return (w - 0.1 * x.T @ y, b - 0.1 * y.sum(0)), {"loss": jnp.mean(y**2)}


def _args(n=3, seed=0):
    rng = np.random.default_rng(seed)
    state = (rng.normal(size=(n, 2)).astype(np.float32), np.zeros(2, np.float32))
    return state, rng.normal(size=(5, n)).astype(np.float32)


def _files(folder: Path) -> list[Path]:
    return sorted(folder.glob("*.exe"))


def test_a_second_instance_loads_the_executable_and_computes_the_same(folder):
    expected = jax.jit(_update)(*_args())
    first = aot.DiskCompiled(jax.jit(_update), "toy", "v1")
    out = first(*_args())
    assert first.sources == ["compiled"] and len(_files(folder)) == 1
    second = aot.DiskCompiled(jax.jit(_update), "toy", "v1")
    again = second(*_args())
    assert second.sources == ["loaded"]
    for got in (out, again):
        for a, b in zip(jax.tree_util.tree_leaves(got), jax.tree_util.tree_leaves(expected),
                        strict=True):
            np.testing.assert_array_equal(a, b)
    second(*_args())  # later calls go straight to the executable
    assert second.sources == ["loaded"]


def test_the_key_separates_programs_and_argument_shapes(folder):
    aot.DiskCompiled(jax.jit(_update), "toy", "v1")(*_args(3))
    aot.DiskCompiled(jax.jit(_update), "toy", "v2")(*_args(3))  # another static key
    both = aot.DiskCompiled(jax.jit(_update), "toy", "v1")
    both(*_args(3))
    both(*_args(4))  # another shape: its own executable, next to the first
    assert both.sources == ["loaded", "compiled"]
    assert len(_files(folder)) == 3


def test_a_damaged_file_is_replaced_by_a_fresh_compile(folder):
    aot.DiskCompiled(jax.jit(_update), "toy", "v1")(*_args())
    (path,) = _files(folder)
    path.write_bytes(b"not an executable")
    again = aot.DiskCompiled(jax.jit(_update), "toy", "v1")
    out = again(*_args())
    assert again.sources == ["compiled"]
    np.testing.assert_array_equal(out[1]["loss"], jax.jit(_update)(*_args())[1]["loss"])
    loaded = aot.DiskCompiled(jax.jit(_update), "toy", "v1")
    loaded(*_args())
    assert loaded.sources == ["loaded"]


def test_an_executable_that_fails_to_run_is_deleted_and_the_jit_takes_over(folder, monkeypatch):
    aot.DiskCompiled(jax.jit(_update), "toy", "v1")(*_args())
    (path,) = _files(folder)

    def broken(*args):
        raise RuntimeError("NOT_FOUND: Function fusion.1 not found")

    monkeypatch.setattr(aot, "_load", lambda path, key: broken)
    fallback = aot.DiskCompiled(jax.jit(_update), "toy", "v1")
    out = fallback(*_args())
    assert fallback.sources == ["jit"] and not path.exists()
    np.testing.assert_array_equal(out[1]["loss"], jax.jit(_update)(*_args())[1]["loss"])


def test_off_without_a_directory_or_with_the_environment_variable(folder, monkeypatch):
    monkeypatch.setenv("RL_TUTOR_EXECUTABLE_CACHE", "0")
    off = aot.DiskCompiled(jax.jit(_update), "toy", "v1")
    off(*_args())
    assert off.sources == ["jit"] and not _files(folder)
    monkeypatch.delenv("RL_TUTOR_EXECUTABLE_CACHE")
    aot.set_directory(None)
    none = aot.DiskCompiled(jax.jit(_update), "toy", "v1")
    none(*_args())
    assert none.sources == ["jit"]


def test_an_unwritable_directory_still_trains(tmp_path, monkeypatch):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    previous = aot._DIRECTORY
    aot.set_directory(blocker / "executables")  # cannot be created: a file is in the way
    try:
        unsaved = aot.DiskCompiled(jax.jit(_update), "toy", "v1")
        out = unsaved(*_args())
    finally:
        aot.set_directory(previous)
    assert unsaved.sources == ["unsaved"]
    np.testing.assert_array_equal(out[1]["loss"], jax.jit(_update)(*_args())[1]["loss"])


def test_only_the_most_recently_used_files_are_kept(folder, monkeypatch):
    monkeypatch.setattr(aot, "MAX_FILES", 2)
    for n in (2, 3, 4):
        aot.DiskCompiled(jax.jit(_update), "toy", "v1")(*_args(n))
    assert len(_files(folder)) == 2


def test_the_code_hash_changes_when_any_module_changes(tmp_path):
    package = tmp_path / "algorithms"
    shutil.copytree(REPO / "algorithms", package, ignore=shutil.ignore_patterns("__pycache__"))
    before = aot.code_hash(package)
    assert aot.code_hash(package) == before
    target = package / "common" / "gae.py"
    target.write_text(target.read_text() + "\n# an edit\n")
    assert aot.code_hash(package) != before


PROBE = """
import json, sys
from algorithms import trainer, interface
from algorithms.common import loop
trainer.enable_compilation_cache(sys.argv[1])
module = interface.load_algorithm(sys.argv[2])
config = module.Config(total_steps=2048, seed=3)
events = list(module.train(config, "mini_envs/CartPole-v0"))
returns = [e.episode_return for e in events if e.kind == "episode"]
params = events[-1].params
print(json.dumps({
    "sources": [s for u in loop._UPDATES.values() for s in u.sources],
    "returns": returns,
    "params": {k: v.tolist() for k, v in params.items()},
}))
"""


@pytest.mark.parametrize("algo", ["ppo", "trpo"])
def test_a_warm_run_loads_its_update_and_trains_the_same_curve(algo, tmp_path):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    env.pop("RL_TUTOR_EXECUTABLE_CACHE", None)

    def run():
        out = subprocess.run([sys.executable, "-c", PROBE, str(tmp_path / "cache"), algo],
                             capture_output=True, text=True, env=env, cwd=REPO, timeout=300,
                             check=True)
        return json.loads(out.stdout.strip().splitlines()[-1])

    cold, warm = run(), run()
    assert cold["sources"] == ["compiled"] and warm["sources"] == ["loaded"]
    assert warm["returns"] == cold["returns"] and len(cold["returns"]) > 10
    assert warm["params"] == cold["params"]
