"""Debug lab `debug-gae` (chapter 4): a rollout turned into PPO's samples,
with one wrong line.

This file is the step between collecting a rollout and PPO's epochs: the
critic's values, GAE's advantages and returns, and the samples the epochs
train on. It runs, PPO trains with it, and it learns badly. One line is
wrong. Find it and fix it; the rest is right as it stands.

    tutor lab train debug-gae     your step beside the library's: the symptom
    tutor lab check debug-gae     what the step computes, then a short run
    tutor lab hint debug-gae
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
    # nothing of the episode is seen after the rollout's last step, so the
    # rollout's end closes it
    dones = batch["dones"].at[-1].set(1.0)
    not_done = 1.0 - dones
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
