"""Compiled updates kept on disk, so that a warm start skips tracing and lowering, not only XLA.

JAX's persistent compilation cache (``trainer.enable_compilation_cache``) saves the XLA compile,
but to find its entry every run first traces the update to a jaxpr and lowers it to StableHLO,
because the cache key is a hash of that program. For PPO's update that is ~0.25 s of a ~1.3 s
cart-pole run. This module keeps the compiled executable itself
(``jax.experimental.serialize_executable``) under a key computed *without* tracing:

* what the caller says the program depends on beyond its arguments (``static_key``: for PPO the
  Config minus the fields that reach the update as data, ``ppo.program_key``);
* the arguments' tree structure, shapes and dtypes (read at the first call);
* a hash of every ``.py`` file of the ``algorithms`` package, so any edit to the code misses;
* the versions of Python, jax and jaxlib, ``XLA_FLAGS``, the JAX options that change tracing, the
  device and this CPU's feature flags (an executable is machine code for one CPU).

On a miss it compiles the update once more under its own name with JAX's cache writes switched
off for that compile: an executable *loaded* from JAX's cache does not serialize back into a
working one on the CPU backend (jax 0.10.2: it loads, then fails to run with "Function ... not
found"), so this compile must be a fresh one. A file that fails to load or to run is deleted and
the plain ``jax.jit`` function takes over; nothing depends on this cache being there. Files are
written to a temporary name and renamed, and only the ``MAX_FILES`` most recently used are kept
(about 0.5 MB each for PPO). ``RL_TUTOR_EXECUTABLE_CACHE=0`` turns it off.

Loading runs pickle on the file, like JAX's own cache: it trusts the user's cache directory.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import pickle
import platform
import sys
import tempfile
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import jax
import numpy as np

FORMAT = 1
MAX_FILES = 32
_DIRECTORY: Path | None = None


def set_directory(path: str | os.PathLike | None) -> None:
    """Where executables go (``None``: nowhere, every update is a plain jit)."""
    global _DIRECTORY
    _DIRECTORY = None if path is None else Path(path)


def directory() -> Path | None:
    if os.environ.get("RL_TUTOR_EXECUTABLE_CACHE", "1") == "0":
        return None
    return _DIRECTORY


def _environment_key() -> str:
    """Everything outside the call that decides what the compiled code is."""
    import jaxlib

    device = jax.devices()[0]
    options = {
        name: getattr(jax.config, name, None)
        for name in ("jax_enable_x64", "jax_default_matmul_precision", "jax_numpy_dtype_promotion",
                     "jax_default_prng_impl", "jax_debug_nans", "jax_debug_infs",
                     "jax_enable_checks")
    }
    return repr((
        FORMAT, _our_code(), sys.version_info[:2], jax.__version__, jaxlib.__version__,
        os.environ.get("XLA_FLAGS", ""), sorted(options.items()), device.platform,
        device.device_kind, platform.machine(), _cpu_flags(),
    ))


@functools.cache
def _our_code() -> str:
    return code_hash(Path(__file__).resolve().parents[1])  # the algorithms package


def code_hash(package: Path) -> str:
    """SHA-256 over the names and contents of every ``.py`` file under ``package``."""
    code = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        code.update(path.relative_to(package).as_posix().encode() + b"\0")
        code.update(path.read_bytes() + b"\0")
    return code.hexdigest()


@functools.cache
def _cpu_flags() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith(("flags", "Features")):
                    return hashlib.sha256(line.encode()).hexdigest()
    except OSError:
        pass
    return platform.processor()


def _signature(args: tuple) -> tuple:
    """The arguments' tree structure and each leaf's shape, dtype and weak type: what a compiled
    executable needs its arguments to match."""
    leaves, tree = jax.tree_util.tree_flatten(args)
    return tree, tuple(_leaf_type(x) for x in leaves)


def _leaf_type(x) -> tuple:
    if hasattr(x, "dtype"):  # numpy and JAX arrays, numpy scalars
        return tuple(x.shape), str(x.dtype), bool(getattr(x, "weak_type", False))
    return (), np.result_type(x).str, True  # a Python number (weakly typed, as in jax.jit)


class DiskCompiled:
    """``jitted(*args)`` (``jitted = jax.jit(fn)``), with the compiled program loaded from disk
    when it was compiled before. ``name`` labels the files; ``static_key`` is everything the
    program depends on besides the structure, shapes and dtypes of its arguments. Like ``jitted``
    it compiles once per argument signature.
    """

    def __init__(self, jitted: Callable, name: str, static_key: Any) -> None:
        self.fn = jitted.__wrapped__  # jax.jit keeps the function it wraps here
        self.jitted, self.name, self.static_key = jitted, name, repr(static_key)
        self._entries: dict[tuple, _Entry] = {}

    @property
    def sources(self) -> list[str]:
        """Per signature seen: "loaded" (from disk), "compiled" (and saved), "unsaved" (the
        file could not be written), or "jit" (the cache is off or its executable failed)."""
        return [entry.source for entry in self._entries.values()]

    def __call__(self, *args):
        signature = _signature(args)
        entry = self._entries.get(signature)
        if entry is None:
            entry = self._entries[signature] = self._prepare(args, signature)
        if entry.source == "loaded" and not entry.ran:
            try:
                out = entry.call(*args)
                jax.block_until_ready(out)
            except Exception:  # a stale or damaged executable: forget it, compile as usual
                if entry.path is not None:
                    _remove(entry.path)
                entry.call, entry.source = self.jitted, "jit"
                return self.jitted(*args)
            entry.ran = True
            return out
        return entry.call(*args)

    def _prepare(self, args: tuple, signature: tuple) -> _Entry:
        folder = directory()
        if folder is None or jax.config.jax_disable_jit:
            return _Entry(self.jitted, "jit")
        key = repr((_environment_key(), self.static_key, str(signature[0]), signature[1]))
        digest = hashlib.sha256(key.encode()).hexdigest()[:40]
        path = folder / f"{self.name}-{digest}.exe"
        compiled = _load(path, key)
        if compiled is not None:
            return _Entry(compiled, "loaded", path)
        try:
            compiled = self._compile_fresh(args)
        except Exception:  # whatever went wrong, the plain jit reports it or works
            return _Entry(self.jitted, "jit")
        try:
            _save(path, key, compiled)
        except Exception:  # a read-only or full disk: this run still has its compiled update
            return _Entry(compiled, "unsaved")
        return _Entry(compiled, "compiled", path)

    def _compile_fresh(self, args: tuple):
        # Under its own name, the program's key in JAX's cache differs from the plain jit's, and
        # with writes off during this compile no entry under it ever exists: XLA compiles afresh.
        def fresh(*a):
            return self.fn(*a)

        fresh.__name__ = fresh.__qualname__ = f"{self.name}_for_disk".replace("-", "_")
        previous = jax.config.jax_persistent_cache_min_compile_time_secs
        jax.config.update("jax_persistent_cache_min_compile_time_secs", float("inf"))
        try:
            return jax.jit(fresh).lower(*args).compile()
        finally:
            jax.config.update("jax_persistent_cache_min_compile_time_secs", previous)


@dataclass
class _Entry:
    """The compiled function for one argument signature, and where it came from."""

    call: Callable
    source: str  # see DiskCompiled.sources
    path: Path | None = None  # its file, if it has one
    ran: bool = False  # a loaded executable has run once without error


def _load(path: Path, key: str):
    from jax.experimental import serialize_executable

    try:
        with open(path, "rb") as f:
            record = pickle.load(f)
        if record.get("format") != FORMAT or record.get("key") != key:
            return None
        compiled = serialize_executable.deserialize_and_load(
            record["executable"], record["in_tree"], record["out_tree"]
        )
        os.utime(path)  # recently used: pruned last
        return compiled
    except FileNotFoundError:
        return None
    except Exception:  # truncated, from another version, ...: remove it and compile
        _remove(path)
        return None


def _save(path: Path, key: str, compiled) -> None:
    from jax.experimental import serialize_executable

    executable, in_tree, out_tree = serialize_executable.serialize(compiled)
    record = {"format": FORMAT, "key": key, "executable": executable,
              "in_tree": in_tree, "out_tree": out_tree}
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".part")
    try:
        with os.fdopen(fd, "wb") as f:
            pickle.dump(record, f, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, path)
    except BaseException:
        _remove(Path(tmp))
        raise
    _prune(path.parent)


def _prune(folder: Path) -> None:
    """Keep the ``MAX_FILES`` most recently used executables."""
    def used(path: Path) -> float:
        try:
            return path.stat().st_mtime
        except OSError:  # removed meanwhile by another run
            return 0.0

    for old in sorted(folder.glob("*.exe"), key=used, reverse=True)[MAX_FILES:]:
        _remove(old)


def _remove(path: Path) -> None:
    with contextlib.suppress(OSError):  # its folder is gone or not a folder: nothing to remove
        path.unlink(missing_ok=True)
