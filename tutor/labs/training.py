"""Train with your code: a lab's functions in place of the library's, beside a run of the library's.

``specs(lab)`` gives two RunSpecs with the same algorithm, env, Config and seed: the library's run
and the learner's, which names the learner's file (``RunSpec.lab``, ``RunSpec.lab_file``). The
worker process of the learner's run calls ``install`` before training (``RunSpec.setup``, the
worker's hook): it loads the file and rebinds module globals of the algorithm that the update
looks up when it is traced (``algorithms.ppo.clipped_surrogate``, ``algorithms.sac.alpha_loss``,
``algorithms.trpo.backtracking_line_search``, ...) to adapters that call the learner's function
with ``xp = jax.numpy``. A debug lab's file is a whole step of the library's shape (PPO's
``update``, SAC's ``update_one``, PPO's ``rollout_samples``) and goes in as it is. Nothing in
``algorithms/`` changes.

``tutor.labs.comparison`` reads the two runs back and says where the curves part.
"""

from __future__ import annotations

import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

from tutor.labs.catalog import Lab


def load_module(path: Path | str, name: str = "learner_lab") -> types.ModuleType:
    """The learner's file as a module (its top level runs here: call it after the checks)."""
    path = Path(path)
    module = types.ModuleType(name)
    module.__file__ = str(path)
    code = compile(path.read_text(encoding="utf-8"), str(path), "exec")
    exec(code, module.__dict__)  # noqa: S102 - the learner's file, checked before training
    return module


# --- the adapters: the library's signature outside, the learner's function inside -----------------


def library_gae(learner: Callable) -> Callable:
    """``algorithms.common.gae.gae``'s signature around the learner's ``gae``.

    Today's rollout adds γ·V(final obs) to a time-limit cut's reward and marks it done, so for
    these arguments a cut is a termination with that reward.
    """
    import jax.numpy as jnp

    def gae(rewards, values, dones, last_value, gamma, lam):
        next_values = jnp.concatenate([values[1:], last_value[None]], axis=0)
        terminated = dones.astype(jnp.float32)
        return learner(jnp, rewards=rewards, values=values, next_values=next_values,
                       terminated=terminated, truncated=jnp.zeros_like(terminated),
                       gamma=gamma, lam=lam)

    return gae


def gae_rollout_samples(learner: Callable) -> Callable:
    """``algorithms.ppo.rollout_samples`` with the learner's ``gae``.

    The lab's run records its cuts apart (``RolloutCollector.record_cuts``, set by ``install``:
    ``terminated``, ``truncated``, ``final_values`` = V of the cut episode's last state,
    ``raw_rewards`` without γ·V folded in) and gives them to the learner as they are; a rollout
    that folds the cut into the reward and ``dones`` goes through ``library_gae``.
    """
    import jax.numpy as jnp

    from algorithms.common import policy as pi

    folded = library_gae(learner)

    def rollout_samples(params, batch, config, spec):
        values, last_values, log_probs = pi.rollout_statistics(params, batch, spec)
        if "truncated" in batch:
            next_values = jnp.concatenate([values[1:], last_values[None]], axis=0)
            truncated = batch["truncated"].astype(jnp.float32)
            next_values = jnp.where(truncated > 0, batch["final_values"], next_values)
            advantages, returns = learner(
                jnp, rewards=batch["raw_rewards"], values=values, next_values=next_values,
                terminated=batch["terminated"].astype(jnp.float32), truncated=truncated,
                gamma=config.gamma, lam=config.gae_lambda)
        else:
            advantages, returns = folded(batch["rewards"], values, batch["dones"], last_values,
                                         config.gamma, config.gae_lambda)
        flat = lambda x: x.reshape((-1, *x.shape[2:]))  # noqa: E731  [T, N, ...] -> [T·N, ...]
        samples = {"obs": flat(batch["obs"]), "actions": flat(batch["actions"]),
                   "log_probs": flat(log_probs), "advantages": flat(advantages),
                   "returns": flat(returns)}
        return samples, flat(values)

    return rollout_samples


