"""Draws the env frames: a Braille text canvas for render_mode="ansi", a numpy raster for "rgb_array".

Both canvases take world coordinates (metres, y up) and know nothing about the envs, so the cart-pole
and the reacher share them. Rendering is off the hot path: nothing here runs inside `step`.
"""

from __future__ import annotations

import numpy as np

# Braille cell: dot (column, row) -> bit, per the Unicode Braille Patterns block (U+2800).
_BRAILLE_BITS = ((0x01, 0x08), (0x02, 0x10), (0x04, 0x20), (0x40, 0x80))  # [row][column]


class BrailleCanvas:
    """A character grid where each cell holds 2x4 dots, plus whole-character overlays.

    A terminal cell is about twice as tall as it is wide, so 2x4 dots per cell gives nearly square
    dots and a circle drawn with equal radii looks round.
    """

    def __init__(self, columns: int, rows: int, x_range: tuple[float, float], y_range: tuple[float, float]):
        self.columns = columns
        self.rows = rows
        self._bits = [[0] * columns for _ in range(rows)]
        self._chars: dict[tuple[int, int], str] = {}
        self._x0, x1 = x_range
        self._y0, y1 = y_range
        self._dots_per_x = 2 * columns / (x1 - self._x0)
        self._dots_per_y = 4 * rows / (y1 - self._y0)

    def _dot(self, x: float, y: float) -> tuple[int, int]:
        """World point -> (dot column, dot row), row 0 at the top."""
        dx = int((x - self._x0) * self._dots_per_x)
        dy = 4 * self.rows - 1 - int((y - self._y0) * self._dots_per_y)
        return dx, dy

    def point(self, x: float, y: float) -> None:
        dx, dy = self._dot(x, y)
        if 0 <= dx < 2 * self.columns and 0 <= dy < 4 * self.rows:
            self._bits[dy // 4][dx // 2] |= _BRAILLE_BITS[dy % 4][dx % 2]

    def line(self, x0: float, y0: float, x1: float, y1: float) -> None:
        (a, b), (c, d) = self._dot(x0, y0), self._dot(x1, y1)
        n = max(abs(c - a), abs(d - b), 1)
        for i in range(n + 1):
            dx = round(a + (c - a) * i / n)
            dy = round(b + (d - b) * i / n)
            if 0 <= dx < 2 * self.columns and 0 <= dy < 4 * self.rows:
                self._bits[dy // 4][dx // 2] |= _BRAILLE_BITS[dy % 4][dx % 2]

    def circle(self, x: float, y: float, radius: float, dots: int = 96) -> None:
        for k in range(dots):
            phi = 2 * np.pi * k / dots
            self.point(x + radius * np.cos(phi), y + radius * np.sin(phi))

    def char(self, x: float, y: float, text: str) -> None:
        """Put `text` (one character) in the cell that holds world point (x, y)."""
        dx, dy = self._dot(x, y)
        column, row = dx // 2, dy // 4
        if 0 <= column < self.columns and 0 <= row < self.rows:
            self._chars[(row, column)] = text

    def lines(self) -> list[str]:
        out = []
        for r in range(self.rows):
            cells = [
                self._chars.get((r, c)) or (chr(0x2800 + bits) if bits else " ")
                for c, bits in enumerate(self._bits[r])
            ]
            out.append("".join(cells).rstrip())
        return out


class Raster:
    """An RGB uint8 image with world-coordinate drawing (y up)."""

    def __init__(self, height: int, width: int, x_range: tuple[float, float], y_range: tuple[float, float]):
        self.image = np.full((height, width, 3), 255, dtype=np.uint8)
        self._x0, x1 = x_range
        self._y0, y1 = y_range
        self._sx = width / (x1 - self._x0)
        self._sy = height / (y1 - self._y0)
        # pixel-centre world coordinates, computed once per frame
        self._px = self._x0 + (np.arange(width) + 0.5) / self._sx
        self._py = self._y0 + (height - np.arange(height) - 0.5) / self._sy

    def rect(self, x0: float, y0: float, x1: float, y1: float, color: tuple[int, int, int]) -> None:
        cols = (self._px >= x0) & (self._px <= x1)
        rows = (self._py >= y0) & (self._py <= y1)
        self.image[np.ix_(rows, cols)] = color

    def disc(self, x: float, y: float, radius: float, color: tuple[int, int, int]) -> None:
        mask = (self._py[:, None] - y) ** 2 + (self._px[None, :] - x) ** 2 <= radius * radius
        self.image[mask] = color

    def segment(self, x0: float, y0: float, x1: float, y1: float, half_width: float, color: tuple[int, int, int]) -> None:
        """A thick line: every pixel within half_width of the segment (x0, y0)-(x1, y1)."""
        ex, ey = x1 - x0, y1 - y0
        length2 = ex * ex + ey * ey or 1e-12
        px = self._px[None, :] - x0
        py = self._py[:, None] - y0
        t = np.clip((px * ex + py * ey) / length2, 0.0, 1.0)
        mask = (px - t * ex) ** 2 + (py - t * ey) ** 2 <= half_width * half_width
        self.image[mask] = color
