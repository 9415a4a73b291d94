"""DDPG, TD3 and SAC: they learn, TD3 without its patches is DDPG, α tracks the target entropy,
same seed gives the same run, a NaN keeps the parameters from before it, and a discrete env is
refused. All seeded; nothing asserts wall time."""

import dataclasses
import subprocess
import sys

import jax
import numpy as np
import pytest

from algorithms import ddpg, sac, td3
from algorithms.common.envs import EnvError, check_env
from algorithms.common.evaluation import evaluate_policy
from algorithms.common.offpolicy import ActionBox
from algorithms.common.replay import ReplayBuffer
from algorithms.interface import EpisodeEvent, Finished, StopTraining, UpdateEvent

CARTPOLE = "mini_envs/CartPoleContinuous-v0"
SMALL = dict(hidden_sizes=(64, 64), warmup_steps=500, batch_size=128)


def _run(module, config, env_id=CARTPOLE):
    events = list(module.train(config, env_id))
    assert isinstance(events[-1], Finished)
    return events


def _random_return(env_id, episodes=10, seed=10_000):
    import gymnasium as gym

    import mini_envs  # noqa: F401

    env = gym.make(env_id)
    env.action_space.seed(seed)
    total = []
    for i in range(episodes):
        env.reset(seed=seed + i)
        done, ret = False, 0.0
        while not done:
            _, r, term, trunc, _ = env.step(env.action_space.sample())
            ret, done = ret + r, term or trunc
        total.append(ret)
    return float(np.mean(total))


@pytest.mark.slow
@pytest.mark.parametrize(
    ("module", "steps"),
    [(ddpg, 5_000), (td3, 5_000), (sac, 4_000)],
    ids=["ddpg", "td3", "sac"],
)
def test_beats_random_on_continuous_cartpole(module, steps):
    config = dataclasses.replace(module.Config(), total_steps=steps, seed=0, **SMALL)
    events = _run(module, config)
    finished = events[-1]
    assert finished.reason == "budget" and finished.step == steps
    policy = module.make_policy(finished.params, CARTPOLE, config)
    trained = float(np.mean(evaluate_policy(policy, CARTPOLE, episodes=10, seed=10_000)["returns"]))
    random = _random_return(CARTPOLE)
    assert random < 40  # the uniform policy drops the pole within a few dozen steps
    print(f"{module.__name__}: trained {trained:.1f} vs random {random:.1f}")
    assert trained > 4 * random, (trained, random)
    # every run measures overestimation: Q(s0, mu(s0)) next to the observed discounted return
    updates = [e for e in events if isinstance(e, UpdateEvent)]
    last = updates[-1].metrics
    assert {"q_estimate", "observed_return", "critic_loss"} <= set(last)
    assert np.isfinite(last["q_estimate"]) and last["observed_return"] > 0


def _tiny(module, **extra):
    fields = dict(total_steps=700, seed=3, hidden_sizes=(32, 32), warmup_steps=200, batch_size=32,
                  update_every=25)
    return dataclasses.replace(module.Config(), **{**fields, **extra})


def test_td3_with_patches_off_is_ddpg():
    """Same seed, same data: TD3 without twin critics, smoothing and delay reproduces DDPG."""
    off = _tiny(td3, twin_critics=False, target_policy_smoothing=False, policy_delay=1,
                exploration_noise=ddpg.Config().exploration_noise)
    ddpg_events = _run(ddpg, _tiny(ddpg), "Pendulum-v1")
    td3_events = _run(td3, off, "Pendulum-v1")
    ddpg_params, td3_params = ddpg_events[-1].params, td3_events[-1].params
    assert set(td3_params) == {k.replace("critic/", "critics/0/") for k in ddpg_params}
    for name, value in ddpg_params.items():
        np.testing.assert_allclose(td3_params[name.replace("critic/", "critics/0/")], value,
                                   rtol=1e-4, atol=1e-5, err_msg=name)
    ddpg_returns = [e.episode_return for e in ddpg_events if isinstance(e, EpisodeEvent)]
    td3_returns = [e.episode_return for e in td3_events if isinstance(e, EpisodeEvent)]
    np.testing.assert_allclose(td3_returns, ddpg_returns, rtol=1e-4)
    # and with the patches on it is a different algorithm on the same data
    full = _run(td3, _tiny(td3), "Pendulum-v1")[-1].params
    assert not np.allclose(full["actor/0/w"], td3_params["actor/0/w"])


