"""Which widget class implements each `::: sim NAME` and `::: lab NAME` directive."""

from __future__ import annotations

import importlib

SIMULATIONS: dict[str, str] = {
    "cliff": "tutor.tui.widgets.sims.cliff:CliffSim",
    "fisher-ellipse": "tutor.tui.widgets.sims.fisher:FisherEllipseSim",
    "trust-region": "tutor.tui.widgets.sims.trust_region:TrustRegionSim",
    "ratio": "tutor.tui.widgets.sims.ratio:RatioSim",
    "clip-curve": "tutor.tui.widgets.sims.clip_curve:ClipCurveSim",
    "gae-lambda": "tutor.tui.widgets.sims.gae:GaeLambdaSim",
    "action-gradient": "tutor.tui.widgets.sims.action_gradient:ActionGradientSim",
    "temperature": "tutor.tui.widgets.sims.temperature:TemperatureSim",
    "map": "tutor.tui.widgets.sims.quadrant_map:QuadrantMapSim",
}

LABS: dict[str, str] = {
    "clip-by-hand": "tutor.tui.widgets.labs.clip_by_hand:ClipByHandLab",
    "finite-difference": "tutor.tui.widgets.labs.finite_difference:FiniteDifferenceLab",
    "entropy": "tutor.tui.widgets.labs.entropy_lab:EntropyLab",
}


def widget_class(kind: str, slug: str):
    """The class for a directive; raises KeyError for an unknown name."""
    table = SIMULATIONS if kind == "sim" else LABS
    module, _, name = table[slug].partition(":")
    return getattr(importlib.import_module(module), name)
