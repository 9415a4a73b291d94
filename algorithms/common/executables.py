"""Compiled programs kept on disk under a key found without tracing: a warm start skips tracing
and lowering, not only XLA's compile.

JAX's persistent compilation cache (``jax_setup``) saves XLA's compile, but to find its entry a
run must first trace the function to a jaxpr and lower it to StableHLO, because that cache's key
is a hash of the lowered program. For PPO's update on the cart-pole that is about 0.6 s of a 2 s
warm start (bench/RESULTS.md). This module keeps the compiled executable itself
(``jax.experimental.serialize_executable``) in ``cache_directory()/executables``, under a key made
of what decides the program, read without tracing:

* the function's module and name, and its static arguments by ``repr`` (frozen dataclasses: the
  action spec or box, and the run's ``Config`` without the knobs that never reach a program, as
  ``config.program_part`` says: runs of another seed load the same file);
* the other arguments' tree structure and each leaf's shape, dtype and weak type;
* a hash of every ``.py`` file of the ``algorithms`` package, so any edit to the code misses, and
  the versions of Python and of the libraries traced into the programs (jax, jaxlib, optax,
  numpy);
* ``XLA_FLAGS``, the JAX options that change tracing, the device and this CPU's feature flags (an
  executable is machine code for one CPU).

Both training loops wrap the functions they are given (``on_disk(update)``, and the probes), so
all seven algorithms use it in the same way and none of their files mentions it.

The key cannot see a function swapped into an algorithm's module (a lab puts the learner's
``rollout_samples`` where ``algorithms.ppo.update`` looks it up when traced, or hands over a whole
``update`` of its own): the program would be saved under the library's key, or the learner's
run would load the library's program, or an earlier version of the learner's file. So whatever
puts other code in place calls ``bypass()`` first, and from then on this process runs every
wrapped function as the plain jit (JAX's own cache, keyed by the lowered program, still serves).

On a miss the function is lowered and compiled with one XLA option restated at the value
``XLA_FLAGS`` already gives it (``FRESH_OPTION``: the same machine code under another key in
JAX's cache, where that compile is not written): an executable JAX loaded from its own cache does
not serialize back into a working one on the CPU (jax 0.10.2: it loads, then fails with
"Function ... not found"), so the saved one must be freshly compiled. If JAX's cache served it
anyway, nothing is saved.

A file is a MAGIC line, an HMAC-SHA256 of the rest and the rest: the pickled executable. Loading
an executable runs machine code, and unpickling runs Python, so a file is unpickled only when its
HMAC checks out under this user's key (``key_path()``, made on first use, readable by its owner
only): a file someone else wrote, a truncated one or a garbled one is deleted unread and the
function compiles as usual. Files are written to a temporary name and renamed, the most
recently used are kept up to ``MAX_BYTES`` in all, and ``RL_TUTOR_EXECUTABLE_CACHE=0`` turns the whole cache off.
Results are bit for bit those of the plain ``jax.jit`` call (tests/test_executables.py).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import hmac
import importlib.metadata
import os
import pickle
import platform
import re
import secrets
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import jax
import numpy as np

from algorithms.common.jax_setup import cache_counts, cache_directory, code_hash
from algorithms.config.fields import program_part

ENV_VARIABLE = "RL_TUTOR_EXECUTABLE_CACHE"
MAGIC = b"rl-tutor executable 1\n"
MAX_BYTES = 256 * 2**20  # PPO's cart-pole update is 0.55 MB, its probe 0.22 MB
#: The XLA option restated on a miss, so the compile is a fresh one (see the module docstring).
FRESH_OPTION = "xla_llvm_disable_expensive_passes"
#: What each wrapped function did, per signature, in this process ("loaded", "saved", "unsaved",
#: "jit"): the tests and the benches read it.
SOURCES: dict[str, list[str]] = {}


def counts() -> dict[str, int]:
    """This process's programs so far: loaded from disk, and compiled then saved to it."""
    made = [source for sources in SOURCES.values() for source in sources]
    return {"loaded": made.count("loaded"), "saved": made.count("saved")}


_BYPASSED: list[str] = []  # why this process bypasses the cache (empty: it does not)


def bypass(reason: str) -> None:
    """Run every wrapped function as the plain jit from now on in this process, because other
    code than ``algorithms/``'s is in place (``reason`` says what; see the module docstring)."""
    _BYPASSED.append(reason)