def test_same_seed_same_run_and_stop_keeps_params():
    config = _tiny(sac)
    first, second = _run(sac, config, "Pendulum-v1"), _run(sac, config, "Pendulum-v1")
    for name, value in first[-1].params.items():
        np.testing.assert_array_equal(second[-1].params[name], value, err_msg=name)
    # a StopTraining thrown in at a yield ends the run with the current parameters
    gen = sac.train(config, "Pendulum-v1")
    event = next(gen)
    while not isinstance(event, UpdateEvent):
        event = next(gen)
    stopped = gen.throw(StopTraining())
    assert isinstance(stopped, Finished) and stopped.reason == "stopped"
    assert set(stopped.params) == set(first[-1].params)


@pytest.mark.parametrize("module", [td3, sac], ids=["td3", "sac"])
def test_probing_changes_nothing_the_run_learns(module):
    # the fused updates that learn are the same program with probes on or off: bit for bit the
    # same run, and a probe on every update call
    probed = _run(module, _tiny(module, probe_every=1), "Pendulum-v1")
    plain = _run(module, _tiny(module, probe_every=0), "Pendulum-v1")
    for name, value in plain[-1].params.items():
        np.testing.assert_array_equal(probed[-1].params[name], value, err_msg=name)
    calls = [e for e in probed if isinstance(e, UpdateEvent)]
    assert calls and all(e.probe for e in calls)
    assert not any(e.probe for e in plain if isinstance(e, UpdateEvent))


def _filled_buffer(env_id="Pendulum-v1", n=2_000, seed=0):
    import gymnasium as gym

    env = gym.make(env_id)
    env.action_space.seed(seed)
    obs, _ = env.reset(seed=seed)
    buffer = ReplayBuffer(3, 1, n, seed=seed)
    for _ in range(n):
        action = env.action_space.sample()
        next_obs, reward, term, trunc, _ = env.step(action)
        buffer.add(obs, action, reward, next_obs, term)
        obs = env.reset()[0] if term or trunc else next_obs
    return env, buffer


def _sac_update(config, env, buffer, n_updates):
    box = ActionBox.of(env.action_space)
    state = sac.init_state(config, np.random.default_rng(0), 3, box)
    state, metrics = sac.update(state, jax.device_put(buffer.sample(64, n_updates)), config, box)
    return state, metrics


@pytest.mark.parametrize(("target_entropy", "direction"), [(1.3, +1), (-6.0, -1)])
def test_sac_alpha_moves_toward_the_target_entropy(target_entropy, direction):
    """H̄ above the policy's entropy must raise α; far below it must lower α. Fixed α stays put."""
    env, buffer = _filled_buffer()
    config = dataclasses.replace(sac.Config(), hidden_sizes=(32, 32), target_entropy=target_entropy)
    state, metrics = _sac_update(config, env, buffer, 200)
    entropy, alpha = float(metrics["entropy"]), float(np.exp(state.log_alpha))
    # the squashed Gaussian in [-2, 2] has entropy at most log 4 ≈ 1.39 and starts near 0.5-1.2
    assert (target_entropy - entropy) * direction > 0
    assert (alpha - config.alpha) * direction > 0.01, alpha

    fixed = dataclasses.replace(config, autotune_alpha=False)
    state, _ = _sac_update(fixed, env, buffer, 50)
    assert float(np.exp(state.log_alpha)) == pytest.approx(config.alpha)


def test_sac_default_target_entropy_is_minus_action_dim():
    """The default Config (target_entropy=None) steers α toward H̄ = −dim(A): α's own loss in a
    real update is −log α · (H̄ − H), H the policy's entropy, with H̄ = −1 on Pendulum."""
    env, buffer = _filled_buffer()
    config = dataclasses.replace(sac.Config(), hidden_sizes=(32, 32))
    assert config.target_entropy is None
    _, metrics = _sac_update(config, env, buffer, 1)
    expected = -np.log(config.alpha) * (-1.0 - float(metrics["entropy"]))
    assert float(metrics["alpha_loss"]) == pytest.approx(expected, rel=1e-5)
    box2 = ActionBox((-1.0, -1.0), (1.0, 1.0))
    assert sac.target_entropy(config, box2) == -2.0


