"""Playing a policy in envs, episode by episode: the one loop behind the deterministic evaluation,
the live env view of a training run, the replay of a finished run, `tutor eval --render` and
`tutor envs show`.

``play`` runs one episode in each of several envs side by side with a batched policy (the
evaluation's ten seeded episodes); ``play_episode`` is the same loop for one env and a policy of
one observation (the views, which draw ``env.render()`` after each step). Numpy and Gymnasium's
env API only: no jax, so the CLI and the UI can use it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Step:
    """One step of one env's episode."""

    env: int  # which of the envs (0 when there is one)
    t: int  # steps into the episode, this one included
    action: Any
    reward: float
    episode_return: float  # the undiscounted return so far, this step's reward included
    terminated: bool  # the episode reached a terminal state
    truncated: bool  # the time limit cut it
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def done(self) -> bool:
        return self.terminated or self.truncated


def play(envs: Sequence[Any], act: Callable[[np.ndarray], Any],
         seeds: Sequence[int | None]) -> Iterator[list[Step]]:
    """One episode in each env of ``envs``, side by side; env i is reset with ``seeds[i]``.

    ``act`` maps the observations of every env, stacked ``[n, obs_dim]`` in float32, to their
    actions (an env whose episode ended keeps its last observation in the batch, so the policy
    always sees the same shape, and its action is dropped). After each step, yields the Steps of
    the envs that were still playing; the generator ends when every episode has."""
    obs = np.stack([np.asarray(env.reset(seed=seed)[0], np.float32).reshape(-1)
                    for env, seed in zip(envs, seeds, strict=True)])
    returns = [0.0] * len(envs)
    playing = list(range(len(envs)))
    t = 0
    while playing:
        actions = act(obs)
        t += 1
        steps = []
        for i in playing:
            next_obs, reward, terminated, truncated, info = envs[i].step(actions[i])
            obs[i] = np.asarray(next_obs, np.float32).reshape(-1)
            returns[i] += float(reward)
            steps.append(Step(i, t, actions[i], float(reward), returns[i], bool(terminated),
                              bool(truncated), dict(info)))
        playing = [s.env for s in steps if not s.done]
        yield steps


def play_episode(env: Any, policy: Callable[[np.ndarray], Any], seed: int | None) -> Iterator[Step]:
    """One episode of ``env`` reset with ``seed``, ``policy`` mapping one observation (float32,
    flat) to one action: ``play`` for a single env."""
    for (step,) in play([env], lambda obs: [policy(obs[0])], [seed]):
        yield step
