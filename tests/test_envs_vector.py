"""The batched reacher (`mini_envs/reacher_vector.py`) against what it stands in for: SyncVectorEnv
over `gymnasium.make("mini_envs/Reacher-v0")`, step for step and bit for bit."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import mini_envs
from algorithms.common.envs import VECTOR_ENV_VARIABLE, make_vector_env
from mini_envs.catalog import CARTPOLE, REACHER
from mini_envs.reacher_vector import ReacherVectorEnv


def reference(num_envs: int, **kwargs) -> gym.vector.SyncVectorEnv:
    mini_envs.register()
    return gym.vector.SyncVectorEnv([lambda: gym.make(REACHER, **kwargs) for _ in range(num_envs)],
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


def test_make_vector_env_batches_the_reacher_only_and_the_variable_turns_it_off(monkeypatch):
    monkeypatch.delenv(VECTOR_ENV_VARIABLE, raising=False)
    assert isinstance(make_vector_env(REACHER, 3), ReacherVectorEnv)
    assert isinstance(make_vector_env(CARTPOLE, 3), gym.vector.SyncVectorEnv)
    monkeypatch.setenv(VECTOR_ENV_VARIABLE, "sync")
    assert isinstance(make_vector_env(REACHER, 3), gym.vector.SyncVectorEnv)
