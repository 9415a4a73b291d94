"""Run a lab's checks: the learner's file in the sandbox process, each result judged against the
calculators' value, and a failure matched to the typical mistake it looks like.

    report = run(lab)            # numpy cases, then (if they all pass) a jax.numpy run
    report.solved                # tutor.labs.report turns it into lines

Standard library only (the sandbox imports numpy and jax, in its own process). Nothing here
blocks longer than the time limit: the sandbox stops a call after ``limit`` seconds itself, and
this side kills it if it does not answer a few seconds after that.
"""

from __future__ import annotations

import contextlib
import json
import os
import selectors
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from tutor.labs import files
from tutor.labs.catalog import Lab
from tutor.labs.checks import Case, cases_for
from tutor.labs.judge import (
    JAX_ABS_TOL,
    JAX_REL_TOL,
    CaseResult,
    JaxResult,
    Report,
    at_line,
    close,
    error_line,
    jax_failure,
    judge,
    settle_mistakes,
    show,
    time_limit,
)

#: Seconds for the sandbox to start (Python and numpy) and to import jax.
START_LIMIT, JAX_START_LIMIT = 30.0, 90.0


# --- the syntax, before anything runs -------------------------------------------------------------


def syntax_error(source: str, path: Path) -> str:
    """'' if ``source`` compiles; else the error with its line, column and a caret under it."""
    try:
        compile(source, str(path), "exec")
    except SyntaxError as exc:
        line = exc.lineno or 0
        column = exc.offset or 0
        text = (exc.text or "").rstrip("\n")
        caret = f"\n    {text.strip()}\n    {' ' * max(column - 1 - (len(text) - len(text.lstrip())), 0)}^" \
            if text.strip() else ""
        return f"SyntaxError at line {line}, column {column}: {exc.msg}{caret}"
    except ValueError as exc:  # a null byte in the file
        return f"SyntaxError: {exc}"
    return ""


# --- the sandbox process --------------------------------------------------------------------------