def _ppo_loss(learner: Callable) -> Callable:
    """``algorithms.ppo.ppo_loss`` with the learner's loss; the diagnostics beside it (the KL
    that ``target_kl`` reads among them) are the library's, so only the loss is the learner's."""
    import jax.numpy as jnp

    from algorithms import ppo
    from algorithms.common import policy as pi

    def ppo_loss(params, batch, config, spec):
        dist = pi.distribution(params["policy"], batch["obs"], spec)
        logp = pi.log_prob(dist, batch["actions"], spec)
        values = pi.value(params["value"], batch["obs"])
        entropy = pi.entropy(dist, spec)
        loss = learner(jnp, logp_new=logp, logp_old=batch["log_probs"],
                       advantages=batch["advantages"], values=values,
                       returns=batch["returns"], entropy=entropy, eps=config.clip_eps,
                       vf_coef=config.vf_coef, ent_coef=config.ent_coef)
        log_ratio = logp - batch["log_probs"]
        ratio = jnp.exp(log_ratio)
        adv = batch["advantages"]
        adv = (adv - adv.mean()) / (adv.std() + 1e-8)
        aux = {"loss": loss,
               "policy_loss": -ppo.clipped_surrogate(ratio, adv, config.clip_eps).mean(),
               "value_loss": 0.5 * jnp.mean((values - batch["returns"]) ** 2),
               "entropy": entropy.mean(),
               "approx_kl": jnp.mean((ratio - 1.0) - log_ratio),
               "clip_fraction": jnp.mean((jnp.abs(ratio - 1.0) > config.clip_eps)
                                         .astype(jnp.float32))}
        return loss, aux

    return ppo_loss


class _Acceptance:
    """TRPO's acceptance test, as ``algorithms.trpo.acceptance`` builds it, that also carries
    its parts (the surrogate, the KL, θ and δ) for the learner's line search."""

    def __init__(self, surrogate, mean_kl, theta_old, delta):
        self.surrogate, self.mean_kl, self.theta_old, self.delta = (surrogate, mean_kl,
                                                                    theta_old, delta)
        self.surrogate_old = surrogate(theta_old)

    def __call__(self, theta):
        return (self.mean_kl(theta) <= self.delta) & (self.surrogate(theta) > self.surrogate_old)


def _line_search(learner: Callable) -> dict[tuple[str, str], Callable]:
    import jax.numpy as jnp

    def acceptance(surrogate, mean_kl, theta_old, delta):
        return _Acceptance(surrogate, mean_kl, theta_old, delta)

    def backtracking_line_search(accept, x, full_step, max_backtracks=10, shrink=0.5):
        theta, backtracks, accepted = learner(
            jnp, surrogate=accept.surrogate, kl=accept.mean_kl, theta=x, step=full_step,
            delta=accept.delta, shrink=shrink, max_backtracks=max_backtracks)
        return (jnp.asarray(theta, jnp.float32), jnp.asarray(backtracks).astype(jnp.int32),
                jnp.asarray(accepted).astype(bool))

    return {("algorithms.trpo", "acceptance"): acceptance,
            ("algorithms.trpo", "backtracking_line_search"): backtracking_line_search}


