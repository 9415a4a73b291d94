"""Settings that differ from an algorithm's defaults on one env: what the benches found it needs
there (``bench/train_onpolicy.py``, ``bench/train_offpolicy.py``; figures in bench/RESULTS.md).

A Config's defaults are tuned for its family's usual env (the cart-pole); a learner who picks
another env gets these on top, from the CLI (``tutor train ppo --env mini_envs/Reacher-v0``), the
Train form and the experiments alike (``parse_config(..., env_id=...)``). Each setting is a
``--set`` text, so it is checked by the Config's own rules, and a learner's ``--set`` wins over it.

Standard library only.
"""

from __future__ import annotations

#: (algorithm, env id) -> knob -> value, as ``--set`` would write it.
TUNED: dict[tuple[str, str], dict[str, str]] = {}


def tuned_settings(algo: str, env_id: str | None) -> list[str]:
    """The ``key=value`` settings tuned for ``algo`` on ``env_id`` ([] if none are)."""
    if not env_id:
        return []
    return [f"{key}={value}" for key, value in TUNED.get((algo, env_id), {}).items()]
