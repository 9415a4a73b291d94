"""Debug lab `debug-gae`: the fixed file.

The planted line set the rollout's last step "done": a rollout of T steps
cuts every episode still running at its end, and treating that cut as an
episode's end drops the bootstrap γ·V(s_T). Every T steps the critic
is taught that the future is worth nothing, and the advantages of the
last steps of each rollout are wrong by γ·V(s_T).
"""

import jax.numpy as jnp

from algorithms.common import policy as pi


def rollout_samples(params, batch, config, spec):
    """The rollout as T·N training samples, and V(s) of each.

    batch holds arrays [T, N, ...], time first: obs, actions, rewards,
    dones (1.0 where the episode ended after step t, by termination or
    time limit) and last_obs, the state after the rollout's last step.
    Returns ({obs, actions, log_probs, advantages, returns} flattened to
    [T·N, ...], the values flattened the same way).
    """
    # V(st), V(s_T) and log π(at|st) under the params that collected them
    values, last_values, log_probs = pi.rollout_statistics(params, batch, spec)
    rewards = batch["rewards"]
    # an episode that ended (fell, or hit the time limit; the rollout has
    # put γ·V of a cut episode's last state into its reward) bootstraps
    # nothing
    not_done = 1.0 - batch["dones"]
    # the value of the state each step reached: the next step's start, and
    # after the last step, where the rollout stopped
    next_values = jnp.concatenate([values[1:], last_values[None]], axis=0)
    deltas = rewards + config.gamma * next_values * not_done - values
    advantages = []
    running = jnp.zeros_like(last_values)
    for t in reversed(range(rewards.shape[0])):
        running = deltas[t] + config.gamma * config.gae_lambda * not_done[t] * running
        advantages.append(running)
    advantages = jnp.stack(advantages[::-1])
    returns = advantages + values

    def flat(x):  # [T, N, ...] -> [T·N, ...]
        return x.reshape((-1, *x.shape[2:]))

    samples = {"obs": flat(batch["obs"]), "actions": flat(batch["actions"]),
               "log_probs": flat(log_probs), "advantages": flat(advantages),
               "returns": flat(returns)}
    return samples, flat(values)
