"""Cases of the `debug-sac` lab: which way one update moves α for a policy much less random than
its target and for one more random; that the critics' step is the library's; then a short
training run.

The learner's ``update_one`` and the library's ``algorithms.sac.update_one`` run on the same
state and minibatch in the sandbox (the continuous cart-pole's sizes, a minibatch drawn from a
seeded generator, the actor's log σ set by its last layer's bias). Which way α must move is
chapter 7's rule, the sac-alpha calculator's ``direction``; how far it moves is the library's
Adam step. When the learner's differs, the library's update with each typical slip built in is
worked too, to name it.
"""

from __future__ import annotations

import dataclasses
import math

from tutor.labs.checks import scenario

TRAIN_STEPS, TRAIN_SEED, GOAL = 12000, 1, 475.0
HERE = "tutor.labs.checks.debug_sac"
BATCH = 64


def _inputs(log_std: float):
    """(config, box, state, batch): SAC's initial state with every log σ near ``log_std``, and
    a minibatch of the continuous cart-pole's shapes."""
    from tutor.labs.checks.harness import _jax

    _jax()
    import jax.numpy as jnp
    import numpy as np

    from algorithms import sac
    from algorithms.common.envs import make_env
    from algorithms.common.offpolicy import ActionBox
    from algorithms.config import parse_config
    from mini_envs.catalog import CARTPOLE_CONTINUOUS

    config = parse_config("sac", [], seed=0)
    env = make_env(CARTPOLE_CONTINUOUS)
    box = ActionBox.of(env.action_space)
    obs_dim = int(np.prod(env.observation_space.shape))
    env.close()
    state = sac.init_state(config, np.random.default_rng(0), obs_dim, box)
    # log σ = LOG_STD_MIN + ½(MAX − MIN)(tanh(raw) + 1): the raw output that gives log_std
    span = sac.LOG_STD_MAX - sac.LOG_STD_MIN
    raw = math.atanh(2 * (log_std - sac.LOG_STD_MIN) / span - 1)
    last = dict(state.actor[-1])
    last["b"] = last["b"].at[box.dim:].set(raw)
    state = state._replace(actor=[*state.actor[:-1], last])
    g = np.random.default_rng(7)
    batch = {"obs": g.normal(size=(BATCH, obs_dim)), "next_obs": g.normal(size=(BATCH, obs_dim)),
             "action": g.uniform(-1, 1, size=(BATCH, box.dim)), "reward": np.ones(BATCH),
             "done": (g.random(BATCH) < 0.05).astype(float)}
    batch = {k: jnp.asarray(v, jnp.float32) for k, v in batch.items()}
    return config, box, state, batch


def _alpha_after(update_one, config, box, state, batch) -> tuple[float, float]:
    new, metrics = update_one(state, batch, config, box)
    return (float(math.exp(float(new.log_alpha) - float(state.log_alpha))),
            float(metrics["entropy"]))


def alpha_moves(learner, log_std: float) -> dict:
    """α after one update over α before, and the entropy estimate the update saw."""
    from algorithms import sac
    from calculators.temperature import alpha_step
    from tutor.labs.checks.harness import replaced

    config, box, state, batch = _inputs(log_std)
    yours = _alpha_after(learner.update_one, config, box, state, batch)
    library = _alpha_after(sac.update_one, config, box, state, batch)
    target = sac.target_entropy(config, box)
    # chapter 7's rule says which way α goes for this entropy: the calculator's direction
    rule = alpha_step(math.exp(float(state.log_alpha)), -library[1], target=target)
    way = rule.value("direction")
    note = (f"the policy's entropy estimate H = {library[1]:.3g} against the target "
            f"H̄ = {target:g}: α {way}")
    out = {"value": [yours[0]], "expected": [library[0]], "note": note}
    # the slips run op by op and cost a second: worked whether or not the learner's differs,
    # so a case that passes can rule one out
    loss = sac.alpha_loss
    slips = {
        "planted": {("algorithms.sac", "alpha_loss"): lambda la, lp, te: -loss(la, lp, te)},
        "target_flipped": {("algorithms.sac", "target_entropy"):
                           lambda c, b: float(b.dim)},
    }
    out["mistakes"] = {}
    for key, functions in slips.items():
        with replaced(functions, clear=False):
            out["mistakes"][key] = [_alpha_after(sac.update_one, config, box, state,
                                                 batch)[0]]
    frozen = dataclasses.replace(config, autotune_alpha=False)
    out["mistakes"]["alpha_frozen"] = [_alpha_after(sac.update_one, frozen, box, state,
                                                    batch)[0]]
    return out


def critics_step(learner) -> dict:
    """The critics' loss and mean Q of one update: the part of the step that is right."""
    from algorithms import sac

    config, box, state, batch = _inputs(-1.5)
    _, yours = learner.update_one(state, batch, config, box)
    _, library = sac.update_one(state, batch, config, box)
    return {"value": [float(yours["critic_loss"]), float(yours["q_mean"])],
            "expected": [float(library["critic_loss"]), float(library["q_mean"])]}


def trains(learner, steps: int = TRAIN_STEPS, seed: int = TRAIN_SEED) -> dict:
    """A short SAC run with the learner's update: the final policy's return."""
    from mini_envs.catalog import CARTPOLE_CONTINUOUS
    from tutor.labs.checks.harness import train_return

    value, line = train_return("sac", CARTPOLE_CONTINUOUS, steps, seed,
                               {("algorithms.sac", "update_one"): learner.update_one})
    return {"value": [value], "note": line}


RATIO = ("α after one update ÷ α before",)


def cases():
    return [
        scenario("update_one", "a policy much less random than its target (log σ = −4): "
                 "α must rise", f"{HERE}:alpha_moves", {"log_std": -4.0}, outputs=RATIO,
                 hint="planted", tolerance=(1e-5, 1e-7), limit=90.0),
        scenario("update_one", "a policy more random than its target (log σ = 1): α must fall",
                 f"{HERE}:alpha_moves", {"log_std": 1.0}, outputs=RATIO, hint="planted",
                 tolerance=(1e-5, 1e-7), limit=90.0),
        scenario("update_one", "the critics' step: their loss and mean Q",
                 f"{HERE}:critics_step", outputs=("critic loss", "mean Q"),
                 tolerance=(1e-5, 1e-6), limit=90.0),
        scenario("update_one", f"training: SAC on the continuous cart-pole, {TRAIN_STEPS:,} "
                 f"steps, seed {TRAIN_SEED}, then the final policy over 10 episodes",
                 f"{HERE}:trains", {"steps": TRAIN_STEPS, "seed": TRAIN_SEED}, expected=(GOAL,),
                 at_least=True, stage=2, limit=300.0, outputs=("final return",), hint="planted"),
    ]
