"""The process that runs a learner's lab file: ``python -m tutor.labs.sandbox``.

The learner's code never runs in the tutor's own process: an endless loop, a crash or a stray
``sys.exit`` here cannot freeze or end the UI. The parent (``tutor.labs.runner``) sends one JSON
request line on stdin and reads one JSON event per line from stdout:

    {"event": "loaded"}                      the file compiled and its top level ran
    {"event": "load_error", "error": E}      it did not (E as below)
    {"event": "result", "id": N, "value": [outputs...]}   or  ..., "error": E}
    {"event": "numpy_done"}                  then the parent answers with one more line:
                                             {"jax": [ids]} to run those calls under jax.numpy
                                             (jitted), {"stage2": [ids]} to run a debug lab's
                                             second stage (a short training run), or {} to stop
    {"event": "jax_ready"}, {"event": "jax_result", ...}, {"event": "done"}
    {"event": "result", ...} for each stage-2 call, then {"event": "stage2_done"}

A call is either one of the learner's functions with arguments (a write lab), or a *scenario*
(a debug lab): ``"scenario": "module:function"`` names trusted code of the checks, called with
the learner's file as a module and the call's arguments; it runs the learner's step on inputs it
builds here and returns ``{"value": [...], "expected": [...], "mistakes": {...}}`` (expected and
mistakes only where they can be known here alone). A call's ``"limit"`` replaces the time
limit for it (a training run needs more than one call's seconds); ``"stage": 2`` calls wait for
the parent's word.

E is ``{"kind", "type", "message", "frames": [[line, function, source], ...]}`` with the learner's
frames only; ``kind`` is ``todo`` (the template's NotImplementedError), ``timeout``, ``branch``
(a Python if/bool/float on a traced array), ``in_place`` (assigning into a jax array),
``numpy_call`` (numpy called on a traced array), ``mask`` (indexing with a boolean array),
``truth_value`` (Python's ``and``/``or``/``if``/``min``/``max`` on a numpy array of several
values) or ``error``. Each call runs under an alarm of
``limit`` seconds; after a timeout the function's other calls are skipped. The learner's prints
are captured and reported with the result, never mixed into the protocol.
"""

from __future__ import annotations

import importlib
import io
import json
import os
import signal
import sys
import traceback
import types
from contextlib import redirect_stdout
from typing import Any


class TimeUp(BaseException):
    """Raised inside the learner's code when its time is up (a BaseException, so the learner's
    own ``except Exception`` does not swallow it)."""


def _alarm(signum, frame):  # noqa: ARG001
    raise TimeUp


