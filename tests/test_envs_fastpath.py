"""The envs' fast physics path (`mini_envs/_fast_step.py`) against the public pymunk code it stands in for."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pymunk
import pytest
from gymnasium.utils.env_checker import check_env

import mini_envs
from mini_envs._fast_step import ENV_VARIABLE
from mini_envs.cartpole import SUBSTEPS, CartPoleContinuousEnv, CartPoleEnv
from mini_envs.reacher import ReacherEnv

ENV_CLASSES = {
    "cartpole": (CartPoleEnv, {}),
    "cartpole-continuous": (CartPoleContinuousEnv, {}),
    "reacher": (ReacherEnv, {}),
    "reacher-frictionless": (ReacherEnv, {"joint_damping": 0.0}),
}


def _random_action(env: gym.Env, rng: np.random.Generator):
    """An action as an agent passes it, continuous ones up to 1.5 so clipping is exercised too."""
    if isinstance(env.action_space, gym.spaces.Discrete):
        return int(rng.integers(2))
    return rng.uniform(-1.5, 1.5, size=env.action_space.shape).astype(np.float32)


def _random_options(env: gym.Env, rng: np.random.Generator) -> dict | None:
    """None (the seeded draw) half of the time, else a start state from wider than the draw."""
    if rng.uniform() < 0.5:
        return None
    if isinstance(env, ReacherEnv):
        radius, phi = 0.2 * np.sqrt(rng.uniform()), rng.uniform(0, 2 * np.pi)
        return {
            "qpos": rng.uniform(-np.pi, np.pi, 2),
            "qvel": rng.uniform(-5.0, 5.0, 2),
            "target": (radius * np.cos(phi), radius * np.sin(phi)),
        }
    return {"state": rng.uniform([-2.0, -1.0, -0.2, -1.0], [2.0, 1.0, 0.2, 1.0])}


def _bits(values) -> bytes:
    return np.asarray(values, dtype=np.float64).tobytes()


def _record(env: gym.Env, seed: int, episodes: int) -> list:
    """Everything a user and a test can see, step by step, over episodes of random length and start."""
    rng = np.random.default_rng(seed)
    state = env.physical_state if hasattr(env, "physical_state") else env.joint_state
    seen = []
    for episode in range(episodes):
        obs, info = env.reset(seed=seed + episode if episode % 3 == 0 else None, options=_random_options(env, rng))
        seen.append((obs.tobytes(), info, _bits(state())))
        for _ in range(int(rng.integers(1, 60))):
            obs, reward, terminated, truncated, info = env.step(_random_action(env, rng))
            seen.append((obs.tobytes(), _bits(reward), terminated, truncated, info, _bits(state())))
            if terminated:
                break
    return seen


@pytest.mark.parametrize("name", ENV_CLASSES)
def test_fast_and_public_paths_give_bitwise_the_same_trajectories(name):
    env_class, kwargs = ENV_CLASSES[name]
    fast, public = env_class(**kwargs, public_physics=False), env_class(**kwargs, public_physics=True)
    assert fast.fast_physics and not public.fast_physics
    trajectory = _record(fast, seed=7, episodes=40)
    assert len(trajectory) > 500
    assert trajectory == _record(public, seed=7, episodes=40)


@pytest.mark.parametrize("env_id", mini_envs.ENV_IDS)
def test_public_path_passes_the_env_checker_without_a_warning(env_id):
    env = gym.make(env_id, public_physics=True)
    assert not env.unwrapped.fast_physics
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


@pytest.mark.parametrize("env_class", [CartPoleEnv, ReacherEnv])
def test_public_path_steps_through_space_step_and_the_fast_path_does_not(env_class, monkeypatch):
    calls = []
    public_step = pymunk.Space.step
    monkeypatch.setattr(pymunk.Space, "step", lambda space, dt: (calls.append(dt), public_step(space, dt))[1])
    action = 1 if env_class is CartPoleEnv else np.zeros(2, dtype=np.float32)
    for public_physics, engine_steps in ((True, SUBSTEPS), (False, 0)):
        env = env_class(public_physics=public_physics)
        env.reset(seed=0)
        calls.clear()
        env.step(action)
        assert len(calls) == engine_steps


def test_the_environment_variable_picks_the_public_path_and_an_argument_overrides_it(monkeypatch):
    monkeypatch.delenv(ENV_VARIABLE, raising=False)
    assert gym.make("mini_envs/CartPole-v0").unwrapped.fast_physics  # the default
    monkeypatch.setenv(ENV_VARIABLE, "1")
    for env_id in mini_envs.ENV_IDS:
        assert not gym.make(env_id).unwrapped.fast_physics
    assert gym.make("mini_envs/Reacher-v0", public_physics=False).unwrapped.fast_physics
    monkeypatch.setenv(ENV_VARIABLE, "0")
    assert ReacherEnv().fast_physics
