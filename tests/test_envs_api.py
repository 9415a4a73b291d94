"""The Gymnasium contract of the mini envs: checker, seeding, vector envs, wrappers, bad input, rendering."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pymunk
import pytest
from gymnasium.error import InvalidAction, ResetNeeded
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st

import mini_envs
from mini_envs.cartpole import CartPoleEnv, _CartPoleBase
from mini_envs.reacher import ReacherEnv

IDS = list(mini_envs.ENV_IDS)


@pytest.mark.parametrize("render_mode", [None, "ansi", "rgb_array"])
@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes_without_a_single_warning(env_id, render_mode):
    env = gym.make(env_id, render_mode=render_mode)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


def test_registration_carries_limits_once():
    specs = {env_id: gym.spec(env_id) for env_id in IDS}
    assert specs["mini_envs/CartPole-v0"].max_episode_steps == 500
    assert specs["mini_envs/CartPole-v0"].reward_threshold == 475.0
    assert specs["mini_envs/CartPoleContinuous-v0"].max_episode_steps == 500
    assert specs["mini_envs/Reacher-v0"].max_episode_steps == 50
    for env_id in IDS:
        env, time_limits = gym.make(env_id), 0
        while isinstance(env, gym.Wrapper):
            time_limits += isinstance(env, gym.wrappers.TimeLimit)
            env = env.env
        assert time_limits == 1
        assert env.metadata["render_fps"] == 50


def test_reacher_episode_is_50_steps_then_truncated():
    env = gym.make("mini_envs/Reacher-v0")
    env.reset(seed=0)
    env.action_space.seed(0)
    ends = [env.step(env.action_space.sample())[2:4] for _ in range(50)]
    assert ends[:-1] == [(False, False)] * 49 and ends[-1] == (False, True)


def _rollout(env: gym.Env, seed: int, steps: int = 80) -> list[tuple]:
    """(obs bytes, reward, terminated, truncated, float64 state) per step, seeded actions."""
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [(obs.tobytes(),)]
    for _ in range(steps):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        state = env.unwrapped.physical_state() if hasattr(env.unwrapped, "physical_state") else env.unwrapped.joint_state()
        out.append((obs.tobytes(), reward, terminated, truncated, state))
        if terminated or truncated:
            break
    return out


@pytest.mark.parametrize("env_id", IDS)
def test_same_seed_same_actions_bitwise_same_trajectory_even_after_other_episodes(env_id):
    fresh = _rollout(gym.make(env_id), seed=11)
    used = gym.make(env_id)
    for seed in (1, 2, 3):
        _rollout(used, seed)
    assert _rollout(used, seed=11) == fresh
    assert _rollout(gym.make(env_id), seed=11) == fresh
    assert _rollout(gym.make(env_id), seed=12) != fresh


@pytest.mark.parametrize("env_class", [CartPoleEnv, ReacherEnv])
def test_reset_leaves_no_solver_cache_behind(env_class, monkeypatch):
    """The joints' warm-start impulses are zero after reset; without clearing them episodes leak."""
    env = env_class()
    _rollout(env, seed=4)
    env.reset(seed=5)
    # (a DampedRotarySpring recomputes its impulse from scratch every step, so it carries nothing)
    warm_started = [j for j in env._joints if not isinstance(j, pymunk.DampedRotarySpring)]
    assert len(warm_started) >= 2 and all(joint.impulse == 0.0 for joint in warm_started)
    # control: skip the clearing and the float64 states of a used env drift from a fresh one
    monkeypatch.setattr(type(env), "_forget_solver_cache", lambda self: None)
    leaky = env_class()
    _rollout(leaky, seed=4)
    assert _rollout(leaky, seed=11) != _rollout(env_class(), seed=11)


@pytest.mark.parametrize(
    "mode,autoreset",
    [("sync", "NEXT_STEP"), ("sync", "SAME_STEP"), ("sync", "DISABLED"), ("async", "NEXT_STEP")],
)
@pytest.mark.parametrize("env_id", IDS)
def test_vector_envs_step_and_autoreset(env_id, mode, autoreset):
    kwargs = {"autoreset_mode": gym.vector.AutoresetMode[autoreset]}
    if mode == "async":
        # other tests in this process have loaded JAX, whose threads make fork() unsafe
        kwargs["context"] = "spawn"
    envs = gym.make_vec(env_id, num_envs=2, vectorization_mode=mode, vector_kwargs=kwargs)
    try:
        obs, _ = envs.reset(seed=[1, 2])
        assert obs.shape == (2, *envs.single_observation_space.shape)
        envs.action_space.seed(0)
        ended = 0
        for _ in range(120 if mode == "sync" else 60):  # long enough to cross episode ends
            obs, rewards, terminated, truncated, _ = envs.step(envs.action_space.sample())
            ended += int(np.sum(terminated | truncated))
            if autoreset == "DISABLED" and np.any(terminated | truncated):
                envs.reset(options={"reset_mask": terminated | truncated})  # the caller's job then
            assert np.all(np.isfinite(obs)) and rewards.shape == (2,)
        assert ended > 0
    finally:
        envs.close()


