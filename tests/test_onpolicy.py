"""The on-policy algorithms learn, keep their promises (TRPO's KL, NPG's ½ΔᵀFΔ = δ), and PPO's loss is
the one `tutor calc clip` works by hand. Seeded; asserts returns after fixed budgets, never time."""

from __future__ import annotations

import importlib
import math
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from on_demand import OnDemand

import calculators
from algorithms.common import policy as pi
from algorithms.common.evaluation import evaluate_policy
from algorithms.interface import EpisodeEvent, Finished, UpdateEvent
from algorithms.ppo import Config as PPOConfig
from algorithms.ppo import clipped_surrogate, ppo_loss

REPO = Path(__file__).resolve().parents[1]

CARTPOLE = "mini_envs/CartPole-v0"
CONTINUOUS = "mini_envs/CartPoleContinuous-v0"


def run(algo: str, env_id: str, **overrides):
    module = importlib.import_module(f"algorithms.{algo}")
    config = module.Config(**overrides)
    events = list(module.train(config, env_id))
    assert isinstance(events[-1], Finished)
    return module, config, events


def deterministic_return(module, config, env_id, finished: Finished, episodes: int = 10) -> float:
    policy = module.make_policy(finished.params, env_id, config)
    return float(np.mean(evaluate_policy(policy, env_id, episodes, seed=1234)["returns"]))


@pytest.fixture(scope="module")
def random_return() -> float:
    import gymnasium as gym

    space = gym.make(CARTPOLE).action_space
    space.seed(0)
    result = evaluate_policy(
        lambda obs: np.array([space.sample() for _ in obs]), CARTPOLE, 10, seed=1234
    )
    return float(np.mean(result["returns"]))


# --- PPO's loss against the calculator ------------------------------------------------------------
# r = 1 ± ε exactly is a kink where L is not differentiable, so the grid avoids it
@pytest.mark.parametrize("r", [0.5, 0.79, 0.95, 1.0, 1.05, 1.15, 1.25, 1.5])
@pytest.mark.parametrize("adv", [2.0, -1.5])
@pytest.mark.parametrize("eps", [0.1, 0.2])
def test_clipped_surrogate_and_its_gradient_match_tutor_calc_clip(r, adv, eps):
    d = calculators.clip(r=r, adv=adv, eps=eps)
    value, grad = jax.value_and_grad(lambda x: clipped_surrogate(x, adv, eps))(jnp.float32(r))
    assert float(value) == pytest.approx(d.value("loss"), rel=1e-6, abs=1e-6)
    assert float(grad) == pytest.approx(d.value("grad"), abs=1e-6)


@pytest.mark.parametrize("eps", [0.1, 0.2, 0.35])
def test_ppo_policy_loss_and_clip_fraction_on_a_batch_match_the_calculator(eps):
    # the loss reads config.clip_eps: the ε of `tutor train ppo --set clip_eps=...` is the ε of
    # `tutor calc clip --eps ...`, sample by sample
    spec = pi.ActionSpec(discrete=True, n=2)
    rng = np.random.default_rng(0)
    params = {"policy": pi.init_policy(rng, 3, spec, (4,)), "value": pi.init_value(rng, 3, (4,))}
    obs = jnp.asarray(rng.normal(size=(6, 3)), jnp.float32)
    actions = jnp.array([0, 1, 1, 0, 1, 0])
    ratios = np.array([0.6, 0.95, 1.0, 1.15, 1.3, 2.0], np.float32)
    advantages = np.array([1.0, -2.0, 0.5, 3.0, -1.0, 0.7], np.float32)
    logp_new = pi.log_prob(pi.distribution(params["policy"], obs, spec), actions, spec)
    batch = {
        "obs": obs,
        "actions": actions,
        "log_probs": logp_new - jnp.log(ratios),  # so that π_θ′ / π_θ = ratios
        "advantages": jnp.asarray(advantages),
        "returns": jnp.zeros(6),
    }
    config = PPOConfig(clip_eps=eps, normalize_advantages=False, vf_coef=0.0, ent_coef=0.0)
    _, aux = jax.jit(ppo_loss, static_argnames=("config", "spec"))(params, batch, config, spec)
    by_hand = [calculators.clip(r=float(r), adv=float(a), eps=eps).value("loss")
               for r, a in zip(ratios, advantages, strict=True)]
    assert float(aux["policy_loss"]) == pytest.approx(-np.mean(by_hand), rel=1e-5)
    assert float(aux["clip_fraction"]) == pytest.approx(np.mean(np.abs(ratios - 1) > eps))
    # the k3 estimator of KL(π_θ‖π_θ′) from the same ratios
    assert float(aux["approx_kl"]) == pytest.approx(np.mean(ratios - 1 - np.log(ratios)), rel=1e-4)


