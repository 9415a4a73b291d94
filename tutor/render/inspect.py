"""A run's probes as the chapters' tables: the lecture's numbers on the learner's own samples.

Each probe (``algorithms.rundir.read_probes``) holds the per-sample numbers an update computed.
Here every row is worked again by the calculators (``calculators.clip``, ``td3_target``,
``sac_target``), the same Derivation objects ``tutor calc`` prints, so the table and a row's full
derivation agree with the calculators by construction; the algorithm's own value stands beside
the calculator's so a learner sees they match. Used by ``tutor inspect`` and the Train screen's
``i``; standard library and calculators only (no jax).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import calculators as calc
from calculators.derivation import Derivation, Table, fmt


@dataclass(frozen=True)
class ProbeView:
    """One probe as a chapter's table, with the derivation behind each row."""

    title: str
    table: Table
    derivations: tuple[Derivation | None, ...]  # one per table row (None: nothing to derive)
    notes: tuple[str, ...] = ()
    extra: tuple[Table, ...] = ()  # e.g. TRPO's line search, the ratio histogram
    #: (the calculator's value, the update's own) for every row, and what they are
    checked: tuple[tuple[float, float], ...] = ()
    checked_name: str = ""

    def row_derivation(self, row: int) -> Derivation | None:
        return self.derivations[row] if 0 <= row < len(self.derivations) else None


class ProbeError(ValueError):
    """A probe that is not one the run's algorithm writes (a damaged or foreign probes.jsonl)."""


def view(algo: str, config: Any, probe: dict[str, Any], box: tuple[float, float] = (-1.0, 1.0)
         ) -> ProbeView:
    """The chapter's table for ``probe`` of a run of ``algo`` with ``config``; ``box`` is the
    first action dimension's (low, high) for TD3's smoothed target. The table is the one the
    algorithm declares beside its probe function (``PROBE_TABLE``), which the trainer writes into
    every probe; a probe written before that is looked up in the algorithm's module. ProbeError,
    saying what is wrong, if the probe lacks a number the table needs or holds one the
    calculators refuse."""
    try:
        table = probe.get("table") or _declared_table(algo)
        return TABLES[table](algo.upper(), config, probe,
                             f"update {probe['update']:,} at step {probe['step']:,}", box)
    except KeyError as exc:
        raise ProbeError(f"the probe of update {probe.get('update')} has no {exc.args[0]!r}, "
                         f"which {algo}'s probes hold") from None
    except (TypeError, ValueError, IndexError, ZeroDivisionError, OverflowError) as exc:
        raise ProbeError(f"the probe of update {probe.get('update')} holds numbers its table "
                         f"cannot be worked from ({type(exc).__name__}: {exc})") from None


def _declared_table(algo: str) -> str:
    """The table an algorithm declares for its probes (imports its module, so jax)."""
    from algorithms.interface import load_algorithm

    return load_algorithm(algo).PROBE_TABLE


def _table(title: str, columns: tuple[str, ...], rows: list[tuple], highlight=()) -> Table:
    cells = tuple(tuple(c if isinstance(c, str) else fmt(c) for c in row) for row in rows)
    values = tuple(tuple(row) for row in rows)
    return Table(title, columns, cells, values, highlight=tuple(highlight))


#: how close the update's float32 value must come to the calculator's float64 one to show ✓
AGREE = 1e-4


def agrees(ours: float, theirs: float) -> bool:
    return abs(ours - theirs) <= AGREE * max(1.0, abs(ours))


def mark(ours: float, theirs: float) -> str:
    return "✓" if agrees(ours, theirs) else f"≠ {fmt(theirs)}"


def _first(x: Any) -> float:
    """A per-sample value: a number, or the first component of an action vector."""
    return float(x[0]) if isinstance(x, list | tuple) else float(x)


