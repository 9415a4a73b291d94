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
from tutor.labs import comparison, training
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
               XDG_STATE_HOME=str(tmp_path / "state"), PYTHONPATH=os.pathsep.join(sys.path))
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

    from tutor.labs.comparison import compare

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


# --- the labs added in issue 22: the reference solutions in place compute the library's numbers


def _cartpole_batch(seed=0, t=16, n=4):
    """A PPO state and a random [T, N] rollout of the cart-pole's shapes."""
    from algorithms.common import policy as pi
    from algorithms.config import parse_config
    from mini_envs.catalog import CARTPOLE

    obs_dim, spec = pi.spaces_of_env(CARTPOLE)
    config = parse_config("ppo", [], seed=seed)
    state = ppo.init_state(config, np.random.default_rng(seed), obs_dim, spec)
    rng = np.random.default_rng(seed + 1)
    batch = {"obs": rng.normal(size=(t, n, obs_dim)), "actions": rng.integers(0, 2, (t, n)),
             "rewards": np.ones((t, n)), "dones": (rng.random((t, n)) < 0.1).astype(float),
             "last_obs": rng.normal(size=(n, obs_dim))}
    batch = {k: jnp.asarray(v, jnp.int32 if k == "actions" else jnp.float32)
             for k, v in batch.items()}
    return config, spec, state, batch


def _install(name, tmp_path, monkeypatch):
    """The reference solution put in place, the library's functions kept to compare."""
    import importlib

    path = tmp_path / lab(name).file_name
    path.write_text(lab(name).solution())
    functions = training.adapters(name, training.load_module(path))
    originals = {}
    for (module_name, fn), new in functions.items():
        module = importlib.import_module(module_name)
        originals[fn] = getattr(module, fn)
        monkeypatch.setattr(module, fn, new)
    return originals


def test_reference_ppo_loss_is_the_librarys_loss_and_gradient(tmp_path, monkeypatch):
    config, spec, state, batch = _cartpole_batch()
    samples, _ = ppo.rollout_samples(state[0], batch, config, spec)
    library = _install("ppo-loss", tmp_path, monkeypatch)["ppo_loss"]
    grad = lambda f: jax.jit(jax.value_and_grad(lambda p: f(p, samples, config, spec)[0]))  # noqa: E731
    (mine, g_mine), (want, g_want) = grad(ppo.ppo_loss)(state[0]), grad(library)(state[0])
    assert np.array_equal(mine, want)
    assert all(np.array_equal(a, b) for a, b in zip(jax.tree.leaves(g_mine),
                                                   jax.tree.leaves(g_want), strict=True))
    aux_mine, aux_want = ppo.ppo_loss(state[0], samples, config, spec)[1], library(
        state[0], samples, config, spec)[1]
    assert set(aux_mine) == set(aux_want)
    assert all(np.allclose(aux_mine[k], aux_want[k], rtol=1e-6) for k in aux_want)


def test_reference_alpha_loss_and_target_entropy_are_the_librarys(tmp_path, monkeypatch):
    from algorithms import sac
    from algorithms.common.offpolicy import ActionBox
    from algorithms.config import parse_config

    library = _install("sac-alpha", tmp_path, monkeypatch)
    config, box = parse_config("sac", []), ActionBox((-1.0, -1.0), (1.0, 1.0))
    assert sac.target_entropy(config, box) == library["target_entropy"](config, box) == -2.0
    logp = jnp.asarray(np.random.default_rng(3).normal(size=256), jnp.float32)
    mine = jax.jit(jax.value_and_grad(sac.alpha_loss))(jnp.float32(-1.3), logp, -2.0)
    want = jax.jit(jax.value_and_grad(library["alpha_loss"]))(jnp.float32(-1.3), logp, -2.0)
    assert np.array_equal(mine[0], want[0]) and np.array_equal(mine[1], want[1])


