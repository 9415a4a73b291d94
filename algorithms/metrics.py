"""What the algorithms report on each update, named once: every view (the Train screen's panels,
the headless progress line, `tutor runs show`, the experiments' outcome lines) reads this table
instead of listing the names each algorithm uses.

Different algorithms report different quantities of one kind, and the names keep them apart
(PPO's ``approx_kl`` is a sample estimate, TRPO's ``kl`` the measured mean KL; DDPG's
``critic_loss`` regresses Q, PPO's ``value_loss`` regresses V); a metric's ``kind`` is what a view
shows them under. Standard library only.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Metric:
    name: str  # the key in an UpdateEvent's metrics
    kind: str  # what a view shows it as: "policy loss", "value loss", "KL", ...
    doc: str
    summary: bool = False  # shown among a run's last metrics (`tutor runs show`, headless)


METRICS: dict[str, Metric] = {m.name: m for m in (
    Metric("policy_loss", "policy loss", "the policy's loss (−surrogate, −L^CLIP, −ĝ's objective)", True),
    Metric("actor_loss", "policy loss", "SAC's actor loss E[α log π(ã|s) − min Q(s, ã)]", True),
    Metric("actor_objective", "policy objective", "DDPG's and TD3's E[Q(s, μ(s))], ascended"),
    Metric("value_loss", "value loss", "½ E[(V_φ(s) − R̂)²], the critic V's regression", True),
    Metric("critic_loss", "value loss", "Σ mean (Q_φ(s, a) − y)², the critics' regression", True),
    Metric("approx_kl", "KL", "PPO's estimate E[(r − 1) − log r] of KL(π_θ ‖ π_θ′)", True),
    Metric("kl", "KL", "the measured mean KL(π_θ ‖ π_θ′) of the step taken", True),
    Metric("quadratic_kl", "KL", "½ΔᵀFΔ, the quadratic model's KL of the full step"),
    Metric("clip_fraction", "clip fraction", "the fraction of samples whose ratio left the band", True),
    Metric("entropy", "entropy", "the policy's entropy H (SAC: −mean log π)", True),
    Metric("alpha", "α", "SAC's temperature", True),
    Metric("alpha_loss", "α loss", "the temperature's loss −log α · (log π + H̄)"),
    Metric("q_estimate", "critic estimate", "the critic's Q(s₀, μ(s₀)) on recent start states"),
    Metric("observed_return", "observed return",
           "the discounted return observed from those start states"),
    Metric("overestimation", "critic bias", "q_estimate − observed_return"),
    Metric("q_mean", "Q", "the critic's mean Q(s, a) on the minibatch"),
    Metric("explained_variance", "explained variance", "1 − Var[R̂ − V] / Var[R̂]", True),
    Metric("grad_norm", "gradient norm", "the policy gradient's norm"),
    Metric("step_norm", "step norm", "‖Δθ‖ of the step taken"),
    Metric("surrogate_improvement", "surrogate gain", "L(θ′) − L(θ) of the step taken"),
    Metric("expected_improvement", "predicted gain", "gᵀ(θ′ − θ), the linear model's gain"),
    Metric("backtracks", "backtracks", "the line search's shrinks before a step passed", True),
    Metric("accepted", "accepted", "1 if the line search took a step, 0 if θ stayed"),
    Metric("minibatch_steps", "minibatch steps", "Adam steps applied (target_kl may stop early)"),
    Metric("loss", "total loss", "PPO's L(θ′, φ) = −L^CLIP + c_v·value − c_H·entropy"),
    Metric("eval_return", "evaluation return", "the periodic deterministic evaluation's mean return"),
    Metric("eval_success", "evaluation success", "its success rate, for an env that reports one"),
    Metric("eval_seconds", "evaluation time", "seconds the evaluation took"),
)}

#: The Train screen's metric panels: a title and the kinds of metric it overlays.
PANELS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("losses", ("policy loss", "value loss")),
    ("KL and clip fraction", ("KL", "clip fraction")),
    ("entropy and α", ("entropy", "α")),
    ("critic estimate vs observed return", ("critic estimate", "observed return")),
)


def kind_of(name: str) -> str:
    """What ``name`` is shown as ("" for a metric not in the table)."""
    metric = METRICS.get(name)
    return metric.kind if metric else ""


def of_kind(metrics: Mapping[str, Any], kind: str) -> list[str]:
    """The names in ``metrics`` (a metrics dict, or series by name) that are of ``kind``, in the
    table's order."""
    return [name for name, m in METRICS.items() if m.kind == kind and name in metrics]


def first_of_kind(metrics: Mapping[str, Any], kind: str) -> tuple[str, Any] | None:
    """The first metric of ``kind`` present in ``metrics``, as (name, value); None if none is."""
    names = of_kind(metrics, kind)
    return (names[0], metrics[names[0]]) if names else None


def summary_names(metrics: Mapping[str, Any]) -> list[str]:
    """The names a run's summary lists among its last metrics, in the table's order."""
    return [name for name, m in METRICS.items() if m.summary and name in metrics]
