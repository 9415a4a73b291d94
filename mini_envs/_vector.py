"""What the batched vector envs (`cartpole_vector`, `reacher_vector`) share with SyncVectorEnv's
reset: the seed each sub-env gets, and the one reset option they do not take."""

from __future__ import annotations

from typing import Any


def sub_env_seeds(seed: int | list[int | None] | None, num_envs: int,
                  options: dict[str, Any] | None, name: str) -> list[int | None]:
    """Sub-env i's seed: ``seed + i`` for an int, the list's i-th for a list, None for None (as
    SyncVectorEnv seeds them); ``options["reset_mask"]`` is refused (``name`` resets all at once)."""
    if options is not None and "reset_mask" in options:
        raise NotImplementedError(f"{name} resets all its envs at once (no reset_mask)")
    if seed is None:
        return [None] * num_envs
    if isinstance(seed, int):
        return [seed + i for i in range(num_envs)]
    seeds = list(seed)
    if len(seeds) != num_envs:
        raise ValueError(f"{len(seeds)} seeds for {num_envs} envs")
    return seeds
