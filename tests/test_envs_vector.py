"""The batched envs (`mini_envs/reacher_vector.py`, `mini_envs/cartpole_vector.py`) against what they
stand in for: SyncVectorEnv over `gymnasium.make(env_id)`, step for step and bit for bit."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import mini_envs
from algorithms.common.envs import VECTOR_ENV_VARIABLE, make_vector_env
from mini_envs.cartpole_vector import CartPoleContinuousVectorEnv, CartPoleVectorEnv
from mini_envs.catalog import CARTPOLE, CARTPOLE_CONTINUOUS, CARTPOLE_SHORT, ENVS, REACHER
from mini_envs.reacher_vector import ReacherVectorEnv


def reference(num_envs: int, env_id: str = REACHER, **kwargs) -> gym.vector.SyncVectorEnv:
    mini_envs.register()
    return gym.vector.SyncVectorEnv([lambda: gym.make(env_id, **kwargs) for _ in range(num_envs)],
                                    autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)


def assert_same(a, b, where: str = "") -> None:
    """Equal in type, dtype, shape and every bit, through dicts and object arrays."""
    if isinstance(a, tuple):
        assert isinstance(b, tuple) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{where}[{i}]")
    elif isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), (where, set(a) ^ set(b))
        for key in a:
            assert_same(a[key], b[key], f"{where}/{key}")
    elif isinstance(a, np.ndarray) and a.dtype == object:
        assert isinstance(b, np.ndarray) and b.dtype == object and a.shape == b.shape, where
        for x, y in zip(a, b, strict=True):
            assert (x is None) == (y is None), where
            if x is not None:
                assert_same(x, y, where)
    else:
        a, b = np.asarray(a), np.asarray(b)
        assert (a.dtype, a.shape) == (b.dtype, b.shape), (where, a.dtype, b.dtype, a.shape, b.shape)
        assert a.tobytes() == b.tobytes(), (where, a, b)


@pytest.mark.parametrize("public_physics", [False, True])
def test_batched_reacher_is_sync_vector_env_bit_for_bit_across_episodes(public_physics):
    n = 5
    ours, theirs = ReacherVectorEnv(n, public_physics=public_physics), reference(n, public_physics=public_physics)
    assert ours.observation_space == theirs.observation_space
    assert ours.action_space == theirs.action_space
    assert_same(ours.reset(seed=11), theirs.reset(seed=11), "reset")
    rng = np.random.default_rng(0)
    truncations = 0
    for t in range(130):  # two autoresets and part of a third episode
        actions = rng.uniform(-1.6, 1.6, size=(n, 2)).astype(np.float32)  # clipping exercised
        actions[t % n] = [np.inf, -np.inf] if t % 7 == 0 else actions[t % n]
        got, want = ours.step(actions), theirs.step(actions)
        for name, a, b in zip(("obs", "reward", "terminated", "truncated", "info"), got, want, strict=True):
            assert_same(a, b, f"step {t} {name}")
        truncations += int(got[3].sum())
    assert truncations == 2 * n
    # seeds as a list, and start states given as options, as SyncVectorEnv passes them on
    options = {"qpos": [0.3, -0.2], "qvel": [0.1, 0.0], "target": [0.05, 0.1]}
    assert_same(ours.reset(seed=[3, 1, 4, 1, 5], options=options),
                theirs.reset(seed=[3, 1, 4, 1, 5], options=options), "reset with options")
    actions = np.full((n, 2), 0.5, np.float32)
    assert_same(ours.step(actions), theirs.step(actions), "step after reset with options")


def test_batched_reacher_checks_its_actions_and_its_order():
    envs = ReacherVectorEnv(2)
    with pytest.raises(gym.error.ResetNeeded):
        envs.step(np.zeros((2, 2), np.float32))
    envs.reset(seed=0)
    with pytest.raises(ValueError, match="NaN"):
        envs.step(np.array([[0.0, np.nan], [0.0, 0.0]], np.float32))
    with pytest.raises(NotImplementedError, match="reset_mask"):
        envs.reset(options={"reset_mask": np.array([True, False])})


CARTPOLES = [(CARTPOLE, CartPoleVectorEnv), (CARTPOLE_CONTINUOUS, CartPoleContinuousVectorEnv),
             (CARTPOLE_SHORT, CartPoleVectorEnv)]


@pytest.mark.parametrize("env_id, batched", CARTPOLES)
def test_batched_cartpole_is_sync_vector_env_bit_for_bit_across_episodes(env_id, batched):
    # a pushing policy that balances, noisier in sub-env 0, so episodes end by falling and, on the
    # short cart-pole, by the time limit
    n, limit = 4, ENVS[env_id].max_episode_steps
    ours, theirs = make_vector_env(env_id, n), reference(n, env_id)
    assert isinstance(ours, batched)
    assert (ours.observation_space, ours.action_space) == (theirs.observation_space, theirs.action_space)
    obs = ours.reset(seed=5)[0]
    assert_same((obs, {}), theirs.reset(seed=5), "reset")
    rng = np.random.default_rng(1)
    ends = {"terminated": 0, "truncated": 0}
    for t in range(min(3 * limit, 700)):
        lean = obs[:, 2] + 0.5 * obs[:, 3]  # push toward the lean, with some noise
        push = (lean + rng.normal(0.0, [1.0, 0.05, 0.05, 0.05]) > 0)
        if batched is CartPoleContinuousVectorEnv:
            actions = np.where(push, 1.0, -1.0)[:, None] * rng.uniform(0.2, 1.6, (n, 1))
            actions = actions.astype(np.float32 if t % 2 else np.float64)  # both dtypes
            actions[t % n] = np.inf if t % 11 == 0 else actions[t % n]  # clipped to full force
        else:
            actions = push.astype(np.int64)
        got, want = ours.step(actions), theirs.step(actions)
        for name, a, b in zip(("obs", "reward", "terminated", "truncated", "info"), got, want, strict=True):
            assert_same(a, b, f"step {t} {name}")
        obs = got[0]
        ends["terminated"] += int(got[2].sum())
        ends["truncated"] += int(got[3].sum())
    assert ends["terminated"] > 0
    if limit <= 100:
        assert ends["truncated"] > 0
    # seeds as a list and a start state given as options, as SyncVectorEnv passes them on
    options = {"state": [0.1, 0.0, 0.05, -0.1]}
    assert_same(ours.reset(seed=[3, 1, 4, 1], options=options),
                theirs.reset(seed=[3, 1, 4, 1], options=options), "reset with options")


def test_batched_cartpoles_check_their_actions_and_their_order():
    envs, continuous = CartPoleVectorEnv(2), CartPoleContinuousVectorEnv(2)
    for env, actions in ((envs, np.zeros(2, np.int64)), (continuous, np.zeros((2, 1), np.float32))):
        with pytest.raises(gym.error.ResetNeeded):
            env.step(actions)
        env.reset(seed=0)
        with pytest.raises(NotImplementedError, match="reset_mask"):
            env.reset(options={"reset_mask": np.array([True, False])})
    for bad in (np.array([0, 2]), np.array([0.0, 1.0]), np.array([0, 1, 1]), np.array([-1, 0])):
        with pytest.raises(gym.error.InvalidAction, match="Discrete"):
            envs.step(bad)
    with pytest.raises(ValueError, match="NaN"):
        continuous.step(np.array([[0.0], [np.nan]], np.float32))
    with pytest.raises(ValueError, match="3 numbers for 2 envs"):
        continuous.step(np.zeros(3))


def test_make_vector_env_batches_our_envs_and_the_variable_turns_it_off(monkeypatch):
    monkeypatch.delenv(VECTOR_ENV_VARIABLE, raising=False)
    assert isinstance(make_vector_env(REACHER, 3), ReacherVectorEnv)
    assert isinstance(make_vector_env(CARTPOLE, 3), CartPoleVectorEnv)
    assert make_vector_env(CARTPOLE_SHORT, 3).max_episode_steps == ENVS[CARTPOLE_SHORT].max_episode_steps
    assert isinstance(make_vector_env("CartPole-v1", 3), gym.vector.SyncVectorEnv)  # Gymnasium's own
    monkeypatch.setenv(VECTOR_ENV_VARIABLE, "sync")
    assert isinstance(make_vector_env(REACHER, 3), gym.vector.SyncVectorEnv)
    assert isinstance(make_vector_env(CARTPOLE, 3), gym.vector.SyncVectorEnv)