class Sandbox:
    def __init__(self, request: dict[str, Any], proto) -> None:
        self.path = request["path"]
        self.limit = float(request.get("limit", 3.0))
        self.functions = {name: [tuple(p) for p in spec["params"]]
                          for name, spec in request["functions"].items()}
        self.returns = {name: len(spec["returns"]) for name, spec in request["functions"].items()}
        self.calls = request["calls"]
        self.proto = proto
        self.module = types.ModuleType("learner_lab")
        self.namespace: dict[str, Any] = self.module.__dict__
        self.timed_out: set[str] = set()
        self.numpy_values: dict[int, Any] = {}

    # --- talking to the parent ------------------------------------------------------------
    def send(self, **event: Any) -> None:
        self.proto.write(json.dumps(event) + "\n")
        self.proto.flush()

    # --- running the learner's code -------------------------------------------------------
    def guarded(self, limit: float, run):
        """``run()`` under the alarm, its prints captured: (value, printed, error or None)."""
        printed = io.StringIO()
        signal.setitimer(signal.ITIMER_REAL, limit)
        try:
            with redirect_stdout(printed):
                value = run()
            return value, printed.getvalue(), None
        except TimeUp as exc:
            return None, printed.getvalue(), self.describe(exc, "timeout")
        except BaseException as exc:  # noqa: BLE001 - anything the learner's code raises
            return None, printed.getvalue(), self.describe(exc)
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)

    def describe(self, exc: BaseException, kind: str = "") -> dict[str, Any]:
        frames = [[f.lineno, f.name, (f.line or "").strip()]
                  for f in traceback.extract_tb(exc.__traceback__) if f.filename == self.path]
        if not kind:
            kind = classify(exc)
        message = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
        return {"kind": kind, "type": type(exc).__name__, "message": message[:400],
                "frames": frames[-6:]}

    def load(self) -> bool:
        with open(self.path, encoding="utf-8") as handle:
            source = handle.read()

        def run():
            code = compile(source, self.path, "exec")
            exec(code, self.namespace)  # noqa: S102 - running the learner's file is the point

        self.namespace.update({"__name__": "learner_lab", "__file__": self.path})
        _, printed, error = self.guarded(self.limit, run)
        if error is not None:
            self.send(event="load_error", error=error, printed=printed[:500])
            return False
        missing = [name for name in self.functions if not callable(self.namespace.get(name))]
        if missing:
            self.send(event="load_error", error={
                "kind": "missing", "type": "", "frames": [],
                "message": f"the file defines no function {missing[0]}"}, printed=printed[:500])
            return False
        self.send(event="loaded")
        return True

    def arguments(self, xp, name: str, args: dict[str, Any], dtype) -> dict[str, Any]:
        out = {}
        for param, kind in self.functions[name]:
            value = args[param]
            if kind == "array":
                out[param] = xp.asarray(value, dtype=dtype)
            elif kind == "float":
                out[param] = float(value)
            elif kind == "int":
                out[param] = int(value)
            else:
                out[param] = make_function(xp, value, dtype)
        return out

    def outputs(self, name: str, value: Any) -> list:
        import numpy as np

        n = self.returns[name]
        if n > 1:
            if not isinstance(value, tuple | list) or len(value) != n:
                got = f"{len(value)} values" if isinstance(value, tuple | list) else "one value"
                raise ValueError(f"{name} returned {got}; the lab expects {n} (a tuple)")
            values = list(value)
        else:
            values = [value]
        plain = []
        for v in values:
            if v is None:
                raise ValueError(f"{name} returned None: is a `return` missing?")
            array = np.asarray(v)
            if array.dtype == object:
                raise ValueError(f"{name} returned {type(v).__name__}, not numbers")
            plain.append(array.tolist())
        return plain

    def run_numpy(self) -> None:
        import numpy as np

        with np.errstate(all="ignore"):  # nan and ∞ are judged by the parent, not warned about
            self._run_calls(np, [c for c in self.calls if c.get("stage", 1) == 1])
        self.send(event="numpy_done")

    def run_stage2(self, ids: list[int]) -> None:
        import numpy as np

        by_id = {call["id"]: call for call in self.calls}
        with np.errstate(all="ignore"):
            self._run_calls(np, [by_id[i] for i in ids])
        self.send(event="stage2_done")

    def _run_calls(self, np, calls: list[dict[str, Any]]) -> None:
        for call in calls:
            name = call["function"]
            if name in self.timed_out:
                self.send(event="result", id=call["id"], skipped="timeout")
                continue
            extra: dict[str, Any] = {}
            if call.get("scenario"):
                def run(call=call, extra=extra):
                    outcome = run_scenario(call["scenario"], self.module, call["args"])
                    extra.update({k: v for k, v in outcome.items() if k != "value"})
                    return outcome["value"]
            else:
                fn = self.namespace[name]

                def run(fn=fn, call=call, name=name):
                    args = self.arguments(np, name, call["args"], np.float64)
                    return self.outputs(name, fn(np, **args))

            value, printed, error = self.guarded(float(call.get("limit") or self.limit), run)
            if error is not None:
                if error["kind"] == "timeout":
                    self.timed_out.add(name)
                self.send(event="result", id=call["id"], error=error, printed=printed[:500])
            else:
                self.numpy_values[call["id"]] = value
                self.send(event="result", id=call["id"], value=value, printed=printed[:500],
                          **extra)

    def run_jax(self, ids: list[int]) -> None:
        try:
            from algorithms.common.jax_setup import set_xla_flags

            set_xla_flags()
            import jax
            import jax.numpy as jnp
        except ImportError:
            self.send(event="jax_missing")
            return
        self.send(event="jax_ready")
        by_id = {call["id"]: call for call in self.calls}
        for i in ids:
            call = by_id[i]
            name = call["function"]
            fn = self.namespace[name]
            arrays = [p for p, kind in self.functions[name] if kind == "array"]

            def run(fn=fn, call=call, name=name, arrays=arrays):
                def traced(*values):
                    args = self.arguments(jnp, name, call["args"], jnp.float32)
                    args.update(zip(arrays, values, strict=True))
                    return fn(jnp, **args)

                inputs = [jnp.asarray(call["args"][p], dtype=jnp.float32) for p in arrays]
                return self.outputs(name, jax.jit(traced)(*inputs))

            # compiling is part of the call: give it more time than a numpy call
            value, printed, error = self.guarded(max(self.limit, 20.0), run)
            if error is not None:
                self.send(event="jax_result", id=i, error=error)
            else:
                self.send(event="jax_result", id=i, value=value)
        self.send(event="done")


