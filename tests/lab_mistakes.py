"""Typical wrong solutions of every code lab, written as a learner would: lab → [(the mistake the
checks should recognise, the file's text)]. The checks' own mistake models live in
tutor/labs/checks/ and are written differently (plain Python on scalars)."""

CLIP_FLAT = '''
def zero_gradient(xp, r, A, eps):
    return ((A > 0) & (r > 1 + eps)) | ((A < 0) & (r < 1 - eps)) | (A == 0)
'''
CLIP_SURROGATE = '''
def clipped_surrogate(xp, r, A, eps):
    return xp.minimum(r * A, xp.clip(r, 1 - eps, 1 + eps) * A)
'''
TD3_SMOOTHING = '''
def smoothed_target_action(xp, mu_next, z, sigma, c, low, high):
    return xp.clip(mu_next + xp.clip(sigma * z, -c, c), low, high)
'''
TD3_TARGET = '''
def td3_target(xp, r, gamma, done, q1, q2):
    return r + gamma * (1 - done) * xp.minimum(q1, q2)
'''
RATIO = '''
def ratio(xp, logp_new, logp_old):
    return xp.exp(logp_new - logp_old)
'''
KL = '''
def categorical_kl(xp, logp, logq):
    p = xp.exp(logp)
    return xp.sum(xp.where(p > 0, p * (logp - logq), 0.0), axis=-1)
'''
ENTROPY = '''
def entropy(xp, p):
    return -xp.sum(p * xp.log(xp.where(p > 0, p, 1.0)), axis=-1)
'''
SOFT = '''
def soft_target(xp, r, gamma, done, q1, q2, alpha, logp_next):
    return r + gamma * (1 - done) * (xp.minimum(q1, q2) - alpha * logp_next)
'''

GAE_TEMPLATE = '''
def gae(xp, rewards, values, next_values, terminated, truncated, gamma, lam):
    deltas = rewards + gamma * {bootstrap} * next_values - values
    out = []
    running = xp.zeros_like(deltas[0])
    for t in reversed(range(rewards.shape[0])):
        running = deltas[t] + gamma * {lam} * {carry} * running
        out.append(running)
    adv = xp.stack(out[::-1])
    return adv, {returns}
'''


def _gae(bootstrap="(1 - terminated)", lam="lam", carry="(1 - terminated[t]) * (1 - truncated[t])",
         returns="adv + values"):
    return GAE_TEMPLATE.format(bootstrap=bootstrap, lam=lam, carry=carry, returns=returns)


RTG = """
def reward_to_go(xp, rewards, dones, last_value, gamma):
    running = last_value
    out = []
    for t in reversed(range(rewards.shape[0])):
        running = rewards[t] + gamma * (1 - dones[t]) * running
        out.append(running)
    return xp.stack(out[::-1])
"""
PG = """
def pg_loss(xp, logp, returns, values):
    return -xp.mean(logp * (returns - values))
"""


def _rtg(body):
    return """
def reward_to_go(xp, rewards, dones, last_value, gamma):
""" + body + PG


PPO_LOSS = """
def ppo_loss(xp, logp_new, logp_old, advantages, values, returns, entropy, eps, vf_coef,
             ent_coef):
    r = xp.exp({ratio})
    a = {adv}
    surrogate = {surrogate}
    value = {half} * xp.mean((values - returns) ** 2)
    return {policy}xp.mean(surrogate) {vsign} vf_coef * value {esign} ent_coef * xp.mean(entropy)
"""


def _ppo(ratio="logp_new - logp_old",
         adv="(advantages - advantages.mean()) / (advantages.std() + 1e-8)",
         surrogate="xp.minimum(r * a, xp.clip(r, 1 - eps, 1 + eps) * a)", half="0.5",
         policy="-", vsign="+", esign="-"):
    return PPO_LOSS.format(ratio=ratio, adv=adv, surrogate=surrogate, half=half, policy=policy,
                           vsign=vsign, esign=esign)


ALPHA_TARGET = """
def target_entropy(xp, action_dim):
    return -action_dim
"""
ALPHA_LOSS = """
def alpha_loss(xp, log_alpha, logp, target_entropy):
    return -xp.mean(log_alpha * (logp + target_entropy))
"""

