"""Cases of the `debug-gae` lab: the advantages and returns the learner's step gives one env of a
real cart-pole rollout (the first, and one three updates in), then a short training run.

The learner's ``rollout_samples`` runs in the sandbox on the rollout and the params that
collected it; the expected values are ``calculators.advantages.gae_episodes`` worked in float64
on the same critic's values (V(st) and V(s_T) from ``policy.rollout_statistics``), with an
episode's end where the rollout says ``done`` and a bootstrap from V(s_T) after the last step.
The typical slips are the same calculator with one input changed.
"""

from __future__ import annotations

from tutor.labs.checks import scenario

TRAIN_STEPS, TRAIN_SEED, GOAL = 25600, 1, 475.0
HERE = "tutor.labs.checks.debug_gae"


def _column(x, env: int) -> list[float]:
    import numpy as np

    return np.asarray(x, np.float64)[:, env].tolist()


def advantages(learner, seed: int = 0, warmup: int = 0, env: int = 0) -> dict:
    """Env ``env``'s advantages and returns from the learner's step, against the calculator's."""
    from algorithms.common import policy as pi
    from calculators.advantages import gae_episodes
    from tutor.labs.checks.harness import ppo_inputs

    config, spec, state, batch = ppo_inputs(seed, warmup)
    samples, _ = learner.rollout_samples(state[0], batch, config, spec)
    t, n = batch["rewards"].shape
    adv = _column(samples["advantages"].reshape(t, n), env)
    ret = _column(samples["returns"].reshape(t, n), env)
    values, last, _ = pi.rollout_statistics(state[0], batch, spec)
    v, r, d = _column(values, env), _column(batch["rewards"], env), _column(batch["dones"], env)
    v_last = float(last[env])

    def worked(dones, bootstrap=True, with_values=True):
        nxt = v[1:] + [v_last if bootstrap else 0.0]
        _, a = gae_episodes(r, v, nxt, dones, [0.0] * t, config.gamma, config.gae_lambda)
        return [a, [x + y for x, y in zip(a, v, strict=True)] if with_values else list(a)]

    ends = [i for i, x in enumerate(d) if x]
    note = (f"env {env}: {t} steps, an episode ends after step{'s' if len(ends) != 1 else ''} "
            f"{', '.join(map(str, ends)) or 'none'}; V(s_T) = {v_last:.4g} after the last")
    return {"value": [adv, ret], "expected": worked(d), "note": note,
            "mistakes": {"planted": worked(d[:-1] + [1.0]),
                         "no_done_mask": worked([0.0] * t),
                         "no_values_in_returns": worked(d, with_values=False)}}


def trains(learner, steps: int = TRAIN_STEPS, seed: int = TRAIN_SEED) -> dict:
    """A short PPO run with the learner's step: the final policy's return."""
    from mini_envs.catalog import CARTPOLE
    from tutor.labs.checks.harness import train_return

    value, line = train_return("ppo", CARTPOLE, steps, seed,
                               {("algorithms.ppo", "rollout_samples"): learner.rollout_samples})
    return {"value": [value], "note": line}


OUTPUTS = ("advantages", "returns")


def cases():
    return [
        scenario("rollout_samples", "the first rollout, env 0", f"{HERE}:advantages",
                 {"seed": 0, "warmup": 0, "env": 0}, outputs=OUTPUTS, hint="planted",
                 tolerance=(1e-4, 1e-5), limit=90.0),
        scenario("rollout_samples", "a rollout three updates in, env 3", f"{HERE}:advantages",
                 {"seed": 0, "warmup": 3, "env": 3}, outputs=OUTPUTS, hint="planted",
                 tolerance=(1e-4, 1e-5), limit=90.0),
        scenario("rollout_samples", f"training: PPO on the cart-pole, {TRAIN_STEPS:,} steps, "
                 f"seed {TRAIN_SEED}, then the final policy over 10 episodes", f"{HERE}:trains",
                 {"steps": TRAIN_STEPS, "seed": TRAIN_SEED}, expected=(GOAL,), at_least=True,
                 stage=2, limit=240.0, outputs=("final return",), hint="planted"),
    ]
