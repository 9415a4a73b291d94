"""Shared test settings."""

import os

import pytest
from hypothesis import settings

# The 2-core CI machine is shared with other work; a per-example deadline only measures that.
# Derandomized: every run of the suite draws the same examples, so CI passes or fails on the
# code, not on the draw. A property that fails only on some draws is a bug to look for with
# `python -m pytest --hypothesis-profile=explore` (fresh draws each run), not a coin CI tosses.
settings.register_profile("rl-tutor", deadline=None, print_blob=True, derandomize=True)
settings.register_profile("explore", deadline=None, print_blob=True)
settings.load_profile("rl-tutor")


_HOME: list[str] = []  # this process's stand-in for the user's data and state folders


def pytest_configure(config):
    # nothing a test does lands in the user's own folders (runs, labs, progress, the executables'
    # key): each test process gets throwaway ones, which a test's own monkeypatch still overrides;
    # the JAX cache (XDG_CACHE_HOME) stays the user's, as one_jax_cache_per_worker says
    import tempfile

    _HOME.append(tempfile.mkdtemp(prefix="rl-tutor-tests-"))
    for variable, folder in (("XDG_DATA_HOME", "data"), ("XDG_STATE_HOME", "state")):
        os.environ[variable] = os.path.join(_HOME[0], folder)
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


def pytest_unconfigure(config):
    import shutil

    for home in _HOME:
        shutil.rmtree(home, ignore_errors=True)


@pytest.fixture(scope="session", autouse=True)
def one_jax_cache_per_worker():
    """Every compile in a test worker goes through the tutor's persistent cache (its user cache
    directory, as for a learner's runs; ``RL_TUTOR_JAX_CACHE`` moves it): a program compiled
    once, by any test of any earlier run, loads from disk. Before, whether a worker used the
    cache at all depended on which test it happened to run first, and the suite took 5 to 8
    minutes. The training processes the tests start use the same cache (they inherit no
    ``RL_TUTOR_JAX_CACHE``); only the tests about the cache give theirs an empty one."""
    from algorithms.common.jax_setup import configure_jax

    configure_jax()


@pytest.fixture(autouse=True)
def no_bypass_left_behind():
    """A test that puts a lab's code in place in this process (``training.install``, a check's
    ``harness.replaced``) stands for a learner's worker or sandbox, where the executables cache
    stays bypassed for good; the next test is another process and starts without it."""
    yield
    import sys

    executables = sys.modules.get("algorithms.common.executables")
    if executables is not None:
        executables._BYPASSED.clear()