def _policy_gradient(module: types.ModuleType) -> dict[tuple[str, str], Callable]:
    """REINFORCE's ``rollout_samples`` with the learner's reward-to-go (keeping V(s) beside
    Ĝ), and its ``policy_gradient_loss`` with the learner's loss of log π, Ĝ and V."""
    import jax.numpy as jnp

    from algorithms.common import policy as pi

    rtg, loss = module.reward_to_go, module.pg_loss

    def rollout_samples(params, batch, config, spec):
        values, last_values, _ = pi.rollout_statistics(params, batch, spec)
        returns = rtg(jnp, rewards=batch["rewards"], dones=batch["dones"].astype(jnp.float32),
                      last_value=last_values, gamma=config.gamma)
        flat = lambda x: x.reshape((-1, *x.shape[2:]))  # noqa: E731  [T, N, ...] -> [T·N, ...]
        return {"obs": flat(batch["obs"]), "actions": flat(batch["actions"]),
                "advantages": flat(returns - values), "returns": flat(returns),
                "values": flat(values)}

    def policy_gradient_loss(policy_params, batch, spec):
        dist = pi.distribution(policy_params, batch["obs"], spec)
        return loss(jnp, logp=pi.log_prob(dist, batch["actions"], spec),
                    returns=batch["returns"], values=batch["values"])

    return {("algorithms.reinforce", "rollout_samples"): rollout_samples,
            ("algorithms.reinforce", "policy_gradient_loss"): policy_gradient_loss}


def adapters(lab_name: str, module: types.ModuleType) -> dict[tuple[str, str], Callable]:
    """(algorithm module, global name) → the function to put there, calling the learner's."""
    import jax.numpy as jnp
    import numpy as np

    if lab_name == "clip":
        learner = module.clipped_surrogate

        def clipped_surrogate(ratio, advantage, eps):
            return learner(jnp, r=ratio, A=advantage, eps=eps)

        return {("algorithms.ppo", "clipped_surrogate"): clipped_surrogate}
    if lab_name == "gae":
        return {("algorithms.ppo", "rollout_samples"): gae_rollout_samples(module.gae)}
    if lab_name == "td3-target":
        target, smoothing = module.td3_target, module.smoothed_target_action

        def td3_target(reward, discount, done, q1_next, q2_next=None, twin_critics=True):
            q2 = q2_next if twin_critics else q1_next  # min(Q1′, Q1′) = Q1′: DDPG's target
            return target(jnp, r=reward, gamma=discount, done=done, q1=q1_next, q2=q2)

        def smoothed_target_action(target_action, z, noise, noise_clip, scale, low, high):
            # the library scales the clipped noise by the Box's half-width; on a [-1, 1] box
            # that is 1, and clip(σz, −c, c)·s = clip(sσz, −sc, sc) elsewhere
            s = np.asarray(scale)
            sigma, c = (noise, noise_clip) if np.all(s == 1) else (noise * s, noise_clip * s)
            return smoothing(jnp, mu_next=target_action, z=z, sigma=sigma, c=c, low=low, high=high)

        return {("algorithms.td3", "td3_target"): td3_target,
                ("algorithms.td3", "smoothed_target_action"): smoothed_target_action}
    if lab_name == "ppo-loss":
        return {("algorithms.ppo", "ppo_loss"): _ppo_loss(module.ppo_loss)}
    if lab_name == "sac-alpha":
        loss, target = module.alpha_loss, module.target_entropy

        def alpha_loss(log_alpha, logp, target_entropy):
            return loss(jnp, log_alpha=log_alpha, logp=logp, target_entropy=target_entropy)

        def target_entropy(config, box):
            if config.target_entropy is not None:
                return config.target_entropy
            return float(target(jnp, action_dim=int(box.dim)))

        return {("algorithms.sac", "alpha_loss"): alpha_loss,
                ("algorithms.sac", "target_entropy"): target_entropy}
    if lab_name == "line-search":
        return _line_search(module.line_search)
    if lab_name == "policy-gradient":
        return _policy_gradient(module)
    if lab_name == "debug-ppo":
        return {("algorithms.ppo", "update"): module.update}
    if lab_name == "debug-gae":
        return {("algorithms.ppo", "rollout_samples"): module.rollout_samples}
    if lab_name == "debug-sac":
        return {("algorithms.sac", "update_one"): module.update_one}
    raise KeyError(f"the {lab_name} lab does not train an agent")


