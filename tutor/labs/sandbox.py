"""The process that runs a learner's lab file: ``python -m tutor.labs.sandbox``.

The learner's code never runs in the tutor's own process: an endless loop, a crash or a stray
``sys.exit`` here cannot freeze or end the UI. The parent (``tutor.labs.runner``) sends one JSON
request line on stdin and reads one JSON event per line from stdout:

    {"event": "loaded"}                      the file compiled and its top level ran
    {"event": "load_error", "error": E}      it did not (E as below)
    {"event": "result", "id": N, "value": [outputs...]}   or  ..., "error": E}
    {"event": "numpy_done"}                  then the parent answers with one more line:
                                             {"jax": [ids]} to run those calls under jax.numpy
                                             (jitted), or {} to stop
    {"event": "jax_ready"}, {"event": "jax_result", ...}, {"event": "done"}

E is ``{"kind", "type", "message", "frames": [[line, function, source], ...]}`` with the learner's
frames only; ``kind`` is ``todo`` (the template's NotImplementedError), ``timeout``, ``branch``
(a Python if/bool/float on a traced array), ``in_place`` (assigning into a jax array),
``numpy_call`` (numpy called on a traced array), ``mask`` (indexing with a boolean array) or
``error``. Each call runs under an alarm of
``limit`` seconds; after a timeout the function's other calls are skipped. The learner's prints
are captured and reported with the result, never mixed into the protocol.
"""

from __future__ import annotations

import io
import json
import os
import signal
import sys
import traceback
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
        self.namespace: dict[str, Any] = {}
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
            self._run_numpy_calls(np)
        self.send(event="numpy_done")

    def _run_numpy_calls(self, np) -> None:
        for call in self.calls:
            name = call["function"]
            if name in self.timed_out:
                self.send(event="result", id=call["id"], skipped="timeout")
                continue
            fn = self.namespace[name]

            def run(fn=fn, call=call, name=name):
                args = self.arguments(np, name, call["args"], np.float64)
                return self.outputs(name, fn(np, **args))

            value, printed, error = self.guarded(self.limit, run)
            if error is not None:
                if error["kind"] == "timeout":
                    self.timed_out.add(name)
                self.send(event="result", id=call["id"], error=error, printed=printed[:500])
            else:
                self.numpy_values[call["id"]] = value
                self.send(event="result", id=call["id"], value=value, printed=printed[:500])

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


def make_function(xp, spec: dict[str, Any], dtype):
    """A function argument from its description: v ↦ F·v, or a quadratic critic a ↦ Q(a)."""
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
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
