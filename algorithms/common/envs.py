"""Building envs for training and checking that an algorithm can train on one.

The check runs before a run starts, so a bad ``--env`` is one line on the command line rather
than a traceback in a training process. It needs gymnasium, never jax.
"""

from __future__ import annotations

from typing import Any

import numpy as np


class EnvError(ValueError):
    """The env cannot be made, or has spaces the algorithm cannot handle; ``rule`` says why."""

    def __init__(self, rule: str) -> None:
        self.rule = rule
        super().__init__(rule)


def make_env(env_id: str, **kwargs: Any):
    """``gymnasium.make(env_id)`` with the mini_envs registered."""
    import gymnasium as gym

    import mini_envs

    mini_envs.register()  # the mini_envs/* ids

    return gym.make(env_id, **kwargs)



#: Set to "sync" to step every env through SyncVectorEnv (the reference, for comparisons).
VECTOR_ENV_VARIABLE = "RL_TUTOR_VECTOR_ENV"


def make_vector_env(env_id: str, num_envs: int, **kwargs: Any):
    """A vector env whose finished sub-envs reset in the same step (final obs in info): the env's
    batched one if it has one (``mini_envs.VECTOR_ENTRY_POINTS``), else SyncVectorEnv over
    ``gymnasium.make(env_id)``. The batched one gets the registration's step limit."""
    import importlib
    import os

    import gymnasium as gym

    import mini_envs

    mini_envs.register()
    batched = mini_envs.VECTOR_ENTRY_POINTS.get(env_id)
    if batched and os.environ.get(VECTOR_ENV_VARIABLE, "") != "sync" and not kwargs.get("render_mode"):
        module, name = batched.split(":")
        from mini_envs.catalog import ENVS

        return getattr(importlib.import_module(module), name)(
            num_envs, max_episode_steps=ENVS[env_id].max_episode_steps, **kwargs)
    return gym.vector.SyncVectorEnv(
        [lambda: gym.make(env_id, **kwargs) for _ in range(num_envs)],
        autoreset_mode=gym.vector.AutoresetMode.SAME_STEP,
    )


def check_spaces(family: str, observation_space, action_space) -> None:
    """Raise EnvError unless the spaces suit the family ("on-policy" or "off-policy").

    On-policy: a Box observation and a Discrete or 1-D Box action (a categorical or Gaussian
    policy). Off-policy: a Box observation and a bounded Box action (actions are squashed into it).
    """
    import gymnasium as gym

    if not isinstance(observation_space, gym.spaces.Box):
        raise EnvError(f"its observation space {observation_space} is not a Box; only Box "
                       "observations are supported")
    if family == "on-policy":
        if isinstance(action_space, gym.spaces.Discrete):
            return
        if isinstance(action_space, gym.spaces.Box) and len(action_space.shape) == 1:
            return
        raise EnvError(f"its action space {action_space} is neither Discrete nor a 1-D Box")
    if not isinstance(action_space, gym.spaces.Box):
        raise EnvError(f"its action space {action_space} is not a continuous Box; DDPG, TD3 and "
                       "SAC need continuous actions (reinforce, npg, trpo and ppo take discrete)")
    if not (np.all(np.isfinite(action_space.low)) and np.all(np.isfinite(action_space.high))):
        raise EnvError(f"its action space {action_space} is unbounded; actions are squashed into "
                       "the Box's bounds")


def check_env(algo: str, env_id: str) -> None:
    """Raise EnvError if ``env_id`` is unknown, cannot be made here, or does not suit ``algo``."""
    import gymnasium as gym

    import mini_envs
    from algorithms.interface import family_of
    from mini_envs.catalog import closest

    mini_envs.register()

    try:
        gym.spec(env_id)
    except gym.error.Error as exc:
        # our nearest spelling first: Gymnasium's own hint names envs this machine lacks (MuJoCo's)
        near = closest(env_id)
        hint = f"did you mean {near}?" if near else f"Gymnasium says: {exc}"
        raise EnvError(f"unknown environment {env_id!r}; {hint} (`tutor envs` lists ours)") from None
    try:
        env = gym.make(env_id)
    except (gym.error.Error, ImportError) as exc:  # e.g. Box2D not installed: DependencyNotInstalled
        raise EnvError(f"{env_id} cannot be made here: {exc}") from None
    try:
        check_spaces(family_of(algo), env.observation_space, env.action_space)
    except EnvError as exc:
        raise EnvError(f"{algo} cannot train on {env_id}: {exc.rule}") from None
    finally:
        env.close()