def test_equal_configs_share_one_compiled_update():
    # the update is compiled per static Config: a second run with an equal Config (the same
    # knobs) prepares nothing new, a changed knob compiles its own program (common.executables
    # records each program it prepares). A Config given a list from Python holds a tuple, so it
    # hashes and equals the tuple's.
    from algorithms import ppo
    from algorithms.common.executables import SOURCES

    def prepared():
        return len(SOURCES.get("algorithms.ppo.update", []))

    given = PPOConfig(total_steps=512, num_envs=2, num_steps=64, hidden_sizes=[8])
    assert given.hidden_sizes == (8,) and hash(given)
    events = list(ppo.train(given, CARTPOLE))
    assert events[-1].kind == "finished" and events[-1].reason == "budget"
    size = prepared()
    config = PPOConfig(total_steps=512, num_envs=2, num_steps=64, hidden_sizes=(8,))
    assert config == given
    list(ppo.train(config, CARTPOLE))
    assert prepared() == size
    list(ppo.train(PPOConfig(**{**vars(config), "clip_eps": 0.1}), CARTPOLE))
    assert prepared() == size + 1


# --- learning on our cart-pole ---------------------------------------------------------------------
BUDGETS = {
    "ppo": dict(total_steps=20_480),
    "trpo": dict(total_steps=20_480),
    "npg": dict(total_steps=30_720),
    "reinforce": dict(total_steps=40_000),
}


@pytest.fixture(scope="module")
def cartpole_runs():
    return OnDemand(lambda algo: run(algo, CARTPOLE, **BUDGETS[algo]))


@pytest.mark.parametrize("algo", list(BUDGETS))
def test_each_algorithm_beats_random_clearly_on_the_cart_pole(algo, cartpole_runs, random_return):
    module, config, events = cartpole_runs[algo]
    learned = deterministic_return(module, config, CARTPOLE, events[-1])
    assert random_return < 40
    assert learned >= max(100.0, 4 * random_return), (algo, learned, random_return)
    assert events[-1].reason == "budget"
    assert events[-1].step == config.total_steps // (config.num_envs * config.num_steps) * (
        config.num_envs * config.num_steps
    )


def test_trpo_accepted_steps_stay_inside_the_trust_region(cartpole_runs):
    _, config, events = cartpole_runs["trpo"]
    updates = [e for e in events if isinstance(e, UpdateEvent)]
    accepted = [e.metrics for e in updates if e.metrics["accepted"] == 1.0]
    assert len(accepted) >= len(updates) // 2
    for m in accepted:
        assert m["kl"] <= config.delta
        assert m["surrogate_improvement"] > 0
        assert 0 <= m["backtracks"] < config.max_backtracks
    for m in (e.metrics for e in updates if e.metrics["accepted"] == 0.0):
        assert m["kl"] == 0.0 and m["backtracks"] == config.max_backtracks


def test_npg_steps_have_the_quadratic_kl_delta(cartpole_runs):
    _, config, events = cartpole_runs["npg"]
    for e in events:
        if isinstance(e, UpdateEvent):
            assert e.metrics["quadratic_kl"] == pytest.approx(config.delta, rel=1e-2)
            # the measured KL is of the same order: the quadratic model is only a model
            assert 0 < e.metrics["kl"] < 5 * config.delta


def test_ppo_reports_its_diagnostics(cartpole_runs):
    _, _, events = cartpole_runs["ppo"]
    metrics = [e.metrics for e in events if isinstance(e, UpdateEvent)][-1]
    for key in ("policy_loss", "value_loss", "entropy", "approx_kl", "clip_fraction",
                "explained_variance", "grad_norm"):
        assert math.isfinite(metrics[key]), key
    assert 0.0 <= metrics["clip_fraction"] <= 1.0