# --- PPO: chapter 5's table on the real samples ---------------------------------------------------
def _ppo(name: str, config: Any, probe: dict, head: str, box) -> ProbeView:
    eps = config.clip_eps
    rows, derivations, flat, checked = [], [], [], []
    short = {"unclipped": "r·Â", "clipped": "clip", "both (equal)": "both"}
    for i, (r, a, objective, gradient) in enumerate(zip(
            probe["ratio"], probe["advantage"], probe["objective"], probe["gradient"],
            strict=True)):
        d = calc.clip(max(r, 1e-12), a, eps)
        derivations.append(d)
        kept = str(d.value("picked"))
        checked.append((d.value("loss"), objective))
        ok = agrees(d.value("loss"), objective) and agrees(d.value("grad"), gradient)
        rows.append((r, a, d.value("unclipped"), d.value("clipped"), d.value("loss"),
                     short.get(kept, kept), d.value("grad"), "✓" if ok else f"≠ {fmt(objective)}"))
        if d.value("flat"):
            flat.append(i)
    table = _table(
        f"PPO, {head}: L = min(r·Â, clip(r)·Â) at ε = {fmt(eps)} (chapter 5); ✓ where the "
        "update's own L and ∂L/∂r match the calculator's",
        ("r", "Â", "r·Â", "clip(r)·Â", "L", "min kept", "∂L/∂r", "update"), rows, highlight=flat)
    edges = probe["hist_edges"]
    hist = _table(
        f"the whole batch's ratios, band [{fmt(1 - eps)}, {fmt(1 + eps)}]",
        ("r from", "to", "Â > 0", "Â < 0"),
        [(edges[i], edges[i + 1], probe["hist_positive"][i], probe["hist_negative"][i])
         for i in range(len(edges) - 1)],
        highlight=[i for i in range(len(edges) - 1)
                   if edges[i + 1] <= 1 - eps or edges[i] >= 1 + eps])
    notes = (f"{len(flat)} of {len(rows)} samples here sit where the clip is flat (zero gradient); "
             f"over the batch {fmt(100 * probe['clip_high'])}% of ratios are above 1 + ε and "
             f"{fmt(100 * probe['clip_low'])}% below 1 − ε; approximate KL {fmt(probe['approx_kl'])}.",)
    return ProbeView("PPO's clip on this update's samples", table, tuple(derivations), notes,
                     (hist,), tuple(checked), "L^CLIP per sample")


# --- DDPG / TD3: the target, both critics, the TD error -------------------------------------------
def _td3(name: str, config: Any, probe: dict, head: str, box: tuple[float, float]) -> ProbeView:
    gamma = config.gamma
    single = "q_next" in probe  # DDPG's one critic; TD3's twins write q1_next and q2_next
    smoothing = getattr(config, "target_policy_smoothing", False)
    scale = (box[1] - box[0]) / 2
    rows, derivations, checked = [], [], []
    for i in range(len(probe["reward"])):
        done = bool(probe["done"][i])
        if single:
            q1n = q2n = probe["q_next"][i]
            q1, q2 = probe["q"][i], None
        else:
            q1n, q2n = probe["q1_next"][i], probe["q2_next"][i]
            q1, q2 = probe["q1"][i], probe["q2"][i]
        kwargs = {}
        if smoothing:
            kwargs = {"mu_next": _first(probe["mu_next"][i]), "noise": config.target_noise * scale,
                      "noise_clip": config.target_noise_clip * scale, "z": _first(probe["z"][i]),
                      "low": box[0], "high": box[1]}
        d = calc.td3_target(probe["reward"][i], gamma, q1n, q2n, done, **kwargs)
        derivations.append(d)
        checked.append((d.value("target"), probe["target"][i]))
        rows.append((probe["reward"][i], "yes" if done else "no", q1n, q2n, d.value("target"),
                     mark(d.value("target"), probe["target"][i]), q1,
                     "-" if q2 is None else q2, probe["td_error"][i]))
    formula = ("y = r + γ(1 − d)·Q′(s′, μ′(s′))" if single
               else "y = r + γ(1 − d)·min(Q′₁, Q′₂) at the smoothed ã")
    table = _table(f"{name}, {head}: {formula}, γ = {fmt(gamma)} (chapter 6); ✓ where the "
                   "update's own y matches the calculator's",
                   ("r", "done", "Q′₁", "Q′₂", "y", "update", "Q₁(s,a)", "Q₂(s,a)", "Q₁ − y"),
                   rows)
    grads = _table("the slope the actor climbs: ∇aQ₁(s, a) at a = μθ(s)",
                   ("μθ(s)", "∇aQ₁"),
                   [(_first(a), _first(g)) for a, g in zip(probe["policy_action"],
                                                           probe["action_gradient"], strict=True)])
    gaps = [abs(r[2] - r[3]) for r in rows if isinstance(r[3], float)]
    notes = ()
    if not single and gaps:
        notes = (f"the twin target critics differ by {fmt(sum(gaps) / len(gaps))} on average here; "
                 "the target takes the smaller.",)
    return ProbeView(f"{name}'s target on this update's minibatch", table, tuple(derivations),
                     notes, (grads,), tuple(checked), "the TD target y")


