"""A run's numbers in words, the same in `tutor runs show`, `tutor eval`, the headless summary and
the Train screen's env view. Standard library only."""

from __future__ import annotations

import math
from typing import Any


def fmt_value(value: Any, digits: int = 3) -> str:
    """A summary's number: ``digits`` significant digits, thousands grouped from 10⁴ on."""
    if value is None:
        return "-"
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        return f"{value:.{digits}g}" if abs(value) < 1e4 else f"{value:,.0f}"
    return str(value)


def best_eval_words(best: Any) -> str:
    """Which evaluation best.npz holds, in the terms it was chosen by: "the evaluation at step
    1,600,000: success 90% (mean return −6.6)", or "... : mean return 500" ("" if unknown)."""
    if not isinstance(best, dict) or not isinstance(best.get("step"), int):
        return ""
    head = f"the evaluation at step {best['step']:,}"
    mean = best.get("mean_return")
    mean_text = f"mean return {mean:.1f}" if isinstance(mean, int | float) else ""
    value = best.get("value")
    if best.get("metric") == "success" and isinstance(value, int | float):
        return f"{head}: success {value:.0%}" + (f" ({mean_text})" if mean_text else "")
    return f"{head}: {mean_text}" if mean_text else head
