"""The Train mode's plumbing: a training process per run, and the data the charts draw."""
