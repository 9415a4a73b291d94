"""A chart widget: redraws a ``tutor.render.charts`` picture at its own size, only when asked."""

from __future__ import annotations

from collections.abc import Callable

from textual.widgets import Static

from tutor.render.plot import Frame

Producer = Callable[[int, int], Frame]


class ChartView(Static):
    """Shows ``producer(width, height)``; call ``redraw()`` when the data behind it changed."""

    DEFAULT_CSS = """
    ChartView { height: 1fr; min-height: 5; }
    """

    def __init__(self, producer: Producer | None = None, **kw) -> None:
        super().__init__("", **kw)
        self.producer = producer
        self._drawn_size: tuple[int, int] | None = None

    def redraw(self) -> None:
        width, height = self.content_size.width, self.content_size.height
        if self.producer is None or width < 10 or height < 3:
            return
        self._drawn_size = (width, height)
        self.update(self.producer(width, height).to_rich())

    def on_resize(self) -> None:
        if (self.content_size.width, self.content_size.height) != self._drawn_size:
            self.redraw()