class SandboxProcess:
    """The sandbox as a child process in its own session, read line by line with deadlines."""

    def __init__(self) -> None:
        env = dict(os.environ)
        repo = str(Path(__file__).resolve().parents[2])
        env["PYTHONPATH"] = repo + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        env.setdefault("JAX_PLATFORMS", "cpu")
        # the labs' arrays are tiny: one BLAS thread starts faster and leaves the cores alone
        env.setdefault("OPENBLAS_NUM_THREADS", "1")
        env.setdefault("OMP_NUM_THREADS", "1")
        self.workdir = tempfile.TemporaryDirectory(prefix="rl-tutor-lab-")
        self.process = subprocess.Popen(
            [sys.executable, "-m", "tutor.labs.sandbox"], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, cwd=self.workdir.name, env=env,
            start_new_session=True)
        self._buffer = b""
        self._selector = selectors.DefaultSelector()
        self._selector.register(self.process.stdout, selectors.EVENT_READ)

    def send(self, message: dict[str, Any]) -> None:
        try:
            self.process.stdin.write((json.dumps(message) + "\n").encode("utf-8"))
            self.process.stdin.flush()
        except (BrokenPipeError, OSError):
            pass

    def receive(self, timeout: float) -> dict[str, Any] | None:
        """The next event, or None if none came within ``timeout`` seconds (or the process
        ended)."""
        deadline = time.monotonic() + timeout
        while b"\n" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0 or not self._selector.select(left):
                return None
            chunk = os.read(self.process.stdout.fileno(), 65536)
            if not chunk:
                return None
            self._buffer += chunk
        line, _, self._buffer = self._buffer.partition(b"\n")
        try:
            return json.loads(line.decode("utf-8", errors="replace"))
        except ValueError:
            return {"event": "garbled"}

    def close(self) -> None:
        if self.process.poll() is None:
            try:
                os.killpg(self.process.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                self.process.kill()
        self.process.wait()
        self._selector.close()
        for stream in (self.process.stdin, self.process.stdout):
            with contextlib.suppress(OSError):
                stream.close()
        self.workdir.cleanup()

    def __enter__(self) -> SandboxProcess:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


class InProcessSandbox:
    """The sandbox's code run in this process, for tests: the same protocol and the same time
    limit (from the main thread), but nothing kills a call stuck inside a library."""

    def __init__(self) -> None:
        from collections import deque

        self.events: Any = deque()
        self.box = None

    def write(self, text: str) -> None:  # the sandbox's protocol stream
        self.events.extend(json.loads(line) for line in text.splitlines() if line.strip())

    def flush(self) -> None:
        pass

    def send(self, message: dict[str, Any]) -> None:
        from tutor.labs import sandbox

        previous = signal.signal(signal.SIGALRM, sandbox._alarm)
        try:
            if self.box is None:
                self.box = sandbox.Sandbox(json.loads(json.dumps(message)), self)
                if self.box.load():
                    self.box.run_numpy()
            else:
                if message.get("jax"):
                    self.box.run_jax(list(message["jax"]))
                if message.get("stage2"):
                    self.box.run_stage2(list(message["stage2"]))
        finally:
            signal.signal(signal.SIGALRM, previous)

    def receive(self, timeout: float) -> dict[str, Any] | None:
        return self.events.popleft() if self.events else None

    def __enter__(self) -> InProcessSandbox:
        return self

    def __exit__(self, *exc: Any) -> None:
        pass


def _request(lab: Lab, path: Path, cases: list[Case], limit: float) -> dict[str, Any]:
    def call(i: int, c: Case) -> dict[str, Any]:
        out: dict[str, Any] = {"id": i, "function": c.function, "args": c.args}
        if c.scenario:
            out["scenario"] = c.scenario
        if c.stage != 1:
            out["stage"] = c.stage
        if c.limit is not None:
            out["limit"] = c.limit
        return out

    return {"path": str(path), "limit": limit,
            "functions": {f.name: {"params": [list(p) for p in f.params],
                                   "returns": list(f.returns)} for f in lab.functions},
            "calls": [call(i, c) for i, c in enumerate(cases)]}


def run(lab: Lab, path: Path | None = None, *, jax: str = "auto",
        limit: float | None = None, in_process: bool = False, stage2: bool = True) -> Report:
    """Check the learner's file for ``lab`` (their file in the labs folder unless ``path``).

    ``jax``: ``auto`` runs the jax.numpy check when every case passes, ``always`` runs it
    regardless (before training), ``never`` skips it. ``stage2`` runs a debug lab's second stage
    (its short training run) once every first-stage case passes; without it the lab cannot
    count as solved. ``in_process`` runs the code here instead of in the sandbox process (for
    tests; the UI and the CLI never do).
    """
    started = time.monotonic()
    path = Path(path) if path is not None else files.ensure(lab)
    limit = time_limit() if limit is None else limit
    report = Report(lab, path)
    try:
        source = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        report.load_error = f"cannot read {path}: {exc}"
        return report
    report.source = source
    report.syntax = syntax_error(source, path)
    if report.syntax:
        return report
    cases = cases_for(lab.name)
    with (InProcessSandbox() if in_process else SandboxProcess()) as box:
        box.send(_request(lab, path, cases, limit))
        first = box.receive(START_LIMIT + limit)
        if first is None or first.get("event") != "loaded":
            if first is None:
                report.load_error = (f"the file's top level did not finish within {limit:g} s "
                                     "(an endless loop outside the functions?)")
            elif first.get("event") == "load_error" and first["error"]["kind"] == "timeout":
                report.load_error = ("an endless loop outside the functions? The file's top "
                                     f"level ran for more than {limit:g} s"
                                     f"{at_line(first['error']['frames'])}")
            elif first.get("event") == "load_error":
                report.load_error = error_line(first["error"])
            else:
                report.load_error = "the sandbox process failed to start"
            return report
        results: dict[int, CaseResult] = {}
        numpy_values: dict[int, list] = {}
        first_stage = [i for i, c in enumerate(cases) if c.stage == 1]
        later = [i for i, c in enumerate(cases) if c.stage != 1]
        event = _collect(box, lab, cases, first_stage, results, numpy_values, limit)
        finished = event is not None and box.receive(limit + 3.0) is not None  # "numpy_done"
        passed_first = all(results[i].passed for i in first_stage)
        # "always" still skips code that passes nothing: there is nothing worth training
        want = not lab.debug and ((jax == "always" and any(r.passed for r in results.values()))
                                  or (jax == "auto" and passed_first))
        run_later = bool(later) and finished and passed_first and stage2
        follow: dict[str, Any] = {}
        if finished and want:
            follow["jax"] = [i for i in first_stage if cases[i].jax and i in numpy_values]
        if run_later:
            follow["stage2"] = later
        if follow.get("jax"):
            box.send(follow)
            report.jax = _run_jax(box, cases, numpy_values, limit, follow["jax"])
        elif finished and want:
            report.jax = JaxResult("skipped", "no case ran under numpy, so there is nothing "
                                   "to compare")
            box.send(follow)
        else:
            box.send(follow)
        if run_later:
            _collect(box, lab, cases, later, results, numpy_values, limit)
        for i in later:
            results.setdefault(i, CaseResult(cases[i], "skipped", problem=(
                "not run yet: it runs once every case above passes" if stage2
                else "not run: --quick skips it")))
        report.results = [results[i] for i in range(len(cases))]
        settle_mistakes(lab, report.results)
        if lab.debug and report.all_pass:
            report.jax = JaxResult("pass", "a debug lab's step is JAX already")
    report.seconds = time.monotonic() - started
    return report


def _collect(box, lab: Lab, cases: list[Case], ids: list[int], results: dict[int, CaseResult],
             values: dict[int, list], limit: float) -> dict[str, Any] | None:
    """Read the sandbox's results for the cases ``ids`` (in order) into ``results``; returns the
    last event (None if the sandbox stopped answering)."""
    event: dict[str, Any] | None = {}
    for _ in ids:
        pending = min(i for i in ids if i not in results)
        wait = (cases[pending].limit or limit) + 3.0
        event = box.receive(wait)
        if event is None or event.get("event") != "result":
            # the process is stuck past its own alarm (or gone): the next case is the culprit
            results[pending] = CaseResult(cases[pending], "timeout", problem=(
                f"an endless loop inside a library call? Stopped after "
                f"{cases[pending].limit or limit:g} s"))
            for i in ids:
                results.setdefault(i, CaseResult(cases[i], "skipped",
                                                 problem="not run: the sandbox was stopped"))
            return None
        i = int(event["id"])
        results[i] = judge(lab, cases[i], event)
        if "value" in event:
            values[i] = event["value"]
    return event


def _run_jax(box: SandboxProcess, cases: list[Case], numpy_values: dict[int, list],
             limit: float, ids: list[int]) -> JaxResult:
    ready = box.receive(JAX_START_LIMIT)
    if ready is None or ready.get("event") == "jax_missing":
        return JaxResult("missing", "jax is not installed here, so the jax.numpy check was skipped")
    for _ in ids:
        event = box.receive(max(limit, 20.0) + 5.0)
        if event is None:
            return JaxResult("fail", f"under jax.numpy a call did not finish within "
                             f"{max(limit, 20.0):g} s")
        i = int(event["id"])
        case = cases[i]
        if "error" in event:
            return jax_failure(case, event["error"])
        if not close(numpy_values[i], event["value"], JAX_REL_TOL, JAX_ABS_TOL):
            return JaxResult("fail", (
                f"{case.function} gives {show(event['value'])} under jax.numpy (float32) but "
                f"{show(numpy_values[i])} under numpy on “{case.label}”: does it call numpy "
                "directly instead of xp?"))
    return JaxResult("pass")
