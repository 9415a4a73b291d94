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


def test_a_config_given_lists_from_python_holds_tuples_and_trains():
    from algorithms import ppo

    config = PPOConfig(total_steps=512, hidden_sizes=[8, 8])
    assert config.hidden_sizes == (8, 8) and hash(config)
    events = list(ppo.train(config, "mini_envs/CartPole-v0"))
    assert events[-1].kind == "finished" and events[-1].reason == "budget"


def test_equal_configs_share_one_compiled_update():
    # the update is jitted with the Config as a static argument: a second run with an equal
    # Config (the same knobs) traces nothing new, a changed knob compiles its own program
    from algorithms import ppo

    config = PPOConfig(total_steps=512, num_envs=2, num_steps=64, hidden_sizes=(8,))
    list(ppo.train(config, CARTPOLE))
    size = ppo.update._cache_size()
    list(ppo.train(config, CARTPOLE))
    assert ppo.update._cache_size() == size
    list(ppo.train(PPOConfig(**{**vars(config), "clip_eps": 0.1}), CARTPOLE))
    assert ppo.update._cache_size() == size + 1


# --- learning on our cart-pole ---------------------------------------------------------------------
BUDGETS = {
    "ppo": dict(total_steps=20_480),
    "trpo": dict(total_steps=20_480),
    "npg": dict(total_steps=30_720),
    "reinforce": dict(total_steps=40_000),
}


@pytest.fixture(scope="module")
def cartpole_runs():
    return {algo: run(algo, CARTPOLE, **budget) for algo, budget in BUDGETS.items()}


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
