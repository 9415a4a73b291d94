"""Shared test settings."""

import os

from hypothesis import settings

# The 2-core CI machine is shared with other work; a per-example deadline only measures that.
settings.register_profile("rl-tutor", deadline=None, print_blob=True)
settings.load_profile("rl-tutor")


def pytest_configure(config):
    # no background compiles from the tutors the tests open (tests/test_warmup.py turns it on)
    os.environ.setdefault("RL_TUTOR_WARMUP", "0")
    # programs compile through JAX's cache alone, which shares one compile among the many tests
    # whose configs differ only in knobs that leave the program as it is (the executables cache
    # keys on the knobs, so it would compile each afresh); tests/test_executables.py and
    # tests/test_warmup.py turn it on
    os.environ.setdefault("RL_TUTOR_EXECUTABLE_CACHE", "0")
    # our envs are registered with Gymnasium before any test makes one, whatever imported
    # mini_envs first (the catalog reads without Gymnasium; mini_envs.register() registers)
    import mini_envs

    mini_envs.register()
