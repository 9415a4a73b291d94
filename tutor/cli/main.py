"""The `tutor` command: one Typer app with the learn, calc, envs and train modes.

Heavy libraries (jax, textual, pymunk) are imported inside the commands that need them, never at
module level here or in the sub-apps, so `tutor calc ...` starts fast.
"""

from __future__ import annotations

import sys
from typing import Any

import typer

# typer (>= 0.26, as pinned) carries its own copy of click; its exceptions are the ones raised
from typer._click import exceptions as click_exceptions
from typer.core import TyperGroup

from tutor.cli.errors import InputError


def _named_in_mro(exc: BaseException, name: str) -> bool:
    """True if exc is a ``name`` of typer's click copy or of click itself (not imported here)."""
    return any(cls.__name__ == name for cls in type(exc).__mro__)


def _wants_json(args: list[str]) -> bool:
    return "--json" in args


def _one_line_error(message: str, args: list[str], option: str = "") -> None:
    message = " ".join(message.split())
    if _wants_json(args):
        import json

        sys.stderr.write(json.dumps({"error": {"option": option, "message": message}}) + "\n")
    else:
        sys.stderr.write(f"tutor: error: {message}\n")


#: The commands, each loaded only when its name is on the command line (or for the full --help),
#: so `tutor calc ...` never builds or imports the train or envs commands:
#: name -> (module, its Typer app, help).
LAZY_SUBAPPS: dict[str, tuple[str, str, str]] = {
    "calc": ("tutor.cli.calc", "app", "Work RL quantities line by line: ratio, clip, KL, entropy, GAE, NPG, targets."),
    "envs": ("tutor.cli.envs", "app", "The mini physics envs (pymunk, Gymnasium API): list them or watch one play."),
    "lab": ("tutor.cli.lab", "app", "Code labs: write the function, check it, train the agent with it."),
    "train": ("tutor.cli.train", "app", "Train an algorithm on an env, headless or with live charts."),
    "runs": ("tutor.cli.runs", "runs_app", "List and inspect training runs."),
    "eval": ("tutor.cli.runs", "eval_app", "Run a saved policy deterministically."),
    "inspect": ("tutor.cli.runs", "inspect_app", "An update's own samples as the chapter's table."),
}


class TutorGroup(TyperGroup):
    """The root group: loads sub-apps lazily and turns every usage error into one line, exit 2."""

    def list_commands(self, ctx: Any) -> list[str]:
        return sorted(set(super().list_commands(ctx)) | set(LAZY_SUBAPPS))

    def get_command(self, ctx: Any, cmd_name: str) -> Any:
        if cmd_name in LAZY_SUBAPPS and cmd_name not in self.commands:
            import importlib

            from typer.main import get_command

            module, attribute, help_text = LAZY_SUBAPPS[cmd_name]
            sub = get_command(getattr(importlib.import_module(module), attribute))
            sub.name = cmd_name
            sub.help = sub.help or help_text
            self.add_command(sub, cmd_name)
        return super().get_command(ctx, cmd_name)

    def main(self, args: Any = None, prog_name: str | None = None, **extra: Any) -> Any:  # type: ignore[override]
        arg_list = list(sys.argv[1:] if args is None else args)
        standalone = extra.pop("standalone_mode", True)
        try:
            # non-standalone: typer returns the code of a typer.Exit (Ctrl-C becomes Exit(130))
            result = super().main(arg_list, prog_name or "tutor", standalone_mode=False, **extra)
            code = result if isinstance(result, int) and not isinstance(result, bool) else 0
        except click_exceptions.NoArgsIsHelpError as exc:
            sys.stdout.write((exc.ctx.get_help() if exc.ctx else str(exc)) + "\n")
            code = 2
        except InputError as exc:
            _one_line_error(exc.format_message(), arg_list, exc.option)
            code = 2
        except typer.Abort:
            sys.stderr.write("tutor: aborted\n")
            code = 130
        except typer.Exit as exc:
            code = exc.exit_code
        except KeyboardInterrupt:
            sys.stderr.write("tutor: interrupted\n")
            code = 130
        except Exception as exc:
            if _named_in_mro(exc, "UsageError"):
                option = ""
                param = getattr(exc, "param", None)
                if param is not None and getattr(param, "opts", None):
                    option = param.opts[0]
                _one_line_error(exc.format_message(), arg_list, option)
                code = getattr(exc, "exit_code", 2)
            elif _named_in_mro(exc, "ClickException"):
                _one_line_error(exc.format_message(), arg_list)
                code = getattr(exc, "exit_code", 1)
            else:
                raise
        if standalone:
            sys.exit(code)
        return code