def test_ppo_target_kl_stops_the_epochs_early():
    _, config, events = run(
        "ppo", CARTPOLE, total_steps=2_048, target_kl=1e-4, update_epochs=10, num_minibatches=4
    )
    steps = [e.metrics["minibatch_steps"] for e in events if isinstance(e, UpdateEvent)]
    assert min(steps) < config.update_epochs * config.num_minibatches


def test_same_seed_same_curve_and_another_seed_another():
    def curve(seed):
        _, _, events = run("ppo", CARTPOLE, total_steps=2_048, seed=seed)
        return [(e.step, e.episode_return) for e in events if isinstance(e, EpisodeEvent)]

    assert curve(3) == curve(3)
    assert curve(3) != curve(4)


# --- continuous actions -------------------------------------------------------------------------------
def test_ppo_balances_the_continuous_cart_pole():
    module, config, events = run("ppo", CONTINUOUS, total_steps=16_384)
    assert deterministic_return(module, config, CONTINUOUS, events[-1]) >= 150
    assert "policy/log_std" in events[-1].params


@pytest.mark.parametrize("algo", ["reinforce", "npg", "trpo"])
def test_gaussian_policies_train_without_trouble(algo):
    module, config, events = run(algo, CONTINUOUS, total_steps=512, num_envs=2, num_steps=128,
                                 hidden_sizes=(8,))
    updates = [e for e in events if isinstance(e, UpdateEvent)]
    assert len(updates) == 2 and events[-1].reason == "budget"
    assert all(math.isfinite(v) for e in updates for v in e.metrics.values())
    action = module.make_policy(events[-1].params, CONTINUOUS, config)(np.zeros(4, np.float32))
    assert action.shape == (1,) and -1.0 <= float(action[0]) <= 1.0


@pytest.mark.parametrize("algo", ["ppo", "trpo"])
def test_probing_changes_nothing_the_run_learns(algo):
    # the probe reads what the update computed: a run is bit for bit the same with probes on
    # (here on every update) or off
    import dataclasses

    module = importlib.import_module(f"algorithms.{algo}")
    params = []
    for every in (1, 0):
        config = dataclasses.replace(module.Config(), total_steps=2048, hidden_sizes=(16, 16),
                                     probe_every=every)
        events = list(module.train(config, "mini_envs/CartPole-v0"))
        assert all(bool(e.probe) == bool(every) for e in events if isinstance(e, UpdateEvent))
        params.append(events[-1].params)
    for name, value in params[1].items():
        np.testing.assert_array_equal(params[0][name], value, err_msg=name)


# --- the reacher: the settings tuned for it and the parts they use ------------------------------
REACHER = "mini_envs/Reacher-v0"


def reacher_config(algo: str, **changes):
    import dataclasses

    from algorithms.config import parse_config

    return dataclasses.replace(parse_config(algo, env_id=REACHER), eval_every=0, probe_every=0,
                               **changes)


def test_ppo_with_the_reacher_settings_gets_the_arm_far_closer_than_doing_nothing():
    # 10 updates of 64 envs x 50 steps; doing nothing leaves the fingertip where it started
    from algorithms import ppo

    config = reacher_config("ppo", total_steps=32_000)
    finished = list(ppo.train(config, REACHER))[-1]
    learned = deterministic_return(ppo, config, REACHER, finished, episodes=20)
    zero_torque = np.mean(evaluate_policy(lambda obs: np.zeros((len(obs), 2), np.float32),
                                          REACHER, 20, seed=1234)["returns"])
    assert learned >= zero_torque + 2.0, (learned, zero_torque)


def test_a_run_on_the_batched_reacher_is_the_run_on_sync_vector_env(monkeypatch):
    from algorithms import ppo
    from algorithms.common.envs import VECTOR_ENV_VARIABLE

    config = reacher_config("ppo", total_steps=400, num_envs=4, hidden_sizes=(8,),
                            num_minibatches=2)
    runs = []
    for mode in ("", "sync"):
        monkeypatch.setenv(VECTOR_ENV_VARIABLE, mode)
        events = list(ppo.train(config, REACHER))
        runs.append(([(e.step, e.episode_return, e.info) for e in events if isinstance(e, EpisodeEvent)],
                     events[-1].params))
    assert runs[0][0] == runs[1][0] and len(runs[0][0]) == 8  # two rollouts of 4 whole episodes
    for name, value in runs[1][1].items():
        np.testing.assert_array_equal(runs[0][1][name], value, err_msg=name)


