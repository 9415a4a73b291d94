"""What the debug labs' scenarios share, run in the sandbox process (jax is imported there only):
the inputs of one real update (a PPO rollout on the cart-pole, a SAC state and minibatch),
what one update did to the policy, and a short training run with the learner's step in place
of the library's.

A scenario is ``scenario(learner, **args) -> {"value": [...], "expected": [...], ...}``: the
learner's file as a module, and the case's arguments (``tutor.labs.checks.Case``).
"""

from __future__ import annotations

import contextlib
import importlib
from collections.abc import Iterator
from typing import Any

_CACHE: dict[tuple, Any] = {}


def _jax():
    from algorithms.common.jax_setup import configure_jax

    configure_jax()


def ppo_inputs(seed: int, warmup: int = 0) -> tuple:
    """(config, spec, state, batch) of PPO on the cart-pole: the params after ``warmup`` library
    updates from the seed's initial ones, and the rollout they collect next (with its shuffles),
    as the on-policy loop builds them. The same for the same arguments, and cached."""
    key = ("ppo", seed, warmup)
    if key in _CACHE:
        return _CACHE[key]
    _jax()
    import jax
    import numpy as np

    from algorithms import ppo
    from algorithms.common.policy import host_distribution, host_value
    from algorithms.common.rollout import RolloutCollector
    from algorithms.config import parse_config
    from mini_envs.catalog import CARTPOLE

    config = parse_config("ppo", [], seed=seed)
    collector = RolloutCollector(CARTPOLE, config.num_envs, seed, config.gamma,
                                 config.normalize_obs)
    spec = collector.spec
    rng = np.random.default_rng(seed)
    state = ppo.init_state(config, rng, collector.obs_dim, spec)
    size = config.num_envs * config.num_steps
    try:
        for k in range(warmup + 1):
            rollout, _ = collector.collect(lambda p, o: host_distribution(p, o, spec), host_value,
                                           jax.device_get(state[0]), rng, config.num_steps)
            batch = dict(vars(rollout))
            batch["shuffles"] = np.stack([rng.permutation(size)
                                          for _ in range(config.update_epochs)]).astype(np.int32)
            batch = jax.device_put(batch)
            if k < warmup:
                state, _ = ppo.update(state, batch, config, spec)
    finally:
        collector.close()
    _CACHE[key] = config, spec, state, batch
    return _CACHE[key]


def policy_shift(before, after, batch, config, spec) -> tuple[float, float]:
    """How far an update moved PPO's policy on its own rollout's samples: the approximate
    KL(πbefore‖πafter) = mean((r − 1) − ln r) and the share of ratios outside [1 − ε, 1 + ε]."""
    import jax.numpy as jnp

    from algorithms.common import policy as pi

    obs = batch["obs"].reshape((-1, *batch["obs"].shape[2:]))
    actions = batch["actions"].reshape((-1, *batch["actions"].shape[2:]))
    old = pi.log_prob(pi.distribution(before[0]["policy"], obs, spec), actions, spec)
    new = pi.log_prob(pi.distribution(after[0]["policy"], obs, spec), actions, spec)
    log_ratio = new - old
    ratio = jnp.exp(log_ratio)
    kl = jnp.mean((ratio - 1.0) - log_ratio)
    outside = jnp.mean((jnp.abs(ratio - 1.0) > config.clip_eps).astype(jnp.float32))
    return float(kl), float(outside)


@contextlib.contextmanager
def replaced(functions: dict[tuple[str, str], Any], clear: bool = True) -> Iterator[None]:
    """The given (module, name) → function in place for the block, the old ones back after (the
    tests run scenarios in their own process).

    A jitted update looks these names up when it is traced, and keeps what it traced: an update
    traced earlier in this process (the library's, worked for an expected value) would go on
    running the library's function. So JAX's trace caches are cleared on the way in and out
    (the persistent compilation cache still spares most of the compiling); ``clear=False`` for a
    block that runs its step op by op (clearing would recompile every operation).
    """
    import jax

    from algorithms.common import executables

    executables.bypass("a lab's check has its functions in place")  # see executables' docstring
    old = {}
    if clear:
        jax.clear_caches()
    try:
        for (module_name, name), function in functions.items():
            module = importlib.import_module(module_name)
            old[module_name, name] = getattr(module, name)
            setattr(module, name, function)
        yield
    finally:
        for (module_name, name), function in old.items():
            setattr(importlib.import_module(module_name), name, function)
        if clear:
            jax.clear_caches()


def train_return(algo: str, env_id: str, steps: int, seed: int,
                 functions: dict[tuple[str, str], Any], episodes: int = 10) -> tuple[float, str]:
    """Train ``algo`` for ``steps`` env steps on ``seed`` with ``functions`` in place of the
    library's, then evaluate the final policy deterministically over ``episodes`` episodes (the
    trainer's seeds); returns (its mean return, a line on the run)."""
    _jax()
    import numpy as np

    from algorithms.common.evaluation import evaluate_policy
    from algorithms.config import parse_config
    from algorithms.interface import load_algorithm

    config = parse_config(algo, ["eval_every=0", "probe_every=0"], steps=steps, seed=seed,
                          env_id=env_id)
    module = load_algorithm(algo)
    returns, final = [], None
    with replaced(functions):
        for event in module.train(config, env_id):
            if event.kind == "episode":
                returns.append(event.episode_return)
            elif event.kind == "finished":
                final = event
    if final is None or final.reason != "budget":
        why = "no end" if final is None else f"{final.reason}: {final.message}"
        return float("nan"), f"{algo} on {env_id}, seed {seed}: the run did not finish ({why})"
    policy = module.make_policy(final.params, env_id, config)
    result = evaluate_policy(policy, env_id, episodes, seed)
    mean = float(np.mean(result["returns"]))
    recent = returns[-10:]
    line = (f"{algo} on {env_id}, seed {seed}: {final.step:,} steps, {len(returns)} episodes "
            f"(the last 10 returned {sum(recent) / max(len(recent), 1):.1f} on average); the "
            f"final policy returns {mean:.1f} over {episodes} evaluation episodes")
    return mean, line
