"""A code lab's place in its chapter (``::: code NAME``): what to write, how far you are, and
enter to open the lab's editor screen."""

from __future__ import annotations

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.widgets import Static

from tutor.tui.widgets.base import Interactive


class CodeLabCard(Interactive):
    """The chapter's link to a code lab. Its slug is ``code:NAME`` (a palette jump focuses it)."""

    kind = "code"

    BINDINGS = [Binding("enter", "open", "Open the lab", id="code-lab.open",
                        tooltip="open the code lab: your file in an editor beside its checks")]

    def __init__(self, name: str) -> None:
        from tutor.labs.catalog import lab

        super().__init__()
        self.lab = lab(name)
        self.slug = f"code:{name}"  # type: ignore[misc]

    def compose(self) -> ComposeResult:
        yield Static(id="code-lab-text")

    def on_mount(self) -> None:
        kind = "Debug lab" if self.lab.debug else "Code lab"
        self.border_title = f"{kind}: {self.lab.title}"
        self.border_subtitle = "enter opens the editor"
        self.refresh_text()

    def status(self) -> str:
        """From the progress file's record: "solved ✓", "solved before, now 10/16", ..."""
        from tutor.labs import files
        from tutor.progress import CodeLabProgress

        path = files.path_of(self.lab)
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            text = None
        saved = self.app.progress.code_labs.get(self.lab.name) or CodeLabProgress()
        return saved.status(text, started=text is not None and text != self.lab.template())

    def refresh_text(self) -> None:
        lab = self.lab
        if lab.debug:  # its summary is the symptom the learner is told
            lines = [Text(f"The symptom: {lab.summary}"),
                     Text("Fix the bug: the code runs, but one line is wrong.", style="bold")]
        else:
            lines = [Text(lab.summary),
                     Text("Write " + ", ".join(f.signature() for f in lab.functions) + ".",
                          style="bold")]
        lines.append(Text(f"{self.status()} · on the command line: tutor lab open {lab.name} "
                          f"--edit, then tutor lab check {lab.name}", style="dim"))
        if lab.trains:
            lines.append(Text(f"Once it passes, it trains the cart-pole ({lab.trains}) in place "
                              "of the library's " + ("step." if lab.debug else "function."),
                              style="dim"))
        self.query_one("#code-lab-text", Static).update(Text("\n").join(lines))

    def readout(self) -> str:
        return self.status()

    def action_open(self) -> None:
        self.mark_tried()
        self.app.open_lab(self.lab.name)
