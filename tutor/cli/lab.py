"""`tutor lab`: the code labs on the command line, the rustlings way.

    tutor lab list                 every lab, its kind (write or debug), chapter and standing
    tutor lab open NAME [--edit]   the path of your file (or open it in $EDITOR)
    tutor lab check NAME           one line per case; exit 0 when all pass, 1 when some fail
    tutor lab watch NAME           check again every time the file is saved
    tutor lab hint NAME            the next hint (--solution, asked twice, shows the solution)
    tutor lab reset NAME           start over from the template, keeping your file as a backup
    tutor lab train NAME           train with your function (or step) beside the library's

Only typer and the standard library load here: the checks run in a sandbox process
(``tutor.labs.runner``), and jax only there or in the training processes.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
from pathlib import Path

import typer

from tutor.cli.errors import InputError
from tutor.cli.options import ascii_float, ascii_int

app = typer.Typer(
    name="lab",
    help="Code labs: write the function, check it, train the agent with it.",
    no_args_is_help=True,
    add_completion=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)

STYLES = {"pass": "green", "fail": "bold red", "hint": "yellow", "detail": "", "head": "bold",
          "note": "dim"}


def _lab(name: str):
    from tutor.labs.catalog import lab

    try:
        return lab(name.strip().lower())
    except KeyError as exc:
        raise InputError("NAME", exc.args[0]) from None


def _console():
    from rich.console import Console

    return Console(soft_wrap=True, highlight=False)


def _print_lines(lines: list[tuple[str, str]]) -> None:
    """The report's lines; on a terminal, wrapped at its width between words, each wrapped line
    indented under the text it continues (piped, each stays one line)."""
    import textwrap

    from rich.text import Text

    console = _console()
    width = _terminal_width()

    def wrapped(line: str) -> str:
        if width is None or len(line) <= width:
            return line
        body = line.lstrip(" ")
        lead = len(line) - len(body)
        return "\n".join(textwrap.wrap(body, width=max(20, width - 1), initial_indent=" " * lead,
                                       subsequent_indent=" " * min(lead + 2, width // 2),
                                       break_on_hyphens=False, break_long_words=False))

    for style, text in lines:
        text = "\n".join(wrapped(line) for line in text.split("\n"))
        console.print(Text(text, style=STYLES.get(style, "")))


def _say(text: str) -> None:
    """One paragraph, wrapped at a terminal's width as the report's lines are."""
    _print_lines([("", text)])


def _progress():
    from tutor import progress as store

    return store.Progress.load()


def _save(saved) -> None:
    try:
        saved.save()
    except OSError as exc:
        sys.stderr.write(f"tutor: could not save progress: {exc}\n")


def standing(lab, saved) -> str:
    """The lab's line from the progress file: "solved ✓", "solved before, now 10/16",
    "10/16 checks pass", "started" or "not started" (``CodeLabProgress.status``)."""
    from tutor.labs import files
    from tutor.progress import CodeLabProgress

    path = files.path_of(lab)
    try:
        text = path.read_text(encoding="utf-8") if path.exists() else None
    except (OSError, UnicodeDecodeError):
        text = None
    mine = saved.code_labs.get(lab.name) or CodeLabProgress()
    return mine.status(text, started=text is not None and text != lab.template())


def _terminal_width() -> int | None:
    """The terminal's width in columns, or None when stdout is not a terminal."""
    return shutil.get_terminal_size().columns if sys.stdout.isatty() else None


@app.command("list")
def list_labs() -> None:
    """Every code lab in the order the chapters reach them, its kind (write the functions, or
    debug a step with a planted bug) and how far you are."""
    from tutor.labs import files
    from tutor.labs.catalog import labs

    saved = _progress()
    # on a terminal narrower than a row, the title goes on a line of its own under it, rather
    # than wrapping at the edge; piped, a lab keeps one line (for grep)
    width = _terminal_width()
    print(f"Code labs (your files are in {files.labs_dir()}):")
    for lab in labs().values():
        trains = f"  trains {lab.trains}" if lab.trains else ""
        head = f"  {lab.name:<16} {lab.kind:<6} ch {lab.chapter}  {standing(lab, saved):<24}"
        if width is None or len(f"{head}  {lab.title}{trains}") <= width:
            print(f"{head}  {lab.title}{trains}")
        elif len(f"{head}{trains}") <= width:
            print(f"{head}{trains}" if trains else head.rstrip())
            print(f"      {lab.title}")
        else:  # a long standing ("solved before, changed since the last check")
            print(head.rstrip())
            print(f"      {lab.title}{trains}")
    print("write: write the functions the stubs describe.\n"
          "debug: a whole step runs but learns badly; find the one wrong line.")
    print("Start one: tutor lab open NAME --edit, then tutor lab check NAME")


