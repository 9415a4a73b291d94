"""What the simulations share: a plot, a readout under it, sliders, and glyphs for both modes."""

from __future__ import annotations

from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal
from textual.widgets import Static

from tutor.render.plot import ascii_mode
from tutor.tui.widgets.base import Interactive
from tutor.tui.widgets.plotview import PlotView
from tutor.tui.widgets.slider import NUDGE, Slider

#: Width of a simulation's picture: fits inside a chapter at 80 columns (border, padding, scrollbar).
PLOT_WIDTH = 66


def glyph(unicode: str, plain: str) -> str:
    """The Unicode glyph, or its ASCII stand-in under ``TUTOR_ASCII``."""
    return plain if ascii_mode() else unicode


class SimBase(Interactive):
    """A simulation with a picture (``#plot``), a readout (``#readout``) and zero or more sliders.

    left/right (h/l) on the simulation move its active slider (the first one, or the one last
    focused with Tab), which is marked with ``>`` while the simulation has the focus; with two
    sliders or more, Tab (shown in the footer) moves to the next one, and from the last on to
    the chapter's next part. Each slider also takes the keys itself when focused. Subclasses
    build the sliders in ``sliders()``, and draw everything from the calculators in
    ``redraw()``.
    """

    kind = "sim"
    side_by_side = False

    BINDINGS = [
        Binding("left,h", "nudge(-1)", "less", id="sim.less", group=NUDGE),
        Binding("right,l", "nudge(1)", "more", id="sim.more", group=NUDGE),
        Binding("tab", "next_slider", "Next slider", id="sim.next-slider",
                tooltip="the next slider (from the last one, tab goes on to the next part)"),
    ]

    DEFAULT_CSS = """
    SimBase #readout {
        height: auto;
    }
    SimBase .side {
        height: auto;
    }
    SimBase .side #readout {
        width: 1fr;
        height: auto;
        padding: 0 0 0 1;
    }
    SimBase .legend {
        height: auto;
        color: $text-muted;
    }
    """

    _active: Slider | None = None
    _readout_text = ""

    def sliders(self) -> list[Slider]:
        return []

    def compose(self) -> ComposeResult:
        if self.side_by_side:
            with Horizontal(classes="side"):
                yield PlotView(id="plot")
                yield Static(id="readout")
        else:
            yield PlotView(id="plot")
            yield Static(id="readout")
        yield Static(id="legend", classes="legend")
        yield from self.sliders()

    def on_mount(self) -> None:
        self.redraw()

    # --- keys and messages --------------------------------------------------------------------
    def active_slider(self) -> Slider | None:
        if self._active is not None:
            return self._active
        found = self.query(Slider)
        return found.first() if found else None

    def action_nudge(self, direction: int) -> None:
        slider = self.active_slider()
        if slider is not None:
            slider.nudge(direction)

    def check_action(self, action: str, parameters: tuple) -> bool | None:
        if action == "next_slider":  # not on the last slider: there tab leaves the simulation
            sliders = list(self.query(Slider))
            return len(sliders) > 1 and self.active_slider() is not sliders[-1]
        return True

    def action_next_slider(self) -> None:
        sliders = list(self.query(Slider))
        active = self.active_slider()
        if active in sliders[:-1]:
            # at once (Widget.focus would queue it): an arrow sent right after tab, in one
            # burst, moves the slider reached, not the one left
            self._active = sliders[sliders.index(active) + 1]
            self.screen.set_focus(self._active)

    def on_descendant_focus(self, event) -> None:
        if isinstance(event.widget, Slider):
            self._active = event.widget
        self.mark_active()

    def on_descendant_blur(self, _event) -> None:
        self.mark_active()

    def on_focus(self) -> None:
        self.mark_active()

    def on_blur(self) -> None:
        self.mark_active()

    def mark_active(self) -> None:
        """Mark the slider that left/right move while the focus is anywhere in the simulation
        (a focused slider marks itself)."""
        focused = self.screen.focused
        inside = focused is self or (focused is not None and focused in self.query(Slider))
        active = self.active_slider()
        for slider in self.query(Slider):
            marked = inside and slider is active
            if slider.has_class("-active") != marked:
                slider.set_class(marked, "-active")
                slider.refresh()

    def on_slider_changed(self, event: Slider.Changed) -> None:
        event.stop()
        self.mark_tried()
        self.redraw()

    def changed(self) -> None:
        """Something other than a slider changed (a key): count it as a try and redraw."""
        self.mark_tried()
        self.redraw()

    # --- drawing ------------------------------------------------------------------------------
    def redraw(self) -> None:
        raise NotImplementedError

    def show(self, frame, readout: str, legend: str = "") -> None:
        """Put up the picture, the readout and a one-line legend naming the glyphs."""
        self.query_one("#plot", PlotView).show(frame)
        self.query_one("#legend", Static).update(Text(legend))
        self.query_one("#legend", Static).display = bool(legend)
        self._readout_text = readout
        self.query_one("#readout", Static).update(Text(readout))

    def readout(self) -> str:
        return self._readout_text

    def picture(self) -> str:
        """The current picture as plain text."""
        return self.query_one("#plot", PlotView).plain()
