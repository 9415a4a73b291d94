"""A focusable one-line slider: label, track and value; left/right (or h/l) move it."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from rich.text import Text
from textual import events
from textual.binding import Binding
from textual.message import Message
from textual.reactive import reactive
from textual.widget import Widget

from calculators.derivation import fmt
from tutor.render.plot import ascii_mode

#: ← and → shown as one footer item, "←→ less/more", so a simulation's own keys fit beside them
NUDGE = Binding.Group("less/more", compact=True)


class Slider(Widget, can_focus=True):
    """A number between ``minimum`` and ``maximum`` in steps of ``step``, or one of ``values``.

    Posts ``Slider.Changed`` whenever the value changes (by key, mouse or code). The track is
    drawn with ``━``/``─`` and a ``●`` knob (``=``/``-`` and ``O`` in ASCII mode), so its position
    reads without colour.
    """

    DEFAULT_CSS = """
    Slider {
        height: 1;
        width: 1fr;
    }
    Slider:focus {
        text-style: bold;
    }
    """

    BINDINGS = [
        Binding("left,h", "nudge(-1)", "less", id="slider.less", group=NUDGE),
        Binding("right,l", "nudge(1)", "more", id="slider.more", group=NUDGE),
    ]

    value: reactive[float] = reactive(0.0)

    class Changed(Message):
        """The slider's value changed."""

        def __init__(self, slider: Slider, value: float) -> None:
            super().__init__()
            self.slider = slider
            self.value = value

        @property
        def control(self) -> Slider:
            return self.slider

    def __init__(self, label: str, value: float, minimum: float = 0.0, maximum: float = 1.0,
                 step: float = 0.1, *, values: Sequence[float] | None = None,
                 formatter: Callable[[float], str] | None = None, label_width: int = 0,
                 track_width: int = 24, name: str | None = None, id: str | None = None,
                 classes: str | None = None) -> None:
        super().__init__(name=name, id=id, classes=classes)
        self.label = label
        self.choices = list(values) if values else None
        if self.choices:
            minimum, maximum = self.choices[0], self.choices[-1]
        self.minimum, self.maximum, self.step = minimum, maximum, step
        self.formatter = formatter or fmt
        self.label_width = label_width or len(label)
        self.track_width = track_width
        self.set_reactive(Slider.value, self._snap(value))

    # --- value handling -----------------------------------------------------------------------
    def _snap(self, value: float) -> float:
        if self.choices:
            return min(self.choices, key=lambda c: abs(c - value))
        value = min(max(value, self.minimum), self.maximum)
        n = round((value - self.minimum) / self.step)
        return round(min(self.minimum + n * self.step, self.maximum), 10)

    def validate_value(self, value: float) -> float:
        return self._snap(value)

    def watch_value(self, old: float, new: float) -> None:
        if old != new:
            self.post_message(self.Changed(self, new))

    @property
    def fraction(self) -> float:
        if self.choices:
            return self.choices.index(self.value) / max(1, len(self.choices) - 1)
        span = self.maximum - self.minimum
        return (self.value - self.minimum) / span if span else 0.0

    def action_nudge(self, direction: int) -> None:
        if self.choices:
            i = self.choices.index(self.value) + direction
            self.value = self.choices[min(max(i, 0), len(self.choices) - 1)]
        else:
            self.value = self.value + direction * self.step

    def nudge(self, direction: int) -> None:
        """Move one notch (used by the widget that owns this slider)."""
        self.action_nudge(direction)

    # --- drawing ------------------------------------------------------------------------------
    def track(self) -> str:
        plain = ascii_mode()
        knob_at = round(self.fraction * (self.track_width - 1))
        full, empty, knob = ("=", "-", "O") if plain else ("━", "─", "●")
        ends = ("[", "]") if plain else ("◂", "▸")
        body = full * knob_at + knob + empty * (self.track_width - 1 - knob_at)
        return ends[0] + body + ends[1]

    def render(self) -> Text:
        # > marks the slider the keys move: focused, or its simulation's active one (-active)
        here = self.has_focus or self.has_class("-active")
        marker = ">" if here else " "
        text = Text(f"{marker}{self.label.rjust(self.label_width)} ")
        text.append(self.track(), style="bold" if here else "")
        text.append(f" {self.formatter(self.value)}", style="bold")
        return text

    def on_focus(self) -> None:
        self.refresh()

    def on_blur(self) -> None:
        self.refresh()

    def on_click(self, event: events.Click) -> None:
        start = len(self.label_width * " ") + 3  # marker, label, space, end cap
        cell = event.x - start
        if 0 <= cell < self.track_width:
            fraction = cell / max(1, self.track_width - 1)
            if self.choices:
                self.value = self.choices[round(fraction * (len(self.choices) - 1))]
            else:
                self.value = self.minimum + fraction * (self.maximum - self.minimum)
