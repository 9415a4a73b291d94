"""Chapter 6 lab: estimate one component of ∇aQ from two critic values, by central differences."""

from __future__ import annotations

from calculators.critic import action_grad, quadratic_q
from calculators.derivation import fmt
from tutor.tui.widgets.labs._common import Task, TaskLab, close, number_check

TARGET = (0.5, 0.3)
CURVATURE = (2.0, 1.0)
H = 0.1
#: Answers within this distance of the analytic ∂Q/∂aᵢ count as right.
TOLERANCE = 0.01
#: (action, component) pairs: the chapter's example, both components, then a second action.
PROBLEMS = (((0.2, -0.1), 0), ((0.2, -0.1), 1), ((0.9, 0.6), 0), ((0.9, 0.6), 1))


def nudged(action: tuple[float, float], i: int, sign: float) -> list[float]:
    out = list(action)
    out[i] += sign * H
    return out


def critic_values(action: tuple[float, float], i: int) -> tuple[float, float]:
    """Q(a + h·eᵢ) and Q(a − h·eᵢ), what the lab shows."""
    return (quadratic_q(nudged(action, i, 1), TARGET, CURVATURE),
            quadratic_q(nudged(action, i, -1), TARGET, CURVATURE))


def diagnosis(action: tuple[float, float], i: int):
    """The hint for a wrong estimate: which step of (Q(a+h·eᵢ) − Q(a−h·eᵢ)) / 2h slipped."""
    q_up, q_down = critic_values(action, i)
    grad = action_grad(action, TARGET, CURVATURE, h=H).value("analytic")
    other = grad[1 - i]

    def diagnose(value: float) -> str | None:
        diff = q_up - q_down
        if close(value, diff / H, TOLERANCE) and diff:
            return f"you divided by h; central differences divide by 2h = {fmt(2 * H)}."
        if close(value, diff, TOLERANCE / 10) and diff:
            return f"that is the difference alone; divide it by 2h = {fmt(2 * H)}."
        if close(value, -diff / (2 * H), TOLERANCE) and diff:
            return "the sign is flipped: it is Q(a + h·e) − Q(a − h·e), the upper value first."
        if close(value, other, TOLERANCE) and not close(other, grad[i], TOLERANCE):
            return f"that is ∂Q/∂a{2 - i}; this task nudges a{i + 1}."
        return (f"compute (Q(a + h·e{i + 1}) − Q(a − h·e{i + 1})) / 2h = "
                f"({fmt(q_up)} − ({fmt(q_down)})) / {fmt(2 * H)}.")

    return diagnose


class FiniteDifferenceLab(TaskLab):
    """Two critic values in, one slope out; checked against the analytic k ⊙ (a* − a)."""

    slug = "finite-difference"
    title = "finite differences"

    def make_tasks(self) -> list[Task]:
        tasks = []
        for action, i in PROBLEMS:
            q_up, q_down = critic_values(action, i)
            d = action_grad(action, TARGET, CURVATURE, h=H)
            expected = d.value("analytic")[i]
            prompt = (f"Critic Q(a) = −½Σ kᵢ(aᵢ − a*ᵢ)², a* = {fmt(TARGET)}, k = {fmt(CURVATURE)}. "
                      f"Actor at a = {fmt(action)}, h = {fmt(H)}:\n"
                      f"  Q(a + h·e{i + 1}) = {fmt(q_up)}    Q(a − h·e{i + 1}) = {fmt(q_down)}\n"
                      f"Estimate ∂Q/∂a{i + 1} (checked within ±{fmt(TOLERANCE)} of the analytic).")
            tasks.append(Task(f"a={fmt(action)} i={i + 1}", prompt, f"∂Q/∂a{i + 1} ≈",
                              number_check(expected, TOLERANCE, diagnosis(action, i)),
                              lambda d=d: d))
        return tasks
