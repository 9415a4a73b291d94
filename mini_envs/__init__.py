"""Small pymunk physics envs (cart-pole, continuous cart-pole, two-link reacher) for Gymnasium.

`import mini_envs` registers them, so ``gymnasium.make("mini_envs/CartPole-v0")`` works; the
registration carries the step limit (`max_episode_steps`, applied once by `gymnasium.make`'s
`TimeLimit`) and the reward threshold.
"""

from __future__ import annotations

import gymnasium

ENV_IDS = ("mini_envs/CartPole-v0", "mini_envs/CartPoleContinuous-v0", "mini_envs/Reacher-v0")

_REGISTRATIONS = (
    dict(id=ENV_IDS[0], entry_point="mini_envs.cartpole:CartPoleEnv", max_episode_steps=500, reward_threshold=475.0),
    dict(
        id=ENV_IDS[1],
        entry_point="mini_envs.cartpole:CartPoleContinuousEnv",
        max_episode_steps=500,
        reward_threshold=475.0,
    ),
    dict(id=ENV_IDS[2], entry_point="mini_envs.reacher:ReacherEnv", max_episode_steps=50),
)

for _kwargs in _REGISTRATIONS:
    # a second import (importlib.reload, a fresh spawn that imported us already) must not warn
    if _kwargs["id"] not in gymnasium.registry:
        gymnasium.register(**_kwargs)

__all__ = ["ENV_IDS"]