LINE_SEARCH = """
def line_search(xp, surrogate, kl, theta, step, delta, shrink, max_backtracks):
    base = surrogate(theta)
    new, count, ok = {start}, max_backtracks, False
    for j in {order}:
        cand = theta + shrink ** {power} * step
        passes = {test}
        new = xp.where(passes, cand, new)
        count = xp.where(passes, j, count)
        ok = ok | passes
    return new, count, ok
"""


def _search(start="theta", order="reversed(range(max_backtracks))", power="j",
            test="(kl(cand) <= delta) & (surrogate(cand) > base)"):
    return LINE_SEARCH.format(start=start, order=order, power=power, test=test)


TWIN_LOSS = """
def critic_loss(xp, q1, q2, r, gamma, done, q1_next, q2_next, q1_next_target, q2_next_target):
    y = r + gamma * (1 - done) * xp.minimum(q1_next_target, q2_next_target)
    return xp.mean((q1 - y) ** 2) + xp.mean((q2 - y) ** 2)
"""
POLYAK = """
def polyak_update(xp, target, online, tau):
    return tau * online + (1 - tau) * target
"""


def _twin(body):
    return """
def critic_loss(xp, q1, q2, r, gamma, done, q1_next, q2_next, q1_next_target, q2_next_target):
""" + body + POLYAK


def _fixed(name, old, new):
    """A debug lab's fixed file with one line changed: a wrong fix."""
    from tutor.labs.catalog import lab

    text = lab(name).solution()
    assert old in text, (name, old)
    return text.replace(old, new)