#: Config settings an adapter relies on: (lab, field, value, why).
NEEDS = (
    ("ppo-loss", "normalize_advantages", True, "your loss normalises the advantages itself"),
    ("policy-gradient", "normalize_advantages", False,
     "your loss takes Ĝ and V(s) and subtracts the baseline itself"),
)


def check_config(lab_name: str, config: Any) -> None:
    """Raise ValueError if ``config`` is one this lab's adapters cannot train with."""
    for name, key, value, why in NEEDS:
        if name == lab_name and getattr(config, key) != value:
            raise ValueError(f"the {lab_name} lab trains with {key}={value} ({why})")


def install(lab_name: str, path: Path | str, config: Any = None) -> list[str]:
    """Put the learner's functions in place of the library's in this process; returns what was
    replaced (``algorithms.ppo.clipped_surrogate``, ...)."""
    import importlib

    from algorithms.common import executables

    if config is not None:
        check_config(lab_name, config)
    # the compiled programs on disk are keyed by the library's names: none may be used or saved
    executables.bypass(f"the {lab_name} lab's code is in place")
    if lab_name == "gae":
        from algorithms.common.rollout import RolloutCollector

        # the learner's GAE tells a cut from a termination itself: the rollout keeps them apart
        RolloutCollector.record_cuts = True
    replaced = []
    for (module_name, name), function in adapters(lab_name, load_module(path)).items():
        target = importlib.import_module(module_name)
        if not callable(getattr(target, name, None)):
            raise AttributeError(f"{module_name} has no function {name} to replace")
        setattr(target, name, function)
        replaced.append(f"{module_name}.{name}")
    return replaced


def install_for_run(spec: Any) -> None:
    """The worker's setup hook for a learner's run (``RunSpec.setup``): ``install`` the spec's lab
    file, or raise with the reason in words."""
    try:
        install(spec.lab, spec.lab_file, spec.config)
    except Exception as exc:  # the learner's file: anything can happen at its top level
        raise RuntimeError(f"your {spec.lab} lab file could not be put in place: "
                           f"{type(exc).__name__}: {exc}") from exc


def env_of(lab: Lab) -> str:
    """The env a lab's runs train on: its own (``env`` in lab.toml), or its algorithm family's
    usual cart-pole."""
    if lab.env:
        return lab.env
    from algorithms.interface import family_of
    from mini_envs.catalog import default_env

    return default_env(family_of(lab.trains))


def specs(lab: Lab, path: Path, steps: int | None = None, seed: int = 0) -> list:
    """[the library's run, the learner's run]: the same algorithm, env, Config and seed; the
    budget is ``steps``, else the lab's own (``steps`` in lab.toml), else the Config's."""
    library = library_spec(lab, steps, seed)
    return [library, learner_spec(lab, path, library, f"your {lab.name}")]


def library_spec(lab: Lab, steps: int | None = None, seed: int = 0):
    """The library's own run for ``lab``: its algorithm on its env, the lab's budget."""
    from algorithms.config import parse_config
    from algorithms.rundir import new_run_dir
    from tutor.runs.spec import RunSpec

    env = env_of(lab)
    config = parse_config(lab.trains, lab.settings,
                          steps=steps if steps is not None else lab.steps, seed=seed, env_id=env)
    return RunSpec(lab.trains, env, config, out=str(new_run_dir(lab.trains)),
                   label=f"{lab.trains} library s{config.seed}", experiment=f"lab-{lab.name}")


def learner_spec(lab: Lab, path: Path, library: Any, label: str):
    """A run like ``library`` (same algorithm, env, Config, seed) with the file at ``path`` in
    place of the library's functions; ``label`` names it ("your clip")."""
    from algorithms.rundir import new_run_dir
    from tutor.runs.spec import RunSpec

    return RunSpec(lab.trains, library.env_id, library.config, out=str(new_run_dir(lab.trains)),
                   label=f"{lab.trains} {label} s{library.config.seed}",
                   experiment=f"lab-{lab.name}", lab=lab.name, lab_file=str(path),
                   setup="tutor.labs.training:install_for_run")
