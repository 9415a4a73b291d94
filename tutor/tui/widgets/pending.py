"""Keys acted on in the order they were typed, however fast they come (a fast typist, a burst
over a slow SSH link, a paste of keystrokes).

Textual hands each key to the widget focused when the key is dispatched, into that widget's own
queue, and runs a non-priority binding only once the key has bubbled back up to the app. So:

- a binding that moves focus (Tab, Enter in a form) runs after the next keys were already handed
  to the old widget: they land in the wrong field. Such keys are priority bindings here, which
  run at dispatch, in order, and move focus at once with ``Screen.set_focus`` (``Widget.focus``
  is queued behind the keys already sent);
- a priority binding that reads a field (Enter, F5) must first let the field take the keys typed
  before it: it awaits ``keys_handled(field)``, and no later key is dispatched meanwhile;
- an editing key bound on the field itself (backspace, the arrows, ctrl+w) runs after the
  characters typed behind it, so "12⌫3" gives "123". ``run_own_binding`` runs such a binding
  inside the field's own key handler instead, in order (Textual issue #6605).
"""

from __future__ import annotations

import asyncio
import contextlib

from textual import events
from textual.binding import NoBinding
from textual.widget import Widget

#: Never hold the keyboard longer than this, whatever happens to the widget.
LIMIT_SECONDS = 1.0


async def keys_handled(widget: Widget) -> None:
    """Return once ``widget`` has handled every message queued before this call."""
    done = asyncio.Event()
    if not widget.is_attached or not widget.call_later(done.set):
        return
    with contextlib.suppress(TimeoutError):
        await asyncio.wait_for(done.wait(), LIMIT_SECONDS)


async def run_own_binding(widget: Widget, event: events.Key) -> bool:
    """Run ``widget``'s own non-priority binding for this key now (stopping the key) and return
    True; False if it has none that runs. The app's keymap is not consulted (the tutor sets
    none)."""
    try:
        bindings = widget._bindings.get_bindings_for_key(event.key)
    except NoBinding:
        return False
    for binding in bindings:
        if not binding.priority and await widget.app.run_action(binding.action, widget):
            event.stop()
            event.prevent_default()
            return True
    return False