WRONG = {
    "clip": [
        ("clip_advantage", '''
def clipped_surrogate(xp, r, A, eps):
    clipped_adv = xp.clip(A, 1 - eps, 1 + eps)
    return xp.minimum(r * A, r * clipped_adv)
''' + CLIP_FLAT),
        ("no_min", '''
def clipped_surrogate(xp, r, A, eps):
    return xp.clip(r, 1 - eps, 1 + eps) * A
''' + CLIP_FLAT),
        ("max_not_min", '''
def clipped_surrogate(xp, r, A, eps):
    return xp.maximum(r * A, xp.clip(r, 1 - eps, 1 + eps) * A)
''' + CLIP_FLAT),
        ("outside_band", CLIP_SURROGATE + '''
def zero_gradient(xp, r, A, eps):
    return (r > 1 + eps) | (r < 1 - eps)
'''),
        ("edge_inclusive", CLIP_SURROGATE + '''
def zero_gradient(xp, r, A, eps):
    return ((A > 0) & (r >= 1 + eps)) | ((A < 0) & (r <= 1 - eps)) | (A == 0)
'''),
    ],
    "gae": [
        ("no_masks", _gae(bootstrap="1.0", carry="1.0")),
        ("truncation_as_termination", _gae(bootstrap="(1 - xp.maximum(terminated, truncated))")),
        ("carries_across_cut", _gae(carry="(1 - terminated[t])")),
        ("lambda_missing", _gae(lam="1.0")),
        ("returns_without_values", _gae(returns="adv")),
    ],
    "td3-target": [
        ("no_done_mask", TD3_SMOOTHING + '''
def td3_target(xp, r, gamma, done, q1, q2):
    return r + gamma * xp.minimum(q1, q2)
'''),
        ("max_not_min", TD3_SMOOTHING + '''
def td3_target(xp, r, gamma, done, q1, q2):
    return r + gamma * (1 - done) * xp.maximum(q1, q2)
'''),
        ("q1_only", TD3_SMOOTHING + '''
def td3_target(xp, r, gamma, done, q1, q2):
    return r + gamma * (1 - done) * q1
'''),
        ("noise_not_clipped", TD3_TARGET + '''
def smoothed_target_action(xp, mu_next, z, sigma, c, low, high):
    return xp.clip(mu_next + sigma * z, low, high)
'''),
        ("action_not_clipped", TD3_TARGET + '''
def smoothed_target_action(xp, mu_next, z, sigma, c, low, high):
    return mu_next + xp.clip(sigma * z, -c, c)
'''),
    ],
    "npg-step": [
        ("no_sqrt", '''
def natural_step(xp, F, g, delta):
    x = xp.linalg.solve(F, g)
    alpha = 2 * delta / (g @ x)
    return x, alpha, alpha * x
'''),
        ("vanilla_norm", '''
def natural_step(xp, F, g, delta):
    x = xp.linalg.solve(F, g)
    alpha = xp.sqrt(2 * delta / (g @ g))
    return x, alpha, alpha * x
'''),
        ("multiplied_by_F", '''
def natural_step(xp, F, g, delta):
    x = F @ g
    alpha = xp.sqrt(2 * delta / (g @ x))
    return x, alpha, alpha * x
'''),
        ("vanilla_direction", '''
def natural_step(xp, F, g, delta):
    x = xp.linalg.solve(F, g)
    alpha = xp.sqrt(2 * delta / (g @ x))
    return x, alpha, alpha * g
'''),
    ],
    "ratio-kl": [
        ("inverted", KL + '''
def ratio(xp, logp_new, logp_old):
    return xp.exp(logp_old - logp_new)
'''),
        ("log_ratio_only", KL + '''
def ratio(xp, logp_new, logp_old):
    return logp_new - logp_old
'''),
        ("wrong_direction", RATIO + '''
def categorical_kl(xp, logp, logq):
    q = xp.exp(logq)
    return xp.sum(xp.where(q > 0, q * (logq - logp), 0.0), axis=-1)
'''),
        ("bits", RATIO + '''
import math

def categorical_kl(xp, logp, logq):
    p = xp.exp(logp)
    return xp.sum(xp.where(p > 0, p * (logp - logq), 0.0), axis=-1) / math.log(2)
'''),
        ("unweighted", RATIO + '''
def categorical_kl(xp, logp, logq):
    return xp.sum(xp.where(logp > -xp.inf, logp - logq, 0.0), axis=-1)
'''),
    ],
    "cg": [
        ("steepest_descent", '''
def conjugate_gradient(xp, fvp, g, iters):
    x = xp.zeros_like(g)
    r = g
    for _ in range(iters):
        Fr = fvp(r)
        alpha = (r @ r) / (r @ Fr + 1e-20)
        x = x + alpha * r
        r = r - alpha * Fr
    return x
'''),
        ("residual_sign", '''
def conjugate_gradient(xp, fvp, g, iters):
    x, r, p = xp.zeros_like(g), g, g
    for _ in range(iters):
        Fp = fvp(p)
        alpha = (r @ r) / (p @ Fp + 1e-20)
        x = x + alpha * p
        r_new = r + alpha * Fp
        p = r_new + (r_new @ r_new) / (r @ r + 1e-20) * p
        r = r_new
    return x
'''),
        ("beta_inverted", '''
def conjugate_gradient(xp, fvp, g, iters):
    x, r, p = xp.zeros_like(g), g, g
    for _ in range(iters):
        Fp = fvp(p)
        alpha = (r @ r) / (p @ Fp + 1e-20)
        x = x + alpha * p
        r_new = r - alpha * Fp
        p = r_new + (r @ r) / (r_new @ r_new + 1e-20) * p
        r = r_new
    return x
'''),
        ("non_finite", '''
def conjugate_gradient(xp, fvp, g, iters):
    x, r, p = xp.zeros_like(g), g, g
    for _ in range(iters):
        Fp = fvp(p)
        alpha = (r @ r) / (p @ Fp)
        x = x + alpha * p
        r_new = r - alpha * Fp
        p = r_new + (r_new @ r_new) / (r @ r) * p
        r = r_new
    return x
'''),
    ],
    "action-grad": [
        ("forward_difference", '''
def action_gradient(xp, q, a, h):
    return xp.stack([(q(a + h * e) - q(a)) / h for e in xp.eye(a.shape[0])])
'''),
        ("divided_by_h", '''
def action_gradient(xp, q, a, h):
    return xp.stack([(q(a + h * e) - q(a - h * e)) / h for e in xp.eye(a.shape[0])])
'''),
        ("sign_flipped", '''
def action_gradient(xp, q, a, h):
    return xp.stack([(q(a - h * e) - q(a + h * e)) / (2 * h) for e in xp.eye(a.shape[0])])
'''),
        ("nudged_all", '''
def action_gradient(xp, q, a, h):
    slope = (q(a + h) - q(a - h)) / (2 * h)
    return slope * xp.ones_like(a)
'''),
    ],
    "soft-target": [
        ("bits", SOFT + '''
def entropy(xp, p):
    return -xp.sum(p * xp.log2(xp.where(p > 0, p, 1.0)), axis=-1)
'''),
        ("no_minus", SOFT + '''
def entropy(xp, p):
    return xp.sum(p * xp.log(xp.where(p > 0, p, 1.0)), axis=-1)
'''),
        ("non_finite", SOFT + '''
def entropy(xp, p):
    return -xp.sum(p * xp.log(p), axis=-1)
'''),
        ("entropy_sign", ENTROPY + '''
def soft_target(xp, r, gamma, done, q1, q2, alpha, logp_next):
    return r + gamma * (1 - done) * (xp.minimum(q1, q2) + alpha * logp_next)
'''),
        ("no_done_mask", ENTROPY + '''
def soft_target(xp, r, gamma, done, q1, q2, alpha, logp_next):
    return r + gamma * (xp.minimum(q1, q2) - alpha * logp_next)
'''),
    ],
    "squashed-logp": [
        ("no_correction", '''
import math

def squashed_log_prob(xp, u, mu, log_std):
    z = (u - mu) / xp.exp(log_std)
    return xp.sum(-0.5 * z**2 - log_std - 0.5 * math.log(2 * math.pi), axis=-1)
'''),
        ("correction_sign", '''
import math

def squashed_log_prob(xp, u, mu, log_std):
    z = (u - mu) / xp.exp(log_std)
    log_det = 2 * (math.log(2) - u - xp.logaddexp(0, -2 * u))
    return xp.sum(-0.5 * z**2 - log_std - 0.5 * math.log(2 * math.pi) + log_det, axis=-1)
'''),
        ("non_finite", '''
import math

def squashed_log_prob(xp, u, mu, log_std):
    z = (u - mu) / xp.exp(log_std)
    gaussian = -0.5 * z**2 - log_std - 0.5 * math.log(2 * math.pi)
    return xp.sum(gaussian - xp.log(1 - xp.tanh(u) ** 2), axis=-1)
'''),
            ("no_square", '''
import math

def squashed_log_prob(xp, u, mu, log_std):
    z = (u - mu) / xp.exp(log_std)
    gaussian = -0.5 * z**2 - log_std - 0.5 * math.log(2 * math.pi)
    return xp.sum(gaussian - xp.log(1 - xp.tanh(u)), axis=-1)
'''),
    ],
}

