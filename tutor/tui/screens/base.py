"""The base of the tutor's full screens: each one checks the terminal size when it changes."""

from __future__ import annotations

from textual.screen import Screen


class TutorScreen(Screen):
    def on_resize(self) -> None:
        check = getattr(self.app, "check_size", None)
        if check is not None:
            self.app.call_after_refresh(check)