def plain(value: Any) -> Any:
    """A scenario's output as JSON: arrays as (nested) lists, numpy scalars as Python numbers."""
    import numpy as np

    if isinstance(value, dict):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    array = np.asarray(value)
    return array.tolist() if array.dtype == bool else array.astype(float).tolist()


def run_scenario(name: str, module: types.ModuleType, args: dict[str, Any]) -> dict[str, Any]:
    """Call the checks' scenario ``name`` ("module:function") on the learner's module: its
    ``value`` (and ``expected``, ``mistakes`` if it gives them), made plain for JSON."""
    where, _, function = name.partition(":")
    outcome = getattr(importlib.import_module(where), function)(module, **args)
    if not isinstance(outcome, dict):
        outcome = {"value": outcome}
    out = {"value": plain(list(outcome["value"]))}
    if "expected" in outcome:
        out["expected"] = plain(list(outcome["expected"]))
    if "mistakes" in outcome:
        out["mistakes"] = {k: plain(list(v)) for k, v in outcome["mistakes"].items()}
    if "note" in outcome:
        out["note"] = str(outcome["note"])
    return out


def make_function(xp, spec: dict[str, Any], dtype):
    """A function argument from its description: v ↦ F·v, a quadratic critic a ↦ Q(a), or a
    line search's surrogate θ ↦ L(θ) and its KL θ ↦ KL̄(θ)."""
    if "surrogate" in spec:
        # L(θ) = c + gᵀd − ½ dᵀHd, d = θ − θ₀: the surrogate's gain bends down along a long step
        s = spec["surrogate"]
        g, h = xp.asarray(s["g"], dtype=dtype), xp.asarray(s["H"], dtype=dtype)
        theta0, c = xp.asarray(s["theta0"], dtype=dtype), float(s.get("c", 0.0))
        return lambda theta: c + xp.sum(g * (theta - theta0)) - 0.5 * xp.sum(
            (theta - theta0) * (h @ (theta - theta0)))
    if "kl" in spec:
        # KL(θ) = q·(1 + k·√(2q)), q = ½ dᵀFd: quadratic near θ₀, more than that further out
        s = spec["kl"]
        f, theta0 = xp.asarray(s["F"], dtype=dtype), xp.asarray(s["theta0"], dtype=dtype)
        k = float(s.get("cubic", 0.0))

        def kl(theta):
            q = 0.5 * xp.sum((theta - theta0) * (f @ (theta - theta0)))
            return q * (1.0 + k * xp.sqrt(2.0 * q))
        return kl
    if "matrix" in spec:
        matrix = xp.asarray(spec["matrix"], dtype=dtype)
        return lambda v: matrix @ v
    if "critic" in spec:
        critic = spec["critic"]
        target = xp.asarray(critic["target"], dtype=dtype)
        curvature = xp.asarray(critic["curvature"], dtype=dtype)
        peak = float(critic["c"])
        # Q(a) = c − ½ Σᵢ kᵢ (aᵢ − a*ᵢ)²
        return lambda a: peak - 0.5 * xp.sum(curvature * (a - target) ** 2)
    raise ValueError(f"unknown function argument {sorted(spec)}")


def classify(exc: BaseException) -> str:
    """What kind of jax.numpy trouble an exception is (or ``todo``/``error``)."""
    if isinstance(exc, NotImplementedError):
        return "todo"
    names = {cls.__name__ for cls in type(exc).__mro__}
    if names & {"TracerBoolConversionError", "ConcretizationTypeError",
                "TracerIntegerConversionError"}:
        return "branch"
    if "TracerArrayConversionError" in names:
        return "numpy_call"
    if "NonConcreteBooleanIndexError" in names:
        return "mask"
    text = str(exc)
    if isinstance(exc, ValueError) and "truth value of an array" in text:
        return "truth_value"
    if isinstance(exc, TypeError) and ("does not support item assignment" in text
                                       or "immutable" in text):
        return "in_place"
    return "error"


def main() -> int:
    # the protocol gets the real stdout; anything printed at the C level goes nowhere
    proto = os.fdopen(os.dup(1), "w", encoding="utf-8")
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    sys.stdout = io.StringIO()
    signal.signal(signal.SIGALRM, _alarm)
    request = json.loads(sys.stdin.readline())
    box = Sandbox(request, proto)
    if not box.load():
        return 0
    box.run_numpy()
    follow = json.loads(sys.stdin.readline() or "{}")
    if follow.get("jax"):
        box.run_jax(list(follow["jax"]))
    if follow.get("stage2"):
        box.run_stage2(list(follow["stage2"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
