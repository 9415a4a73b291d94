"""The one interface every algorithm offers to the trainer, the headless CLI and the TUI.

Each algorithm module (``algorithms.ppo``, ``algorithms.sac``, ...) defines:

* ``Config``: a frozen dataclass imported from ``algorithms.config.<name>`` (no jax there, so the
  CLI and the UI read it too). Every field documents itself: what the knob does, its symbol in
  the chapters, the chapter that explains it and the values it may take.
* ``train(config: Config, env_id: str) -> Iterator[Event]``: a generator. It runs until
  ``config.total_steps`` env steps are spent and yields the events below as it goes. Closing the
  generator stops it after the current update. A caller that wants the parameters of a stopped
  run throws ``StopTraining`` into the generator at a yield; the loop then yields
  ``Finished(reason="stopped")`` with the current parameters. The last event is a ``Finished``.
* ``make_policy(params, env_id, config) -> Callable[[np.ndarray], np.ndarray]``: a deterministic
  action function for evaluation (mean action / argmax), from the ``params`` a ``Finished`` carried.
* ``probe(before, after, batch, config, spec)`` and ``PROBE_TABLE``: the per-sample numbers of one
  update that its chapter's table names, and the name of that table (``tutor.render.inspect``);
  the shared loops call ``probe`` only on the updates that keep one (``common.loop``).

Which spaces an algorithm can train on follows from its family (``family_of``), checked by
``common.envs.check_env`` before a run starts.

The events are plain frozen dataclasses holding Python floats and ints (never jax arrays), so
they pickle across a process boundary and serialise to one JSON line each.
"""

from __future__ import annotations

import dataclasses
import importlib
from dataclasses import dataclass, field
from typing import Any

#: Algorithm name -> module path. Modules are imported lazily: importing this file stays cheap.
ALGORITHMS: dict[str, str] = {
    "reinforce": "algorithms.reinforce",
    "npg": "algorithms.npg",
    "trpo": "algorithms.trpo",
    "ppo": "algorithms.ppo",
    "ddpg": "algorithms.ddpg",
    "td3": "algorithms.td3",
    "sac": "algorithms.sac",
}

#: The shared loops attach a parameter snapshot to an UpdateEvent at most this often (seconds).
SNAPSHOT_SECONDS = 1.0

#: Which family an algorithm belongs to (chapter 8's map): on-policy or off-policy.
ON_POLICY = ("reinforce", "npg", "trpo", "ppo")
OFF_POLICY = ("ddpg", "td3", "sac")


def family_of(algo: str) -> str:
    """ "on-policy" or "off-policy" (KeyError for an unknown algorithm)."""
    if algo in ON_POLICY:
        return "on-policy"
    if algo in OFF_POLICY:
        return "off-policy"
    raise KeyError(algo)


@dataclass(frozen=True)
class EpisodeEvent:
    """One finished training episode."""

    step: int  # env steps taken so far (all envs together)
    episode_return: float
    length: int
    wall_time: float  # seconds since train() started
    info: dict[str, float] = field(default_factory=dict)  # e.g. {"is_success": 1.0}
    kind: str = "episode"


@dataclass(frozen=True)
class UpdateEvent:
    """One parameter update (or one batch of fused updates)."""

    step: int
    update: int  # 1-based update counter
    wall_time: float
    metrics: dict[str, float]  # e.g. policy_loss, value_loss, approx_kl, clip_fraction, entropy
    kind: str = "update"
    #: The current parameters (flat name -> np.ndarray, as in Finished), attached at most once a
    #: second (SNAPSHOT_SECONDS) so a live view can act with the policy being trained, and always
    #: when the update ran a periodic evaluation (``"eval_return" in metrics``): then they are the
    #: parameters that were evaluated, which the trainer keeps as best.npz if they did best. Never
    #: written to metrics.jsonl; None on most updates.
    params: dict[str, Any] | None = None
    #: On the first and every ``config.probe_every``-th update call: a small probe of its batch,
    #: the per-sample numbers the chapter's table names (lists of floats by name; see each
    #: algorithm's ``probe``), which the trainer keeps in probes.jsonl. None on the others.
    probe: dict[str, Any] | None = None


@dataclass(frozen=True)
class Finished:
    """The end of a run: the final parameters as a flat dict of numpy arrays."""

    step: int
    wall_time: float
    params: dict[str, Any]  # flat name -> np.ndarray, saved as params.npz
    reason: str = "budget"  # "budget" | "stopped" | "nan" (the parameters from before the NaN)
    message: str = ""
    kind: str = "finished"


Event = EpisodeEvent | UpdateEvent | Finished


class StopTraining(Exception):
    """Thrown into a ``train()`` generator to ask for a ``Finished(reason="stopped")`` event."""


def event_to_json(event: Event) -> dict[str, Any]:
    """One event as a JSON-ready dict, without parameter arrays (which are never copied)."""
    data = {}
    for f in dataclasses.fields(event):
        if f.name in ("params", "probe"):
            continue
        value = getattr(event, f.name)
        data[f.name] = dict(value) if isinstance(value, dict) else value
    return data


def load_algorithm(name: str):
    """Import and return the module for algorithm ``name`` (raises KeyError if unknown)."""
    return importlib.import_module(ALGORITHMS[name])
