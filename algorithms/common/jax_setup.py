"""Where a training run sets up JAX: two XLA options and the persistent compilation cache.

Call ``configure_jax()`` before the first computation of a run (the trainer, the benches and the
tests do). It sets, each only when ``XLA_FLAGS`` does not mention it already, so either can be
overridden:

* ``xla_llvm_disable_expensive_passes=true``: skips LLVM's expensive optimisation passes; on this
  CPU a PPO update compiles in about a third of the time and runs as fast;
* ``xla_cpu_enable_concurrency_optimized_scheduler=false``: runs an update's small kernels in
  program order instead of handing independent ones to other threads, which for networks this
  size only adds hand-offs (PPO's update ~15% faster, identical results; bench/RESULTS.md).

and turns on JAX's persistent compilation cache (``user_cache_dir("rl-tutor")/jax``, or
``RL_TUTOR_JAX_CACHE``), so a run whose update was compiled before loads it from disk.
``cache_counts()`` says how many of this process's compilations the cache served (hits) and how
many it had to compile (misses); the trainer writes them into summary.json.
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

XLA_DEFAULTS = {
    "xla_llvm_disable_expensive_passes": "true",
    "xla_cpu_enable_concurrency_optimized_scheduler": "false",
}


def set_xla_flags() -> None:
    """Add ``XLA_DEFAULTS`` to ``XLA_FLAGS`` (before XLA starts; later it has no effect)."""
    flags = os.environ.get("XLA_FLAGS", "")
    for name, value in XLA_DEFAULTS.items():
        if name not in flags:
            flags = f"{flags} --{name}={value}".strip()
    os.environ["XLA_FLAGS"] = flags


def cache_directory() -> Path:
    import platformdirs

    env = os.environ.get("RL_TUTOR_JAX_CACHE")
    return Path(env) if env else Path(platformdirs.user_cache_dir("rl-tutor")) / "jax"


@functools.cache
def code_hash() -> str:
    """SHA-256 over the names and contents of every ``.py`` file of the ``algorithms`` package:
    what compiled programs are valid for (the executables' key, the warm-up's marker)."""
    package = Path(__file__).resolve().parents[1]
    code = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        code.update(path.relative_to(package).as_posix().encode() + b"\0")
        code.update(path.read_bytes() + b"\0")
    return code.hexdigest()


_COUNTS = {"hits": 0, "misses": 0}
_EVENTS = {"/jax/compilation_cache/cache_hits": "hits",
           "/jax/compilation_cache/cache_misses": "misses"}
_listening = False


def _count(event: str, *args, **kwargs) -> None:
    if event in _EVENTS:
        _COUNTS[_EVENTS[event]] += 1


def cache_counts() -> dict[str, int]:
    """This process's compilations so far: served by the persistent cache, or compiled."""
    return dict(_COUNTS)


def configure_jax(cache: str | os.PathLike | None = None) -> Path:
    """Set the XLA options and turn on the compilation cache in ``cache`` (default
    ``cache_directory()``); returns the cache directory. Later calls are harmless."""
    set_xla_flags()
    import jax

    path = Path(cache) if cache is not None else cache_directory()
    path.mkdir(parents=True, exist_ok=True)
    jax.config.update("jax_compilation_cache_dir", str(path))
    # our jits are small and compile in about a second: cache them all
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    global _listening
    if not _listening:
        jax.monitoring.register_event_listener(_count)
        _listening = True
    return path
