"""Every calculator declared once: its inputs, the rules between them, and the function it runs.

The command line (``tutor calc``), the chapters' ``{{ kind arg=value }}`` references and ``:::``
directives, and the TUI's calculator screen are all built from ``CALCULATORS``, so each front end
has every input with the same name, default and help, and text becomes a value in one place:

    >>> from calculators.registry import calculator, parse_line
    >>> name, args = parse_line("clip r=1.5 adv=2")
    >>> calculator(name).run(args).value()
    2.4

An input is named as in the chapters (``logp_new``); its command-line flag is the same name with
dashes (``--logp-new``). Values arrive as text (``"0.5,0.5"``), as a pair of texts for a pair of
Gaussians, or as ``True`` for a flag given on the command line; every bad value raises
``CalcInputError`` naming the input. Standard library only; a calculator's module is imported
when it runs. The declarations are named tuples, not dataclasses: they are built on every
start of ``tutor calc``, and a named tuple class costs a fifth of a frozen dataclass's.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

from calculators import checks
from calculators.checks import CalcInputError

if TYPE_CHECKING:  # pragma: no cover
    from calculators.derivation import Derivation


def flag_of(name: str) -> str:
    """The command-line spelling of an input: ``logp_new`` → ``--logp-new``."""
    return "--" + name.replace("_", "-")


def line_spelling(text: str) -> str:
    """Rewrite flags in a help text or message as the line syntax names them: ``--logp-new`` →
    ``logp_new``, for the chapters and the TUI."""
    return re.sub(r"--([a-z][a-z0-9-]*)", lambda m: m.group(1).replace("-", "_"), text)


# --- reading text ---------------------------------------------------------------------------------


def _read_number(param: str, item: str, in_list: bool = False) -> float:
    """One number as a user writes it: ASCII digits (``−`` may stand for ``-``), finite."""
    word = item.strip().replace("−", "-")
    where = " (lists are comma-separated)" if in_list else ""
    if not word:
        raise CalcInputError(param, f"expected a number, got an empty item{where}" if in_list
                             else "expected a number, got nothing")
    if not word.isascii():  # float() would read '１' and '𝟙'; the training CLI refuses them too
        raise CalcInputError(param, f"must be a number written with ASCII digits, not {item.strip()!r}")
    try:
        x = float(word)
    except ValueError:
        raise CalcInputError(param, f"expected a number, got {item.strip()!r}{where}") from None
    if math.isnan(x) or (math.isinf(x) and "inf" in word.lower()):
        raise CalcInputError(param, f"must be a finite number, got {item.strip()!r}")
    if math.isinf(x):
        raise CalcInputError(param, f"{item.strip()!r} is beyond the float range (±1.8e308)")
    return x


def _number(param: str, text: str) -> float:
    return _read_number(param, text)


def _numbers(param: str, text: str) -> list[float]:
    return [_read_number(param, item, in_list=True) for item in text.split(",")]


def _matrix(param: str, text: str) -> list[list[float]]:
    return [_numbers(param, row) for row in text.split(";")]


_TRUE, _FALSE = ("true", "yes", "1", "on"), ("false", "no", "0", "off")


def _flag(param: str, text: str | bool) -> bool:
    if isinstance(text, bool):
        return text
    word = text.strip().lower()
    if word in _TRUE or word in _FALSE:
        return word in _TRUE
    raise CalcInputError(param, f"expected true or false (or 1/0, yes/no), got {text!r}")


def _gaussian(param: str, text: str) -> tuple[list[float], list[float]]:
    """'MU,SIGMA' for one dimension, or 'MU1,MU2;SIGMA1,SIGMA2' for a diagonal Gaussian."""
    if ";" in text:
        mu_text, _, sigma_text = text.partition(";")
        mu, sigma = _numbers(param, mu_text), _numbers(param, sigma_text)
        if len(mu) != len(sigma):
            raise CalcInputError(param, "the mean and sigma vectors must have equal length")
        return mu, sigma
    values = _numbers(param, text)
    if len(values) != 2:
        raise CalcInputError(param, "write MU,SIGMA (or MU1,MU2;SIGMA1,SIGMA2 for a diagonal Gaussian)")
    return [values[0]], [values[1]]


def _gaussians(param: str, value: str | Sequence[str]) -> tuple[tuple[list[float], list[float]], ...]:
    """Two Gaussians: two texts from the command line, or one text with a space in a line."""
    texts = value.split() if isinstance(value, str) else list(value)
    if len(texts) != 2:
        raise CalcInputError(param, 'give two Gaussians, MU1,SIGMA1 MU2,SIGMA2 (in a line, quoted: '
                             'gaussian="0,1 1,2")')
    return tuple(_gaussian(param, t) for t in texts)


class Kind(NamedTuple):
    """One sort of input: how it is read from text, shown in ``--help`` and described."""

    name: str
    read: Callable[[str, Any], Any]  # (input name, text) -> value; raises CalcInputError
    metavar: str  # in --help
    describe: str  # in the TUI's list of inputs ("" for a plain number)
    words: int = 1  # how many command-line words it takes (0 for a flag)


FLOAT = Kind("float", _number, "<float>", "")
FLOATS = Kind("floats", _numbers, "<list>", "comma list")
MATRIX = Kind("matrix", _matrix, "<matrix>", "rows split by ';'")
FLAG = Kind("flag", _flag, "", "a switch: the name alone", words=0)
GAUSSIANS = Kind("gaussians", _gaussians, "<p q>", 'quoted pair: "0,1 1,2"', words=2)


class Input(NamedTuple):
    """One input of a calculator. ``default`` is a value (not text); None means "not given"."""

    name: str
    kind: Kind
    help: str
    default: Any = None
    required: bool = False

    @property
    def flag(self) -> str:
        return flag_of(self.name)

    def read(self, value: Any) -> Any:
        return self.kind.read(self.name, value)

    def default_text(self) -> str:
        """The default as a user would write it ("" if there is none)."""
        if self.default is None or self.kind is FLAG:
            return ""
        return str(self.default)


# --- rules between inputs -------------------------------------------------------------------------


def _either(names: Sequence[str], joiner: str) -> str:
    flags = [flag_of(n) for n in names]
    return flags[0] if len(flags) == 1 else ", ".join(flags[:-1]) + f" {joiner} " + flags[-1]


class Needs(NamedTuple):
    """Any of ``inputs`` makes sense only with every one of ``needs`` given too."""

    inputs: tuple[str, ...]
    needs: tuple[str, ...]
    why: str

    def check(self, given: set[str]) -> None:
        used = [name for name in self.inputs if name in given]
        if used and not all(name in given for name in self.needs):
            raise CalcInputError(used[0], f"{self.why}: give {_either(self.needs, 'and')}")


class Excludes(NamedTuple):
    """``input`` cannot be combined with any of ``others``."""

    input: str
    others: tuple[str, ...]
    why: str

    def check(self, given: set[str]) -> None:
        clash = [name for name in self.others if name in given]
        if self.input in given and clash:
            raise CalcInputError(self.input,
                                 f"cannot be combined with {_either(clash, 'or')} ({self.why})")


# --- calculators ----------------------------------------------------------------------------------


class Calculator(NamedTuple):
    """A calculator as every front end sees it: name, inputs, rules, examples and its function.

    ``work`` receives every input by name (defaults filled in, None where an optional input was
    not given) and returns the Derivation. ``examples`` are written in the line syntax of the
    chapters and the TUI; the CLI's ``--help`` shows them as flags.
    """

    name: str
    summary: str
    inputs: tuple[Input, ...]
    work: Callable[[dict[str, Any]], Derivation]
    examples: tuple[str, ...]
    rules: tuple[Needs | Excludes, ...] = ()
    #: steps (keys, or their beginnings) whose value may be ±∞ or undefined because the math
    #: says so, as a KL where q is 0; any other step that is not finite is an overflow
    unbounded: tuple[str, ...] = ()

    def input(self, name: str) -> Input:
        for item in self.inputs:
            if item.name == name:
                return item
        names = ", ".join(i.name for i in self.inputs)
        raise CalcInputError(name, f"{self.name} has no input {name!r}; its inputs: {names}")

    def read(self, given: Mapping[str, Any]) -> dict[str, Any]:
        """Every input's value: the given ones read from text, the others their defaults."""
        values = {name: self.input(name).read(text) for name, text in given.items()}
        for item in self.inputs:
            if item.name not in values:
                if item.required:
                    raise CalcInputError(item.name, f"is required ({item.help.rstrip('.')})")
                values[item.name] = False if item.kind is FLAG else item.default
        for rule in self.rules:
            rule.check(set(given))
        return values

    def run(self, given: Mapping[str, Any]) -> Derivation:
        """Read the given inputs (text, or True for a flag) and work the calculation.

        A calculator reports its own overflows, naming the input; should one slip through, a step
        that is not finite is still refused here, never shown as ∞ or nan.
        """
        values = self.read(given)
        derivation = self.work(values)
        for d in (derivation, *derivation.children):
            for step in d.steps:
                if not step.key.startswith(self.unbounded) and not _finite(step.value):
                    numbers = {name: list(_flat(values[name])) for name in given}
                    raise checks.beyond_range(step.formula or step.label,
                                              {k: v for k, v in numbers.items() if v} or {"": []})
        return derivation

    def cli_example(self, line: str) -> str:
        """An example line (``clip r=1.5 adv=2``) as a command (``tutor calc clip --r 1.5 --adv 2``)."""
        name, args = parse_line(line)
        words = ["tutor", "calc", name]
        for key, text in args.items():
            item = self.input(key)
            if item.kind is FLAG:
                words += [item.flag] if _flag(key, text) else []
            elif item.kind.words == 2:
                words += [item.flag, *text.split()]
            else:
                words += [item.flag, f'"{text}"' if ";" in text or " " in text else text]
        return " ".join(words)


