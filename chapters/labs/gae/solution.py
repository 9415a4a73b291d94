"""Code lab `gae`: the reference solution."""


def gae(xp, rewards, values, next_values, terminated, truncated,
        gamma, lam):
    """Advantages Ât and value targets Ât + V(st), time first."""
    # δt = rt + γ(1 − terminatedt)·V(st+1) − V(st): a terminal state
    # has no future to bootstrap. Written in the order of
    # algorithms/common/gae.py: under jax.jit XLA fuses a·b + c into
    # one rounding, so another order may differ in the last bit.
    deltas = rewards + gamma * next_values * (1.0 - terminated) - values
    # any episode end stops the recursion: Ât+1 is another episode's
    carry = gamma * lam * (1.0 - terminated) * (1.0 - truncated)
    advantages = []
    running = xp.zeros_like(deltas[0])
    for t in reversed(range(rewards.shape[0])):
        running = deltas[t] + carry[t] * running
        advantages.append(running)
    advantages = xp.stack(advantages[::-1])
    return advantages, advantages + values
