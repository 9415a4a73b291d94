"""Shared test settings."""

from hypothesis import settings

# The 2-core CI machine is shared with other work; a per-example deadline only measures that.
settings.register_profile("rl-tutor", deadline=None, print_blob=True)
settings.load_profile("rl-tutor")