def _flat(value: Any) -> Iterator[float]:
    """The numbers in an input's value: a number, a list, a matrix or a pair of Gaussians."""
    if isinstance(value, bool):
        return
    if isinstance(value, int | float):
        yield float(value)
    elif isinstance(value, list | tuple):
        for item in value:
            yield from _flat(item)


def _finite(value: Any) -> bool:
    return all(math.isfinite(x) for x in _flat(value))


def parse_line(text: str) -> tuple[str, dict[str, str]]:
    """``'kl p=0.5,0.5 q=0.9,0.1 bits'`` → ``('kl', {'p': '0.5,0.5', 'q': '0.9,0.1', 'bits': 'true'})``.

    Words are split as a shell would, so a value with a space is quoted: ``gaussian="0,1 1,2"``.
    A word without ``=`` is a flag set to true.
    """
    words = split_words(text)
    if not words:
        raise CalcInputError("", "the line is empty: write a calculator's name and its inputs")
    return words[0], parse_words(words[1:])


def split_words(text: str) -> list[str]:
    """Split a line into words as a shell would (quotes group, a backslash escapes)."""
    if not any(c in text for c in "\"'\\"):
        return text.split()  # what shlex gives without quotes or escapes, without importing it
    import shlex

    try:
        return shlex.split(text)
    except ValueError as exc:  # an unbalanced quote
        raise CalcInputError("", f"cannot read the line: {exc}") from None


