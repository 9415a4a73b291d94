"""Train with your code: the reference solutions put in place of the library's functions compute
the same numbers under jax.jit, and a short PPO run with the learner's clip draws the library's
curve on the same seed."""

import os
import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from algorithms import ppo, td3
from algorithms.common import gae as gae_module
from tutor.labs import training
from tutor.labs.catalog import lab


def learner(name, tmp_path):
    path = tmp_path / lab(name).file_name
    path.write_text(lab(name).solution())
    module = training.load_module(path)
    return {name: f for (_, name), f in training.adapters(name, module).items()}


def test_reference_clip_and_gae_equal_the_library_under_jit(tmp_path):
    rng = np.random.default_rng(0)
    ratio = jnp.asarray(np.exp(rng.normal(0, 0.3, 256)), jnp.float32)
    adv = jnp.asarray(rng.normal(0, 1, 256), jnp.float32)
    mine = learner("clip", tmp_path)["clipped_surrogate"]
    assert np.array_equal(jax.jit(lambda r, a: mine(r, a, 0.2))(ratio, adv),
                          jax.jit(lambda r, a: ppo.clipped_surrogate(r, a, 0.2))(ratio, adv))
    t, n = 32, 8
    rewards = jnp.asarray(rng.random((t, n)), jnp.float32)
    values = jnp.asarray(rng.normal(size=(t, n)), jnp.float32)
    dones = jnp.asarray(rng.random((t, n)) < 0.05, jnp.float32)
    last = jnp.asarray(rng.normal(size=n), jnp.float32)
    path = tmp_path / "gae.py"
    path.write_text(lab("gae").solution())
    mine = training.library_gae(training.load_module(path).gae)
    got = jax.jit(lambda *a: mine(*a, 0.98, 0.8))(rewards, values, dones, last)
    want = jax.jit(lambda *a: gae_module.gae(*a, 0.98, 0.8))(rewards, values, dones, last)
    for g, w in zip(got, want, strict=True):
        assert np.array_equal(g, w)  # bit for bit: the same curves follow


def test_reference_td3_target_equals_the_library_under_jit(tmp_path):
    rng = np.random.default_rng(1)
    mine = learner("td3-target", tmp_path)
    r, d, q1, q2 = (jnp.asarray(x, jnp.float32) for x in (
        rng.normal(size=64), rng.random(64) < 0.2, rng.normal(size=64), rng.normal(size=64)))
    for twin in (True, False):
        assert np.array_equal(
            jax.jit(lambda *a, t=twin: mine["td3_target"](*a, twin_critics=t))(r, 0.99, d, q1, q2),
            jax.jit(lambda *a, t=twin: td3.td3_target(*a, twin_critics=t))(r, 0.99, d, q1, q2))
    mu = jnp.asarray(rng.uniform(-1, 1, (64, 1)), jnp.float32)
    z = jnp.asarray(rng.normal(size=(64, 1)), jnp.float32)
    box = (np.ones(1, np.float32), -np.ones(1, np.float32), np.ones(1, np.float32))
    assert np.array_equal(mine["smoothed_target_action"](mu, z, 0.2, 0.5, *box),
                          td3.smoothed_target_action(mu, z, 0.2, 0.5, *box))


def test_install_replaces_the_library_function_in_its_module(tmp_path, monkeypatch):
    path = tmp_path / "clip.py"
    path.write_text(lab("clip").solution())
    monkeypatch.setattr(ppo, "clipped_surrogate", ppo.clipped_surrogate)  # restored afterwards
    assert training.install("clip", path) == ["algorithms.ppo.clipped_surrogate"]
    assert ppo.clipped_surrogate.__name__ == "clipped_surrogate"
    assert ppo.clipped_surrogate.__module__ == "tutor.labs.training"


@pytest.mark.slow
def test_training_with_the_reference_clip_draws_the_librarys_curve(tmp_path):
    env = dict(os.environ, RL_TUTOR_LABS=str(tmp_path / "labs"), RL_TUTOR_RUNS=str(tmp_path / "r"),
               XDG_STATE_HOME=str(tmp_path / "state"), PYTHONPATH=os.pathsep.join(sys.path),
               RL_TUTOR_JAX_CACHE=str(tmp_path.parent / "jax-cache-shared"))
    (tmp_path / "labs").mkdir()
    (tmp_path / "labs" / "clip.py").write_text(lab("clip").solution())
    out = subprocess.run([sys.executable, "-m", "tutor", "lab", "train", "clip", "--steps",
                          "2048", "--headless"], env=env, capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "ppo library s0: budget, 2,048 steps" in out.stdout
    assert "ppo your clip s0: budget, 2,048 steps" in out.stdout
    assert "The curves match: all " in out.stdout


def test_the_verdict_says_where_two_curves_part_in_returns():
    from types import SimpleNamespace

    from tutor.labs.training import compare

    def run(returns, goal_step=None, final=None):
        steps = [100.0 * (i + 1) for i in range(len(returns))]
        return SimpleNamespace(returns=SimpleNamespace(ys=returns, xs=steps), goal_step=goal_step,
                               threshold=475.0, eval={"mean_return": final} if final else None)

    same = compare(run([10.0, 20.0, 500.0], 3000, 500.0), run([10.0, 20.0, 500.0], 3000, 500.0))
    assert same.equal and same.text.startswith("The curves match: all 3 episode returns")
    assert "the library's at step 3,000, yours at step 3,000" in same.text
    assert "Final evaluation: the library's 500, yours 500." in same.text and same.gap == 0
    parted = compare(run([10.0, 20.0, 500.0], 3000, 480.0), run([10.0, 21.0, 30.0], None, 25.0))
    assert not parted.equal and parted.first_difference == 1 and parted.part_step == 200
    assert ("part at episode 2 of 3 (step 200): the library's return 20.0, yours 21.0."
            in parted.text)
    # where each ended, in returns: the last episodes' mean and the final evaluation
    assert "Last 10 episodes: the library's mean return 176.7, yours 20.3." in parted.text
    assert "Final evaluation: the library's 480, yours 25." in parted.text
    assert parted.gap == 455.0 and "yours not reached" in parted.text
    assert "float32 rounding" not in parted.text
    # the rounding is named only when every check of the learner's code passed
    assert "float32 rounding" in compare(run([10.0, 20.0, 500.0], 3000), run([10.0, 21.0, 30.0]),
                                         checks_pass=True).text
    first = compare(run([10.0]), run([11.0]), checks_pass=True)
    assert first.first_difference == 0 and "float32" not in first.text  # wrong from the start
    shorter = compare(run([10.0, 20.0]), run([10.0]))
    assert shorter.first_difference == 1 and not shorter.equal
    assert not compare(run([]), run([])).equal