def enabled() -> bool:
    return not _BYPASSED and os.environ.get(ENV_VARIABLE, "1") != "0"


def directory() -> Path:
    return cache_directory() / "executables"


def key_path() -> Path:
    import platformdirs

    return Path(platformdirs.user_data_dir("rl-tutor")) / "executable-key"


@functools.cache
def _secret() -> bytes | None:
    """This user's HMAC key: made on first use with owner-only permissions; None (no cache) if
    it cannot be made or is readable by anyone else."""
    path = key_path()
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with contextlib.suppress(FileExistsError):
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
            with os.fdopen(fd, "wb") as f:
                f.write(secrets.token_bytes(32))
        info = path.stat()
        if info.st_mode & 0o077 or (hasattr(os, "getuid") and info.st_uid != os.getuid()):
            return None
        secret = path.read_bytes()
    except OSError:
        return None
    return secret if len(secret) == 32 else None


@functools.cache
def _environment() -> str:
    """Everything outside the call that decides what the compiled code is."""
    versions = [importlib.metadata.version(name) for name in ("jax", "jaxlib", "optax", "numpy")]
    options = [(name, getattr(jax.config, name, None)) for name in (
        "jax_enable_x64", "jax_default_matmul_precision", "jax_numpy_dtype_promotion",
        "jax_default_prng_impl", "jax_debug_nans", "jax_debug_infs", "jax_enable_checks")]
    device = jax.devices()[0]
    return repr((MAGIC, code_hash(), sys.version_info[:3], versions, options,
                 os.environ.get("XLA_FLAGS", ""), device.platform, device.device_kind,
                 platform.machine(), _cpu_flags()))


def _cpu_flags() -> str:
    with contextlib.suppress(OSError), open("/proc/cpuinfo", encoding="utf-8") as f:
        for line in f:
            if line.startswith(("flags", "Features")):
                return hashlib.sha256(line.encode()).hexdigest()
    return platform.processor()


def _leaf(x) -> tuple:
    if hasattr(x, "dtype"):  # numpy and JAX arrays, numpy scalars
        return tuple(x.shape), str(x.dtype), bool(getattr(x, "weak_type", False))
    return (), np.result_type(x).str, True  # a Python number: weakly typed, as jax.jit sees it


def _static_text(value) -> str:
    if dataclasses.is_dataclass(value) and any("knob" in f.metadata
                                               for f in dataclasses.fields(value)):
        value = program_part(value)  # a Config: only the knobs that reach the program
    return repr(value)


@contextlib.contextmanager
def _not_into_jax_cache():
    """JAX's cache keeps no copy of the fresh compile: a later miss of our file (an edit to the
    code, a file pruned) then compiles afresh again, instead of loading JAX's copy, which would
    not serialize. Only JAX's writes are held back (its option is read at write time), and only
    for this one compile."""
    option = "jax_persistent_cache_min_compile_time_secs"
    before = getattr(jax.config, option)
    jax.config.update(option, float("inf"))
    try:
        yield
    finally:
        jax.config.update(option, before)


def _fresh_options() -> dict[str, Any]:
    found = re.search(rf"--{FRESH_OPTION}=(\w+)", os.environ.get("XLA_FLAGS", ""))
    return {FRESH_OPTION: (found.group(1) if found else "false").lower() in ("true", "1")}


