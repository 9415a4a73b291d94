"""Cases of the `debug-ppo` lab: what one update does to the policy on a real rollout, from the
initial policy and from one that has learned a little; then a short training run.

The learner's ``update`` and the library's ``algorithms.ppo.update`` run on the same state and
rollout in the sandbox; the check compares how far each moved the policy on the rollout's own
samples (the approximate KL from the collecting policy, and the share of ratios outside the
band). A fixed file moves it as the library's does. When the two differ, the same update with
each typical slip built in is worked too, to name what the learner's looks like.
"""

from __future__ import annotations

from functools import partial

from tutor.labs.checks import scenario

#: The training run: PPO on the cart-pole for this many steps on this seed, where the library's
#: update ends at 500 (tests/test_code_labs_debug.py and bench/RESULTS.md show both runs).
TRAIN_STEPS, TRAIN_SEED, GOAL = 25600, 1, 475.0
HERE = "tutor.labs.checks.debug_ppo"


_VARIANTS: dict = {}


def _variant(refresh: str, epochs: int | None = None):
    """PPO's update with log π refreshed each ``refresh`` ("epoch", "minibatch") and ``epochs``
    epochs instead of K: the slips the lab's hints name, jitted (once per process)."""
    if (refresh, epochs) not in _VARIANTS:
        _VARIANTS[refresh, epochs] = _build(refresh, epochs)
    return _VARIANTS[refresh, epochs]


def _build(refresh: str, epochs: int | None):
    import jax
    import jax.numpy as jnp
    import optax

    from algorithms import ppo
    from algorithms.common import policy as pi

    @partial(jax.jit, static_argnames=("config", "spec"))
    def update(state, batch, config, spec):
        params, opt_state = state
        optimizer = ppo.make_optimizer(config)
        samples, _ = ppo.rollout_samples(params, batch, config, spec)
        grad_fn = jax.value_and_grad(ppo.ppo_loss, has_aux=True)

        def fresh(params, data):
            dist = pi.distribution(params["policy"], data["obs"], spec)
            return dict(data, log_probs=pi.log_prob(dist, data["actions"], spec))

        def step(carry, indices):
            params, opt_state, data = carry
            minibatch = jax.tree.map(lambda x: x[indices], data)
            if refresh == "minibatch":
                minibatch = fresh(params, minibatch)
            (_, aux), grads = grad_fn(params, minibatch, config, spec)
            updates, opt_state = optimizer.update(grads, opt_state, params)
            return (optax.apply_updates(params, updates), opt_state, data), aux["loss"]

        def epoch(carry, permutation):
            params, opt_state = carry
            data = fresh(params, samples) if refresh == "epoch" else samples
            (params, opt_state, _), _ = jax.lax.scan(
                step, (params, opt_state, data), permutation.reshape(config.num_minibatches, -1))
            return (params, opt_state), None

        shuffles = batch["shuffles"][:epochs] if epochs else batch["shuffles"]
        (params, opt_state), _ = jax.lax.scan(epoch, (params, opt_state), shuffles)
        return (params, opt_state), {"loss": jnp.float32(0.0)}

    return update


def one_update(learner, seed: int = 0, warmup: int = 0) -> dict:
    """How far the learner's update and the library's move the policy on one rollout."""
    from algorithms import ppo
    from tutor.labs.checks.harness import policy_shift, ppo_inputs
    from tutor.labs.judge import close

    config, spec, state, batch = ppo_inputs(seed, warmup)
    yours = policy_shift(state, learner.update(state, batch, config, spec)[0], batch, config,
                         spec)
    library = policy_shift(state, ppo.update(state, batch, config, spec)[0], batch, config,
                           spec)
    out = {"value": list(yours), "expected": list(library)}
    if not close(list(yours), list(library), 1e-4, 1e-7):
        slips = {"planted": _variant("minibatch"), "every_epoch": _variant("epoch"),
                 "one_epoch": _variant("never", epochs=1)}
        out["mistakes"] = {key: list(policy_shift(state, update(state, batch, config, spec)[0],
                                                  batch, config, spec))
                           for key, update in slips.items()}
    return out


def trains(learner, steps: int = TRAIN_STEPS, seed: int = TRAIN_SEED) -> dict:
    """A short PPO run with the learner's update: the final policy's return."""
    from mini_envs.catalog import CARTPOLE
    from tutor.labs.checks.harness import train_return

    value, line = train_return("ppo", CARTPOLE, steps, seed,
                               {("algorithms.ppo", "update"): learner.update})
    return {"value": [value], "note": line}


SHIFT = ("approximate KL from the rollout's policy", "share of ratios outside [1 − ε, 1 + ε]")


def cases():
    return [
        scenario("update", "one update from the initial policy, on its first rollout",
                 f"{HERE}:one_update", {"seed": 0, "warmup": 0}, outputs=SHIFT, hint="planted",
                 tolerance=(1e-4, 1e-7), limit=90.0),
        scenario("update", "one update from a policy three updates in",
                 f"{HERE}:one_update", {"seed": 0, "warmup": 3}, outputs=SHIFT, hint="planted",
                 tolerance=(1e-4, 1e-7), limit=90.0),
        scenario("update", f"training: PPO on the cart-pole, {TRAIN_STEPS:,} steps, seed "
                 f"{TRAIN_SEED}, then the final policy over 10 episodes", f"{HERE}:trains",
                 {"steps": TRAIN_STEPS, "seed": TRAIN_SEED}, expected=(GOAL,), at_least=True,
                 stage=2, limit=240.0, outputs=("final return",), hint="planted"),
    ]
