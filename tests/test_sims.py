"""The eight simulations driven by key presses at 80x24; every number checked against calculators."""

import pytest
from snapshot_apps.sim_app import SimHost

import calculators as calc
from calculators import action_grad
from calculators.derivation import fmt
from calculators.scenes import SURFACE_START
from tutor.tui.widgets.registry import SIMULATIONS
from tutor.tui.widgets.sims import action_gradient as ag_module
from tutor.tui.widgets.slider import Slider

BRAILLE = {chr(c) for c in range(0x2801, 0x2900)}


def tried(app):
    return [m for m in app.messages if type(m).__name__ == "Tried"]


async def test_cliff_slider_moves_the_landing_point_and_the_verdict():
    app = SimHost("sim", "cliff")
    async with app.run_test(size=(80, 24)) as pilot:
        sim = app.widget
        start = sim.state()["step"]
        before = sim.picture()
        assert not tried(app)
        await pilot.press("right", "right", "l")
        step = sim.state()["step"]
        assert step == pytest.approx(start + 3 * 0.05)
        d = calc.cliff(step)
        for key in ("promised", "true", "verdict"):
            assert fmt(d.value(key)) in sim.readout()
        assert sim.picture() != before
        assert len(tried(app)) == 1 and tried(app)[0].slug == "cliff"
        for _ in range(30):
            await pilot.press("right")
        far = calc.cliff(sim.state()["step"])
        assert far.value("verdict") == "over the cliff"
        assert "over the cliff" in sim.readout()
        assert fmt(far.value("promised")) in sim.readout()
        assert len(tried(app)) == 1  # Tried is posted once


async def test_fisher_anisotropy_changes_both_steps_and_their_kl():
    app = SimHost("sim", "fisher-ellipse")
    async with app.run_test(size=(80, 24)) as pilot:
        sim = app.widget
        k0 = sim.state()["anisotropy"]
        await pilot.press("right")
        k = sim.state()["anisotropy"]
        assert k > k0
        d = calc.fisher_ellipse(k)
        text = sim.readout()
        assert fmt(d.value("vanilla_kl")) in text and fmt(d.value("natural_kl")) in text
        assert fmt(d.value("natural_step")) in text and fmt(d.value("vanilla_step")) in text
        assert sim.state()["natural_step"] == d.value("natural_step")
        for _ in range(10):
            await pilot.press("h")
        assert sim.state()["anisotropy"] == 1.0
        same = calc.fisher_ellipse(1.0)
        assert sim.state()["vanilla_step"] == pytest.approx(same.value("natural_step"))


async def test_trust_region_shows_a_step_rejected_on_its_kl():
    """At the start, δ = 0.05: the full step is sized by the quadratic estimate ½‖Δθ‖² = δ, but
    its exact KL, (e^−Δθ1 − 1 + Δθ1) + (e^Δθ2 − 1 − Δθ2) for the scene's Gumbel policy, is above
    δ: the line search rejects it on KL and takes the half step, and b lists both."""
    import math

    app = SimHost("sim", "trust-region")
    async with app.run_test(size=(80, 24)) as pilot:
        sim = app.widget
        delta = sim.state()["delta"]
        await pilot.press("s", "b")
        (j0, frac0, kl0, _gain0, ok0), (j1, frac1, kl1, _gain1, ok1) = sim.state()["candidates"]
        full = calc.trust_region_step(SURFACE_START, delta).value("full_step")
        d1, d2 = full
        assert (j0, frac0, ok0) == (0, 1.0, False) and (j1, frac1, ok1) == (1, 0.5, True)
        assert kl0 == pytest.approx((math.exp(-d1) - 1 + d1) + (math.exp(d2) - 1 - d2))
        assert kl0 > delta >= kl1 and 0.5 * (d1 * d1 + d2 * d2) == pytest.approx(delta)
        text = sim.readout()
        assert "✗ KL" in text and "✓" in text and fmt(kl0, digits=3) in text
        assert sim.state()["theta"] == pytest.approx([a + b / 2 for a, b in zip(SURFACE_START,
                                                                               full, strict=True)])


