"""Chapter 5 lab: the clip by hand. Fill r·A, clip(r), the min and "gradient?" for each table row.

The rows are drawn (``draw_tables``) from a seed kept in the progress file with the cells
answered right and the row you were on, so reopening the chapter shows the same rows and the
same score: an ε and two advantages the chapter's tables do not use, with ratios inside the
band, on its edge and beyond it. Once every row is solved, ctrl+r draws new ones.

Enter is a priority binding: it waits until the box has taken the keys typed before it, checks,
and moves the cursor on before the next key is handed out (``tutor.tui.widgets.pending``), so a
fast "0.9⏎1.8⏎" fills two boxes.
"""

from __future__ import annotations

import random

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal
from textual.widgets import Input, Label, Static

import calculators as calc
from calculators.derivation import Derivation, fmt
from calculators.policy import kink
from tutor.tui.widgets.derivation_view import DerivationView
from tutor.tui.widgets.labs._common import LAB_CSS, AnswerBox, LabBase, close, parse_number
from tutor.tui.widgets.pending import keys_handled

#: The chapter's two tables, (advantage, ratios) at ε = 0.2: the lab draws other ones.
TEXT_EPS = 0.2
TEXT_TABLES = ((2.0, (0.9, 1.0, 1.1, 1.2, 1.5, 2.0)), (-2.0, (1.0, 0.8, 0.5, 1.5)))
EPSILONS = (0.1, 0.15, 0.25, 0.3)
ADVANTAGES = (0.5, 1.0, 1.5, 2.5, 3.0)
#: Numbers within this distance of the calculator's value count as right (the tables use 2 places).
TOLERANCE = 0.005
CELLS = ("unclipped", "clipped_ratio", "loss", "gradient")
CELL_LABELS = {"unclipped": "r·A", "clipped_ratio": "clip(r)", "loss": "min", "gradient": "grad? y/n"}
YES, NO, EDGE = ("y", "yes", "1", "true"), ("n", "no", "0", "false"), ("e", "edge")


def draw_tables(rng: random.Random) -> tuple[float, tuple[tuple[float, tuple[float, ...]], ...]]:
    """ε and two tables like the chapter's: a good action with six ratios (below, inside, on the
    upper edge and above the band) and a bad one with four (inside, on the lower edge, below and
    above), none of them the chapter's numbers."""
    eps = rng.choice(EPSILONS)
    lo, hi = round(1 - eps, 10), round(1 + eps, 10)

    def pick(a: float, b: float, k: int) -> list[float]:
        grid = [round(a + 0.05 * i, 10) for i in range(round((b - a) / 0.05) + 1)]
        return sorted(rng.sample([x for x in grid if abs(x - lo) > 1e-9 and abs(x - hi) > 1e-9], k))

    good = (*pick(lo - 0.2, lo - 0.05, 1), *pick(lo + 0.05, hi - 0.05, 2), hi,
            *pick(hi + 0.05, hi + 0.8, 2))
    bad = (1.0, lo, *pick(max(0.05, lo - 0.5), lo - 0.05, 1), *pick(hi + 0.05, hi + 0.6, 1))
    adv_good, adv_bad = rng.sample(ADVANTAGES, 2)
    return eps, ((adv_good, good), (-adv_bad, bad))


def rows(tables: tuple = TEXT_TABLES, eps: float = TEXT_EPS) -> list[tuple[int, Derivation]]:
    """(table number, the row's clip Derivation), from ``calculators.clip_table``."""
    out = []
    for t, (adv, rs) in enumerate(tables):
        out += [(t, child) for child in calc.clip_table(list(rs), adv, eps).children]
    return out


def expected_gradient(d: Derivation) -> str:
    r, adv, eps = d.inputs["r"], d.inputs["adv"], d.inputs["eps"]
    if kink(r, adv, eps):
        return "edge"
    return "no" if d.value("flat") else "yes"