def parse_words(words: Sequence[str]) -> dict[str, str]:
    args: dict[str, str] = {}
    for word in words:
        key, eq, value = word.partition("=")
        args[key] = value if eq else "true"
    return args


# The functions behind each calculator: they only route inputs to calculators' modules.


def _ratio(v: dict[str, Any]) -> Derivation:
    from calculators.policy import ratio

    return ratio(v["new"], v["old"], logp_new=v["logp_new"], logp_old=v["logp_old"], eps=v["eps"])


def _clip(v: dict[str, Any]) -> Derivation:
    from calculators.policy import clip, clip_table

    rs = v["r"]
    return clip(rs[0], v["adv"], v["eps"]) if len(rs) == 1 else clip_table(rs, v["adv"], v["eps"])


def _kl(v: dict[str, Any]) -> Derivation:
    from calculators.information import kl, kl_gaussian

    if v["gaussian"] is not None:
        (mu1, sigma1), (mu2, sigma2) = v["gaussian"]
        return kl_gaussian(mu1, sigma1, mu2, sigma2, bits=v["bits"])
    return kl(v["p"], v["q"], logits_p=v["logits_p"], logits_q=v["logits_q"],
              temperature=v["temperature"], bits=v["bits"], normalize=v["normalize"])


def _entropy(v: dict[str, Any]) -> Derivation:
    from calculators.information import entropy, entropy_gaussian

    if v["gaussian"] is not None:
        return entropy_gaussian(v["gaussian"], mu=v["mu"], alpha=v["alpha"])
    return entropy(v["p"], logits=v["logits"], temperature=v["temperature"], alpha=v["alpha"],
                   normalize=v["normalize"], bits=v["bits"])


