"""`tutor calc ...`: the calculators on the command line, as Rich, plain text or JSON.

Keep this module light: it imports calculators (standard library only), rich and typer, never
jax, textual or pymunk.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import typer

app = typer.Typer(
    help="Work RL quantities line by line: ratios, the clip, KL, entropy, GAE, NPG, targets.",
    no_args_is_help=True,
    add_completion=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)

# Output options shared by every command.
PlainOpt = typer.Option(False, "--plain", help="Plain text (also when NO_COLOR is set or not a tty).")
JsonOpt = typer.Option(False, "--json", help="JSON (schema rl-tutor.derivation/1, see README).")
PlotOpt = typer.Option(False, "--plot", help="Draw a small terminal picture under the derivation.")
AsciiOpt = typer.Option(False, "--ascii", help="Draw the picture with plain ASCII characters.")


def _input_error(option: str, rule: str) -> Exception:
    from tutor.cli import InputError

    return InputError(option, rule)


@contextmanager
def _checked() -> Iterator[None]:
    """Turn a calculator's CalcInputError into the CLI's one-line error."""
    from calculators.checks import CalcInputError

    try:
        yield
    except CalcInputError as exc:
        raise _input_error(exc.option, exc.rule) from None


def floats(option: str, text: str | None) -> list[float] | None:
    """Parse '0.9,1.0,1.1' into floats; a bad item names the option."""
    if text is None:
        return None
    items = [t.strip() for t in text.split(",")]
    out = []
    for item in items:
        try:
            out.append(float(item))
        except ValueError:
            raise _input_error(option, f"expected a number, got {item!r} (lists are comma-separated)") from None
    return out


def matrix(option: str, text: str) -> list[list[float]]:
    """Parse '2,0;0,0.5' (rows separated by ';')."""
    return [floats(option, row) or [] for row in text.split(";")]


def _mode(plain: bool, as_json: bool) -> str:
    if as_json:
        return "json"
    if plain or os.environ.get("NO_COLOR") or not sys.stdout.isatty():
        return "plain"
    return "rich"


def emit(derivation: Any, plain: bool, as_json: bool, figure: Callable[[], Any] | None = None) -> None:
    """Print a derivation (and optionally its figure) in the chosen output mode."""
    mode = _mode(plain, as_json)
    if mode == "json":
        sys.stdout.write(derivation.to_json() + "\n")
        return
    frame = figure() if figure else None
    if mode == "plain":
        sys.stdout.write(derivation.to_plain() + "\n")
        if frame is not None:
            sys.stdout.write("\n" + frame.to_plain() + "\n")
        return
    from rich.console import Console

    console = Console(highlight=False)
    console.print(derivation)
    if frame is not None:
        console.print()
        console.print(frame.to_rich())


@app.command()
def ratio(
    new: float = typer.Option(None, "--new", help="πnew(a|s), a probability in (0, 1]."),
    old: float = typer.Option(None, "--old", help="πold(a|s), a probability in (0, 1]."),
    logp_new: float = typer.Option(None, "--logp-new", help="log πnew(a|s) instead of --new."),
    logp_old: float = typer.Option(None, "--logp-old", help="log πold(a|s) instead of --old."),
    eps: float = typer.Option(0.2, "--eps", help="Clip range ε in (0, 1)."),
    plot: bool = PlotOpt, ascii_only: bool = AsciiOpt, plain: bool = PlainOpt, as_json: bool = JsonOpt,
) -> None:
    """The importance ratio r = πnew/πold against the band [1−ε, 1+ε].

    Example: tutor calc ratio --new 0.99 --old 0.05
    """
    import calculators as calc

    with _checked():
        d = calc.ratio(new, old, logp_new=logp_new, logp_old=logp_old, eps=eps)
    def figure():
        from tutor.figures import ratio_figure

        return ratio_figure(d.value(), eps, ascii=ascii_only or None)

    emit(d, plain, as_json, figure if plot else None)


@app.command()
def clip(
    r: str = typer.Option(..., "--r", help="Ratio r > 0, or a comma list for a sweep table."),
    adv: float = typer.Option(..., "--adv", help="Advantage A."),
    eps: float = typer.Option(0.2, "--eps", help="Clip range ε in (0, 1)."),
    plot: bool = PlotOpt, ascii_only: bool = AsciiOpt, plain: bool = PlainOpt, as_json: bool = JsonOpt,
) -> None:
    """PPO's clipped objective min(r·A, clip(r, 1−ε, 1+ε)·A), which term won, and ∂L/∂r.

    Example: tutor calc clip --r 1.5 --adv 2   or   tutor calc clip --r 0.9,1.0,1.1,1.2,1.5,2.0 --adv 2
    """
    import calculators as calc

    rs = floats("--r", r) or []
    with _checked():
        d = calc.clip(rs[0], adv, eps) if len(rs) == 1 else calc.clip_table(rs, adv, eps)
    def figure():
        from tutor.figures import clip_figure

        return clip_figure(rs, adv, eps, ascii=ascii_only or None)

    emit(d, plain, as_json, figure if plot else None)


def _gaussian_spec(option: str, text: str) -> tuple[list[float], list[float]]:
    """'MU,SIGMA' for one dimension, or 'MU1,MU2;SIGMA1,SIGMA2' for a diagonal Gaussian."""
    if ";" in text:
        mu_text, _, sigma_text = text.partition(";")
        mu, sigma = floats(option, mu_text) or [], floats(option, sigma_text) or []
        if len(mu) != len(sigma):
            raise _input_error(option, "the mean and sigma vectors must have equal length")
        return mu, sigma
    values = floats(option, text) or []
    if len(values) != 2:
        raise _input_error(option, "write MU,SIGMA (or MU1,MU2;SIGMA1,SIGMA2 for a diagonal Gaussian)")
    return [values[0]], [values[1]]


@app.command()
def kl(
    p: str = typer.Option(None, "--p", help="Probabilities p, e.g. 0.5,0.5."),
    q: str = typer.Option(None, "--q", help="Probabilities q, e.g. 0.9,0.1."),
    logits_p: str = typer.Option(None, "--logits-p", help="Logits for p (softmax with --temperature)."),
    logits_q: str = typer.Option(None, "--logits-q", help="Logits for q."),
    temperature: float = typer.Option(1.0, "--temperature", help="Softmax temperature T > 0."),
    gaussian: tuple[str, str] | None = typer.Option(
        None, "--gaussian", help="Two Gaussians: MU1,SIGMA1 MU2,SIGMA2 (diagonal: M,M;S,S)."),
    bits: bool = typer.Option(False, "--bits", help="Report in bits instead of nats."),
    normalize: bool = typer.Option(False, "--normalize", help="Rescale p and q to sum to 1."),
    plain: bool = PlainOpt, as_json: bool = JsonOpt,
) -> None:
    """KL(p‖q) term by term, with KL(q‖p) beside it to show the asymmetry.

    Example: tutor calc kl --p 0.5,0.5 --q 0.9,0.1   or   tutor calc kl --gaussian 0,1 1,2
    """
    import calculators as calc

    with _checked():
        if gaussian:
            mu1, s1 = _gaussian_spec("--gaussian", gaussian[0])
            mu2, s2 = _gaussian_spec("--gaussian", gaussian[1])
            d = calc.kl_gaussian(mu1, s1, mu2, s2, bits=bits)
        else:
            d = calc.kl(floats("--p", p), floats("--q", q), logits_p=floats("--logits-p", logits_p),
                        logits_q=floats("--logits-q", logits_q), temperature=temperature, bits=bits,
                        normalize=normalize)
    emit(d, plain, as_json)


@app.command()
def entropy(
    p: str = typer.Option(None, "--p", help="Probabilities, e.g. 0.9,0.05,0.05."),
    logits: str = typer.Option(None, "--logits", help="Logits, put through softmax(z / T)."),
    temperature: float = typer.Option(1.0, "--temperature", help="Softmax temperature T > 0."),
    alpha: float = typer.Option(None, "--alpha", help="SAC temperature α: adds the bonus αH."),
    gaussian: str = typer.Option(None, "--gaussian", help="σ of a diagonal Gaussian: SIGMA[,SIGMA..]."),
    mu: str = typer.Option(None, "--mu", help="Means for --gaussian (for the tanh-squashed entropy)."),
    normalize: bool = typer.Option(False, "--normalize", help="Rescale p to sum to 1."),
    bits: bool = typer.Option(False, "--bits", help="Report in bits instead of nats."),
    plot: bool = PlotOpt, ascii_only: bool = AsciiOpt, plain: bool = PlainOpt, as_json: bool = JsonOpt,
) -> None:
    """Entropy H = −Σ p ln p term by term, ln n as its ceiling, and SAC's bonus αH.

    Example: tutor calc entropy --p 0.9,0.05,0.05 --alpha 0.2
    """
    import calculators as calc

    with _checked():
        if gaussian is not None:
            if p is not None or logits is not None:
                raise _input_error("--gaussian", "give --gaussian alone, without --p or --logits")
            d = calc.entropy_gaussian(floats("--gaussian", gaussian) or [], mu=floats("--mu", mu),
                                      alpha=alpha)
        else:
            d = calc.entropy(floats("--p", p), logits=floats("--logits", logits),
                             temperature=temperature, alpha=alpha, normalize=normalize, bits=bits)
    figure = None
    if plot and gaussian is None:
        from tutor.figures import probability_bars

        probs = d.value("p_probs") if logits is not None else list(d.inputs["p"])
        figure = lambda: probability_bars(probs, ascii=ascii_only or None)  # noqa: E731
    emit(d, plain, as_json, figure)


@app.command()
def returns(
    rewards: str = typer.Option(..., "--rewards", help="Rewards r0,r1,... of one trajectory."),
    values: str = typer.Option(None, "--values", help="Critic values V(s0),V(s1),... (same length)."),
    gamma: float = typer.Option(0.99, "--gamma", help="Discount γ in [0, 1]."),
    lam: float = typer.Option(0.95, "--lam", help="GAE λ in [0, 1]."),
    last_value: float = typer.Option(0.0, "--last-value", help="V(s_T) after the last reward (0 if it ended)."),
    plain: bool = PlainOpt, as_json: bool = JsonOpt,
) -> None:
    """Discounted returns, TD errors δt and GAE advantages, backward in time.

    Example: tutor calc returns --rewards 1,0,1 --values 0.5,0.4,0.3 --gamma 0.99 --lam 0.95
    """
    import calculators as calc

    with _checked():
        d = calc.returns(floats("--rewards", rewards) or [], floats("--values", values), gamma, lam,
                         last_value)
    emit(d, plain, as_json)


@app.command()
def npg(
    fisher: str = typer.Option(..., "--fisher", help="Fisher matrix F, rows separated by ';'."),
    grad: str = typer.Option(..., "--grad", help="Policy gradient g."),
    delta: float = typer.Option(0.01, "--delta", help="KL budget δ > 0."),
    alpha: float = typer.Option(0.1, "--alpha", help="Step size α for the vanilla and natural steps."),
    plain: bool = PlainOpt, as_json: bool = JsonOpt,
) -> None:
    """F⁻¹g, the vanilla and natural steps with their KL ½ΔθᵀFΔθ, and TRPO's largest step.

    Example: tutor calc npg --fisher "2,0;0,0.5" --grad 1,1 --delta 0.01
    """
    import calculators as calc

    with _checked():
        d = calc.npg(matrix("--fisher", fisher), floats("--grad", grad) or [], delta, alpha)
    emit(d, plain, as_json)


@app.command("td3-target")
def td3_target(
    r: float = typer.Option(..., "--r", help="Reward r."),
    gamma: float = typer.Option(0.99, "--gamma", help="Discount γ in [0, 1]."),
    q1: float = typer.Option(..., "--q1", help="Q1′(s′, ã) from the first target critic."),
    q2: float = typer.Option(..., "--q2", help="Q2′(s′, ã) from the second target critic."),
    done: bool = typer.Option(False, "--done", help="The episode ended at s′ (no bootstrap)."),
    mu_next: float = typer.Option(None, "--mu-next", help="Target actor's action μ′(s′), to smooth."),
    noise: float = typer.Option(None, "--noise", help="Target-policy noise σ."),
    noise_clip: float = typer.Option(0.5, "--noise-clip", help="Noise clip c."),
    z: float = typer.Option(None, "--z", help="A standard-normal draw z, so ε = σ·z."),
    low: float = typer.Option(-1.0, "--low", help="Lowest action."),
    high: float = typer.Option(1.0, "--high", help="Highest action."),
    plain: bool = PlainOpt, as_json: bool = JsonOpt,
) -> None:
    """TD3's target r + γ(1−d)·min(Q1′, Q2′), with target-policy smoothing if --mu-next is given.

    Example: tutor calc td3-target --r 1 --gamma 0.99 --q1 10 --q2 9 --mu-next 0.3 --noise 0.2 --z 1.5
    """
    import calculators as calc

    if mu_next is None and (noise is not None or z is not None):
        raise _input_error("--mu-next", "smoothing needs the target action μ′(s′): give --mu-next")
    with _checked():
        d = calc.td3_target(r, gamma, q1, q2, done, mu_next=mu_next,
                            noise=0.2 if noise is None else noise, noise_clip=noise_clip,
                            z=0.0 if z is None else z, low=low, high=high)
    emit(d, plain, as_json)


@app.command("sac-target")
def sac_target(
    r: float = typer.Option(..., "--r", help="Reward r."),
    gamma: float = typer.Option(0.99, "--gamma", help="Discount γ in [0, 1]."),
    q1: float = typer.Option(..., "--q1", help="Q1′(s′, a′)."),
    q2: float = typer.Option(..., "--q2", help="Q2′(s′, a′)."),
    alpha: float = typer.Option(..., "--alpha", help="Temperature α ≥ 0."),
    logp: float = typer.Option(..., "--logp", help="log π(a′|s′) of the sampled next action."),
    done: bool = typer.Option(False, "--done", help="The episode ended at s′ (no bootstrap)."),
    plain: bool = PlainOpt, as_json: bool = JsonOpt,
) -> None:
    """SAC's soft target r + γ(1−d)·(min(Q1′, Q2′) − α log π(a′|s′)).

    Example: tutor calc sac-target --r 1 --gamma 0.99 --q1 10 --q2 9 --alpha 0.2 --logp -1.2
    """
    import calculators as calc

    with _checked():
        d = calc.sac_target(r, gamma, q1, q2, alpha, logp, done)
    emit(d, plain, as_json)


@app.command("action-grad")
def action_grad(
    action: str = typer.Option(..., "--action", help="The actor's action a."),
    target: str = typer.Option(..., "--target", help="The critic's best action a*."),
    curvature: str = typer.Option(..., "--curvature", help="Curvatures kᵢ > 0 of the critic."),
    c: float = typer.Option(0.0, "--c", help="The critic's peak value c."),
    lr: float = typer.Option(0.1, "--lr", help="Actor step size η along ∇aQ."),
    plain: bool = PlainOpt, as_json: bool = JsonOpt,
) -> None:
    """∇aQ of a quadratic critic Q = c − ½Σkᵢ(aᵢ − a*ᵢ)², analytic and by finite differences.

    Example: tutor calc action-grad --action 0.2,-0.1 --target 0.5,0.3 --curvature 1,2
    """
    import calculators as calc

    with _checked():
        d = calc.action_grad(floats("--action", action) or [], floats("--target", target) or [],
                             floats("--curvature", curvature) or [], c=c, lr=lr)
    emit(d, plain, as_json)