WRONG["clip"] += [
    ("loss_sign", """
def clipped_surrogate(xp, r, A, eps):
    return -xp.minimum(r * A, xp.clip(r, 1 - eps, 1 + eps) * A)
""" + CLIP_FLAT),
    ("fixed_eps", """
def clipped_surrogate(xp, r, A, eps):
    return xp.minimum(r * A, xp.clip(r, 0.8, 1.2) * A)
""" + CLIP_FLAT),
    ("sides_swapped", CLIP_SURROGATE + """
def zero_gradient(xp, r, A, eps):
    return ((A > 0) & (r < 1 - eps)) | ((A < 0) & (r > 1 + eps)) | (A == 0)
"""),
    ("zero_advantage", CLIP_SURROGATE + """
def zero_gradient(xp, r, A, eps):
    return ((A > 0) & (r > 1 + eps)) | ((A < 0) & (r < 1 - eps))
"""),
]
WRONG["gae"] += [
    ("next_from_values", """
def gae(xp, rewards, values, next_values, terminated, truncated, gamma, lam):
    nxt = xp.concatenate([values[1:], next_values[-1:]], axis=0)
    deltas = rewards + gamma * (1 - terminated) * nxt - values
    out = []
    running = xp.zeros_like(deltas[0])
    for t in reversed(range(rewards.shape[0])):
        running = deltas[t] + gamma * lam * (1 - terminated[t]) * (1 - truncated[t]) * running
        out.append(running)
    adv = xp.stack(out[::-1])
    return adv, adv + values
"""),
    ("forward_in_time", """
def gae(xp, rewards, values, next_values, terminated, truncated, gamma, lam):
    deltas = rewards + gamma * (1 - terminated) * next_values - values
    out = []
    running = xp.zeros_like(deltas[0])
    keep = xp.ones_like(deltas[0])
    for t in range(rewards.shape[0]):
        running = deltas[t] + gamma * lam * keep * running
        out.append(running)
        keep = (1 - terminated[t]) * (1 - truncated[t])
    adv = xp.stack(out)
    return adv, adv + values
"""),
]
WRONG["td3-target"] += [
    ("clip_noise_to_box", TD3_TARGET + """
def smoothed_target_action(xp, mu_next, z, sigma, c, low, high):
    return xp.clip(mu_next + xp.clip(sigma * z, low, high), low, high)
"""),
    ("z_unscaled", TD3_TARGET + """
def smoothed_target_action(xp, mu_next, z, sigma, c, low, high):
    return xp.clip(mu_next + xp.clip(z, -c, c), low, high)
"""),
    ("mask_on_reward", TD3_SMOOTHING + """
def td3_target(xp, r, gamma, done, q1, q2):
    return (1 - done) * (r + gamma * xp.minimum(q1, q2))
"""),
    ("no_gamma", TD3_SMOOTHING + """
def td3_target(xp, r, gamma, done, q1, q2):
    return r + (1 - done) * xp.minimum(q1, q2)
"""),
]
WRONG["policy-gradient"] = [
    ("crosses_episodes", _rtg("""
    running = last_value
    out = []
    for t in reversed(range(rewards.shape[0])):
        running = rewards[t] + gamma * running
        out.append(running)
    return xp.stack(out[::-1])
""")),
    ("no_bootstrap", _rtg("""
    running = xp.zeros_like(rewards[0])
    out = []
    for t in reversed(range(rewards.shape[0])):
        running = rewards[t] + gamma * (1 - dones[t]) * running
        out.append(running)
    return xp.stack(out[::-1])
""")),
    ("undiscounted", _rtg("""
    running = last_value
    out = []
    for t in reversed(range(rewards.shape[0])):
        running = rewards[t] + (1 - dones[t]) * running
        out.append(running)
    return xp.stack(out[::-1])
""")),
    ("total_return", _rtg("""
    running = last_value
    out = []
    for t in reversed(range(rewards.shape[0])):
        running = rewards[t] + gamma * (1 - dones[t]) * running
        out.append(running)
    g = out[::-1]
    # every step of an episode gets the return of the episode's first step
    whole = [g[0]]
    for t in range(1, rewards.shape[0]):
        whole.append(xp.where(dones[t - 1] > 0, g[t], whole[-1]))
    return xp.stack(whole)
""")),
    ("forward_in_time", _rtg("""
    running = xp.zeros_like(rewards[0])
    out = []
    for t in range(rewards.shape[0]):
        running = rewards[t] + gamma * running
        out.append(running)
        running = running * (1 - dones[t])
    return xp.stack(out)
""")),
    ("loss_sign", RTG + """
def pg_loss(xp, logp, returns, values):
    return xp.mean(logp * (returns - values))
"""),
    ("no_baseline", RTG + """
def pg_loss(xp, logp, returns, values):
    return -xp.mean(logp * returns)
"""),
    ("baseline_added", RTG + """
def pg_loss(xp, logp, returns, values):
    return -xp.mean(logp * (returns + values))
"""),
    ("sum_not_mean", RTG + """
def pg_loss(xp, logp, returns, values):
    return -xp.sum(logp * (returns - values))
"""),
]
WRONG["ppo-loss"] = [
    ("policy_sign", _ppo(policy="")),
    ("value_sign", _ppo(vsign="-")),
    ("entropy_sign", _ppo(esign="+")),
    ("ratio_inverted", _ppo(ratio="logp_old - logp_new")),
    ("not_normalised", _ppo(adv="advantages")),
    ("no_half", _ppo(half="1.0")),
    ("no_clip", _ppo(surrogate="r * a")),
]
WRONG["sac-alpha"] = [
    ("loss_sign", ALPHA_TARGET + """
def alpha_loss(xp, log_alpha, logp, target_entropy):
    return xp.mean(log_alpha * (logp + target_entropy))
"""),
    ("target_positive", ALPHA_LOSS + """
def target_entropy(xp, action_dim):
    return action_dim
"""),
    ("target_log", ALPHA_LOSS + """
import math

def target_entropy(xp, action_dim):
    return -math.log(action_dim)
"""),
    ("target_subtracted", ALPHA_TARGET + """
def alpha_loss(xp, log_alpha, logp, target_entropy):
    return -xp.mean(log_alpha * (logp - target_entropy))
"""),
    ("alpha_not_log", ALPHA_TARGET + """
def alpha_loss(xp, log_alpha, logp, target_entropy):
    return -xp.mean(xp.exp(log_alpha) * (logp + target_entropy))
"""),
    ("sum_not_mean", ALPHA_TARGET + """
def alpha_loss(xp, log_alpha, logp, target_entropy):
    return -xp.sum(log_alpha * (logp + target_entropy))
"""),
]
WRONG["line-search"] = [
    ("no_kl_test", _search(test="surrogate(cand) > base")),
    ("no_gain_test", _search(test="kl(cand) <= delta")),
    ("gain_vs_zero", _search(test="(kl(cand) <= delta) & (surrogate(cand) > 0)")),
    ("kl_strict", _search(test="(kl(cand) < delta) & (surrogate(cand) > base)")),
    ("last_acceptable", _search(order="range(max_backtracks)")),
    ("shrink_first", _search(power="(j + 1)")),
    ("moves_when_rejected", _search(start="theta + shrink ** (max_backtracks - 1) * step")),
]
WRONG["twin-critic"] = [
    ("online_in_target", _twin("""
    y = r + gamma * (1 - done) * xp.minimum(q1_next, q2_next)
    return xp.mean((q1 - y) ** 2) + xp.mean((q2 - y) ** 2)
""")),
    ("independent_targets", _twin("""
    y1 = r + gamma * (1 - done) * q1_next_target
    y2 = r + gamma * (1 - done) * q2_next_target
    return xp.mean((q1 - y1) ** 2) + xp.mean((q2 - y2) ** 2)
""")),
    ("one_critic", _twin("""
    y = r + gamma * (1 - done) * xp.minimum(q1_next_target, q2_next_target)
    return xp.mean((q1 - y) ** 2)
""")),
    ("averaged_critics", _twin("""
    y = r + gamma * (1 - done) * (q1_next_target + q2_next_target) / 2
    return xp.mean((q1 - y) ** 2) + xp.mean((q2 - y) ** 2)
""")),
    ("tau_swapped", TWIN_LOSS + """
def polyak_update(xp, target, online, tau):
    return (1 - tau) * online + tau * target
"""),
    ("hard_copy", TWIN_LOSS + """
def polyak_update(xp, target, online, tau):
    return online
"""),
]