def check_cell(d: Derivation, cell: str, text: str) -> tuple[bool, str]:
    """Check one typed cell of a row against the calculator; a wrong answer gets the step that slipped."""
    r, adv, eps = d.inputs["r"], d.inputs["adv"], d.inputs["eps"]
    lo, hi = 1 - eps, 1 + eps
    band = f"[{fmt(lo)}, {fmt(hi)}]"
    unclipped, cr, clipped = d.value("unclipped"), d.value("clipped_ratio"), d.value("clipped")
    loss = d.value("loss")
    if cell == "gradient":
        typed = text.strip().lower()
        want = expected_gradient(d)
        said = "yes" if typed in YES else "no" if typed in NO else "edge" if typed in EDGE else None
        if said is None:
            return False, "type y (a gradient remains), n (flat) or edge."
        if want == "edge":
            if said in ("edge", "yes"):
                return True, (f"edge: r sits on {fmt(r)}; from inside the band the slope is "
                              f"A = {fmt(adv)}, one step further out it is 0.")
            return False, (f"r = {fmt(r)} is the band's edge itself: from inside the band the "
                           f"slope is still A = {fmt(adv)}; answer edge.")
        if said == want:
            if want == "no":
                return True, "flat: the min keeps clip(r)·A, which no longer moves with r."
            outside = r > hi or r < lo
            return True, ("yes, and punished: r moved against A, so the min keeps r·A."
                          if outside else f"yes: the min keeps r·A, whose slope is A = {fmt(adv)}.")
        if want == "no":
            return False, (f"the min keeps clip(r)·A = {fmt(clipped)}; clip(r) is the constant "
                           f"{fmt(cr)} here, so its slope in r is 0 — flat.")
        return False, (f"the min keeps r·A = {fmt(unclipped)}, whose slope in r is A = {fmt(adv)}, "
                       "so a gradient remains.")
    value = parse_number(text)
    if value is None:
        return False, "type a number, e.g. 0.75 or −1.25."
    if cell == "unclipped":
        if close(value, unclipped, TOLERANCE):
            return True, f"r·A = {fmt(r)} × {fmt(adv)} = {fmt(unclipped)}."
        if close(value, -unclipped, TOLERANCE):
            return False, f"mind the sign: A = {fmt(adv)}, so r·A = {fmt(r)} × ({fmt(adv)})."
        if close(value, clipped, TOLERANCE) and cr != r:
            return False, ("that is clip(r)·A; the unclipped term multiplies the raw ratio "
                           f"r = {fmt(r)} by A.")
        if close(value, r + adv, TOLERANCE):
            return False, "multiply r by A, don't add them."
        return False, f"r·A is the ratio times the advantage: {fmt(r)} × ({fmt(adv)})."
    if cell == "clipped_ratio":
        if close(value, cr, TOLERANCE):
            return True, f"clip({fmt(r)}, {fmt(lo)}, {fmt(hi)}) = {fmt(cr)}."
        if close(value, r, TOLERANCE):
            return False, f"r = {fmt(r)} lies outside the band {band}: move it to the nearest edge."
        if close(value, lo if cr == hi else hi, TOLERANCE) and cr != r:
            return False, "wrong edge: above the band clip gives 1+ε, below it 1−ε."
        if close(value, clipped, TOLERANCE):
            return False, "clip(r) is the ratio alone; multiply by A only in the next step."
        if lo <= r <= hi:
            return False, f"r = {fmt(r)} is inside the band {band}, so clip leaves it unchanged."
        return False, f"clip(r) keeps r inside {band}: the nearest point of the band to r."
    if cell == "loss":
        if close(value, loss, TOLERANCE):
            return True, (f"min({fmt(unclipped)}, {fmt(clipped)}) = {fmt(loss)}, the "
                          f"{d.value('picked')} term.")
        if close(value, unclipped, TOLERANCE):
            return False, (f"you multiplied the unclipped ratio — clip r to {band} first: "
                           f"clip(r)·A = {fmt(clipped)} is the smaller term.")
        if close(value, clipped, TOLERANCE):
            return False, (f"you kept the clipped term, but r·A = {fmt(unclipped)} is smaller and "
                           "the min keeps it: a move against A is never clipped away.")
        if close(value, cr, TOLERANCE) and cr != clipped:
            return False, f"multiply clip(r) by A first: clip(r)·A = {fmt(cr)} × ({fmt(adv)})."
        if close(value, max(unclipped, clipped), TOLERANCE):
            return False, "that is the larger term; L takes the min of r·A and clip(r)·A."
        return False, f"L = min(r·A, clip(r)·A) = min({fmt(unclipped)}, {fmt(clipped)})."
    raise KeyError(cell)