class OnDisk:
    """``jitted(*args)``, whose last ``statics`` arguments are static, with the compiled program
    loaded from disk when this code compiled it before. Like ``jitted``, it compiles once per
    argument signature and keeps the result for the process."""

    def __init__(self, jitted: Callable, statics: int = 2) -> None:
        self.jitted, self.statics = jitted, statics
        self.name = f"{jitted.__module__}.{jitted.__qualname__}"
        self._calls: dict[tuple, Callable] = {}

    def __call__(self, *args):
        if _BYPASSED:  # other code in place: not even what this process compiled before it
            return self.jitted(*args)
        dynamic, static = args[:-self.statics], args[-self.statics:]
        leaves, tree = jax.tree_util.tree_flatten(dynamic)
        signature = (static, tree, tuple(_leaf(x) for x in leaves))
        call = self._calls.get(signature)
        if call is None:
            call = self._calls[signature] = self._prepare(args, signature)
        return call(*dynamic)

    def _record(self, source: str) -> None:
        SOURCES.setdefault(self.name, []).append(source)

    def _plain(self, static: tuple) -> Callable:
        return lambda *dynamic: self.jitted(*dynamic, *static)

    def _prepare(self, args: tuple, signature: tuple) -> Callable:
        static = args[-self.statics:]
        secret = _secret() if enabled() else None
        if secret is None:
            self._record("jit")
            return self._plain(static)
        _, tree, leaves = signature
        key = hashlib.sha256(repr((_environment(), self.name, [_static_text(s) for s in static],
                                   str(tree), leaves)).encode()).hexdigest()
        path = directory() / f"{self.name}-{key[:32]}.exe"
        loaded = _load(path, key, secret)
        if loaded is not None:
            self._record("loaded")
            return self._checked(loaded, path, static)
        hits = cache_counts()["hits"]
        lowered = self.jitted.lower(*args)
        with _not_into_jax_cache():
            compiled = lowered.compile(compiler_options=_fresh_options())
        if cache_counts()["hits"] > hits:  # JAX's cache served it: it would not serialize back
            self._record("unsaved")
        else:
            self._record("saved" if _save(path, key, secret, compiled) else "unsaved")
        return compiled

    def _checked(self, compiled: Callable, path: Path, static: tuple) -> Callable:
        """A loaded executable's first call is watched: if it fails, the file goes and the
        plain jit takes over for good."""
        state = {"call": None}

        def call(*dynamic):
            if state["call"] is not None:
                return state["call"](*dynamic)
            try:
                out = compiled(*dynamic)
                jax.block_until_ready(out)
                state["call"] = compiled
            except Exception:  # a stale or damaged executable
                _remove(path)
                self._record("jit")
                state["call"] = self._plain(static)
                out = state["call"](*dynamic)
            return out

        return call


def _load(path: Path, key: str, secret: bytes) -> Callable | None:
    from jax.experimental import serialize_executable

    try:
        data = path.read_bytes()
    except OSError:
        return None
    head, mac, body = data[:len(MAGIC)], data[len(MAGIC):len(MAGIC) + 32], data[len(MAGIC) + 32:]
    if head != MAGIC or not hmac.compare_digest(mac, hmac.new(secret, body, "sha256").digest()):
        _remove(path)  # not written by this user's tutor, or damaged: never unpickled
        return None
    try:
        stored_key, payload, in_tree, out_tree = pickle.loads(body)
        if stored_key != key:
            raise ValueError("another program's executable")
        compiled = serialize_executable.deserialize_and_load(payload, in_tree, out_tree)
    except Exception:
        _remove(path)
        return None
    with contextlib.suppress(OSError):
        os.utime(path)  # recently used: kept longest
    return compiled


def _save(path: Path, key: str, secret: bytes, compiled) -> bool:
    from jax.experimental import serialize_executable

    try:
        payload, in_tree, out_tree = serialize_executable.serialize(compiled)
        body = pickle.dumps((key, payload, in_tree, out_tree), protocol=pickle.HIGHEST_PROTOCOL)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, temp = tempfile.mkstemp(dir=path.parent, prefix=".", suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            f.write(MAGIC + hmac.new(secret, body, "sha256").digest() + body)
        os.replace(temp, path)
    except Exception:
        with contextlib.suppress(NameError, OSError):
            os.unlink(temp)
        return False
    _prune(path.parent)
    return True


def _prune(folder: Path) -> None:
    """Delete the least recently used files beyond ``MAX_BYTES`` in all."""
    files = []
    for path in folder.glob("*.exe"):
        with contextlib.suppress(OSError):  # another process may remove one meanwhile
            info = path.stat()
            files.append((info.st_mtime, info.st_size, path))
    kept = 0
    for _, size, path in sorted(files, key=lambda f: f[0], reverse=True):
        kept += size
        if kept > MAX_BYTES:
            _remove(path)


def _remove(path: Path) -> None:
    with contextlib.suppress(OSError):
        path.unlink()


@functools.cache
def on_disk(jitted: Callable, statics: int = 2) -> Callable:
    """The one ``OnDisk`` of ``jitted`` in this process (so runs after the first reuse what it
    compiled or loaded, as ``jax.jit`` itself would); a function that is not jitted (a test's
    stand-in) is returned as it is."""
    return OnDisk(jitted, statics) if hasattr(jitted, "lower") else jitted