# --- SAC: the soft target ----------------------------------------------------------------------------
def _sac(name: str, config: Any, probe: dict, head: str, box) -> ProbeView:
    gamma, alpha = config.gamma, probe["alpha"]
    rows, derivations, checked = [], [], []
    for i in range(len(probe["reward"])):
        done = bool(probe["done"][i])
        d = calc.sac_target(probe["reward"][i], gamma, probe["q1_next"][i], probe["q2_next"][i],
                            alpha, probe["logp_next"][i], done)
        derivations.append(d)
        checked.append((d.value("target"), probe["target"][i]))
        rows.append((probe["reward"][i], "yes" if done else "no", probe["q1_next"][i],
                     probe["q2_next"][i], probe["logp_next"][i], d.value("target"),
                     mark(d.value("target"), probe["target"][i]), probe["q1"][i], probe["q2"][i]))
    table = _table(f"SAC, {head}: y = r + γ(1 − d)(min Q′ − α log π(a′|s′)), γ = {fmt(gamma)}, "
                   f"α = {fmt(alpha)} (chapter 7); ✓ where the update's own y matches",
                   ("r", "done", "Q′₁", "Q′₂", "log π′", "y", "update", "Q₁(s,a)", "Q₂(s,a)"),
                   rows)
    notes = (f"the policy's entropy {fmt(probe['entropy'])} against its target "
             f"{fmt(probe['target_entropy'])}: α "
             + ("grows" if probe["entropy"] < probe["target_entropy"] else "shrinks")
             + " while the entropy stays on this side.",)
    return ProbeView("SAC's soft target on this update's minibatch", table, tuple(derivations),
                     notes, (), tuple(checked), "the soft target y")


# --- NPG / TRPO: the step, and TRPO's line search ---------------------------------------------------
def _natural(name: str, config: Any, probe: dict, head: str, box) -> ProbeView:
    table = _table(f"{name}, {head}: what the quadratic model promised, and what happened",
                   ("", "predicted", "measured"),
                   [("mean KL", probe["predicted_kl"], probe["measured_kl"]),
                    ("surrogate improvement", probe["predicted_improvement"],
                     probe["measured_improvement"])])
    extra: tuple[Table, ...] = ()
    notes = [f"the budget δ = {fmt(config.delta)}: the natural step is scaled so that "
             "½ΔᵀFΔ = δ."]
    if "search_kl" in probe:  # TRPO's line search
        taken = int(probe["backtracks"]) if probe["accepted"] else None
        rows = []
        for j, (f, kl, gain, ok) in enumerate(zip(probe["search_fraction"], probe["search_kl"],
                                                  probe["search_improvement"],
                                                  probe["search_acceptable"], strict=True)):
            verdict = ("taken" if j == taken else "acceptable" if ok else
                       "rejected: KL > δ" if kl > config.delta else "rejected: no improvement")
            rows.append((j, f, kl, gain, verdict))
        extra = (_table("the line search: θ + cʲΔ until KL ≤ δ and the surrogate improves",
                        ("j", "cʲ", "mean KL", "improvement", "verdict"), rows,
                        highlight=[taken] if taken is not None else []),)
        notes.append("no candidate passed: the policy stayed put" if taken is None else
                     f"backtracked {taken} time{'s' if taken != 1 else ''}: "
                     f"step cʲΔ with cʲ = {fmt(rows[taken][1])}")
    return ProbeView(f"{name}'s step on this update's batch", table, (None, None),
                     tuple(notes), extra)


# --- REINFORCE: the estimator's terms and the step ----------------------------------------------------
def _reinforce(name: str, config: Any, probe: dict, head: str, box) -> ProbeView:
    rows = [(lp, a, w) for lp, a, w in zip(probe["log_prob"], probe["advantage"],
                                           probe["weighted"], strict=True)]
    table = _table(f"REINFORCE, {head}: the terms log π(a|s)·Â whose mean's gradient is ĝ "
                   "(chapter 0)", ("log π(a|s)", "Â", "log π · Â"), rows)
    expected = config.learning_rate * probe["grad_norm"]
    notes = (f"the step: α = {fmt(probe['step_size'])}, ‖ĝ‖ = {fmt(probe['grad_norm'])}, "
             f"θ moved ‖Δθ‖ = {fmt(probe['step_norm'])}"
             + (f" (α‖ĝ‖ = {fmt(expected)} for plain SGD)" if config.optimizer == "sgd" else "")
             + ".",)
    return ProbeView("REINFORCE's estimator on this update's batch", table,
                     tuple(None for _ in rows), notes)


#: The chapters' tables by the name an algorithm declares beside its probe (``PROBE_TABLE``).
TABLES = {"clip": _ppo, "td-target": _td3, "soft-target": _sac, "natural-step": _natural,
          "policy-gradient": _reinforce}


def action_box(env_id: str) -> tuple[float, float]:
    """The first action dimension's bounds (for TD3's smoothed target), (-1, 1) if discrete."""
    try:
        from algorithms.common.envs import make_env

        env = make_env(env_id)
        low, high = env.action_space.low, env.action_space.high
        env.close()
        return float(low.ravel()[0]), float(high.ravel()[0])
    except Exception:
        return -1.0, 1.0