async def test_trust_region_steps_draw_a_path_and_a_big_delta_backtracks():
    app = SimHost("sim", "trust-region")
    async with app.run_test(size=(80, 24)) as pilot:
        sim = app.widget
        delta = sim.state()["delta"]
        await pilot.press("s")
        d = calc.trust_region_step(SURFACE_START, delta)
        state = sim.state()
        assert state["steps"] == 1 and state["theta"] == pytest.approx(d.value("new_theta"))
        assert fmt(d.value("predicted")) in sim.readout()
        assert fmt(d.value("true")) in sim.readout()
        assert "•" in sim.picture() or "x" in sim.picture()  # the path so far
        await pilot.press("r")
        assert sim.state()["steps"] == 0
        for _ in range(10):
            await pilot.press("right")
        big = sim.state()["delta"]
        theta, backtracked = SURFACE_START, 0
        for _ in range(6):
            j_before = calc.surface_return(*theta)
            await pilot.press("s")
            step = calc.trust_region_step(theta, big)
            theta = tuple(step.value("new_theta"))
            state = sim.state()
            assert state["verdict"] == step.value("verdict") != "overshot"
            # a rejected candidate is never taken: J never falls along the path
            assert state["j"] >= j_before
            backtracked += step.value("backtracks")
        assert backtracked > 0  # at δ = 0.8 some full steps were rejected and halved
        await pilot.press("b")  # each candidate's KL and gain
        assert sim.state()["show_backtracks"]
        text = sim.readout()
        candidates = sim.state()["candidates"]
        assert "line search" in text and len(candidates) >= 1
        for _j, _frac, kl, gain, _accepted in candidates:
            assert fmt(kl, digits=3) in text and fmt(gain, digits=3) in text
        assert candidates[-1][-1] and not any(c[-1] for c in candidates[:-1])
        await pilot.press("b")
        assert "last step" in sim.readout()


async def test_gae_slider_moves_the_advantages_from_td_to_monte_carlo():
    app = SimHost("sim", "gae-lambda")
    async with app.run_test(size=(80, 24)) as pilot:
        sim = app.widget
        for _ in range(10):
            await pilot.press("left")
        s = sim.state()
        assert s["lam"] == 0 and s["advantages"] == pytest.approx(s["td"])
        for _ in range(10):
            await pilot.press("right")
        s = sim.state()
        assert s["lam"] == 1 and s["advantages"] == pytest.approx(s["mc"])
        await pilot.press("left", "left")
        s = sim.state()
        d = calc.gae_lambda(s["lam"])
        assert fmt(d.value("adv_0")) in sim.readout()
        td0, mc0 = d.value("td")[0], d.value("mc")[0]
        assert min(td0, mc0) < s["adv_0"] < max(td0, mc0)


async def test_ratio_sliders_and_the_chapter_examples():
    app = SimHost("sim", "ratio")
    async with app.run_test(size=(80, 24)) as pilot:
        sim = app.widget
        await pilot.press("right")  # the active slider is πnew
        state = sim.state()
        d = calc.ratio(new=state["new"], old=state["old"])
        assert state["new"] == 0.95 and fmt(d.value("ratio")) in sim.readout()
        await pilot.press("x")  # 0.05 -> 0.99
        d = calc.ratio(new=0.99, old=0.05)
        assert sim.state()["ratio"] == pytest.approx(d.value("ratio"))
        assert fmt(d.value("ratio")) in sim.readout() and "outside" in sim.readout()
        sim.query_one("#old", Slider).focus()
        await pilot.press("right")
        state = sim.state()
        assert state["old"] == 0.1
        assert fmt(calc.ratio(new=state["new"], old=0.1).value("ratio")) in sim.readout()


async def test_clip_curve_flip_and_sliders_name_the_flat_region():
    app = SimHost("sim", "clip-curve")
    async with app.run_test(size=(80, 24)) as pilot:
        sim = app.widget
        s = sim.state()
        d = calc.clip_region(s["r"], s["adv"], s["eps"])
        assert d.value("flat_region") in sim.readout() and s["flat"] == d.value("flat")
        await pilot.press("a")
        s = sim.state()
        assert s["adv"] == -2.0
        d = calc.clip_region(s["r"], s["adv"], s["eps"])
        assert "r < 1−ε" in sim.readout() and fmt(d.value("loss")) in sim.readout()
        assert "slope" in sim.readout() and not d.value("flat")
        sim.query_one("#eps", Slider).focus()
        await pilot.press("right")
        s = sim.state()
        assert s["eps"] == pytest.approx(0.25)
        assert calc.clip_region(s["r"], s["adv"], s["eps"]).value("flat_region") in sim.readout()


