"""A code lab in the TUI: your file in an editor beside its checks (under them at 80 columns).

The editor is ``CodeEditor`` (Textual's TextArea with Python's indentation keys; highlighting when
tree-sitter is installed, the ``textual[syntax]`` extra; plain text otherwise). What you type is
saved to your lab file (``tutor.labs.files``) shortly after you stop, so the file on disk and the
editor agree; a change made to the file elsewhere (``e`` opens it in $EDITOR, or any editor in
another terminal) is loaded and checked at once. Checks run in the sandbox process from a worker
thread, so an endless loop in your code stops after the time limit with a message and the screen
never freezes. Each check's outcome is kept in the progress file, so a lab solved once and broken
since says "solved before, now 10/16".

esc in the editor moves to the checks pane, whose keys (scroll, back to the editor) show in the
footer; esc there goes back to the chapter. A write lab asks for functions; a debug lab (``kind
= "debug"``) hands over a working-looking step with one planted bug and tells its symptom.
"""

from __future__ import annotations

import subprocess
import time

from rich.console import Group
from rich.padding import Padding
from rich.syntax import Syntax
from rich.text import Text
from textual import work
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical, VerticalScroll
from textual.widgets import Footer, Static

from tutor.labs import files
from tutor.labs.catalog import lab as find_lab
from tutor.tui.screens.base import TutorScreen
from tutor.tui.widgets.code_editor import CodeEditor
from tutor.tui.widgets.pending import keys_handled

#: Seconds after the last keystroke before the editor's text is written to the file.
AUTOSAVE_SECONDS = 0.8
#: Seconds between looks at the file for changes made outside the tutor.
POLL_SECONDS = 0.5
#: At least this many columns put the checks beside the editor instead of under it.
WIDE = 120
STYLES = {"pass": "green", "fail": "bold red", "hint": "yellow", "detail": "", "head": "bold",
          "note": "dim"}


def hanging(part):
    """An indented line wraps under its own start, not at the pane's edge."""
    if not isinstance(part, Text):
        return part
    indent = len(part.plain) - len(part.plain.lstrip(" "))
    if not indent:
        return part
    return Padding(part[indent:], (0, 0, 0, indent))


class LabResults(VerticalScroll):
    """The checks pane: the last check's lines. Its keys show in the footer while it has focus."""

    BINDINGS = [
        # the footer is 80 columns: one entry for the four scroll keys
        Binding("up", "scroll_up", "Scroll", key_display="↑↓/pgdn", id="lab.results.up",
                tooltip="scroll the checks a line (↑ ↓) or a page (pgup pgdn)"),
        Binding("down", "scroll_down", "Scroll", show=False, id="lab.results.down"),
        Binding("pagedown", "page_down", "Page down", show=False, id="lab.results.pgdn"),
        Binding("pageup", "page_up", "Page up", show=False, id="lab.results.pgup"),
        # priority, and set_focus at once: what is typed right after lands in the editor
        Binding("i,enter", "screen.edit", "Editor", key_display="⏎", id="lab.edit",
                priority=True, tooltip="back into the editor (enter or i)"),
        # F4 and F8 work here as everywhere on the screen, but their footer entries would push
        # "esc Chapter" and "f6 Hint" out of 80 columns: these hide them while the pane has focus
        Binding("f4", "screen.external_editor", "$EDITOR", show=False, priority=True),
        Binding("f8", "screen.train", "Train", show=False, priority=True),
    ]