app = typer.Typer(
    cls=TutorGroup,
    name="tutor",
    help="An offline tutor for advanced model-free RL: learn, calculate, train.",
    add_completion=False,
    no_args_is_help=False,
    invoke_without_command=True,
    context_settings={"help_option_names": ["-h", "--help"]},
    pretty_exceptions_enable=False,
)


@app.callback()
def root(
    ctx: typer.Context,
    ascii_only: bool = typer.Option(
        False, "--ascii", help="Draw every plot with plain ASCII (also TUTOR_ASCII=1)."
    ),
) -> None:
    """With no command, open the tutor (the Learn mode)."""
    if ascii_only:
        import os

        os.environ["TUTOR_ASCII"] = "1"
    if ctx.invoked_subcommand is None:
        run_default()


WELCOME = """\
rl-tutor: advanced model-free RL (NPG, TRPO, PPO, DDPG, TD3, SAC) in the terminal.

  tutor calc ratio   --new 0.99 --old 0.05        importance ratio against the clip band
  tutor calc clip    --r 1.5 --adv 2 --plot       PPO's clipped objective, or a sweep table
  tutor calc kl      --p 0.5,0.5 --q 0.9,0.1      KL both ways, term by term
  tutor calc entropy --p 0.9,0.05,0.05 --alpha 0.2
  tutor calc returns --rewards 1,0,1 --values 0.5,0.4,0.3
  tutor calc npg     --fisher "4,0;0,0.5" --grad 1,1
  tutor calc td3-target / sac-target / action-grad / ppo-loss / ratios / squash / sac-alpha

Every command has --help with an example; --plain and --json change the output.
"""


def run_default() -> None:
    """What `tutor` with no command does: open the Learn mode on a terminal, else say what
    exists."""
    if sys.stdout.isatty():
        from tutor.tui.app import run_app

        run_app()
        return
    sys.stdout.write(WELCOME)


__all__ = ["app", "main", "InputError", "TutorGroup"]


@app.command()
def learn(
    chapter: str = typer.Argument(None, help="Chapter number (0-9) or name, e.g. 4 or ppo."),
) -> None:
    """Open the tutor, optionally at a chapter (the same as plain `tutor`)."""
    start = None
    if chapter is not None:
        from chapters.loader import find_chapter, load_chapters

        try:
            start = find_chapter(chapter).id
        except KeyError:
            names = ", ".join(f"{c.id} {c.slug}" for c in load_chapters())
            raise InputError("CHAPTER", f"no chapter {chapter!r}; choose one of: {names}") from None
    from tutor.tui.app import run_app

    run_app(start)


@app.command()
def progress(
    reset: bool = typer.Option(False, "--reset", help="Clear all saved progress (the old file is kept beside it, to undo)."),
) -> None:
    """Show where saved progress lives and a summary of it; --reset clears it."""
    from tutor import progress as store

    path = store.default_path()
    try:
        store.check_path(path)
    except store.ProgressPathError as exc:
        raise InputError("progress", str(exc)) from None
    if reset:
        from tutor.labs.files import labs_dir

        kept = store.reset(path)
        if kept is None:
            print(f"No saved progress at {path}.")
        else:
            print(f"Progress cleared. The old file is kept as {kept}: rename it back to "
                  f"{path.name} to undo this.")
        print(f"Your code lab files in {labs_dir()} are kept; `tutor lab reset NAME` starts "
              "one over.")
        return
    from chapters.index import chapter_index
    from chapters.loader import load_chapters

    saved = store.Progress.load(path)
    if saved.notice:
        print(saved.notice)
    print(f"Progress file: {path}")
    # "N/M tried" counts as the home screen does: simulations moved and hand labs touched
    parts = {info.id: info.parts for info in chapter_index()}
    for ch in load_chapters():
        mine = saved.chapters.get(ch.id)
        if mine is None:
            continue
        right, total = mine.score(ch.question_count)
        tried = f", {store.parts_tried(mine)}/{parts[ch.id]} tried" if parts.get(ch.id) else ""
        print(f"  {ch.id} {ch.title}: {'read' if mine.read else 'opened'}{tried}, "
              f"quiz {right}/{total}")
    solved = [name for name, lab in sorted(saved.code_labs.items()) if lab.solved]
    if saved.code_labs:
        from tutor.labs.catalog import ORDER

        # a lab solved once whose latest check fails says so ("solved before, now 10/16")
        shown = [name if saved.code_labs[name].status() == "solved ✓"
                 else f"{name} ({saved.code_labs[name].status()})" for name in solved]
        print(f"  code labs solved: {', '.join(shown) or 'none yet'} "
              f"({len(solved)} of {len(ORDER)})")
    if saved.last_chapter is not None:
        print(f"Continue at chapter {saved.last_chapter}.")


def main() -> None:
    """Console-script entry point."""
    app()