def test_reference_line_search_takes_the_librarys_step(tmp_path, monkeypatch):
    from algorithms import trpo

    library = _install("line-search", tmp_path, monkeypatch)
    f = jnp.asarray([[4.0, 0.0], [0.0, 0.5]], jnp.float32)

    def problem(growth):
        theta0 = jnp.asarray([0.3, -0.2], jnp.float32)
        surrogate = lambda th: jnp.sum(th - theta0) - 0.05 * jnp.sum((th - theta0) ** 2)  # noqa: E731
        q = lambda th: 0.5 * (th - theta0) @ f @ (th - theta0)  # noqa: E731
        kl = lambda th: q(th) * (1 + growth * jnp.sqrt(2 * q(th)))  # noqa: E731
        return surrogate, kl, theta0

    for growth in (0.0, 3.0, 40.0):  # accepted at once, after a backtrack, after several
        surrogate, kl, theta0 = problem(growth)
        step = jnp.asarray([0.03, 0.24], jnp.float32)

        def search(accept_fn, search_fn, s=surrogate, k=kl, t=theta0, st=step):
            return jax.jit(lambda: search_fn(accept_fn(s, k, t, 0.02), t, st, 10, 0.5))()

        mine = search(trpo.acceptance, trpo.backtracking_line_search)
        want = search(library["acceptance"], library["backtracking_line_search"])
        for a, b in zip(mine, want, strict=True):
            assert np.array_equal(a, b), growth
    # the record TRPO's probe keeps runs the library's test, which the replacement still is
    surrogate, kl, theta0 = problem(3.0)
    test = trpo.acceptance(surrogate, kl, theta0, 0.02)
    assert bool(test(theta0 + 0.5 * jnp.asarray([0.03, 0.24]))) and not bool(
        test(theta0 + jnp.asarray([0.03, 0.24])))


def test_reference_reward_to_go_and_loss_are_reinforces(tmp_path, monkeypatch):
    from algorithms import reinforce
    from algorithms.config import parse_config

    _, spec, state, batch = _cartpole_batch(seed=4)
    config = parse_config("reinforce", [])
    assert not config.normalize_advantages
    library = _install("policy-gradient", tmp_path, monkeypatch)
    mine = jax.jit(lambda: reinforce.rollout_samples(state[0], batch, config, spec))()
    want = jax.jit(lambda: library["rollout_samples"](state[0], batch, config, spec))()
    # jax unrolls the learner's Python loop where the library scans: XLA fuses the two
    # differently, and a return may differ in its last bit (so these curves part by rounding)
    for key in ("returns", "advantages"):
        assert np.allclose(mine[key], want[key], rtol=1e-6, atol=1e-6), key
        assert np.max(np.abs(mine[key] - want[key])) <= 4 * np.finfo(np.float32).eps * np.max(
            np.abs(want[key]))
    assert np.array_equal(mine["obs"], want["obs"])
    # given the same samples, the loss and its gradient are the library's bit for bit
    same = dict(want, values=want["returns"] - want["advantages"])
    grad = lambda f, s: jax.jit(jax.value_and_grad(lambda p: f(p, s, spec)))(state[0]["policy"])  # noqa: E731
    (l1, g1), (l2, g2) = grad(reinforce.policy_gradient_loss, same), grad(
        library["policy_gradient_loss"], dict(want, advantages=same["returns"] - same["values"]))
    assert np.array_equal(l1, l2)
    assert all(np.array_equal(a, b) for a, b in zip(jax.tree.leaves(g1), jax.tree.leaves(g2),
                                                   strict=True))
    with pytest.raises(ValueError, match="normalize_advantages=False"):
        training.check_config("policy-gradient", parse_config(
            "reinforce", ["normalize_advantages=true"]))


def test_before_training_a_mistake_that_does_not_show_is_said_so(tmp_path):
    from lab_mistakes import WRONG

    from tutor.labs import runner

    text = dict(WRONG["clip"])["fixed_eps"]
    path = tmp_path / "clip.py"
    path.write_text(text)
    report = runner.run(lab("clip"), path, jax="never", in_process=True)
    notes = comparison.quiet_notes(report)
    assert len(notes) == 1 and lab("clip").quiet["fixed_eps"] in notes[0]
    assert notes[0].startswith("Your code looks like “Your band does not follow ε")
    path.write_text(dict(WRONG["clip"])["no_min"])  # a mistake that shows: no note
    assert comparison.quiet_notes(runner.run(lab("clip"), path, jax="never", in_process=True)) == []


def test_the_gae_labs_run_hands_the_learner_its_cuts(tmp_path, monkeypatch):
    # install (the learner's worker) makes the rollout keep the cuts apart, so a GAE that
    # mistakes a cut for a termination computes other targets in training, not only in the checks
    from algorithms.common.rollout import RolloutCollector

    monkeypatch.setattr(RolloutCollector, "record_cuts", False)
    monkeypatch.setattr(ppo, "rollout_samples", ppo.rollout_samples)  # undone after the test
    path = tmp_path / "gae.py"
    path.write_text(lab("gae").solution())
    assert training.install("gae", path) == ["algorithms.ppo.rollout_samples"]
    assert RolloutCollector.record_cuts
