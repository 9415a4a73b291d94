"""Small pymunk physics envs (cart-pole, continuous cart-pole, two-link reacher) for Gymnasium.

``mini_envs.register()`` registers them, so ``gymnasium.make("mini_envs/CartPole-v0")`` works
(``algorithms.common.envs.make_env`` calls it); ``import mini_envs`` does too when Gymnasium is
loaded already. The registration carries the step limit (`max_episode_steps`, applied once by
`gymnasium.make`'s `TimeLimit`) and the reward threshold, both from `mini_envs.catalog`, the one
list of our envs and their goals, which reads without Gymnasium (the tutor's UI reads it).
"""

from __future__ import annotations

import sys

from mini_envs.catalog import (
    CARTPOLE,
    CARTPOLE_CONTINUOUS,
    CARTPOLE_SHORT,
    ENVS,
    OURS,
    REACHER,
    REGISTERED,
)

ENV_IDS = OURS

_ENTRY_POINTS = {
    CARTPOLE: "mini_envs.cartpole:CartPoleEnv",
    CARTPOLE_CONTINUOUS: "mini_envs.cartpole:CartPoleContinuousEnv",
    REACHER: "mini_envs.reacher:ReacherEnv",
    CARTPOLE_SHORT: "mini_envs.cartpole:CartPoleEnv",
}

#: Envs with a batched vector env of their own (many copies stepped in one object, bit for bit the
#: SyncVectorEnv of the single env without its per-copy Python): module:class, imported when used.
VECTOR_ENTRY_POINTS = {
    CARTPOLE: "mini_envs.cartpole_vector:CartPoleVectorEnv",
    CARTPOLE_CONTINUOUS: "mini_envs.cartpole_vector:CartPoleContinuousVectorEnv",
    REACHER: "mini_envs.reacher_vector:ReacherVectorEnv",
    CARTPOLE_SHORT: "mini_envs.cartpole_vector:CartPoleVectorEnv",
}

_REGISTRATIONS = tuple(
    dict(id=env_id, entry_point=_ENTRY_POINTS[env_id],
         max_episode_steps=ENVS[env_id].max_episode_steps,
         reward_threshold=ENVS[env_id].reward_threshold)
    for env_id in REGISTERED
)


def register() -> None:
    """Register our envs with Gymnasium (once: a second call changes nothing and never warns)."""
    import gymnasium

    for kwargs in _REGISTRATIONS:
        if kwargs["id"] not in gymnasium.registry:
            gymnasium.register(**kwargs)


if "gymnasium" in sys.modules:
    register()

__all__ = ["ENV_IDS", "VECTOR_ENTRY_POINTS", "register"]