#: The debug labs: the planted file (the template), and wrong fixes of the fixed file.
DEBUG_WRONG = {
    "debug-ppo": [
        ("every_epoch", _fixed(
            "debug-ppo", """    def minibatch_step(carry, indices):
        params, opt_state = carry
        minibatch = jax.tree.map(lambda x: x[indices], samples)
""", """    def minibatch_step(carry, indices):
        params, opt_state, current = carry
        minibatch = jax.tree.map(lambda x: x[indices], current)
""").replace("""        params = optax.apply_updates(params, updates)
        return (params, opt_state), aux

    def epoch(carry, permutation):
        return jax.lax.scan(minibatch_step, carry,
                            permutation.reshape(config.num_minibatches, -1))
""", """        params = optax.apply_updates(params, updates)
        return (params, opt_state, current), aux

    def epoch(carry, permutation):
        params, opt_state = carry
        dist = ppo.pi.distribution(params["policy"], samples["obs"], spec)
        current = dict(samples, log_probs=ppo.pi.log_prob(dist, samples["actions"], spec))
        (params, opt_state, _), aux = jax.lax.scan(
            minibatch_step, (params, opt_state, current),
            permutation.reshape(config.num_minibatches, -1))
        return (params, opt_state), aux
""")),
        ("one_epoch", _fixed("debug-ppo", 'batch["shuffles"])', 'batch["shuffles"][:1])')),
    ],
    "debug-gae": [
        ("no_done_mask", _fixed("debug-gae", '    not_done = 1.0 - batch["dones"]\n',
                                '    not_done = jnp.ones_like(batch["dones"])\n')),
        ("no_values_in_returns", _fixed("debug-gae", "    returns = advantages + values\n",
                                        "    returns = advantages\n")),
    ],
    "debug-sac": [
        ("target_flipped", _fixed("debug-sac", "    target = sac.target_entropy(config, box)\n",
                                  "    target = -sac.target_entropy(config, box)\n")),
        ("alpha_frozen", _fixed("debug-sac",
                                "        log_alpha = optax.apply_updates(state.log_alpha, updates)\n",
                                "        log_alpha = state.log_alpha\n")),
    ],
}
for _name in DEBUG_WRONG:
    DEBUG_WRONG[_name].insert(0, ("planted", __import__("tutor.labs.catalog", fromlist=["lab"])
                                  .lab(_name).template()))