def _returns(v: dict[str, Any]) -> Derivation:
    from calculators.advantages import returns

    return returns(v["rewards"], v["values"], v["gamma"], v["lam"], v["last_value"])


def _npg(v: dict[str, Any]) -> Derivation:
    from calculators.natural_gradient import npg

    return npg(v["fisher"], v["grad"], v["delta"], v["alpha"])


def _td3_target(v: dict[str, Any]) -> Derivation:
    from calculators.targets import td3_target

    return td3_target(v["r"], v["gamma"], v["q1"], v["q2"], v["done"], mu_next=v["mu_next"],
                      noise=v["noise"], noise_clip=v["noise_clip"], z=v["z"], low=v["low"],
                      high=v["high"])


def _sac_target(v: dict[str, Any]) -> Derivation:
    from calculators.targets import sac_target

    return sac_target(v["r"], v["gamma"], v["q1"], v["q2"], v["alpha"], v["logp"], v["done"])


def _ppo_loss(v: dict[str, Any]) -> Derivation:
    from calculators.policy import ppo_loss

    return ppo_loss(v["r"], v["adv"], v["value"], v["ret"], v["eps"], entropy=v["entropy"],
                    vf_coef=v["vf_coef"], ent_coef=v["ent_coef"])


def _ratios(v: dict[str, Any]) -> Derivation:
    from calculators.policy import ratio_batch

    return ratio_batch(v["r"], v["eps"], v["target_kl"])


def _squash(v: dict[str, Any]) -> Derivation:
    from calculators.temperature import squash

    return squash(v["u"], v["mu"], v["sigma"])


def _sac_alpha(v: dict[str, Any]) -> Derivation:
    from calculators.temperature import alpha_step

    return alpha_step(v["alpha"], v["logp"], v["dim"], v["target"], v["lr"])


def _action_grad(v: dict[str, Any]) -> Derivation:
    from calculators.critic import action_grad

    return action_grad(v["action"], v["target"], v["curvature"], c=v["c"], lr=v["lr"])


def _cg(v: dict[str, Any]) -> Derivation:
    from calculators.iterative import conjugate_gradient

    return conjugate_gradient(v["fisher"], v["grad"], v["iters"])


def _line_search(v: dict[str, Any]) -> Derivation:
    from calculators.iterative import line_search_model

    return line_search_model(v["slope"], v["curvature"], v["kl"], v["delta"], v["growth"],
                             v["shrink"], v["backtracks"])


def _ppo_batch(v: dict[str, Any]) -> Derivation:
    from calculators.losses import ppo_batch

    return ppo_batch(v["logp_new"], v["logp_old"], v["adv"], v["value"], v["ret"], v["entropy"],
                     v["eps"], v["vf_coef"], v["ent_coef"], v["raw"])


def _pg_loss(v: dict[str, Any]) -> Derivation:
    from calculators.losses import policy_gradient

    return policy_gradient(v["rewards"], v["logp"], v["dones"], v["values"], v["gamma"],
                           v["last_value"])


def _twin_td(v: dict[str, Any]) -> Derivation:
    from calculators.losses import twin_td

    return twin_td(v["r"], v["q1"], v["q2"], v["q1_next"], v["q2_next"], v["gamma"], v["done"])


