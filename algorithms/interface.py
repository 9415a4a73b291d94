"""The one interface every algorithm offers to the trainer, the headless CLI and the TUI.

Each algorithm module (``algorithms.ppo``, ``algorithms.sac``, ...) defines:

* ``Config``: a frozen dataclass. Every field has a default that solves our cart-pole and a
  docstring-style comment saying what the knob does and which chapter explains it. The fields
  ``total_steps`` and ``seed`` are common to all.
* ``train(config: Config, env_id: str) -> Iterator[Event]``: a generator. It builds its envs with
  ``gymnasium.make`` (``import mini_envs`` first so our ids exist), runs until ``config.total_steps``
  env steps are spent, and yields the events below as it goes. Closing the generator (``.close()``,
  e.g. after Ctrl-C) stops it after the current update; the caller keeps what it has written.
  The last event is always a ``Finished``. A caller that wants the parameters of a stopped run
  throws ``StopTraining`` into the generator instead (``event = gen.throw(StopTraining())``); an
  algorithm that supports this catches it at its yield and yields ``Finished(reason="stopped")``
  with the current parameters (one that does not lets it propagate; the caller then keeps what
  it has written, without final parameters).
* ``make_policy(params, env_id, config) -> Callable[[np.ndarray], np.ndarray]``: a deterministic
  action function for evaluation (mean action / argmax), from the ``params`` a ``Finished`` carried.
* optionally ``check_spaces(observation_space, action_space)``: raises ``ValueError`` (its message
  says why) for spaces the algorithm cannot handle; the trainer calls it before a run so the CLI
  can refuse bad input with one line.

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
    #: Optional snapshot of the current parameters (flat name -> np.ndarray, as in Finished), which
    #: a loop may attach now and then so a live view can act with the policy being trained. It is
    #: never written to metrics.jsonl; None on most updates.
    params: dict[str, Any] | None = None


@dataclass(frozen=True)
class Finished:
    """The end of a run: the final parameters as a flat dict of numpy arrays."""

    step: int
    wall_time: float
    params: dict[str, Any]  # flat name -> np.ndarray, saved as params.npz
    reason: str = "budget"  # "budget" | "stopped" | "nan"
    message: str = ""
    kind: str = "finished"


Event = EpisodeEvent | UpdateEvent | Finished


class StopTraining(Exception):
    """Thrown into a ``train()`` generator to ask for a ``Finished(reason="stopped")`` event."""


def event_to_json(event: Event) -> dict[str, Any]:
    """One event as a JSON-ready dict, without parameter arrays (which are never copied)."""
    data = {}
    for f in dataclasses.fields(event):
        if f.name == "params":
            continue
        value = getattr(event, f.name)
        data[f.name] = dict(value) if isinstance(value, dict) else value
    return data


def load_algorithm(name: str):
    """Import and return the module for algorithm ``name`` (raises KeyError if unknown)."""
    return importlib.import_module(ALGORITHMS[name])