@pytest.mark.parametrize("module", [ddpg, td3, sac], ids=["ddpg", "td3", "sac"])
def test_a_nan_keeps_the_parameters_from_before_it(module):
    # step sizes of 1e30 blow the networks up within the first fused call of updates
    config = _tiny(module, actor_lr=1e30, critic_lr=1e30, total_steps=400)
    events = _run(module, config, "Pendulum-v1")
    finished = events[-1]
    assert finished.reason == "nan" and "non-finite" in finished.message
    assert not any(isinstance(e, UpdateEvent) for e in events)
    # the parameters are those the run started with: no update was kept
    box = ActionBox((-2.0,), (2.0,))
    initial = module.export(module.init_state(config, np.random.default_rng(config.seed), 3, box))
    assert set(finished.params) == set(initial)
    for name, value in initial.items():
        assert np.all(np.isfinite(finished.params[name])), name
        np.testing.assert_array_equal(finished.params[name], value, err_msg=name)


@pytest.mark.parametrize("algo", ["ddpg", "td3", "sac"])
def test_discrete_env_is_refused(algo):
    with pytest.raises(EnvError, match=r"action space Discrete\(2\)"):
        check_env(algo, "mini_envs/CartPole-v0")


def test_cli_refuses_a_discrete_env_in_one_line_with_exit_2():
    proc = subprocess.run(
        [sys.executable, "-m", "tutor", "train", "sac", "--env", "mini_envs/CartPole-v0",
         "--steps", "100", "--headless"],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Discrete(2)" in lines[0], proc.stderr


def test_observation_normalisation_travels_with_the_params():
    config = _tiny(ddpg, normalize_obs=True, total_steps=400)
    finished = _run(ddpg, config, "Pendulum-v1")[-1]
    mean, var = finished.params["obs_norm/mean"], finished.params["obs_norm/var"]
    # Pendulum's observation is (cos θ, sin θ, θ̇): the statistics are those of the data, not (0, 1)
    assert mean.shape == (3,) and np.all(var > 0) and not np.allclose(var, 1.0)
    policy = ddpg.make_policy(finished.params, "Pendulum-v1", config)
    obs = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 3.0]], np.float32)
    batch = policy(obs)
    assert batch.shape == (2, 1) and np.all(np.abs(batch) <= 2.0)
    np.testing.assert_allclose(policy(obs[1]), batch[1], rtol=1e-6)


def test_the_overestimation_probe_bootstraps_an_episode_the_time_limit_cut():
    # Pendulum's episodes all end by the 200-step limit: the observed return of such an episode
    # is Σ γᵗ rₜ + γ²⁰⁰ Q(s_T, μ(s_T)). With a critic that answers a constant c, the observed
    # return moves by exactly γ²⁰⁰ · Δc when c does.
    import jax.numpy as jnp

    def observed_with(c):
        def constant_q(state, obs, config, box):
            return jnp.full((obs.shape[0],), c, jnp.float32)

        config = _tiny(ddpg, total_steps=450, warmup_steps=300, update_every=50)
        events = list(ddpg_run_with_q(config, constant_q))
        probe = [e.metrics for e in events if isinstance(e, UpdateEvent)][-1]
        assert probe["q_estimate"] == pytest.approx(c)
        return probe["observed_return"]

    gamma = ddpg.Config().gamma
    assert observed_with(10.0) - observed_with(0.0) == pytest.approx(gamma**200 * 10.0, rel=1e-4)


def ddpg_run_with_q(config, q_value):
    from algorithms.common.offpolicy import run_off_policy

    return run_off_policy(config, "Pendulum-v1", init_state=ddpg.init_state, update=ddpg.update,
                          probe=ddpg.probe, act=ddpg.act, q_value=q_value, export=ddpg.export)


def test_tutor_train_sac_without_env_trains_on_the_continuous_cart_pole(tmp_path):
    # catalog.default_env("off-policy"): the discrete cart-pole, the global default, is refused
    from algorithms import rundir
    from mini_envs.catalog import CARTPOLE_CONTINUOUS

    out = tmp_path / "run"
    proc = subprocess.run(
        [sys.executable, "-m", "tutor", "train", "sac", "--steps", "1200", "--set",
         "warmup_steps=1000", "--set", "hidden_sizes=16,16", "--headless", "--out", str(out)],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert f"sac on {CARTPOLE_CONTINUOUS}" in proc.stdout
    summary = rundir.read_summary(out)
    assert summary["env_id"] == CARTPOLE_CONTINUOUS and summary["status"] == "budget"
