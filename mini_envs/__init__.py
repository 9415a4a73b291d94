"""Small pymunk physics envs (cart-pole, continuous cart-pole, two-link reacher) for Gymnasium.

`import mini_envs` registers them, so ``gymnasium.make("mini_envs/CartPole-v0")`` works; the
registration carries the step limit (`max_episode_steps`, applied once by `gymnasium.make`'s
`TimeLimit`) and the reward threshold, both from `mini_envs.catalog`, the one list of our envs
and their goals.
"""

from __future__ import annotations

import gymnasium

from mini_envs.catalog import CARTPOLE, CARTPOLE_CONTINUOUS, ENVS, OURS, REACHER

ENV_IDS = OURS

_ENTRY_POINTS = {
    CARTPOLE: "mini_envs.cartpole:CartPoleEnv",
    CARTPOLE_CONTINUOUS: "mini_envs.cartpole:CartPoleContinuousEnv",
    REACHER: "mini_envs.reacher:ReacherEnv",
}

_REGISTRATIONS = tuple(
    dict(id=env_id, entry_point=_ENTRY_POINTS[env_id],
         max_episode_steps=ENVS[env_id].max_episode_steps,
         reward_threshold=ENVS[env_id].reward_threshold)
    for env_id in OURS
)

for _kwargs in _REGISTRATIONS:
    # a second import (importlib.reload, a fresh spawn that imported us already) must not warn
    if _kwargs["id"] not in gymnasium.registry:
        gymnasium.register(**_kwargs)

__all__ = ["ENV_IDS"]
