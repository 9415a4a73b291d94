"""Debug lab `debug-ppo` (chapter 4): PPO's update, with one wrong line.

This file is a whole PPO update: the function PPO's training loop calls
once per rollout (every epoch, every minibatch, one Adam step on PPO's
loss). It runs, PPO trains with it, and it learns badly. One line is
wrong. Find it and fix it; the rest is right as it stands.

    tutor lab train debug-ppo     your update beside the library's: the symptom
    tutor lab check debug-ppo     what one update does, then a short training run
    tutor lab hint debug-ppo
"""

from functools import partial

import jax
import jax.numpy as jnp
import optax

from algorithms import ppo
from algorithms.common import policy as pi


@partial(jax.jit, static_argnames=("config", "spec"))
def update(state, batch, config, spec):
    """One PPO update on one rollout: ((params, opt_state), metrics).

    batch holds the rollout as arrays [T, N, ...] (obs, actions,
    rewards, dones, last_obs) and "shuffles": one permutation of the T·N
    samples for each epoch. config is PPO's Config, spec the action space.
    """
    params, opt_state = state
    optimizer = ppo.make_optimizer(config)
    # the rollout as T·N samples: obs, actions, the advantages and returns
    # of GAE, and log π(a|s) under the policy that collected them
    samples, values = ppo.rollout_samples(params, batch, config, spec)
    loss_and_grad = jax.value_and_grad(ppo.ppo_loss, has_aux=True)

    def minibatch_step(carry, indices):
        params, opt_state = carry
        minibatch = jax.tree.map(lambda x: x[indices], samples)
        # the policy has moved since the rollout: bring log π of these
        # samples up to date with it
        dist = pi.distribution(params["policy"], minibatch["obs"], spec)
        minibatch["log_probs"] = pi.log_prob(dist, minibatch["actions"], spec)
        (_, aux), grads = loss_and_grad(params, minibatch, config, spec)
        aux["grad_norm"] = optax.tree.norm(grads)
        updates, opt_state = optimizer.update(grads, opt_state, params)
        params = optax.apply_updates(params, updates)
        return (params, opt_state), aux

    def epoch(carry, permutation):
        return jax.lax.scan(minibatch_step, carry,
                            permutation.reshape(config.num_minibatches, -1))

    (params, opt_state), aux = jax.lax.scan(epoch, (params, opt_state),
                                            batch["shuffles"])
    metrics = {k: v.mean() for k, v in aux.items()}
    metrics["minibatch_steps"] = jnp.float32(config.update_epochs
                                             * config.num_minibatches)
    metrics["explained_variance"] = ppo.explained_variance(values,
                                                           samples["returns"])
    return (params, opt_state), metrics