def test_common_wrappers():
    env = gym.wrappers.RecordEpisodeStatistics(
        gym.wrappers.NormalizeObservation(gym.wrappers.FrameStackObservation(gym.make("mini_envs/CartPole-v0"), 4))
    )
    env.reset(seed=0)
    env.action_space.seed(0)
    terminated = truncated = False
    while not (terminated or truncated):
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
    assert info["episode"]["l"] == info["episode"]["r"] > 0
    # (ClipAction widens the space to ±inf, so Gymnasium wants RescaleAction beneath it; float32
    # bounds, because RescaleAction warns when float64 ones are cast to the float32 space)
    continuous = gym.wrappers.ClipAction(gym.wrappers.RescaleAction(gym.make("mini_envs/Reacher-v0"), np.float32(-2), np.float32(2)))
    continuous.reset(seed=0)
    obs, _, _, _, info = continuous.step(np.array([5.0, -2.0], dtype=np.float32))
    assert obs.shape == (10,) and 0.0 <= info["distance"] <= 0.41
    flat = gym.wrappers.TimeAwareObservation(gym.make("mini_envs/CartPoleContinuous-v0"))
    obs, _ = flat.reset(seed=0)
    assert obs.shape == (5,)


# --- bad input ------------------------------------------------------------------------------------
@pytest.mark.parametrize("action", [2, -1, 1.0, 0.5, float("nan"), "1", None, np.array([1]), np.array([0, 1])])
def test_discrete_cartpole_rejects_actions_outside_discrete_2(action):
    env = CartPoleEnv()
    env.reset(seed=0)
    with pytest.raises(InvalidAction, match=r"Discrete\(2\)"):
        env.step(action)


def test_discrete_cartpole_accepts_numpy_integers():
    a, b = CartPoleEnv(), CartPoleEnv()
    a.reset(seed=0)
    b.reset(seed=0)
    for action in (1, 0, 1):
        assert a.step(action)[0].tobytes() == b.step(np.int64(action))[0].tobytes()
    assert a.step(np.array(1))[0].tobytes() == b.step(np.int32(1))[0].tobytes()


@pytest.mark.parametrize(
    "env_id,big,clipped",
    [
        ("mini_envs/CartPoleContinuous-v0", [5.0], [1.0]),
        ("mini_envs/CartPoleContinuous-v0", [-np.inf], [-1.0]),
        ("mini_envs/Reacher-v0", [3.0, -np.inf], [1.0, -1.0]),
    ],
)
def test_continuous_envs_clip_out_of_range_actions(env_id, big, clipped):
    a, b = gym.make(env_id), gym.make(env_id)
    a.reset(seed=3)
    b.reset(seed=3)
    for _ in range(5):
        out_a = a.step(np.array(big, dtype=np.float32))
        out_b = b.step(np.array(clipped, dtype=np.float32))
        assert out_a[0].tobytes() == out_b[0].tobytes() and out_a[1] == out_b[1]


@pytest.mark.parametrize(
    "env_class,action",
    [
        (mini_envs.cartpole.CartPoleContinuousEnv, np.array([np.nan], dtype=np.float32)),
        (mini_envs.cartpole.CartPoleContinuousEnv, [float("nan")]),
        (ReacherEnv, np.array([0.1, np.nan], dtype=np.float32)),
    ],
)
def test_nan_actions_raise(env_class, action):
    env = env_class()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="NaN"):
        env.step(action)


@pytest.mark.parametrize(
    "env_class,action",
    [(mini_envs.cartpole.CartPoleContinuousEnv, np.zeros(2)), (ReacherEnv, np.zeros(3)), (ReacherEnv, "left")],
)
def test_wrong_shape_actions_raise(env_class, action):
    env = env_class()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(action)


def test_step_after_termination_or_before_reset_needs_a_reset():
    """Gymnasium: once terminated, "the user needs to call reset()"; we enforce it."""
    env = CartPoleEnv()
    with pytest.raises(ResetNeeded, match="before step"):
        env.step(0)
    env.reset(seed=0)
    terminated = False
    while not terminated:
        _, reward, terminated, _, _ = env.step(1)
        assert reward == 1.0
    with pytest.raises(ResetNeeded, match="terminated"):
        env.step(1)
    env.reset()
    env.step(1)  # a reset makes it steppable again
    with pytest.raises(ResetNeeded):
        ReacherEnv().step(np.zeros(2, dtype=np.float32))


def test_reset_options_are_validated():
    with pytest.raises(ValueError, match="4 finite"):
        CartPoleEnv().reset(options={"state": [0.0, 0.0, np.nan, 0.0]})
    with pytest.raises(ValueError, match="within 0.2"):
        ReacherEnv().reset(options={"target": (0.3, 0.0)})
    with pytest.raises(ValueError, match="render_mode"):
        CartPoleEnv(render_mode="human")


