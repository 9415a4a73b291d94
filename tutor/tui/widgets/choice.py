"""A radio button whose state reads without colour: ``(●)`` chosen, ``( )`` not, ``›`` the cursor.

Textual's own RadioButton draws the same ``●`` for both states and shows its set's cursor by a
background, both told apart by colour alone, which ``NO_COLOR`` and a monochrome terminal take
away. In ASCII mode (``TUTOR_ASCII``) the glyphs are ``(*)`` and ``>``.
"""

from __future__ import annotations

from textual.content import Content
from textual.style import Style
from textual.widgets import RadioButton

from tutor.render.plot import ascii_mode


class Choice(RadioButton):
    """A RadioButton drawn as ``›(●) label``: the cursor mark while its RadioSet has the focus
    and the cursor is on it (what enter or space would choose), then its state."""

    @property
    def _button(self) -> Content:
        plain = ascii_mode()
        cursor = self.has_class("-selected") and self.parent is not None and self.parent.has_focus
        mark = (">" if plain else "›") if cursor else " "
        inner = ("*" if plain else "●") if self.value else " "
        # the toggle's colour stays (green when chosen), but the glyphs carry the state
        colour = self.get_visual_style("toggle--button").foreground
        return Content.assemble(mark, (f"({inner})", Style(foreground=colour, bold=self.value)))