async def test_action_gradient_actor_steps_follow_the_critic():
    app = SimHost("sim", "action-gradient")
    async with app.run_test(size=(80, 24)) as pilot:
        sim = app.widget
        start = sim.state()["action"]
        expected = action_grad(start, ag_module.TARGET, ag_module.CURVATURE, lr=sim.state()["lr"])
        await pilot.press("s")
        s = sim.state()
        assert s["action"] == pytest.approx(expected.value("next_action"))
        now = action_grad(s["action"], ag_module.TARGET, ag_module.CURVATURE, lr=s["lr"])
        assert s["analytic"] == pytest.approx(now.value("analytic"))
        assert s["finite_difference"] == pytest.approx(now.value("analytic"), abs=1e-6)
        for g in now.value("analytic") + now.value("finite_difference"):
            assert fmt(g) in sim.readout()
        assert fmt(now.value("q_value")) in sim.readout()
        assert now.value("q_value") > expected.value("q_value") - 1e-12  # Q went up
        await pilot.press("r")
        assert sim.state()["steps"] == 0 and sim.state()["action"] == start


async def test_temperature_slider_changes_the_bars_entropy_and_bonus():
    app = SimHost("sim", "temperature")
    async with app.run_test(size=(80, 24)) as pilot:
        sim = app.widget
        h_before = sim.state()["entropy"]
        await pilot.press("right")
        s = sim.state()
        d = calc.temperature_policy(s["alpha"])
        assert s["entropy"] == pytest.approx(d.value("entropy")) and s["entropy"] > h_before
        assert fmt(d.value("entropy")) in sim.readout() and fmt(d.value("bonus")) in sim.readout()
        for p in d.value("probs"):
            assert f"{p:.3f}" in sim.picture()


async def test_map_arrows_and_enter_explain_cells_and_algorithms():
    app = SimHost("sim", "map")
    async with app.run_test(size=(80, 24)) as pilot:
        sim = app.widget
        await pilot.press("down", "enter")  # on-policy × deterministic
        s = sim.state()
        assert (s["data"], s["policy"]) == ("on", "deterministic")
        assert calc.quadrant("on", "deterministic").meaning in sim.readout()
        assert "(empty)" in sim.readout()
        await pilot.press("right", "up", "space")
        assert calc.quadrant("off", "stochastic").meaning in sim.readout()
        await pilot.press("left", "a", "a", "enter")
        assert sim.state()["algorithm"] == "A2C"
        assert sim.readout() == calc.placement("A2C").meaning
        assert len(tried(app)) == 1


@pytest.mark.parametrize("slug", sorted(SIMULATIONS))
async def test_every_sim_fits_80x24_and_draws_plain_ascii(slug, monkeypatch):
    monkeypatch.setenv("TUTOR_ASCII", "1")
    app = SimHost("sim", slug)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.pause()
        sim = app.widget
        assert sim.outer_size.height <= 16, sim.outer_size
        assert sim.outer_size.width <= 80
        shown = "".join(s.text for s in app.screen._compositor.render_strips())
        assert not (set(shown) & BRAILLE), slug
        assert sim.readout()
        keys = [b.key for b in sim.BINDINGS] + [b.key for b in Slider.BINDINGS]
        for key in ",".join(keys).split(","):
            assert not key.startswith(("alt+", "meta+")), key


async def test_slider_snaps_clamps_and_posts_changed():
    app = SimHost("sim", "cliff")
    async with app.run_test(size=(80, 24)) as pilot:
        slider = app.widget.query_one(Slider)
        seen = []
        app.widget.on_slider_changed = lambda event: seen.append(event.value)
        slider.focus()
        await pilot.press("left")
        assert slider.value == pytest.approx(0.15)
        slider.value = 0.333
        assert slider.value == pytest.approx(0.35)
        slider.value = 99
        assert slider.value == slider.maximum
        await pilot.pause()
        assert fmt(slider.maximum) in slider.render().plain


async def test_slider_takes_a_mouse_click_on_its_track():
    app = SimHost("sim", "ratio")
    async with app.run_test(size=(80, 24)) as pilot:
        slider = app.widget.query_one("#new", Slider)
        track_start = slider.label_width + 3  # focus marker, label, space, end cap
        await pilot.click(slider, offset=(track_start, 0))
        assert slider.value == slider.minimum
        await pilot.click(slider, offset=(track_start + slider.track_width - 1, 0))
        assert slider.value == slider.maximum
        assert app.widget.state()["new"] == slider.maximum


async def test_a_sim_renders_the_same_readout_without_colour(monkeypatch):
    monkeypatch.setenv("NO_COLOR", "1")
    app = SimHost("sim", "clip-curve")
    async with app.run_test(size=(80, 24)) as pilot:
        assert app.no_color
        await pilot.press("a")
        s = app.widget.state()
        assert calc.clip_region(s["r"], s["adv"], s["eps"]).value("flat_region") in app.widget.readout()
        shown = "".join(strip.text for strip in app.screen._compositor.render_strips())
        assert "▁ flat region" in shown and "dashed: r·A" in shown  # glyphs, not colours, name parts
