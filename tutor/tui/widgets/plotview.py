"""A widget that shows one ``tutor.render.plot.Frame`` and redraws the moment it is given a new one."""

from __future__ import annotations

from textual.widgets import Static

from tutor.render.plot import Frame


class PlotView(Static):
    """Shows a Frame (braille/ASCII rows with style names) as Rich text; height follows the frame."""

    DEFAULT_CSS = """
    PlotView {
        height: auto;
        width: auto;
    }
    """

    def __init__(self, frame: Frame | None = None, *, name: str | None = None,
                 id: str | None = None, classes: str | None = None) -> None:
        super().__init__("", name=name, id=id, classes=classes)
        self._frame: Frame | None = None
        if frame is not None:
            self.show(frame)

    @property
    def frame(self) -> Frame | None:
        return self._frame

    def show(self, frame: Frame) -> None:
        """Replace the picture; Static.update refreshes the widget at once."""
        self._frame = frame
        self.update(frame.to_rich())

    def plain(self) -> str:
        """The picture as plain text (what a test or a screen reader sees)."""
        return self._frame.to_plain() if self._frame else ""
