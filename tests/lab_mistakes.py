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
