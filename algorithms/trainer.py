"""Run an algorithm into a run directory, and evaluate a saved run the same way.

``train_run`` is the one way a run happens, for ``tutor train``, the Train screen's worker and the
benches: it sets up JAX, feeds the algorithm's events to a ``rundir.RunWriter``, keeps the best
periodic evaluation's parameters, stops cleanly on Ctrl-C or when asked, and always leaves a final
status: a failure after the run began (an exception in the algorithm, a full disk, a final
evaluation that raises) ends with status "error" and a one-line reason in summary.json.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from algorithms import rundir
from algorithms.interface import Event, Finished, StopTraining, load_algorithm


class TrainingFailed(RuntimeError):
    """The run began but could not finish; summary.json holds the same one-line reason."""


class _StopOnSigint:
    """First Ctrl-C asks the run to stop after the current update; a second one interrupts."""

    def __init__(self) -> None:
        self.requested = False
        self._previous: Any = None

    def __enter__(self) -> _StopOnSigint:
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def _handle(self, signum, frame) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True

    def __exit__(self, *exc: Any) -> None:
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)


def _one_line(exc: BaseException) -> str:
    return " ".join(f"{type(exc).__name__}: {exc}".split())


def train_run(
    algo: str,
    env_id: str,
    config: Any,
    run_dir: Path,
    on_event: Callable[[Event, rundir.RunState], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
    eval_episodes: int = 10,
    handle_sigint: bool = True,
    label: str = "",
    experiment: str = "",
    on_start: Callable[[rundir.RunWriter], None] | None = None,
    group: str = "",
) -> rundir.RunState:
    """Train ``algo`` on ``env_id`` with ``config`` into ``run_dir``; returns the final RunState.

    ``config`` is the algorithm's Config (``algorithms.config.parse_config``) and the env was
    checked (``common.envs.check_env``) by the caller. Stops after the current update (status
    "stopped") when ``should_stop()`` turns true or on Ctrl-C; keeps the parameters from before a
    NaN (status "nan"). After a run that produced parameters, evaluates its deterministic policy
    over ``eval_episodes`` seeded episodes. Raises TrainingFailed after recording the reason.
    ``label`` names the run for people (default ``rundir.run_label``); ``on_start(writer)`` is
    called once the run directory exists.
    """
    from algorithms.common import executables
    from algorithms.common.jax_setup import cache_counts, configure_jax

    configure_jax()
    module = load_algorithm(algo)
    writer = rundir.RunWriter(run_dir, algo, env_id, config, label, experiment, group,
                              probe_table=getattr(module, "PROBE_TABLE", ""))
    if on_start is not None:
        on_start(writer)
    final: Finished | None = None
    sigint = _StopOnSigint() if handle_sigint else contextlib.nullcontext()
    try:
        with sigint:
            events = module.train(config, env_id)
            stop_sent = False
            try:
                event = next(events)
                while True:
                    writer.record(event)
                    if on_event is not None:
                        on_event(event, writer.state)
                    if isinstance(event, Finished):
                        final = event
                        break
                    stop = (handle_sigint and sigint.requested) or (
                        should_stop is not None and should_stop())
                    if stop and not stop_sent:
                        stop_sent = True
                        event = events.throw(StopTraining())
                    else:
                        event = next(events)
            except StopIteration:
                pass
            finally:
                events.close()
        if final is None:
            writer.close("stopped", "stopped before the algorithm returned its parameters")
            return writer.state
        rundir.save_params(writer.run_dir / rundir.PARAMS, final.params)
        policy = module.make_policy(final.params, env_id, config)
        writer.state.eval = evaluate(policy, env_id, eval_episodes, config.seed)
    except KeyboardInterrupt:
        writer.close("stopped", "interrupted by a second Ctrl-C; the final parameters were not saved"
                     if final is None else "interrupted by a second Ctrl-C during the final "
                     "evaluation")
        raise
    except BaseException as exc:
        where = "the final evaluation" if final is not None else "training"
        message = f"{where} failed: {_one_line(exc)}"
        writer.close("error", message)
        raise TrainingFailed(message) from exc
    writer.state.compile_cache = {**cache_counts(), **executables.counts()}
    writer.close(final.reason, final.message)
    return writer.state


def compile_run(algo: str, env_id: str, config: Any) -> dict[str, int]:
    """Compile what a run of ``config`` compiles, into the persistent cache, without training
    it: the run goes as far as its first update (the update, its probe, the critic's estimate)
    and stops; nothing is written but the cache. Returns the process's cache counts."""
    from algorithms.common.jax_setup import cache_counts, configure_jax

    configure_jax()
    events = load_algorithm(algo).train(config, env_id)
    try:
        for event in events:
            if event.kind in ("update", "finished"):
                break
    finally:
        events.close()
    return cache_counts()


def evaluate(policy, env_id: str, episodes: int, seed: int) -> dict[str, Any]:
    """Deterministic evaluation over ``episodes`` episodes seeded ``seed + EVAL_SEED_OFFSET + i``,
    summarised as summary.json's ``eval`` (mean and per-episode returns)."""
    from algorithms.common.evaluation import EVAL_SEED_OFFSET, evaluate_policy, summarize

    result = evaluate_policy(policy, env_id, episodes, seed + EVAL_SEED_OFFSET)
    return summarize(result, seed + EVAL_SEED_OFFSET)


def evaluate_run(run: rundir.LoadedRun, episodes: int = 10, which: str = "final") -> dict[str, Any]:
    """Evaluate a saved run's parameters exactly as the trainer did at its end (same seeds)."""
    return evaluate(run.policy(which), run.env_id, episodes, run.config.seed)
