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
from tutor.tui.widgets.slider import Slider

#: Width of a simulation's picture: fits inside a chapter at 80 columns (border, padding, scrollbar).
PLOT_WIDTH = 66


def glyph(unicode: str, plain: str) -> str:
    """The Unicode glyph, or its ASCII stand-in under ``TUTOR_ASCII``."""
    return plain if ascii_mode() else unicode


class SimBase(Interactive):
    """A simulation with a picture (``#plot``), a readout (``#readout``) and zero or more sliders.

    left/right (h/l) on the simulation move its active slider (the first one, or the one last
    focused with Tab); each slider also takes the keys itself when focused. Subclasses build the
    sliders in ``sliders()``, and draw everything from the calculators in ``redraw()``.
    """

    kind = "sim"
    side_by_side = False

    BINDINGS = [
        Binding("left,h", "nudge(-1)", "less", id="sim.less"),
        Binding("right,l", "nudge(1)", "more", id="sim.more"),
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

    def on_descendant_focus(self, event) -> None:
        if isinstance(event.widget, Slider):
            self._active = event.widget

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
