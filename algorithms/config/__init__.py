"""Each algorithm's ``Config``, and the one way text becomes a validated Config.

``algorithms.config.ppo.Config`` (and the six others) are frozen dataclasses whose fields document
themselves (``fields.knob``). They import without jax, so the CLI and the UI read them directly,
and the same object travels from the command line (or the Train form) to the training process
and into the loss: ``tutor train ppo --set clip_eps=0.1`` becomes ``Config(clip_eps=0.1)`` here,
once, and ``algorithms/ppo.py`` reads ``config.clip_eps``.

Standard library only.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import re
import typing
from collections.abc import Iterable, Mapping
from typing import Any

from algorithms.config.fields import ConfigError, Knob, knob_of
from algorithms.interface import ALGORITHMS

__all__ = ["ConfigError", "Knob", "config_class", "parse_config", "config_from_dict",
           "config_to_dict", "describe_fields", "FieldInfo"]

#: Names a saved config.json may still use from before the on- and off-policy families agreed on
#: one spelling; they are read under their current name, so old runs keep loading.
RENAMED = {"hidden": "hidden_sizes", "normalize_observations": "normalize_obs"}


def config_class(algo: str) -> type:
    """The Config dataclass of ``algo`` (ConfigError naming ALGO if there is no such algorithm)."""
    if algo not in ALGORITHMS:
        raise ConfigError("ALGO", f"unknown algorithm {algo!r}; choose from {', '.join(ALGORITHMS)}")
    return importlib.import_module(f"algorithms.config.{algo}").Config


@dataclasses.dataclass(frozen=True)
class FieldInfo:
    """One knob as the Train form and ``--help`` show it."""

    name: str
    type_name: str  # "float", "int", "bool", "float | None", "tuple[int, ...]", "str"
    default: Any
    knob: Knob

    def default_text(self) -> str:
        return value_to_text(self.default)


def describe_fields(config_cls: type) -> list[FieldInfo]:
    """Every field of a Config class, in declaration order, with its documentation."""
    hints = typing.get_type_hints(config_cls)
    out = []
    for field in dataclasses.fields(config_cls):
        out.append(FieldInfo(field.name, _type_name(hints[field.name]), field.default,
                             knob_of(field)))
    return out


def _type_name(annotation: Any) -> str:
    text = str(annotation) if typing.get_origin(annotation) else annotation.__name__
    return text.replace("typing.", "").replace("NoneType", "None")


def value_to_text(value: Any) -> str:
    """A field value as ``--set`` text: the inverse of ``parse_text``."""
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, tuple | list):
        return ",".join(value_to_text(v) for v in value)
    if isinstance(value, float):
        return repr(value)
    return str(value)


def parse_text(name: str, annotation: Any, text: Any) -> Any:
    """``--set`` text (or a JSON value) as a value of the field's type; the domain is checked by
    the Config itself. ASCII digits only: ``１`` (a full-width one) is not a number here."""
    import types

    origin, args = typing.get_origin(annotation), typing.get_args(annotation)
    if origin in (types.UnionType, typing.Union):
        if text is None or (isinstance(text, str) and text.strip().lower() in ("none", "null")):
            return None
        (inner,) = [a for a in args if a is not type(None)]
        return parse_text(name, inner, text)
    if origin is tuple:
        if isinstance(text, list | tuple):
            items = list(text)
        else:
            items = [p for p in re.split(r"[,\s]+", str(text).strip().strip("()[]")) if p]
        return tuple(parse_text(name, args[0], item) for item in items)
    if not isinstance(text, str):  # a JSON value: its type is checked by the Config
        return text
    word = text.strip()
    if annotation is bool:
        lowered = word.lower()
        if lowered in ("true", "1", "yes", "on"):
            return True
        if lowered in ("false", "0", "no", "off"):
            return False
        raise ConfigError(name, f"must be true or false, not {text!r}")
    if annotation in (int, float) and not word.isascii():
        raise ConfigError(name, f"must be a number written with ASCII digits, not {text!r}")
    if annotation is int:
        try:
            return int(word.replace("_", ""))
        except ValueError:
            pass
        try:
            number = float(word)
        except ValueError:
            number = math.nan
        if math.isfinite(number) and number == int(number):
            return int(number)  # 1e5
        raise ConfigError(name, f"must be a whole number, not {text!r}")
    if annotation is float:
        try:
            return float(word.replace("_", ""))
        except ValueError:
            raise ConfigError(name, f"must be a number, not {text!r}") from None
    return word


def build(config_cls: type, values: Mapping[str, Any]) -> Any:
    """``config_cls(**values)``, its checks' errors as ConfigError (a TypeError names no field)."""
    try:
        return config_cls(**values)
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:
        raise ConfigError("config", str(exc)) from None


def parse_config(algo: str, settings: Iterable[str] = (), *, steps: int | None = None,
                 seed: int | None = None, base: Any = None, env_id: str | None = None) -> Any:
    """The Config of ``algo`` from ``key=value`` settings (as ``--set`` gives them), a budget and a
    seed, on top of ``base`` (default: the Config's defaults, with the settings tuned for
    ``env_id`` if it is given, ``config.tuned``). Raises ConfigError naming the key."""
    from algorithms.config.tuned import tuned_settings

    config_cls = config_class(algo)
    hints = typing.get_type_hints(config_cls)
    names = [f.name for f in dataclasses.fields(config_cls)]
    values: dict[str, Any] = {}
    tuned = tuned_settings(algo, env_id) if base is None else []
    for pair in [*tuned, *settings]:
        key, sep, text = str(pair).partition("=")
        key = key.strip()
        if not sep or not key:
            raise ConfigError("--set", f"expected key=value, got {pair!r}")
        if key not in names:
            raise ConfigError(key, f"{algo} has no knob {key!r}; its knobs: {', '.join(names)}")
        values[key] = parse_text(key, hints[key], text)
    if steps is not None:
        values["total_steps"] = steps
    if seed is not None:
        values["seed"] = seed
    if base is not None:
        return build(config_cls, {**dataclasses.asdict(base), **values})
    return build(config_cls, values)


def config_to_dict(config: Any) -> dict[str, Any]:
    """The Config as JSON-ready values (tuples become lists)."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(config).items()}


def config_from_dict(algo: str, data: Any) -> Any:
    """A Config from a saved ``config.json``'s ``"config"`` object. Keys this version no longer
    knows are ignored, renamed ones are read under their new name; a value that breaks its rule
    raises ConfigError naming the key."""
    if not isinstance(data, Mapping):
        raise ConfigError("config", f"must be an object of knobs, not {type(data).__name__}")
    config_cls = config_class(algo)
    hints = typing.get_type_hints(config_cls)
    values = {}
    for key, value in data.items():
        key = RENAMED.get(key, key)
        if key in hints:
            values[key] = parse_text(key, hints[key], value)
    return build(config_cls, values)
