"""A property-based fuzz of `tutor calc`: every calculator and every option of the registry, fed
numbers huge and tiny, nan and inf as text, Unicode digits, garbage, ragged lists and matrices.

Whatever comes in, a user sees either a result (exit 0) with no nan in it, and no ∞ except a KL
that the math makes infinite, or one line naming the problem (exit 2; one JSON object on stderr
with --json), never a traceback. In-process through Typer's CliRunner, with a fixed seed
(derandomize) and a bounded number of examples: about ten seconds of the suite.
"""

import json
import math
import re

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from calculators.registry import CALCULATORS, FLAG, FLOAT, FLOATS, GAUSSIANS, MATRIX
from tutor.cli.main import app

runner = CliRunner()

#: Examples per calculator: 9 calculators × this × ~6 ms an invocation.
EXAMPLES = 80
FUZZ = settings(derandomize=True, max_examples=EXAMPLES, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

# --- numbers as a careless or curious user types them --------------------------------------------

huge = st.floats(1e290, 1.7976931348623157e308) | st.floats(-1.7976931348623157e308, -1e290)
tiny = st.floats(5e-324, 1e-290) | st.floats(-1e-290, -5e-324)
moderate = st.floats(-10, 10, allow_nan=False)
any_float = st.floats(allow_nan=False, allow_infinity=False)
writings = st.sampled_from([repr, "{:g}".format, "{:.3e}".format, "{:.17g}".format,
                            lambda x: repr(x).replace("-", "−")])
SPECIAL = ["nan", "NaN", "-nan", "inf", "-inf", "Infinity", "1e400", "-1e400", "1e-400", "0", "-0",
           "0.0", "1_000", " 2 ", "", " ", "１", "𝟙", "١٢", "²", "½", "0x10", "1e", "e5", "--1", "+3",
           ".5", "5.", "−0.5", "1;2", "true", "abc", "1.5.2"]
garbage = st.text(max_size=6)


def written(floats: st.SearchStrategy) -> st.SearchStrategy:
    return st.tuples(floats, writings).map(lambda fw: fw[1](fw[0]))


numbers = st.one_of(written(moderate), written(huge), written(tiny), written(any_float),
                    st.sampled_from(SPECIAL), garbage)


def unit(lo: float = 0.0, hi: float = 1.0) -> st.SearchStrategy:
    return written(st.floats(lo, hi))


#: Any magnitude, from the smallest subnormal to the largest float, of either sign.
extreme = st.one_of(moderate, moderate, huge, tiny, any_float)
positive = st.one_of(st.floats(0.01, 10), st.floats(0.01, 10), huge.map(abs), tiny.map(abs),
                     st.floats(5e-324, 1e308))

#: For each number input, values in its domain (at any scale where the domain allows it).
PLAUSIBLE = {
    "eps": unit(0.001, 0.999), "gamma": unit(), "lam": unit(), "new": written(st.floats(5e-324, 1)),
    "old": written(st.floats(5e-324, 1)), "temperature": written(positive),
    "alpha": written(positive | st.just(0.0)), "delta": written(positive), "lr": written(positive),
    "noise": written(positive | st.just(0.0)), "noise_clip": written(positive),
    "low": unit(-2, 0), "high": unit(0.1, 2), "r": written(extreme),
}


@st.composite
def distribution(draw, n: int) -> str:
    """A probability vector of n entries: zeros, subnormal entries and rounding error included."""
    weights = draw(st.lists(st.sampled_from([0.0, 1.0]) | st.floats(0, 1) | tiny.map(abs),
                            min_size=n, max_size=n))
    total = math.fsum(weights)
    if total == 0:
        weights[0], total = 1.0, 1.0
    return ",".join(draw(writings)(w / total) for w in weights)


def listed(items: st.SearchStrategy, min_size: int = 0, max_size: int = 5) -> st.SearchStrategy:
    return st.lists(items, min_size=min_size, max_size=max_size).map(",".join)


number_lists = st.one_of(listed(numbers), listed(written(moderate)), listed(written(huge)),
                         st.sampled_from(["", ",", "1,,2", ",1", "1,", "1;2", "1,2;3,4"]))


@st.composite
def spd_matrix(draw, n: int) -> str:
    """A symmetric positive-definite n×n matrix at a scale from 1e−300 to 1e300."""
    scale = 10.0 ** draw(st.integers(-300, 300))
    diag = [scale * draw(st.floats(1.0, 10.0)) for _ in range(n)]
    off = {(i, j): scale * draw(st.floats(-0.2, 0.2)) for i in range(n) for j in range(i)}
    rows = [[diag[i] if i == j else off[max(i, j), min(i, j)] for j in range(n)] for i in range(n)]
    return ";".join(",".join(draw(writings)(x) for x in row) for row in rows)


@st.composite
def wild_matrix(draw) -> str:
    """A square matrix of any numbers, or ragged rows."""
    n = draw(st.integers(1, 4))
    if draw(st.booleans()):
        return ";".join(draw(number_lists) for _ in range(n))
    return ";".join(",".join(draw(numbers) for _ in range(n)) for _ in range(n))


def gaussian_text(n: int) -> st.SearchStrategy:
    """One Gaussian as MU,SIGMA (n = 1) or MU1,..;SIGMA1,.. (diagonal)."""
    mus = listed(written(extreme), n, n)
    sigmas = listed(written(positive), n, n)
    return st.tuples(mus, sigmas).map(lambda ms: ",".join(ms) if n == 1 else ";".join(ms))


def plausible(item, n: int) -> st.SearchStrategy:
    """A value in the input's domain, with lists of the length n shared by the invocation."""
    if item.kind is FLOAT:
        return PLAUSIBLE.get(item.name, written(extreme))
    if item.kind is FLOATS:
        if item.name in ("p", "q"):
            return distribution(max(n, 2))
        if item.name in ("logits", "logits_p", "logits_q"):
            return listed(written(extreme), max(n, 2), max(n, 2))
        if item.name in ("curvature", "gaussian", "r"):
            return listed(written(positive), n, n)
        if item.name == "grad":  # the matrix brings the extreme scale
            return listed(written(moderate | tiny), n, n)
        return listed(written(extreme), n, n)
    if item.kind is MATRIX:
        return spd_matrix(n)
    if item.kind is GAUSSIANS:
        return st.tuples(gaussian_text(n), gaussian_text(n))
    raise AssertionError(item.kind)


def wild(item) -> st.SearchStrategy:
    """Anything at all of the input's kind: garbage, nan, Unicode digits, ragged lists."""
    if item.kind is FLOAT:
        return numbers
    if item.kind is FLOATS:
        return number_lists
    if item.kind is MATRIX:
        return wild_matrix()
    if item.kind is GAUSSIANS:
        return st.tuples(numbers | number_lists, numbers | number_lists)
    raise AssertionError(item.kind)


#: Inputs that belong together, (always given, given or not), so that a draw often reaches the
#: calculation, not only a rule between inputs. A calculator not listed has one family.
FAMILIES = {
    "ratio": ((("new", "old"), ("eps",)), (("logp_new", "logp_old"), ("eps",))),
    "kl": ((("p", "q"), ("normalize", "bits")), (("logits_p", "logits_q"), ("temperature", "bits")),
           (("gaussian",), ("bits",))),
    "entropy": ((("p",), ("alpha", "normalize", "bits")),
                (("logits",), ("temperature", "alpha", "bits")), (("gaussian",), ("mu", "alpha"))),
    "td3-target": (((), ("gamma", "done")),
                   (("mu_next",), ("gamma", "done", "noise", "noise_clip", "z", "low", "high"))),
}


@st.composite
def invocation(draw, name: str) -> list[str]:
    """`tutor calc NAME ...` arguments: one family of inputs, now and then one input dropped and
    one from outside added, with values in their domains at any scale, and a share of wild ones
    that changes per draw."""
    calc = CALCULATORS[name]
    optional = tuple(i.name for i in calc.inputs if not i.required)
    core, maybe = draw(st.sampled_from(FAMILIES.get(name, (((), optional),))))
    given = {i.name for i in calc.inputs if i.required} | set(core)
    given |= {n for n in maybe if draw(st.booleans())}
    if draw(st.booleans()) and draw(st.booleans()) and draw(st.booleans()):
        given.discard(draw(st.sampled_from(sorted(given))))
    if draw(st.booleans()) and draw(st.booleans()) and draw(st.booleans()):
        given.add(draw(st.sampled_from([i.name for i in calc.inputs])))
    n = draw(st.integers(1, 4))
    wildness = draw(st.sampled_from([0.0, 0.0, 0.0, 0.1, 0.4]))
    args = [name]
    for item in calc.inputs:
        if item.name not in given:
            continue
        if item.kind is FLAG:
            args.append(item.flag)
            continue
        value = draw(wild(item) if draw(st.floats(0, 1)) < wildness else plausible(item, n))
        args += [item.flag, *value] if item.kind is GAUSSIANS else [item.flag, value]
    return args + draw(st.sampled_from([[], ["--plain"], ["--json"]]))


# --- what a user must see -------------------------------------------------------------------------

NAN = re.compile(r"\bnan\b", re.IGNORECASE)


def _numbers_in(value):
    if isinstance(value, list):
        for v in value:
            yield from _numbers_in(v)
    else:
        yield value


def check(args: list[str]) -> None:
    name = args[0]
    result = runner.invoke(app, ["calc", *args])
    shown = f"tutor calc {' '.join(args)}\nstdout: {result.stdout!r}\nstderr: {result.stderr!r}"
    assert result.exception is None or isinstance(result.exception, SystemExit), (
        f"{shown}\n{result.exception!r}")
    assert result.exit_code in (0, 2), shown
    assert "Traceback" not in result.stdout + result.stderr, shown
    as_json = "--json" in args
    if result.exit_code == 2:
        assert result.stdout == "", shown
        lines = result.stderr.strip().splitlines()
        assert len(lines) == 1, shown
        if as_json:
            error = json.loads(lines[0])["error"]
            assert set(error) == {"option", "message"} and error["message"], shown
        else:
            assert lines[0].startswith("tutor: error: ") and lines[0] != "tutor: error: ", shown
        return
    unbounded = CALCULATORS[name].unbounded
    if as_json:
        data = json.loads(result.stdout)
        for step in data["steps"]:
            # a non-finite value is written "inf", "-inf" or "nan" (the KL asymmetry ∞ − ∞)
            if any(v in ("nan", "inf", "-inf") for v in _numbers_in(step["value"])):
                assert step["key"].startswith(unbounded), (step, shown)
            assert not NAN.search(step["display"]), (step, shown)
        assert not NAN.search(data["result"]["display"] + data["meaning"]), shown
    else:
        assert not NAN.search(result.stdout), shown
        if not unbounded:
            assert "∞" not in result.stdout, shown


@pytest.mark.parametrize("name", sorted(CALCULATORS))
def test_fuzz_calc_command(name):
    @FUZZ
    @given(invocation(name))
    def fuzz(args):
        check(args)

    fuzz()


# --- the examples of issue 14, each once, as a user typed them ---------------------------------

ISSUE_14 = [
    ["kl", "--gaussian", "0,1", "0,1e-200"],
    ["kl", "--gaussian", "0,1e200", "0,1"],
    ["entropy", "--gaussian", "1e-200"],
    ["entropy", "--gaussian", "1e200"],
    ["npg", "--fisher", "1e308", "--grad", "10"],
    ["npg", "--fisher", "1", "--grad", "1e200"],
    ["action-grad", "--action", "1e200", "--target", "0", "--curvature", "1"],
    ["action-grad", "--action", "0", "--target", "1", "--curvature", "1e308"],
    ["entropy", "--logits", "1,2", "--temperature", "1e-308"],
    ["kl", "--logits-p", "0,1000", "--logits-q", "1000,0"],
    ["kl", "--p", "1,0", "--q", "0.5,0.5"],
    ["kl", "--p", "1,0", "--q", "0,1"],
    ["clip", "--r", "１", "--adv", "2"],
    ["clip", "--r", "𝟙", "--adv", "2"],
]


@pytest.mark.parametrize("args", ISSUE_14, ids=lambda a: " ".join(a))
@pytest.mark.parametrize("mode", [[], ["--json"]])
def test_issue_14_examples_pass_the_fuzz_checks(args, mode):
    check([*args, *mode])
