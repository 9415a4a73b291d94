"""The help screen: every key, and how the tutor is laid out."""

from __future__ import annotations

from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import VerticalScroll
from textual.screen import ModalScreen
from textual.widgets import Markdown

HELP = """\
# Keys

| Where | Key | Does |
|---|---|---|
| everywhere | `?` | this help |
| everywhere | `ctrl+p` | command palette: jump to a chapter, simulation or calculator |
| everywhere | `ctrl+q` | quit |
| home | `↑` `↓` `enter` | choose and open a chapter |
| home | `c` | the calculator |
| chapter | `↑` `↓` `pgup` `pgdn` | scroll |
| chapter | `tab` / `shift+tab` | next / previous simulation, lab or question |
| chapter | `n` / `p` | next / previous chapter |
| chapter | `g` | jump to the quiz |
| chapter | `q` or `esc` | back home |
| simulation | `←` `→` (or `h` `l`) | move its slider; its other keys show in the footer |
| quiz | `1`-`4`, or `↑` `↓` `enter` | answer; `r` retries |

Progress saves as you go (chapters read, simulations tried, labs solved, quiz answers, where
you stopped); `tutor progress --reset` clears it. `tutor --ascii` draws plots in plain ASCII.
Press `esc` or `q` to close this help.
"""


class HelpScreen(ModalScreen):
    BINDINGS = [Binding("escape,q,question_mark", "dismiss", "Close", id="help.close")]

    def compose(self) -> ComposeResult:
        with VerticalScroll(id="help-body"):
            yield Markdown(HELP)

    def action_dismiss(self) -> None:
        self.dismiss()
