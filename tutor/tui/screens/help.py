"""The help screen: the keys of the screen it was opened from, read from its bindings (so the list
can't drift from what the keys do), then the keys that work everywhere and a few words on the
tutor."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import VerticalScroll
from textual.screen import ModalScreen, Screen
from textual.widgets import Markdown

ABOUT = """\
## Everywhere

| Key | Does |
|---|---|
| `?` or `F1` | this help: the keys of the screen you are on (`F1` also where `?` is typed as text) |
| `ctrl+p` | command palette: jump to a chapter, simulation, lab or calculator |
| `ctrl+q` | quit (with runs training, you choose: stop them, keep them running, or stay) |
| `tab` / `shift+tab` | next / previous field, simulation, slider, lab or question |

Simulations, labs and questions show their own keys in the footer while they have the focus
(a simulation with two sliders shows `tab` to reach the next one); the chapter's `n` `p` `g` `t`
leave the footer then, to make room, and still work outside a box you type in.

Quitting: `q` in a chapter, the runs browser or this help never quits, it goes back. On the home
screen `q` quits, except as the first key after coming back to it: then it asks, and a second `q`
quits. So `esc q` or `q q` in a chapter only brings you home. `ctrl+q` quits at once, anywhere.

Progress saves as you go (chapters read, simulations tried, labs solved, quiz answers, where
you stopped); `tutor progress --reset` clears it. Runs live in the runs folder (`tutor runs`
lists them); a run keeps training when you quit the tutor if you ask it to, and the home screen
shows it when you come back. `tutor --ascii` draws plots in plain ASCII.
Press `esc` or `q` to close this help.
"""

#: Keys every screen has, listed once under "Everywhere".
_GLOBAL = ("question_mark", "f1", "ctrl+q", "ctrl+p", "ctrl+c", "tab", "shift+tab")


def _ours(node) -> set[str]:
    """The actions the tutor's own classes bind on ``node`` (a subclass of a Textual widget,
    such as CursorList, inherits the widget's cursor keys: those are not listed)."""
    return {b.action for cls in type(node).__mro__ if cls.__module__.startswith("tutor.")
            for b in cls.__dict__.get("BINDINGS", ()) if isinstance(b, Binding)}


def screen_keys(screen: Screen) -> list[tuple[str, str]]:
    """(key, what it does) for every binding active on ``screen``, footer-hidden ones included."""
    rows = []
    seen = set()
    for key, active in screen.active_bindings.items():
        binding = active.binding
        everywhere = key in _GLOBAL and active.node in (screen, screen.app)  # listed below
        if everywhere or not binding.description or binding.action in seen:
            continue
        if binding.action not in _ours(active.node) or "copy" in binding.action:
            continue  # a Textual widget's own cursor keys (up, down, page up, ...), copying
        seen.add(binding.action)
        keys = [k.strip() for k in binding.key.split(",")] if "," in binding.key else [key]
        shown = " ".join(f"`{screen.app.get_key_display(Binding(k, ''))}`" for k in keys)
        rows.append((shown, binding.tooltip or binding.description))
    return rows


def help_markdown(screen: Screen) -> str:
    title = getattr(screen, "HELP_TITLE", "") or type(screen).__name__.removesuffix("Screen")
    lines = [f"# Keys: {title}", "", "| Key | Does |", "|---|---|"]
    lines += [f"| {key} | {text} |" for key, text in screen_keys(screen)]
    return "\n".join(lines) + "\n\n" + ABOUT


class HelpScreen(ModalScreen):
    BINDINGS = [Binding("escape,q,question_mark,f1", "dismiss", "Close", id="help.close")]

    def __init__(self, screen: Screen | None = None) -> None:
        super().__init__()
        self.for_screen = screen

    def compose(self) -> ComposeResult:
        screen = self.for_screen or self.app.screen
        with VerticalScroll(id="help-body"):
            yield Markdown(help_markdown(screen))

    def action_dismiss(self) -> None:
        self.dismiss()