@app.command("open")
def open_lab(
    name: str = typer.Argument(..., help="The lab, e.g. clip (tutor lab list names them all)."),
    edit: bool = typer.Option(False, "--edit", "-e", help="Open the file in $VISUAL or $EDITOR."),
) -> None:
    """Print the path of your file for the lab (made from its template the first time); a debug
    lab's symptom goes to stderr, so `$EDITOR $(tutor lab open NAME)` still works."""
    from tutor.labs import files

    lab = _lab(name)
    path = files.ensure(lab)
    if lab.debug:
        print(f"The symptom: {lab.summary}", file=sys.stderr)
    if not edit:
        print(path)
        return
    command = files.editor_command()
    if command is None:
        raise InputError("--edit", "set $EDITOR (or $VISUAL) to your editor, e.g. "
                         "EDITOR=nano; or open the path that `tutor lab open` prints")
    try:
        subprocess.call([*command, str(path)])
    except OSError as exc:
        raise InputError("--edit", f"cannot run the editor {command[0]!r}: {exc.strerror}") from None
    print(path)


def _record(lab, report) -> None:
    """Keep the check's outcome in the progress file (a lab solved once says so if it breaks)."""
    saved = _progress()
    saved.code_lab(lab.name).record_check(report.passed, report.total, report.solved,
                                          report.source)
    _save(saved)


def _check(lab, numpy_only: bool, quick: bool = False):
    from tutor.labs import runner
    from tutor.labs.report import report_lines

    if lab.debug and not quick:
        print("The checks run your step in the sandbox, then a short training run with it "
              f"({lab.check_wait}).", flush=True)
    report = runner.run(lab, jax="never" if numpy_only else "auto", stage2=not quick)
    _print_lines(report_lines(report))
    _record(lab, report)
    return report


@app.command("check")
def check(
    name: str = typer.Argument(..., help="The lab, e.g. clip."),
    numpy_only: bool = typer.Option(False, "--numpy-only", help="Skip the jax.numpy run (a "
                                    "second faster); the lab counts as solved only with it."),
    quick: bool = typer.Option(False, "--quick", help="A debug lab: skip the short training run "
                               "at the end; the lab counts as solved only with it."),
) -> None:
    """Run the lab's checks on your file: one line per case, the hint for a recognised mistake.
    Exit code 0 when every check passes, 1 when some fail."""
    report = _check(_lab(name), numpy_only, quick)
    if not (report.all_pass and report.jax.status != "fail"):
        raise typer.Exit(1)


@app.command("watch")
def watch(
    name: str = typer.Argument(..., help="The lab, e.g. clip."),
    interval: float = typer.Option(0.3, "--interval", help="Seconds between looks at the file.",
                                   click_type=ascii_float(0.05, 10.0)),
    times: int = typer.Option(0, "--times", hidden=True, click_type=ascii_int(), help="Stop after this many checks."),
) -> None:
    """Check the lab now and again every time its file changes; Ctrl-C stops."""
    from tutor.labs import files

    lab = _lab(name)
    path = files.ensure(lab)
    checks = 0

    def stamp():
        try:
            stat = path.stat()
            return stat.st_mtime_ns, stat.st_size
        except OSError:
            return None

    try:
        while True:
            seen = stamp()
            print(f"── checking {path.name} ({time.strftime('%H:%M:%S')}) ──", flush=True)
            _check(lab, numpy_only=False)
            checks += 1
            if times and checks >= times:
                return
            print(f"Watching {path} for changes; Ctrl-C stops.", flush=True)
            while stamp() == seen:
                time.sleep(interval)
    except KeyboardInterrupt:
        print("\nStopped watching.")


@app.command("hint")
def hint(
    name: str = typer.Argument(..., help="The lab, e.g. clip."),
    solution: bool = typer.Option(False, "--solution", help="Show the reference solution (ask "
                                  "twice: the first time only asks if you are sure)."),
) -> None:
    """The next hint of the lab's ladder, one at a time."""
    lab = _lab(name)
    saved = _progress()
    mine = saved.code_lab(lab.name)
    if solution:
        mine.solution_asks += 1
        _save(saved)
        if mine.solution_asks < 2:
            _say(f"The reference solution gives the lab away. Sure? Ask once more "
                 f"(tutor lab hint {lab.name} --solution) to see it; your file stays as it is.")
            return
        what = "the fixed file" if lab.debug else "the reference solution"
        print(f"# {what} of `{lab.name}` (your file is unchanged)\n")
        print(lab.solution(), end="")
        return
    from tutor.labs.hints import rung, rungs

    total = rungs(lab)
    if mine.hints >= total:
        _say(f"That was the last hint ({total} of {total}). Again: "
             + " ".join(f"{i + 1}. {lab.hints[i]}" for i in range(len(lab.hints)))
             + (f" {total}. `tutor calc` works a case: "
                f"{lab.worked}." if lab.worked else ""))
        _say(f"The {'fixed file' if lab.debug else 'reference solution'}: tutor lab hint "
             f"{lab.name} --solution (asked twice).")
        return
    mine.hints += 1
    _save(saved)
    _say(f"Hint {mine.hints} of {total}: {rung(lab, mine.hints)}")
    if mine.hints < total:
        _say(f"(tutor lab hint {lab.name} again for the next one)")
    else:
        _say(f"(the last hint; the {'fixed file' if lab.debug else 'reference solution'}: "
             f"tutor lab hint {lab.name} --solution, asked twice)")