def _polyak(v: dict[str, Any]) -> Derivation:
    from calculators.losses import polyak

    return polyak(v["target"], v["online"], v["tau"])


_EPS = Input("eps", FLOAT, "Clip range ε in (0, 1).", 0.2)
_GAMMA = Input("gamma", FLOAT, "Discount γ in [0, 1].", 0.99)
_TEMPERATURE = Input("temperature", FLOAT, "Softmax temperature T > 0.", 1.0)
_BITS = Input("bits", FLAG, "Report in bits instead of nats.")
_DONE = Input("done", FLAG, "s′ is terminal: no bootstrap (a time-limit cut is not terminal).")

_ALL = (
    Calculator(
        "ratio", "The importance ratio r = πnew/πold against the band [1−ε, 1+ε].",
        (Input("new", FLOAT, "πnew(a|s), a probability in (0, 1]."),
         Input("old", FLOAT, "πold(a|s), a probability in (0, 1]."),
         Input("logp_new", FLOAT, "log πnew(a|s) instead of --new."),
         Input("logp_old", FLOAT, "log πold(a|s) instead of --old."),
         _EPS),
        _ratio, ("ratio new=0.99 old=0.05",),
    ),
    Calculator(
        "clip", "PPO's clipped objective min(r·A, clip(r, 1−ε, 1+ε)·A), which term won, and ∂L/∂r.",
        (Input("r", FLOATS, "Ratio r > 0, or a comma list for a sweep table.", required=True),
         Input("adv", FLOAT, "Advantage A.", required=True),
         _EPS),
        _clip, ("clip r=1.5 adv=2", "clip r=0.9,1.0,1.1,1.2,1.5,2.0 adv=2"),
    ),
    Calculator(
        "ppo-loss", "PPO's whole loss for one sample: −L_CLIP + c_v·½(V − R̂)² − c_H·H.",
        (Input("r", FLOAT, "Ratio r > 0.", required=True),
         Input("adv", FLOAT, "Advantage A.", required=True),
         Input("value", FLOAT, "The critic's V(s).", required=True),
         Input("ret", FLOAT, "The return target R̂ for V(s).", required=True),
         _EPS,
         Input("entropy", FLOAT, "Entropy H of π(·|s), in nats.", 0.0),
         Input("vf_coef", FLOAT, "Weight c_v ≥ 0 of the value loss.", 0.5),
         Input("ent_coef", FLOAT, "Weight c_H ≥ 0 of the entropy bonus.", 0.0)),
        _ppo_loss, ("ppo-loss r=1.5 adv=2 value=0.8 ret=1.2 entropy=0.6 ent_coef=0.01",),
    ),
    Calculator(
        "ratios", "A minibatch of ratios as PPO watches it: clip fraction and approximate KL.",
        (Input("r", FLOATS, "Ratios r > 0 of a minibatch, comma-separated.", required=True),
         _EPS,
         Input("target_kl", FLOAT, "PPO's target_kl: stop the epochs when the KL passes it.")),
        _ratios, ("ratios r=0.7,0.95,1.1,1.35 eps=0.2 target_kl=0.02",),
    ),
    Calculator(
        "kl", "KL(p‖q) term by term, with KL(q‖p) beside it to show the asymmetry.",
        (Input("p", FLOATS, "Probabilities p, e.g. 0.5,0.5."),
         Input("q", FLOATS, "Probabilities q, e.g. 0.9,0.1."),
         Input("logits_p", FLOATS, "Logits for p (softmax with --temperature)."),
         Input("logits_q", FLOATS, "Logits for q."),
         _TEMPERATURE,
         Input("gaussian", GAUSSIANS, "Two Gaussians: MU1,SIGMA1 MU2,SIGMA2 (diagonal: M,M;S,S)."),
         _BITS,
         Input("normalize", FLAG, "Rescale p and q to sum to 1.")),
        _kl, ("kl p=0.5,0.5 q=0.9,0.1", 'kl gaussian="0,1 1,2"'),
        rules=(
            Excludes("gaussian", ("p", "q", "logits_p", "logits_q", "temperature", "normalize"),
                     "two Gaussians are given by their means and spreads"),
            Needs(("temperature",), ("logits_p", "logits_q"), "the temperature divides logits"),
            Needs(("normalize",), ("p", "q"), "--normalize rescales probabilities"),
        ),
        unbounded=("pq_term_", "qp_term_", "kl_pq", "kl_qp", "asymmetry"),
    ),
    Calculator(
        "entropy", "Entropy H = −Σ p ln p term by term, ln n as its ceiling, and SAC's bonus αH.",
        (Input("p", FLOATS, "Probabilities, e.g. 0.9,0.05,0.05."),
         Input("logits", FLOATS, "Logits, put through softmax(z / T)."),
         _TEMPERATURE,
         Input("alpha", FLOAT, "SAC temperature α: adds the bonus αH."),
         Input("gaussian", FLOATS, "σ of a diagonal Gaussian: SIGMA[,SIGMA..]."),
         Input("mu", FLOATS, "Means for --gaussian (for the tanh-squashed entropy)."),
         Input("normalize", FLAG, "Rescale p to sum to 1."),
         _BITS),
        _entropy, ("entropy p=0.9,0.05,0.05 alpha=0.2",),
        rules=(
            Excludes("gaussian", ("p", "logits", "temperature", "normalize"),
                     "a Gaussian is given by its spreads"),
            Excludes("gaussian", ("bits",), "a Gaussian's entropy is worked in nats"),
            Needs(("mu",), ("gaussian",), "the means belong to a Gaussian"),
            Needs(("temperature",), ("logits",), "the temperature divides logits"),
            Needs(("normalize",), ("p",), "--normalize rescales probabilities"),
        ),
    ),
    Calculator(
        "returns", "Discounted returns, TD errors δt and GAE advantages, backward in time.",
        (Input("rewards", FLOATS, "Rewards r0,r1,... of one trajectory.", required=True),
         Input("values", FLOATS, "Critic values V(s0),V(s1),... (same length)."),
         _GAMMA,
         Input("lam", FLOAT, "GAE λ in [0, 1].", 0.95),
         Input("last_value", FLOAT, "V(s_T) after the last reward (0 if it ended).", 0.0)),
        _returns, ("returns rewards=1,0,1 values=0.5,0.4,0.3 gamma=0.99 lam=0.95",),
    ),
    Calculator(
        "npg", "F⁻¹g, the vanilla and natural steps with their KL ½ΔθᵀFΔθ, and TRPO's largest step.",
        (Input("fisher", MATRIX, "Fisher matrix F, rows separated by ';'.", required=True),
         Input("grad", FLOATS, "Policy gradient g.", required=True),
         Input("delta", FLOAT, "KL budget δ > 0.", 0.01),
         Input("alpha", FLOAT, "Step size α for the vanilla and natural steps.", 0.1)),
        _npg, ("npg fisher=4,0;0,0.5 grad=1,1 delta=0.01",),
    ),
    Calculator(
        "td3-target",
        "TD3's target r + γ(1−d)·min(Q1′, Q2′), with target-policy smoothing if --mu-next is given.",
        (Input("r", FLOAT, "Reward r.", required=True),
         _GAMMA,
         Input("q1", FLOAT, "Q1′(s′, ã) from the first target critic.", required=True),
         Input("q2", FLOAT, "Q2′(s′, ã) from the second target critic.", required=True),
         _DONE,
         Input("mu_next", FLOAT, "Target actor's action μ′(s′), to smooth."),
         Input("noise", FLOAT, "Target-policy noise σ.", 0.2),
         Input("noise_clip", FLOAT, "Noise clip c.", 0.5),
         Input("z", FLOAT, "A standard-normal draw z, so ε = σ·z.", 0.0),
         Input("low", FLOAT, "Lowest action.", -1.0),
         Input("high", FLOAT, "Highest action.", 1.0)),
        _td3_target, ("td3-target r=1 gamma=0.99 q1=10 q2=9 mu_next=0.3 noise=0.2 z=1.5",),
        rules=(Needs(("noise", "noise_clip", "z", "low", "high"), ("mu_next",),
                     "smoothing needs the target action μ′(s′)"),),
    ),
    Calculator(
        "sac-target", "SAC's soft target r + γ(1−d)·(min(Q1′, Q2′) − α log π(a′|s′)).",
        (Input("r", FLOAT, "Reward r.", required=True),
         _GAMMA,
         Input("q1", FLOAT, "Q1′(s′, a′).", required=True),
         Input("q2", FLOAT, "Q2′(s′, a′).", required=True),
         Input("alpha", FLOAT, "Temperature α ≥ 0.", required=True),
         Input("logp", FLOAT, "log π(a′|s′) of the sampled next action.", required=True),
         _DONE),
        _sac_target, ("sac-target r=1 gamma=0.99 q1=10 q2=9 alpha=0.2 logp=-1.2",),
    ),
    Calculator(
        "squash", "SAC's tanh-squashed Gaussian: log π(a) = log N(u; μ, σ²) − ln(1 − tanh²u).",
        (Input("u", FLOAT, "The Gaussian sample u before the squash.", required=True),
         Input("mu", FLOAT, "Mean μ of the Gaussian.", 0.0),
         Input("sigma", FLOAT, "Spread σ > 0 of the Gaussian.", 1.0)),
        _squash, ("squash u=1.5 mu=0.5 sigma=0.8",),
    ),
    Calculator(
        "sac-alpha", "One step on SAC's temperature: L(α) = −log α·(log π + H̄), H̄ = −dim(A).",
        (Input("alpha", FLOAT, "The temperature α > 0 before the step.", required=True),
         Input("logp", FLOAT, "log π(a|s) of a sampled action.", required=True),
         Input("dim", FLOAT, "Action dimensions: the target entropy is −dim.", 1.0),
         Input("target", FLOAT, "A target entropy H̄ instead of −dim."),
         Input("lr", FLOAT, "Step size η on log α.", 0.01)),
        _sac_alpha, ("sac-alpha alpha=0.2 logp=0.4 dim=1 lr=0.1",),
        rules=(Excludes("target", ("dim",), "the target entropy is −dim unless given"),),
    ),
    Calculator(
        "action-grad",
        "∇aQ of a quadratic critic Q = c − ½Σkᵢ(aᵢ − a*ᵢ)², analytic and by finite differences.",
        (Input("action", FLOATS, "The actor's action a.", required=True),
         Input("target", FLOATS, "The critic's best action a*.", required=True),
         Input("curvature", FLOATS, "Curvatures kᵢ > 0 of the critic.", required=True),
         Input("c", FLOAT, "The critic's peak value c.", 0.0),
         Input("lr", FLOAT, "Actor step size η along ∇aQ.", 0.1)),
        _action_grad, ("action-grad action=0.2,-0.1 target=0.5,0.3 curvature=1,2",),
    ),
    Calculator(
        "cg", "Conjugate gradient for F x = g, one iteration at a time (TRPO's inner loop).",
        (Input("fisher", MATRIX, "Fisher matrix F, rows separated by ';'.", required=True),
         Input("grad", FLOATS, "Right-hand side g, the policy gradient.", required=True),
         Input("iters", FLOAT, "Iterations, a whole number from 1 to 50.", 10)),
        _cg, ("cg fisher=4,1;1,3 grad=1,-2 iters=2",),
    ),
    Calculator(
        "line-search", "TRPO's backtracking line search: each candidate's KL and gain, the one "
        "taken.",
        (Input("slope", FLOAT, "First-order gain gᵀΔ of the full step.", required=True),
         Input("curvature", FLOAT, "How the gain bends: a fraction f gains f·slope − ½f²·h.", 0.0),
         Input("kl", FLOAT, "Quadratic KL ½ΔᵀFΔ of the full step, > 0.", required=True),
         Input("delta", FLOAT, "KL budget δ > 0.", 0.02),
         Input("growth", FLOAT, "Extra KL far out, ≥ 0: KL(f) = f²·kl·(1 + growth·f).", 0.0),
         Input("shrink", FLOAT, "Shrink factor c in (0, 1).", 0.5),
         Input("backtracks", FLOAT, "Candidates to try, a whole number from 1 to 50.", 10)),
        _line_search, ("line-search slope=0.1 curvature=0.05 kl=0.02 growth=0.5 delta=0.02",),
    ),
    Calculator(
        "ppo-batch", "PPO's loss over a minibatch: ratios, advantages normalised, the three terms.",
        (Input("logp_new", FLOATS, "log πθ′(a|s) of each sample under the policy being fitted.",
               required=True),
         Input("logp_old", FLOATS, "log πθ(a|s) under the policy that collected them.",
               required=True),
         Input("adv", FLOATS, "Advantages Â.", required=True),
         Input("value", FLOATS, "The critic's V(s) of each sample.", required=True),
         Input("ret", FLOATS, "Return targets R̂.", required=True),
         Input("entropy", FLOATS, "Entropy H(π(·|s)) of each sample (default 0)."),
         _EPS,
         Input("vf_coef", FLOAT, "Weight c_v ≥ 0 of the value loss.", 0.5),
         Input("ent_coef", FLOAT, "Weight c_H ≥ 0 of the entropy bonus.", 0.0),
         Input("raw", FLAG, "Use the advantages as given (no normalisation over the batch).")),
        _ppo_batch, ("ppo-batch logp_new=-0.5,-1,-0.2 logp_old=-0.7,-0.9,-0.2 adv=1,-0.5,2 "
                     "value=0.3,0.1,0.8 ret=0.5,0,1.2",),
    ),
    Calculator(
        "pg-loss", "REINFORCE's loss: rewards-to-go across episode ends, the baseline, −mean log π·Â.",
        (Input("rewards", FLOATS, "Rewards r0,r1,... of a rollout.", required=True),
         Input("logp", FLOATS, "log π(at|st) of each action taken.", required=True),
         Input("dones", FLOATS, "1 where the episode ended after that step, else 0 (default 0)."),
         Input("values", FLOATS, "The baseline V(st) (default 0)."),
         _GAMMA,
         Input("last_value", FLOAT, "V(s_T) after the rollout's last step.", 0.0)),
        _pg_loss, ("pg-loss rewards=1,1,1,1 logp=-0.5,-0.7,-0.2,-0.9 dones=0,1,0,0 "
                   "values=0.5,0.2,0.8,0.4 gamma=0.9 last_value=2",),
    ),
    Calculator(
        "twin-td", "The twin critics' TD loss: one target from the target critics' min, both "
        "squared errors.",
        (Input("r", FLOAT, "Reward r.", required=True),
         Input("q1", FLOAT, "Q1(s, a), the first online critic.", required=True),
         Input("q2", FLOAT, "Q2(s, a), the second online critic.", required=True),
         Input("q1_next", FLOAT, "Q′1(s′, a′), the first target critic.", required=True),
         Input("q2_next", FLOAT, "Q′2(s′, a′), the second target critic.", required=True),
         _GAMMA,
         _DONE),
        _twin_td, ("twin-td r=1 q1=5 q2=6 q1_next=12 q2_next=10",),
    ),
    Calculator(
        "polyak", "One Polyak step of target weights: φ′ ← τφ + (1 − τ)φ′.",
        (Input("target", FLOATS, "The target network's weights φ′.", required=True),
         Input("online", FLOATS, "The online network's weights φ.", required=True),
         Input("tau", FLOAT, "τ in [0, 1] (0.005 in TD3 and SAC papers).", 0.005)),
        _polyak, ("polyak target=0,1 online=1,0 tau=0.05",),
    ),
)

#: Every calculator by name, in the order the CLI and the TUI list them.
CALCULATORS: dict[str, Calculator] = {c.name: c for c in _ALL}


def calculator(name: str) -> Calculator:
    """The calculator called ``name``; a KeyError lists the real ones."""
    try:
        return CALCULATORS[name]
    except KeyError:
        raise KeyError(f"no calculator {name!r}; choose one of: {', '.join(CALCULATORS)}") from None


def run(name: str, given: Mapping[str, Any]) -> Derivation:
    """Work calculator ``name`` on the given inputs (text by input name)."""
    return calculator(name).run(given)
