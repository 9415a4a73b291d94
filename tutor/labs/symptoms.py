"""A debug lab's symptom, claim by claim: every figure its summary tells the learner, checked.

A debug lab opens with the symptom its planted bug causes ("climbs to 200-450 in its first 10,000
steps, then falls back to about 30"). Those figures come from training runs, so they are not typed
in and trusted: lab.toml's ``[[symptom]]`` entries (``catalog.Claim``) say, for each phrase of
the summary with a figure in it (``says``), what it measures and the range it claims. A claim on the lab's Config
(``measure = "setting"``) is checked by the tests; a claim on a run is checked by
``bench/lab_training.py``, which trains the library and the planted file at the lab's own budget
and seed (what `tutor lab train` shows the learner) and prints each claim beside what it
measured. ``tests/test_code_labs_debug.py`` checks that no figure in a summary is left without a
claim.

Measures, over a run's training episodes (10 in a row, as the comparison's "last 10 episodes"):

* ``peak``: the highest mean of 10 consecutive episode returns, among the episodes that end by
  ``before`` steps (all of them without it);
* ``last``: the mean of the last 10 episode returns;
* ``final``: the final deterministic evaluation's mean return;
* ``reached``: the first step at which 10 consecutive episode returns average ``at`` or more
  (None: never);
* ``metric``: the last value of an update metric (``metric``, e.g. SAC's ``alpha``);
* ``setting``: a setting of the Config the lab's runs train with (``setting``, e.g. ``num_steps``).
"""

from __future__ import annotations

from typing import Any

from tutor.labs.catalog import Claim
from tutor.labs.comparison import RECENT as WINDOW  # the comparison's "last 10 episodes"
from tutor.labs.comparison import final_return


def _means(steps: list[float], returns: list[float]) -> list[tuple[float, float]]:
    """(the step the window's last episode ended at, the window's mean) for every WINDOW episodes
    in a row."""
    return [(steps[i + WINDOW - 1], sum(returns[i:i + WINDOW]) / WINDOW)
            for i in range(len(returns) - WINDOW + 1)]


def measure(claim: Claim, history: Any = None, config: Any = None) -> float | None:
    """What ``claim`` measures on a run's ``RunHistory`` (or, for a setting, on ``config``)."""
    if claim.measure == "setting":
        return float(getattr(config, claim.setting))
    steps, returns = list(history.returns.xs), list(history.returns.ys)
    means = _means(steps, returns)
    if claim.measure == "peak":
        kept = [m for step, m in means if claim.before is None or step <= claim.before]
        return max(kept) if kept else None
    if claim.measure == "last":
        return means[-1][1] if means else None
    if claim.measure == "reached":
        return next((step for step, m in means if m >= claim.at), None)
    if claim.measure == "final":
        return final_return(history)
    series = history.metrics.get(claim.metric)
    return series.ys[-1] if series is not None and series.ys else None
