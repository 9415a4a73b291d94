"""Code lab `policy-gradient`: the reference solution."""


def reward_to_go(xp, rewards, dones, last_value, gamma):
    """Ĝt = rt + γ(1 − donet)·Ĝt+1, from Ĝ_T = V(s_T)."""
    # in the order of algorithms/common/gae.py's reward_to_go: under jax.jit the same sum in
    # another order can round differently, and the curves would part
    running = last_value
    returns = []
    for t in reversed(range(rewards.shape[0])):
        running = rewards[t] + gamma * (1.0 - dones[t]) * running
        returns.append(running)
    return xp.stack(returns[::-1])


def pg_loss(xp, logp, returns, values):
    """−mean(log π(a|s)·(Ĝ − V(s))): its gradient is −ĝ."""
    advantages = returns - values
    return -xp.mean(logp * advantages)
