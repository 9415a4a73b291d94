"""`tutor calc ...`: the calculators on the command line, as Rich, plain text or JSON.

One command per calculator of ``calculators.registry``, generated from its declaration: each input
becomes an option (``logp_new`` → ``--logp-new``) whose text the registry reads, so the command
line, the chapters and the TUI accept the same inputs. Keep this module light: it imports
calculators (standard library only), rich and typer, never jax, textual or pymunk.
"""

from __future__ import annotations

import inspect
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
PlainOpt = typer.Option(False, "--plain", help="Plain text (also when stdout is not a terminal).")
JsonOpt = typer.Option(False, "--json", help="JSON (schema rl-tutor.derivation/1, see README).")
PlotOpt = typer.Option(False, "--plot", help="Draw a small terminal picture under the derivation.")
AsciiOpt = typer.Option(False, "--ascii", help="Draw the picture with plain ASCII characters.")


def _input_error(option: str, rule: str) -> Exception:
    from tutor.cli.errors import InputError

    return InputError(option, rule)


@contextmanager
def _checked() -> Iterator[None]:
    """Turn a calculator's CalcInputError into the CLI's one-line error."""
    from calculators.checks import CalcInputError

    try:
        yield
    except CalcInputError as exc:
        raise _input_error(exc.option if exc.param else "", exc.rule) from None


def _mode(plain: bool, as_json: bool) -> str:
    if as_json:
        return "json"
    # NO_COLOR on a terminal keeps the Rich layout, whose columns wrap within a narrow terminal
    # (Rich leaves the colour out); plain text is for pipes and files, or asked for
    if plain or not sys.stdout.isatty():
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


# --- pictures: only on the command line, drawn from the derivation's own inputs ------------------


def _ratio_figure(d: Any, ascii_only: bool | None) -> Any:
    from tutor.render.figures import ratio_figure

    return ratio_figure(d.value("ratio"), d.inputs["eps"], ascii=ascii_only)


def _clip_figure(d: Any, ascii_only: bool | None) -> Any:
    from tutor.render.figures import clip_figure

    r = d.inputs["r"]
    return clip_figure(list(r) if isinstance(r, tuple) else [r], d.inputs["adv"], d.inputs["eps"],
                       ascii=ascii_only)


def _entropy_figure(d: Any, ascii_only: bool | None) -> Any:
    if "sigma" in d.inputs:  # a Gaussian has no bars to draw
        return None
    from tutor.render.figures import probability_bars

    probs = d.value("p_probs") if "logits" in d.inputs else list(d.inputs["p"])
    return probability_bars(probs, ascii=ascii_only)


FIGURES: dict[str, Callable[[Any, bool | None], Any]] = {
    "ratio": _ratio_figure, "clip": _clip_figure, "entropy": _entropy_figure,
}


# --- one Typer command per calculator in the registry ---------------------------------------------


def _option(item: Any) -> inspect.Parameter:
    """The Typer option of one registry input; the value stays text for the registry to read."""
    from calculators.registry import FLAG

    if item.kind is FLAG:
        annotation: Any = bool
        option = typer.Option(False, item.flag, help=item.help)
    else:
        annotation = tuple[str, str] | None if item.kind.words == 2 else str | None
        # the default as text, so --help shows it; the command passes on only what was typed
        default = ... if item.required else (item.default_text() or None)
        option = typer.Option(default, item.flag, help=item.help, metavar=item.kind.metavar)
    return inspect.Parameter(item.name, inspect.Parameter.KEYWORD_ONLY, default=option,
                             annotation=annotation)


_OUTPUT_OPTIONS = (("plain", PlainOpt), ("as_json", JsonOpt))
_PICTURE_OPTIONS = (("plot", PlotOpt), ("ascii_only", AsciiOpt))


def _command(calc: Any) -> Callable[..., None]:
    figure = FIGURES.get(calc.name)

    def command(ctx: typer.Context, **options: Any) -> None:
        plain, as_json = options.pop("plain"), options.pop("as_json")
        plot, ascii_only = options.pop("plot", False), options.pop("ascii_only", False)
        # what the user typed, not the defaults: the registry's rules ask what was given
        given = {name: value for name, value in options.items()
                 if ctx.get_parameter_source(name).name != "DEFAULT"}
        with _checked():
            d = calc.run(given)
        picture = None
        if plot and figure is not None:
            picture = lambda: figure(d, ascii_only or None)  # noqa: E731
        emit(d, plain, as_json, picture)

    extras = (_PICTURE_OPTIONS if figure else ()) + _OUTPUT_OPTIONS
    params = [inspect.Parameter("ctx", inspect.Parameter.KEYWORD_ONLY, annotation=typer.Context)]
    params += [_option(item) for item in calc.inputs] + [
        inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=opt, annotation=bool)
        for name, opt in extras]
    command.__signature__ = inspect.Signature(params)  # type: ignore[attr-defined]
    command.__annotations__ = {p.name: p.annotation for p in params}
    examples = "   or   ".join(calc.cli_example(line) for line in calc.examples)
    command.__doc__ = f"{calc.summary}\n\nExample: {examples}"
    command.__name__ = calc.name.replace("-", "_")
    return command


def _register() -> None:
    from calculators.registry import CALCULATORS

    for calc in CALCULATORS.values():
        app.command(calc.name)(_command(calc))


_register()
