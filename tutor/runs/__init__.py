"""Training runs from the tutor's side: starting, queueing, watching and re-attaching them, and
the chapters' experiments."""
