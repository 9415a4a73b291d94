"""The Train form's defaults on the reacher are the settings the benches tuned for it
(algorithms/config/tuned.py), for every algorithm tuned there, and a box the learner edited keeps
their text when the env changes."""

from __future__ import annotations

import pytest

from algorithms.config import parse_config
from algorithms.config.tuned import TUNED
from mini_envs.catalog import CARTPOLE, REACHER
from tutor.tui.app import TutorApp
from tutor.tui.screens.train_form import TrainFormScreen


@pytest.mark.parametrize("algo", ["ppo", "trpo", "npg", "reinforce", "sac", "td3"])
async def test_the_forms_reacher_defaults_are_the_tuned_ones(algo, tmp_path, monkeypatch):
    monkeypatch.setenv("RL_TUTOR_RUNS", str(tmp_path / "runs"))
    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        app.push_screen(TrainFormScreen(algo, REACHER))
        await pilot.pause()
        form = app.screen
        config = form.config()
        assert config == parse_config(algo, [], env_id=REACHER)
        for knob, text in TUNED[(algo, REACHER)].items():  # each tuned value, as the bench set it
            alone = parse_config(algo, [f"{knob}={text}"])
            assert getattr(config, knob) == getattr(alone, knob), knob
        assert config != parse_config(algo, [])  # not the cart-pole's defaults


async def test_an_edited_box_keeps_its_text_when_the_env_changes(tmp_path, monkeypatch):
    monkeypatch.setenv("RL_TUTOR_RUNS", str(tmp_path / "runs"))
    app = TutorApp(progress_path=tmp_path / "p.json")
    async with app.run_test(size=(80, 24)) as pilot:
        app.push_screen(TrainFormScreen("ppo", CARTPOLE))
        await pilot.pause()
        form = app.screen
        form.query_one("#knob-clip_eps").value = "0.1"
        form.env_id = REACHER
        form.follow_env()
        await pilot.pause()
        config = form.config()
        assert config.clip_eps == 0.1  # the learner's
        assert config == parse_config("ppo", ["clip_eps=0.1"], env_id=REACHER)  # the rest tuned
