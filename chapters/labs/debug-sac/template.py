"""Debug lab `debug-sac` (chapter 7): one update of SAC, with one wrong line.

This file is a whole SAC update on one minibatch: the critics' step, the
actor's, the temperature's, and the target networks' Polyak step, the
function SAC's training loop runs for every minibatch it samples. It
runs, SAC trains with it, and it learns badly. One line is wrong. Find
it and fix it; the rest is right as it stands.

    tutor lab train debug-sac     your update beside the library's: the symptom
    tutor lab check debug-sac     what one update does, then a short training run
    tutor lab hint debug-sac
"""

import jax
import jax.numpy as jnp
import optax

from algorithms import sac
from algorithms.common.polyak import polyak_update


def update_one(state, batch, config, box):
    """One step each for the critics, the actor and the temperature α,
    then the target critics' Polyak step: (state, metrics).

    state is SAC's State (actor, critics, critics_target, log_alpha, their
    optimiser states, key); batch a minibatch of transitions (obs, action,
    reward, next_obs, done); config SAC's Config; box the action box.
    """
    key, k_next, k_pi = jax.random.split(state.key, 3)
    alpha = jnp.exp(state.log_alpha)

    # critics: both regress on the soft target y, held fixed
    y, _ = sac.critic_target(state, batch, k_next, config, box)
    y = jax.lax.stop_gradient(y)

    def critic_loss(critics):
        qs = [sac.q_value(phi, batch["obs"], batch["action"]) for phi in critics]
        return sum(jnp.mean((q - y) ** 2) for q in qs), qs[0]

    critic_optim = optax.adam(config.critic_lr)
    (loss_q, q1), grads = jax.value_and_grad(critic_loss, has_aux=True)(state.critics)
    updates, critic_opt = critic_optim.update(grads, state.critic_opt, state.critics)
    critics = optax.apply_updates(state.critics, updates)

    # actor: lower α log π(ã|s) − min Q(s, ã), through ã's reparameterisation
    def actor_loss(theta):
        action, logp = sac.sample_action(theta, batch["obs"], k_pi, box)
        q = jnp.minimum(*(sac.q_value(phi, batch["obs"], action) for phi in critics))
        return jnp.mean(alpha * logp - q), logp

    actor_optim = optax.adam(config.actor_lr)
    (loss_pi, logp), grads = jax.value_and_grad(actor_loss, has_aux=True)(state.actor)
    updates, actor_opt = actor_optim.update(grads, state.actor_opt, state.actor)
    actor = optax.apply_updates(state.actor, updates)

    # temperature: steer the policy's entropy −E[log π] toward the target
    target = sac.target_entropy(config, box)

    def temperature_loss(log_alpha):
        return jnp.mean(log_alpha * jax.lax.stop_gradient(logp + target))

    loss_alpha, grad_alpha = jax.value_and_grad(temperature_loss)(state.log_alpha)
    if config.autotune_alpha:
        alpha_optim = optax.adam(config.alpha_lr)
        updates, alpha_opt = alpha_optim.update(grad_alpha, state.alpha_opt, state.log_alpha)
        log_alpha = optax.apply_updates(state.log_alpha, updates)
    else:
        log_alpha, alpha_opt = state.log_alpha, state.alpha_opt

    state = sac.State(actor, critics, polyak_update(state.critics_target, critics, config.tau),
                      log_alpha, actor_opt, critic_opt, alpha_opt, key)
    metrics = {"critic_loss": loss_q, "actor_loss": loss_pi, "alpha_loss": loss_alpha,
               "alpha": jnp.exp(log_alpha), "entropy": -jnp.mean(logp),
               "q_mean": jnp.mean(q1)}
    return state, metrics
