"""Debug lab `debug-ppo`: the fixed file.

The planted lines brought log π of each minibatch "up to date" with the policy before its step.
Then every ratio is exactly 1 when its gradient is taken, the clip never acts, and each of the
K·(minibatches) steps is a plain policy-gradient step on reused data: the policy runs off the
cliff of chapter 0. The ratio's denominator is the policy that collected the rollout, fixed for
the whole update.
"""

from functools import partial

import jax
import jax.numpy as jnp
import optax

from algorithms import ppo


@partial(jax.jit, static_argnames=("config", "spec"))
def update(state, batch, config, spec):
    """One PPO update on one rollout: ((params, opt_state), metrics)."""
    params, opt_state = state
    optimizer = ppo.make_optimizer(config)
    # the rollout as T·N samples: obs, actions, the advantages and returns
    # of GAE, and log π(a|s) under the policy that collected them, which
    # every epoch's ratios divide by
    samples, values = ppo.rollout_samples(params, batch, config, spec)
    loss_and_grad = jax.value_and_grad(ppo.ppo_loss, has_aux=True)

    def minibatch_step(carry, indices):
        params, opt_state = carry
        minibatch = jax.tree.map(lambda x: x[indices], samples)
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
