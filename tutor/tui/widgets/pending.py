"""Wait until a widget has handled the keys already sent to it, so a key can act on what the
learner typed before it.

Textual hands each key to the widget focused when the key is dispatched, into that widget's own
queue. A binding that moves focus or reads a field (Tab, Enter, F5) runs when its own key is
handled, and keys typed just after it (a fast typist, a burst over SSH, a paste) may already sit
in the old widget's queue: they land in the wrong field, or the check reads the text without
them. A priority binding runs at dispatch time instead, in order; when it must read a field, it
first awaits ``keys_handled(field)`` (a callback queued behind the field's pending keys), and
while it waits no later key is dispatched.
"""

from __future__ import annotations

import asyncio

from textual.widget import Widget

#: Never hold the keyboard longer than this, whatever happens to the widget.
LIMIT_SECONDS = 1.0


async def keys_handled(widget: Widget) -> None:
    """Return once ``widget`` has handled every message queued before this call."""
    done = asyncio.Event()
    if not widget.is_attached or not widget.call_later(done.set):
        return
    try:
        await asyncio.wait_for(done.wait(), LIMIT_SECONDS)
    except TimeoutError:
        pass