@app.command("reset")
def reset(name: str = typer.Argument(..., help="The lab, e.g. clip.")) -> None:
    """Start the lab over from its template; your old file is kept beside it as a backup."""
    from tutor.labs import files

    lab = _lab(name)
    backup = files.reset(lab)
    path = files.path_of(lab)
    if backup is None:
        print(f"{path} is the template again (there was nothing of yours to keep).")
    else:
        print(f"{path} is the template again; your old file is kept as {backup}.")


@app.command("train")
def train(
    name: str = typer.Argument(..., help="A lab whose code can train (tutor lab list says "
                               "which: clip, gae, ppo-loss, the debug labs, ...)."),
    steps: int = typer.Option(None, "--steps", click_type=ascii_int(), help="Env steps for each "
                              "run (default: the lab's own budget, else the algorithm's).",
                              min=1, max=100_000_000),
    seed: int = typer.Option(None, "--seed", help="The seed both runs share (default: the "
                             "lab's own, 0 for most).", click_type=ascii_int(min=0)),
    headless: bool = typer.Option(False, "--headless", help="Print the comparison instead of "
                                  "opening the Train screen (also when stdout is not a terminal)."),
) -> None:
    """Train with your function (or, in a debug lab, your step) in place of the library's, beside
    a run of the library's own on the same seed. The checks run first; code that passes none is
    refused (a debug lab's file trains as long as it runs: its symptom is the point)."""
    from tutor.labs import comparison, files, runner, training
    from tutor.labs.catalog import labs

    lab = _lab(name)
    if not lab.trains:
        trainable = ", ".join(n for n, lab in labs().items() if lab.trains)
        raise InputError("NAME", f"the {lab.name} lab does not train an agent; these do: "
                         f"{trainable}")
    report = runner.run(lab, jax="always", stage2=False)
    if not any(r.status == "skipped" and r.case.stage != 1 for r in report.results):
        _record(lab, report)  # (a debug lab's training stage, skipped here, would count as failed)
    refusal = comparison.refuse_training(report)
    if refusal:
        _print_lines([("fail", f"✗ {refusal}")])
        raise typer.Exit(1)
    failing = sum(r.status == "fail" for r in report.results)
    if failing:
        print(f"Warning: {failing} of {report.total} checks fail; training anyway shows what "
              "that does to learning.")
    for note in comparison.quiet_notes(report):
        print(f"Note: {note}")
    path = files.path_of(lab)
    try:
        specs = training.specs(lab, path, steps=steps, seed=lab.seed if seed is None else seed)
    except Exception as exc:  # a ConfigError naming the budget
        raise InputError("--steps", str(getattr(exc, "rule", exc))) from None
    if not headless and sys.stdout.isatty() and sys.stdin.isatty():
        from tutor.tui.app import run_training_app

        run_training_app(specs, title=f"{lab.name}: library vs yours",
                         verdict=comparison.verdict_for(report))
        return
    raise typer.Exit(train_headless(specs))


def train_headless(specs: list) -> int:
    """Run both specs side by side through the run queue; print the comparison. Returns the exit
    code: 0 when both runs finish, 1 when one fails."""
    from tutor.labs.comparison import compare
    from tutor.runs.headless import follow
    from tutor.runs.queue import RunQueue

    queue = RunQueue()
    sessions = queue.submit(specs)
    print("Training " + " and ".join(s.data.title for s in sessions) + " ...", flush=True)

    def on_interrupt(count: int) -> None:
        if count == 1:
            print("\nStopping both runs after their current update (Ctrl-C again ends them now).")

    follow(queue, sessions, on_interrupt=on_interrupt)
    for s in sessions:
        d = s.data
        print(f"  {d.title}: {d.status}, {d.steps:,} steps, {d.episodes} episodes"
              + (f", goal at {d.goal_step:,}" if d.goal_step is not None else "")
              + (f" ({d.message})" if d.message and d.status not in ("budget",) else "")
              + f"  [{Path(d.run_dir).name}]")
    result = compare(sessions[0].data, sessions[1].data)
    print(result.text)
    failed = any(s.data.status in ("error", "nan", "interrupted") for s in sessions)
    return 1 if failed else 0