def test_start_state_is_gymnasiums_for_the_same_seed():
    ours, _ = gym.make("mini_envs/CartPole-v0").reset(seed=42)
    theirs, _ = gym.make("CartPole-v1").reset(seed=42)
    assert ours.tobytes() == theirs.tobytes()


def test_reacher_targets_fill_the_disc_uniformly():
    env = ReacherEnv()
    radii = np.array([np.hypot(*env.reset(seed=s)[0][4:6]) for s in range(400)])
    assert radii.max() <= 0.2
    # uniform in area: P(r < 0.1) = (0.1 / 0.2)² = 1/4
    assert abs(np.mean(radii < 0.1) - 0.25) < 0.07


def test_reacher_reward_and_success():
    env = ReacherEnv()
    env.reset(options={"qpos": (0.0, 0.0), "qvel": (0.0, 0.0), "target": (0.2, 0.0)})
    _, reward, _, _, info = env.step(np.array([0.5, -0.5], dtype=np.float32))
    assert reward == pytest.approx(-info["distance"] - 0.1 * (0.25 + 0.25))
    assert info["distance"] < 0.02 and info["is_success"] is True  # the straight arm reaches 0.21 m
    env.reset(options={"qpos": (np.pi, 0.0), "qvel": (0.0, 0.0), "target": (0.2, 0.0)})
    _, reward, _, _, info = env.step(np.zeros(2, dtype=np.float32))
    assert info["distance"] == pytest.approx(0.41, abs=1e-3) and not info["is_success"]
    assert reward == pytest.approx(-info["distance"])


# --- rendering ------------------------------------------------------------------------------------
@pytest.mark.parametrize("env_id", IDS)
def test_ansi_frame_fits_80_by_24(env_id):
    env = gym.make(env_id, render_mode="ansi")
    env.reset(seed=0)
    env.action_space.seed(0)
    for _ in range(10):
        if env.step(env.action_space.sample())[2]:
            break
    frame = env.render()
    lines = frame.split("\n")
    assert isinstance(frame, str) and len(lines) <= 24 and max(map(len, lines)) <= 80
    assert any(ord(ch) >= 0x2800 for ch in frame)  # Braille drawing


def test_ansi_cartpole_shows_the_cart_where_it_is():
    env = CartPoleEnv(render_mode="ansi")
    columns = []
    for x in (-2.0, 0.0, 2.0):
        env.reset(options={"state": (x, 0.0, 0.0, 0.0)})
        cart_row = env.render().split("\n")[-3]
        columns.append(cart_row.index("◘"))
    assert columns[0] < columns[1] < columns[2]
    assert columns[1] == pytest.approx(38, abs=1)


@pytest.mark.parametrize("env_id", IDS)
def test_rgb_array_is_a_small_uint8_image(env_id):
    env = gym.make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    image = env.render()
    assert image.dtype == np.uint8 and image.ndim == 3 and image.shape[2] == 3
    assert max(image.shape[:2]) <= 400 and image.min() < 100 < image.max()


def test_rgb_cartpole_pole_leans_the_way_theta_says():
    env = CartPoleEnv(render_mode="rgb_array")

    def pole_centroid(theta: float) -> float:
        env.reset(options={"state": (0.0, 0.0, theta, 0.0)})
        image = env.render().astype(int)
        pole = (abs(image[..., 0] - 202) < 3) & (abs(image[..., 1] - 152) < 3)
        return float(np.nonzero(pole)[1].mean())

    assert pole_centroid(-0.3) < pole_centroid(0.0) < pole_centroid(0.3)


def test_render_before_reset_and_without_mode():
    with pytest.raises(ResetNeeded):
        CartPoleEnv(render_mode="ansi").render()
    env = _CartPoleBase()
    env.reset(seed=0)
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.render() is None


@settings(max_examples=40, deadline=None)
@given(a=st.floats(allow_nan=False, width=32), b=st.floats(allow_nan=False, width=32))
def test_any_number_acts_as_its_clip_to_the_unit_box(a, b):
    """Every non-NaN action, ±inf included, steps exactly like clip(action, -1, 1)."""
    raw, clipped = ReacherEnv(), ReacherEnv()
    raw.reset(seed=1)
    clipped.reset(seed=1)
    out_raw = raw.step(np.array([a, b], dtype=np.float32))
    out_clipped = clipped.step(np.clip(np.array([a, b], dtype=np.float32), -1, 1))
    assert out_raw[0].tobytes() == out_clipped[0].tobytes() and out_raw[1] == out_clipped[1]


@settings(max_examples=40, deadline=None)
@given(action=st.integers().filter(lambda n: n not in (0, 1)))
def test_every_other_integer_is_rejected_by_the_discrete_cartpole(action):
    env = CartPoleEnv()
    env.reset(seed=0)
    with pytest.raises(InvalidAction):
        env.step(action)
    env.step(1)  # the refused action changed nothing: the episode goes on