class ClipByHandLab(LabBase):
    """The learner works two drawn tables, a good and a bad action, one row at a time."""

    slug = "clip-by-hand"
    title = "the clip by hand"

    BINDINGS = [
        Binding("enter", "check_row", "Check", id="clip-lab.check", show=False, priority=True,
                tooltip="check every filled cell of the row"),
        Binding("ctrl+n,f4", "row(1)", "Next row", id="clip-lab.next", priority=True),
        Binding("ctrl+y,f3", "row(-1)", "Prev row", id="clip-lab.previous", priority=True),
        Binding("ctrl+o,f2", "toggle_working", "Working", id="clip-lab.working"),
        Binding("ctrl+r", "redraw", "New rows", id="clip-lab.redraw",
                tooltip="draw new rows (once every row is solved)"),
    ]

    DEFAULT_CSS = LAB_CSS + """
    .answer-row Input, .answer-row Input:focus { width: 9; }
    #table { height: auto; }
    """


    def __init__(self, seed: int | None = None, **kwargs) -> None:
        """``seed`` fixes the rows (tests, snapshots) and keeps nothing; without it the lab takes
        its seed and answers from the app's progress (a fresh seed if there is none)."""
        super().__init__(**kwargs)
        self.saved = None  # the progress record when the app keeps one (HandLabProgress)
        self.index = 0
        self.right: set[tuple[int, str]] = set()
        self._feedback = ""
        self._explicit_seed = seed
        self.draw(seed)  # on mount, a saved seed replaces this draw (see restore)

    def draw(self, seed: int | None) -> None:
        self.eps, self.tables = draw_tables(random.Random(seed))
        self.rows = rows(self.tables, self.eps)

    @property
    def row(self) -> Derivation:
        return self.rows[self.index][1]

    def compose(self) -> ComposeResult:
        yield Static(id="prompt")
        yield Static(id="table")
        with Horizontal(classes="answer-row"):
            for cell in CELLS:
                yield Label(CELL_LABELS[cell])
                yield AnswerBox(placeholder="_____", id=f"cell-{cell}")
        yield Static(id="feedback")
        yield DerivationView(id="working")

    def on_mount(self) -> None:
        if self._explicit_seed is None:
            self.restore()
        self.show_row()

    def restore(self) -> None:
        """Take the seed, the right cells and the row from the progress file."""
        progress = getattr(self.app, "progress", None)
        if progress is None:
            return
        self.saved = progress.hand_lab(self.slug)
        self.draw(self.saved.seed)
        self.right = {(i, c) for i, c in self.saved.right if 0 <= i < len(self.rows) and c in CELLS}
        self.index = self.saved.row if 0 <= self.saved.row < len(self.rows) else 0
        if self.row_solved():  # left off having solved it: on to the next open row
            self.index = next((i for i in range(len(self.rows)) if not self.row_solved(i)),
                              self.index)

    def remember(self) -> None:
        if self.saved is not None:
            self.saved.right = sorted(self.right)
            self.saved.row = self.index
            self.app.save_progress()

    # --- state --------------------------------------------------------------------------------
    def row_solved(self, index: int | None = None) -> bool:
        i = self.index if index is None else index
        return all((i, cell) in self.right for cell in CELLS)

    def task_name(self, index: int | None = None) -> str:
        d = self.rows[self.index if index is None else index][1]
        sign = "+" if d.inputs["adv"] > 0 else ""
        return f"A={sign}{fmt(d.inputs['adv'])} r={fmt(d.inputs['r'])}"

    def readout(self) -> str:
        return self._feedback

    def state(self) -> dict:
        return {"row": self.task_name(), "index": self.index,
                "right": sorted(c for i, c in self.right if i == self.index),
                "solved": [self.task_name(i) for i in range(len(self.rows)) if self.row_solved(i)]}

    # --- drawing ------------------------------------------------------------------------------
    def _table_text(self) -> Text:
        table_no = self.rows[self.index][0]
        adv = self.tables[table_no][0]
        title = calc.clip_table(list(self.tables[table_no][1]), adv, self.eps).tables[0]
        text = Text(title.title, style="bold")
        text.append(f"\n  {'r':>5} {'r·A':>7} {'clip(r)':>8} {'min → L':>8}  gradient?")
        for i, (t, d) in enumerate(self.rows):
            if t != table_no:
                continue
            cells = [fmt(d.inputs["r"], 2)]
            shown = {
                "unclipped": fmt(d.value("unclipped"), 2),
                "clipped_ratio": fmt(d.value("clipped_ratio"), 2),
                "loss": fmt(d.value("loss"), 2),
                "gradient": expected_gradient(d),
            }
            cells += [shown[c] if (i, c) in self.right else "?" for c in CELLS]
            marker = ">" if i == self.index else " "
            line = f"\n{marker} {cells[0]:>5} {cells[1]:>7} {cells[2]:>8} {cells[3]:>8}  {cells[4]}"
            text.append(line, style="bold" if i == self.index else "")
        return text

    def show_row(self) -> None:
        self.show_row_header()
        self.query_one("#table", Static).update(self._table_text())
        for cell in CELLS:
            box = self.query_one(f"#cell-{cell}", Input)
            box.value = ""
            box.set_class((self.index, cell) in self.right, "-right")
        self.set_feedback("")
        self.show_working(self.row_solved())

    def show_row_header(self) -> None:
        d = self.row
        sign = "+" if d.inputs["adv"] > 0 else ""
        done = " ✓" if self.row_solved() else ""
        count = sum(self.row_solved(i) for i in range(len(self.rows)))
        self.query_one("#prompt", Static).update(Text(
            f"Row {self.index + 1} of {len(self.rows)}{done} · A = {sign}{fmt(d.inputs['adv'])}, "
            f"ε = {fmt(self.eps)}, r = {fmt(d.inputs['r'])} · solved {count}/{len(self.rows)} · Enter checks"))

    def set_feedback(self, text: str) -> None:
        self._feedback = text
        self.query_one("#feedback", Static).update(Text(text))

    def show_working(self, visible: bool) -> None:
        self.query_one("#working", DerivationView).show(self.row if visible else None)
        self.query_one("#table", Static).display = not visible

    # --- keys and answers ---------------------------------------------------------------------
    def submit(self, cell: str, text: str) -> bool:
        """Check one cell of the current row (what Enter does); True if it was right."""
        self.mark_tried()
        right, message = check_cell(self.row, cell, text)
        label = CELL_LABELS[cell].removesuffix(" y/n")
        if right:
            self.right.add((self.index, cell))
            self.remember()
            self.query_one(f"#cell-{cell}", Input).add_class("-right")
            self.query_one("#table", Static).update(self._table_text())
            if self.row_solved():
                self.mark_solved(self.task_name())
                count = sum(self.row_solved(i) for i in range(len(self.rows)))
                left = (f"{len(self.rows) - count} rows to go; ctrl+n for the next."
                        if count < len(self.rows) else
                        f"All {len(self.rows)} rows solved: both tables by hand. ctrl+r draws "
                        "new rows.")
                self.set_feedback(f"Row solved. {label}: {message} {left}")
                self.show_row_header()
                self.show_working(True)
                self.refresh_bindings()
            else:
                self.set_feedback(f"{label}: right. {message}")
                self._focus_next_open(cell)
        else:
            self.set_feedback(f"{label}: not yet — {message}")
        return right

    def _focus_next_open(self, cell: str) -> None:
        start = CELLS.index(cell)
        for c in CELLS[start + 1:] + CELLS[:start]:
            if (self.index, c) not in self.right:
                # at once, not as Widget.focus() does (queued behind keys already typed)
                self.screen.set_focus(self.query_one(f"#cell-{c}", Input))
                return

    async def action_check_row(self) -> None:
        """Enter checks every filled cell of the row, not only the one with the cursor."""
        box = self.app.focused
        if not isinstance(box, Input):
            return
        await keys_handled(box)  # the keys typed before Enter are in the box now
        cell = (box.id or "").removeprefix("cell-")
        if cell not in CELLS:
            return
        filled = [c for c in CELLS if (self.index, c) not in self.right
                  and self.query_one(f"#cell-{c}", Input).value.strip()]
        if cell not in filled:
            filled.insert(0, cell)
        messages = []
        for c in filled:
            self.submit(c, self.query_one(f"#cell-{c}", Input).value)
            messages.append(self._feedback)
            if self.row_solved():
                return
        if len(messages) > 1:
            self.set_feedback("  ".join(messages))

    async def action_row(self, direction: int) -> None:
        if isinstance(self.app.focused, Input):
            await keys_handled(self.app.focused)  # what was typed before goes to this row
        self.index = (self.index + direction) % len(self.rows)
        if self.saved is not None:
            self.saved.row = self.index  # saved with the next answer, or when the chapter closes
        self.show_row()
        self.screen.set_focus(self.query_one(f"#cell-{CELLS[0]}", Input))

    def check_action(self, action: str, parameters: tuple) -> bool | None:
        if action == "redraw":
            return all(self.row_solved(i) for i in range(len(self.rows)))
        return True

    def action_redraw(self) -> None:
        """New rows once every row is solved: a new seed, the score back to 0."""
        from tutor.progress import new_seed

        seed = new_seed()
        if self.saved is not None:
            self.saved.seed = seed
        self.draw(seed)
        self.right.clear()
        self.index = 0
        self.remember()
        self.show_row()
        self.refresh_bindings()
        self.screen.set_focus(self.query_one(f"#cell-{CELLS[0]}", Input))

    def action_toggle_working(self) -> None:
        showing = self.query_one("#working", DerivationView).derivation is not None
        self.show_working(not showing)
