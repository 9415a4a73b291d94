"""Inspect a run's updates: the chapter's table filled with one update's own samples.

``←``/``→`` walk the probes (a live run's new ones arrive as it writes them), ``↑``/``↓`` pick a
row, ``enter`` works that sample through the calculator line by line (the same Derivation
``tutor calc`` prints), ``esc`` goes back to the run.
"""

from __future__ import annotations

from pathlib import Path

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import VerticalScroll
from textual.widgets import Footer, Static

from calculators.derivation import HIGHLIGHT_STYLE
from tutor.tui.screens.base import TutorScreen
from tutor.tui.widgets.derivation_view import DerivationView

#: seconds between looks for new probes of a live run
REFRESH_SECONDS = 1.0


class InspectScreen(TutorScreen):
    HELP_TITLE = "inspecting an update (a probe of its batch, as the chapter's table)"
    BINDINGS = [
        Binding("left", "probe(-1)", "Earlier", id="inspect.earlier", priority=True,
                tooltip="the probe of an earlier update"),
        Binding("right", "probe(1)", "Later", id="inspect.later", priority=True,
                tooltip="the probe of a later update (a live run adds them as it trains)"),
        Binding("up", "row(-1)", "Row", id="inspect.up", show=False, priority=True,
                tooltip="the row above"),
        Binding("down", "row(1)", "Row", id="inspect.down", show=False, priority=True,
                tooltip="the row below (pgup / pgdn scroll)"),
        Binding("enter", "derive", "Work the row", id="inspect.derive", priority=True,
                tooltip="work the selected sample through the calculator, line by line"),
        Binding("question_mark", "app.show_help_screen", "Help", id="inspect.help"),
        Binding("escape,q", "back", "Back", id="inspect.back", tooltip="back to the run"),
    ]

    def __init__(self, run_dir: Path) -> None:
        super().__init__()
        self.run_dir = Path(run_dir)
        self.probes: list[dict] = []
        self.index = -1  # the probe shown (-1: the latest, following new ones)
        self.row = 0
        self.show_derivation = False
        self.loaded = None
        self.box = (-1.0, 1.0)

    def compose(self) -> ComposeResult:
        yield Static("", id="title-bar")
        with VerticalScroll(id="inspect-body"):
            yield Static("", id="inspect-table")
            yield DerivationView(id="inspect-derivation")
            yield Static("", id="inspect-extra")
        yield Footer()

    def on_mount(self) -> None:
        from algorithms import rundir

        try:
            self.loaded = rundir.load_run(self.run_dir)
        except rundir.RunDirError as exc:
            self.query_one("#inspect-table", Static).update(Text(str(exc), style="bold red"))
            return
        from tutor.render.inspect import action_box

        self.box = action_box(self.loaded.env_id)
        self.refresh_probes()
        self.set_interval(REFRESH_SECONDS, self.refresh_probes)
        self.query_one("#inspect-body").focus()

    @property
    def current(self) -> int:
        return len(self.probes) - 1 if self.index < 0 else self.index

    def refresh_probes(self) -> None:
        from algorithms import rundir

        probes = rundir.read_probes(self.run_dir)
        if len(probes) != len(self.probes) or not self.probes:
            if self.index >= 0 and self.probes:
                # the writer thins old probes once there are too many: stay on the update shown
                # (or the nearest kept before it), not on a position that may be gone
                shown = self.probes[min(self.index, len(self.probes) - 1)].get("update", 0)
                kept = [i for i, p in enumerate(probes) if p.get("update", 0) <= shown]
                self.index = kept[-1] if kept else 0
            self.probes = probes
            self.redraw()

    def view(self):
        from tutor.render.inspect import view

        return view(self.loaded.algo, self.loaded.config, self.probes[self.current], self.box)

    def redraw(self) -> None:
        table_box = self.query_one("#inspect-table", Static)
        title = self.query_one("#title-bar", Static)
        label = (self.loaded.summary.get("label") if self.loaded else "") or self.run_dir.name
        if not self.probes:
            title.update(f" Inspect · {label}")
            table_box.update(Text("No probe yet: the run keeps one from its first update on.",
                                  style="italic"))
            return
        from tutor.render.inspect import ProbeError

        try:
            shown = self.view()
        except ProbeError as exc:
            title.update(f" Inspect · {label}")
            table_box.update(Text(f"This probe cannot be shown: {exc}.", style="bold red"))
            self.query_one("#inspect-extra", Static).update("")
            self.query_one(DerivationView).show(None)
            return
        probe = self.probes[self.current]
        follow = " (following the latest)" if self.index < 0 else ""
        title.update(f" Inspect · {label} · update {probe['update']:,} · probe "
                     f"{self.current + 1} of {len(self.probes)}{follow}")
        self.row = max(0, min(self.row, len(shown.table.rows) - 1))
        text = Text()
        lines = shown.table.text_lines()
        head = len(lines) - len(shown.table.rows)
        workable = shown.row_derivation(self.row) is not None
        for i, (line, highlighted) in enumerate(lines):
            # the cursor row ends in ◀ (in the room the header's last column leaves, so nothing
            # shifts) and is in reverse video where enter works it: both show without colour;
            # the rows the calculator sets apart are bold as well as coloured
            style = "bold" if i < head else (HIGHLIGHT_STYLE if highlighted else "")
            here = i - head == self.row
            if here and workable:
                style = "reverse"
            text.append(line, style=style)
            text.append("  ◀\n" if here else "\n", style="bold")
        table_box.update(text)
        extra = Text()
        for table in shown.extra:
            extra.append("\n".join(table.plain_lines()) + "\n\n")
        for note in shown.notes:
            extra.append(note + "\n", style="italic")
        self.query_one("#inspect-extra", Static).update(extra)
        self.query_one(DerivationView).show(
            shown.row_derivation(self.row) if self.show_derivation else None)

    def action_probe(self, delta: int) -> None:
        if not self.probes:
            return
        target = self.current + delta
        if target >= len(self.probes) - 1:
            self.index = -1  # at the newest: keep following it
        else:
            self.index = max(0, target)
        self.redraw()

    def action_row(self, delta: int) -> None:
        self.row += delta
        self.redraw()
        body = self.query_one("#inspect-body", VerticalScroll)
        table_top = self.query_one("#inspect-table").virtual_region.y
        line = table_top + 4 + self.row  # the title, the header and the rule come first
        if not body.scroll_y <= line < body.scroll_y + body.size.height - 1:
            body.scroll_to(y=max(0, line - body.size.height // 2), animate=False)

    def action_derive(self) -> None:
        self.show_derivation = not self.show_derivation
        self.redraw()
        if self.show_derivation:
            self.query_one(DerivationView).scroll_visible(animate=False)

    def action_back(self) -> None:
        self.app.pop_screen()