def test_below_its_floor_the_policy_explores_at_exactly_the_floors_entropy():
    # log σ starts at −1.5, under the floor −0.5: every update's policy has the entropy of
    # σ = e^−0.5 in each of the 2 action dimensions, H = 2 (½ ln 2πe + log σ)
    from algorithms import ppo

    config = reacher_config("ppo", total_steps=1_000, num_envs=4, hidden_sizes=(8,),
                            num_minibatches=2, init_log_std=-1.5, log_std_floor=-0.5)
    updates = [e for e in ppo.train(config, REACHER) if isinstance(e, UpdateEvent)]
    expected = 2 * (0.5 * math.log(2 * math.pi * math.e) - 0.5)
    assert len(updates) == 5
    for event in updates:
        assert event.metrics["entropy"] == pytest.approx(expected, abs=1e-5)


def test_reward_normalisation_scales_the_rollouts_rewards_not_the_returns_reported():
    # the cart-pole pays 1 per step: the rollout keeps 1 / std of the discounted return so far,
    # the finished episodes report their length, as without normalisation
    from algorithms.common.rollout import RolloutCollector

    spec = pi.ActionSpec(True, 2)
    rollouts = []
    for scaled in (False, True):
        collector = RolloutCollector(CARTPOLE, 4, seed=0, gamma=0.9, normalize_rewards=scaled)
        params = {"policy": pi.init_policy(np.random.default_rng(0), 4, spec, (8,)),
                  "value": pi.init_value(np.random.default_rng(0), 4, (8,))}
        params = jax.device_get(params)
        rollouts.append(collector.collect(lambda p, o: pi.host_distribution(p, o, spec),
                                          pi.host_value, params, np.random.default_rng(0), 200))
        collector.close()
    (plain, plain_episodes), (scaled, scaled_episodes) = rollouts
    assert [(e.episode_return, e.length) for e in plain_episodes] == \
        [(e.episode_return, e.length) for e in scaled_episodes]
    assert all(e.episode_return == e.length for e in scaled_episodes) and len(scaled_episodes) > 4
    np.testing.assert_array_equal(plain.rewards, 1.0)  # a fall is terminal: no bootstrap added
    # G ← 0.9 G + 1 climbs towards 10 within an episode: its std is near 2, so are the rewards' 1/std
    assert scaled.rewards[50:].min() > 0.2 and scaled.rewards[50:].max() < 1.0


def test_a_rollout_that_records_cuts_keeps_them_apart_and_folds_them_the_same(monkeypatch):
    # the gae lab's run: every reacher episode is cut at 50 steps (it has no terminal state);
    # the raw rewards plus γ·V(final obs) at the cuts are the folded rewards the library uses
    from algorithms.common.rollout import RolloutCollector
    from mini_envs.catalog import REACHER

    monkeypatch.setattr(RolloutCollector, "record_cuts", True)
    collector = RolloutCollector(REACHER, 2, seed=0, gamma=0.9)
    obs_dim, spec = collector.obs_dim, collector.spec
    params = jax.device_get({"policy": pi.init_policy(np.random.default_rng(0), obs_dim, spec, (8,)),
                             "value": pi.init_value(np.random.default_rng(0), obs_dim, (8,))})
    rollout, _ = collector.collect(lambda p, o: pi.host_distribution(p, o, spec), pi.host_value,
                                   params, np.random.default_rng(0), 120)
    collector.close()
    np.testing.assert_array_equal(rollout.truncated[[49, 99]], 1.0)  # the cuts, in both envs
    assert rollout.truncated.sum() == 4 and rollout.terminated.sum() == 0
    np.testing.assert_array_equal(rollout.dones, rollout.truncated)
    assert np.all(rollout.final_values[rollout.truncated == 0] == 0)
    assert np.all(rollout.final_values[rollout.truncated == 1] != 0)
    np.testing.assert_allclose(rollout.raw_rewards + 0.9 * rollout.final_values, rollout.rewards,
                               rtol=1e-6)
