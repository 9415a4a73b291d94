"""The gae lab's env: the cart-pole cut at 100 steps, registered with the others, not listed on
the Train form, and where a policy that balances ends every episode by the time limit (so a cut
and a termination are told apart in the targets)."""

import numpy as np

import mini_envs
from algorithms.common.envs import check_env, make_env
from mini_envs.catalog import CARTPOLE, CARTPOLE_SHORT, ENVS, OURS, REGISTERED, goal_of
from tutor.labs.catalog import lab
from tutor.labs.training import env_of


def test_the_short_cart_pole_is_registered_but_not_listed():
    assert CARTPOLE_SHORT in REGISTERED and CARTPOLE_SHORT not in OURS
    assert CARTPOLE_SHORT not in mini_envs.ENV_IDS
    assert ENVS[CARTPOLE_SHORT].max_episode_steps == 100 and goal_of(CARTPOLE_SHORT).value == 95.0
    check_env("ppo", CARTPOLE_SHORT)
    assert env_of(lab("gae")) == CARTPOLE_SHORT


def test_a_balanced_pole_is_cut_at_100_steps_and_the_physics_is_the_cart_poles():
    short, full = make_env(CARTPOLE_SHORT), make_env(CARTPOLE)
    obs_s, _ = short.reset(seed=3)
    obs_f, _ = full.reset(seed=3)
    assert np.array_equal(obs_s, obs_f)
    for t in range(1, 101):  # noqa: B007 (t is the step the loop ended on)
        # push toward the side the pole leans: it stays up, so only the time limit ends it
        action = int(obs_s[2] + 0.5 * obs_s[3] > 0)
        obs_s, _, terminated, truncated, _ = short.step(action)
        obs_f, *_ = full.step(action)
        assert np.array_equal(obs_s, obs_f)
        if terminated or truncated:
            break
    assert (t, terminated, truncated) == (100, False, True)