class LabScreen(TutorScreen):
    """Write the lab's functions (or fix its bug); F5 checks, F6 hints, F4 opens $EDITOR, F8
    trains with them."""

    HELP_TITLE = ("a code lab (type in the editor: Enter keeps the indentation, Tab indents, "
                  "shift+tab dedents; what you type is saved to your lab file; esc moves to the "
                  "checks, where the letter keys work too, and esc again goes back to the chapter)")

    BINDINGS = [
        # esc first: in the checks pane the footer reads "⏎ Editor  esc Chapter  f5 Check ..."
        Binding("escape", "leave", "Chapter", id="lab.leave",
                tooltip="from the checks, back to the chapter (in the editor, esc moves to the "
                        "checks)"),
        Binding("f5", "check", "Check", id="lab.check", priority=True,
                tooltip="save and run the checks (in a sandbox process, with a time limit)"),
        Binding("f6", "hint", "Hint", id="lab.hint", priority=True,
                tooltip="the next hint of the ladder"),
        Binding("f4", "external_editor", "$EDITOR", id="lab.editor", priority=True,
                tooltip="open the same file in $VISUAL or $EDITOR; the screen re-checks after"),
        Binding("f8", "train", "Train", id="lab.train", priority=True,
                tooltip="train the cart-pole with your code beside the library's"),
        Binding("f7", "solution", "Solution", id="lab.solution", show=False, priority=True,
                tooltip="the reference solution (press it twice)"),
        Binding("ctrl+s", "save", "Save", id="lab.save", show=False, priority=True,
                tooltip="write the editor's text to your lab file now"),
        Binding("question_mark", "app.show_help_screen", "Help", id="lab.help", show=False),
        # Out of the editor, letters work too. Priority, so a letter sent right after esc (in one
        # SSH burst) is not lost; check_action hands them to the editor while it has the focus.
        Binding("c", "letter('check')", "Check", id="lab.check.letter", show=False, priority=True),
        Binding("h", "letter('hint')", "Hint", id="lab.hint.letter", show=False, priority=True),
        Binding("e", "letter('external_editor')", "$EDITOR", id="lab.editor.letter", show=False,
                priority=True),
        Binding("s", "letter('solution')", "Solution", id="lab.solution.letter", show=False,
                priority=True),
        Binding("t", "letter('train')", "Train", id="lab.train.letter", show=False, priority=True),
        Binding("q", "letter('leave')", "Back", id="lab.back", show=False, priority=True,
                tooltip="back to the chapter"),
    ]

    def __init__(self, name: str) -> None:
        super().__init__(name=f"lab-{name}")
        self.lab = find_lab(name)
        self.path = files.ensure(self.lab)
        self._disk_text = self.path.read_text(encoding="utf-8")
        self._disk_stamp = self._stamp()
        self._save_timer = None
        self._check_again = False
        self._checked_text = self._disk_text  # the text the running (or last) check was given
        self.report = None
        self.checking = False
        self.status = ""
        self.panel: list = []  # what the checks panel shows, as renderables

    # --- layout -------------------------------------------------------------------------------
    def compose(self) -> ComposeResult:
        lab = self.lab
        # short enough for one row at 80 columns (a debug lab's title says "Debug" itself)
        yield Static(f" {lab.name} · {lab.title} (ch. {lab.chapter})", id="title-bar")
        with Horizontal(id="lab-main"):
            self._editor = CodeEditor(self._disk_text, id="lab-editor")
            self._editor.border_title = f" your file: {self.path.name} "
            yield self._editor
            with Vertical(id="lab-side") as side:
                side.border_title = " checks "
                yield Static("", id="lab-status")  # stays in view while the checks scroll
                with LabResults(id="lab-results"):
                    yield Static("", id="lab-checks")
        yield Footer()

    def on_mount(self) -> None:
        self.set_class(self.app.size.width >= WIDE, "-wide")
        self.set_interval(POLL_SECONDS, self.poll_file)
        self.show_status(self.lead_in())
        self.set_panel(self.intro())
        self.editor.focus()

    def standing(self) -> str:
        """The lab's line from the progress file: "solved ✓", "solved before, now 10/16", ..."""
        from tutor.progress import CodeLabProgress

        saved = self.app.progress.code_labs.get(self.lab.name) or CodeLabProgress()
        return saved.status(self.editor.text, started=self.editor.text != self.lab.template())

    def lead_in(self) -> str:
        """The status line on opening: what to do, and how far you got before."""
        standing = self.standing()
        if self.lab.debug:
            ask = "Fix the bug."
        else:
            ask = f"Write {', '.join(f.signature() for f in self.lab.functions)}."
        if standing == "solved ✓":
            return f"{ask} You solved this lab ✓; F5 checks it again."
        if standing.startswith("solved before"):
            return f"{ask} {standing[0].upper()}{standing[1:]}: F5 checks it again."
        return f"{ask} F5 checks."

    def intro(self) -> list:
        """The checks pane before the first check: the task, the file, the keys that work."""
        lab = self.lab
        keys = ["F5 check", "F6 hint", "F4 $EDITOR"]
        if lab.trains:
            keys.append("F8 train")
        keys += ["esc to the checks", "F1 every key"]
        lead = (Text(f"The symptom: {lab.summary}", style="bold") if lab.debug
                else Text(lab.summary))
        parts = [lead]
        if lab.debug:
            parts.append(Text("The code runs, but one line is wrong. Find it, fix it, F5 checks."
                              + (" F8 trains it beside the library's: the symptom, live."
                                 if lab.trains else ""), style="italic"))
        parts += [Text(f"Your file: {self.path}", style="dim"), Text(" · ".join(keys), style="dim")]
        return parts

    def on_resize(self) -> None:
        super().on_resize()
        self.set_class(self.app.size.width >= WIDE, "-wide")

    @property
    def editor(self) -> CodeEditor:
        return self._editor

    @property
    def highlighted(self) -> bool:
        """True when the editor highlights Python (tree-sitter and its Python grammar)."""
        from textual.document._syntax_aware_document import SyntaxAwareDocument

        return isinstance(self.editor.document, SyntaxAwareDocument)

    def show_status(self, text: str, style: str = "bold") -> None:
        self.status = text
        self.query_one("#lab-status", Static).update(Text(text, style=style))

    def set_panel(self, parts: list) -> None:
        self.panel = parts
        self.query_one("#lab-checks", Static).update(Group(*(hanging(p) for p in parts)))
        self.query_one(LabResults).scroll_home(animate=False)  # new lines: read from the top

    def panel_text(self) -> str:
        """The checks panel as plain text (for tests and screen readers)."""
        return "\n".join(p.plain if isinstance(p, Text) else getattr(p, "code", str(p))
                         for p in self.panel)

    # --- the file -----------------------------------------------------------------------------
    def _stamp(self):
        try:
            stat = self.path.stat()
            return stat.st_mtime_ns, stat.st_size
        except OSError:
            return None

    @property
    def dirty(self) -> bool:
        return self.editor.text != self._disk_text

    def on_text_area_changed(self, event: CodeEditor.Changed) -> None:
        if self._save_timer is not None:
            self._save_timer.stop()
        if self.dirty:
            self._save_timer = self.set_timer(AUTOSAVE_SECONDS, self.save)

    def save(self) -> bool:
        """Write the editor's text to the file if it differs; False if writing failed."""
        if self._save_timer is not None:
            self._save_timer.stop()
            self._save_timer = None
        if not self.dirty:
            return True
        text = self.editor.text
        try:
            files.write(self.lab, text)
        except OSError as exc:
            self.notify(f"Could not save {self.path}: {exc}", severity="error", timeout=8)
            return False
        self._disk_text = text
        self._disk_stamp = self._stamp()
        return True

    def poll_file(self) -> None:
        """Load and check a change someone made to the file outside this editor."""
        stamp = self._stamp()
        if stamp == self._disk_stamp:
            return
        self._disk_stamp = stamp
        try:
            text = self.path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            return
        if text == self._disk_text:
            return
        if self.dirty:
            self.notify("Your lab file changed on disk while you were typing here; F5 or "
                        "ctrl+s writes this editor's text over it.", severity="warning", timeout=8)
            self._disk_text = text
            return
        self._disk_text = text
        row, column = self.editor.cursor_location
        self.editor.load_text(text)
        last = max(self.editor.document.line_count - 1, 0)
        self.editor.cursor_location = (min(row, last), column)
        self.notify("Your lab file changed on disk: loaded it, checking.", timeout=3)
        self.start_check()

    # --- checking -----------------------------------------------------------------------------
    def action_save(self) -> None:
        if self.save():
            self.notify(f"Saved {self.path.name}.", timeout=2)

    async def action_check(self) -> None:
        await keys_handled(self.editor)  # F5 right after typing checks what was typed
        self.start_check()

    def start_check(self) -> None:
        if self.checking:
            self._check_again = True  # the file changed under a running check: check it after
            self.notify("A check is running; the new text is checked when it ends.", timeout=2)
            return
        if not self.save():
            return
        self.checking = True
        self._checked_text = self._disk_text
        if self.lab.debug:  # the step's cases, then a short training run
            self.show_status(f"checking … (what the step computes, then a short run: "
                             f"{self.lab.check_wait}; you can keep typing)", style="italic")
        else:
            self.show_status(f"checking … (the sandbox stops a call after "
                             f"{self._limit():g} s; you can keep typing)", style="italic")
        self.run_check()

    @staticmethod
    def _limit() -> float:
        from tutor.labs.judge import time_limit

        return time_limit()

    @work(thread=True, exclusive=True, group="lab-check")
    def run_check(self, jax: str = "auto", then_train: bool = False) -> None:
        from tutor.labs import runner

        started = time.monotonic()
        try:
            report = runner.run(self.lab, self.path, jax=jax)
        except Exception as exc:  # the tutor's own failure: say it, never crash the screen
            self.app.call_from_thread(self._check_failed, exc)
            return
        report.seconds = time.monotonic() - started
        self.app.call_from_thread(self.show_report, report, then_train)

    def _check_failed(self, exc: Exception) -> None:
        self.checking = False
        self.show_status(f"The check itself failed: {type(exc).__name__}: {exc}", "bold red")

    def show_report(self, report, then_train: bool = False) -> None:
        self.checking = False
        self.report = report
        if self._check_again and not then_train:
            self._check_again = False
            self.start_check()
            return
        from tutor.labs.report import report_lines

        parts = [Text(text, style=STYLES.get(style, ""))
                 for style, text in report_lines(report, keys=True)]
        self.set_panel(parts)
        mine = self.app.progress.code_lab(self.lab.name)
        solved_before = mine.solved
        mine.record_check(report.passed, report.total, report.solved, self._checked_text)
        self.app.save_progress()
        before = " · solved before" if solved_before else ""
        if report.syntax:
            self.show_status(report.syntax.splitlines()[0] + before, "bold red")
            self._go_to_line(report.syntax)
        elif report.load_error:
            self.show_status(report.load_error + before, "bold red")
        elif report.solved:
            done = (f"✓ the bug is fixed: all {report.total} checks pass"
                    if self.lab.debug else
                    f"✓ all {report.total} checks pass, under jax.numpy too: solved")
            self.show_status(done + (" · F8 trains with it" if self.lab.trains else ""),
                             "bold green")
            if not solved_before:
                self.notify(f"Lab {self.lab.name} solved.", timeout=4)
        elif report.all_pass and report.jax.status == "fail":
            self.show_status(f"✗ numpy passes, jax.numpy fails{before}: {report.jax.message}",
                             "bold red")
            if report.jax.line:
                self.editor.cursor_location = (report.jax.line - 1, 0)
        elif all(r.status == "todo" for r in report.results):
            self.show_status("Nothing written yet: the functions still raise "
                             f"NotImplementedError.{before}", "bold")
        elif solved_before:
            self.show_status(f"✗ solved before, now {report.passed}/{report.total} · F6 hint",
                             "bold red")
        else:
            self.show_status(f"✗ {report.passed} of {report.total} checks pass · F6 hint",
                             "bold red")
        if then_train:
            self._train_after(report)

    def _go_to_line(self, syntax: str) -> None:
        import re

        match = re.search(r"line (\d+), column (\d+)", syntax)
        if match:
            line, column = int(match.group(1)), int(match.group(2))
            self.editor.cursor_location = (max(line - 1, 0), max(column - 1, 0))

    # --- hints and the solution ---------------------------------------------------------------
    def action_hint(self) -> None:
        """The next rung of the ladder (``tutor.labs.hints``, as ``tutor lab hint`` gives it):
        the words, then the case worked by the calculator if the lab has one."""
        from tutor.labs.hints import rung, rungs

        mine = self.app.progress.code_lab(self.lab.name)
        total = rungs(self.lab)
        if mine.hints < total:
            mine.hints += 1
            self.app.save_progress()
        shown = [Text(f"Hint {n} of {total}: {rung(self.lab, n)}", style="yellow")
                 for n in range(1, mine.hints + 1)]
        if mine.hints >= total:
            shown.append(Text("That is every hint. F7 twice shows the reference solution.",
                              style="dim"))
        else:
            shown.append(Text("F6 again for the next one.", style="dim"))
        self.set_panel(shown)

    def action_solution(self) -> None:
        mine = self.app.progress.code_lab(self.lab.name)
        mine.solution_asks += 1
        self.app.save_progress()
        if mine.solution_asks < 2:
            self.set_panel([Text("The reference solution gives the lab away. Sure? Press F7 once "
                                 "more to see it (your file stays as it is).", style="yellow")])
            return
        self.set_panel([Text("The reference solution (your file is unchanged):", style="bold"),
                        Syntax(self.lab.solution(), "python", theme="ansi_dark",
                               background_color="default", word_wrap=True)])

    # --- $EDITOR ------------------------------------------------------------------------------
    def action_external_editor(self) -> None:
        from textual.app import SuspendNotSupported

        from tutor.labs.files import editor_command

        command = editor_command()
        if command is None:
            self.notify("Set $EDITOR (or $VISUAL) to your editor first, e.g. EDITOR=vim.",
                        severity="warning", timeout=6)
            return
        if not self.save():
            return
        try:
            with self.app.suspend():
                problem = self._run_editor(command)
        except SuspendNotSupported:
            # no terminal to hand over (headless, a web driver): run it without one
            self._editor_in_thread(command)
            return
        self.after_external_edit(problem)

    def _run_editor(self, command: list[str]) -> str:
        """Run the editor on the file and wait; "" or why it could not run."""
        try:
            subprocess.call([*command, str(self.path)])
        except OSError as exc:
            return f"Cannot run the editor {command[0]!r}: {exc.strerror}"
        return ""

    @work(thread=True, group="lab-editor")
    def _editor_in_thread(self, command: list[str]) -> None:
        problem = self._run_editor(command)
        self.app.call_from_thread(self.after_external_edit, problem)

    def after_external_edit(self, problem: str = "") -> None:
        if problem:
            self.notify(problem, severity="error", timeout=6)
            return
        self._disk_stamp = None  # look again now, whatever the clock's resolution
        self.poll_file()
        if not self.checking:
            self.start_check()

    # --- training -----------------------------------------------------------------------------
    def check_action(self, action: str, parameters: tuple) -> bool | None:
        if action == "letter":
            if self.focused is self.editor:
                return False  # typed into the code
            action = parameters[0]
        if action == "train":
            return bool(self.lab.trains)
        return True

    async def action_letter(self, action: str) -> None:
        await self.run_action(action)

    async def action_train(self) -> None:
        if not self.lab.trains:
            return
        await keys_handled(self.editor)
        if self.checking:
            self.notify("A check is running; train again when it ends.", timeout=3)
            return
        if not self.save():
            return
        self.checking = True
        self._checked_text = self._disk_text
        self.show_status("checking before training (numpy, then jax.numpy) …", style="italic")
        self.run_check(jax="always", then_train=True)

    def _train_after(self, report) -> None:
        from tutor.labs import comparison, training

        refusal = comparison.refuse_training(report, check="The report on this screen")
        if refusal:
            self.show_status(refusal, "bold red")
            self.notify(refusal, severity="error", timeout=8)
            return
        specs = training.specs(self.lab, self.path)
        self.app.start_training(specs, f"{self.lab.name}: library vs yours",
                                verdict=comparison.verdict)

    # --- leaving ------------------------------------------------------------------------------
    def action_edit(self) -> None:
        self.set_focus(self.editor)

    def action_leave(self) -> None:
        if self.focused is self.editor:  # the editor's own esc does this; a palette call too
            self.set_focus(self.query_one(LabResults))
            return
        self.save()
        self.app.open_chapter(self.lab.chapter, focus=f"code:{self.lab.name}")

    def on_unmount(self) -> None:
        self.save()
