"""The replay buffer keeps bounded memory, wraps around, and samples stored transitions uniformly."""

import numpy as np
import pytest

from algorithms.common.replay import ReplayBuffer


def _fill(buffer: ReplayBuffer, n: int) -> None:
    for i in range(n):
        buffer.add(obs=[i, -i], action=[i / 10], reward=float(i), next_obs=[i + 1, -i - 1], done=i % 7 == 0)


def test_wraps_and_keeps_the_newest_transitions():
    buffer = ReplayBuffer(obs_dim=2, act_dim=1, capacity=5)
    nbytes = buffer.nbytes
    _fill(buffer, 12)
    assert len(buffer) == 5
    assert buffer.nbytes == nbytes  # memory did not grow
    # transitions 7..11 survive; slot i % 5 holds transition i
    assert sorted(buffer.reward.tolist()) == [7.0, 8.0, 9.0, 10.0, 11.0]
    assert buffer.reward[12 % 5 - 1] == 11.0
    np.testing.assert_array_equal(buffer.next_obs[buffer.reward == 9.0], [[10.0, -10.0]])
    assert buffer.done[buffer.reward == 7.0][0] == 1.0


def test_samples_uniformly_over_stored_transitions():
    buffer = ReplayBuffer(obs_dim=2, act_dim=1, capacity=10, seed=3)
    _fill(buffer, 25)  # holds 15..24
    batch = buffer.sample(batch_size=1000, num_batches=20)
    assert batch["obs"].shape == (20, 1000, 2)
    assert batch["action"].shape == (20, 1000, 1)
    rewards = batch["reward"].ravel()
    values, counts = np.unique(rewards, return_counts=True)
    assert values.tolist() == list(range(15, 25))
    # chi-square test of uniformity, 9 degrees of freedom: 99.9% quantile is 27.9
    expected = rewards.size / 10
    chi2 = float(((counts - expected) ** 2 / expected).sum())
    assert chi2 < 27.9
    # each sampled row is one consistent transition
    np.testing.assert_array_equal(batch["obs"][..., 0], batch["reward"])
    np.testing.assert_array_equal(batch["next_obs"][..., 0], batch["reward"] + 1)


def test_partial_buffer_samples_only_filled_slots_and_is_seeded():
    a = ReplayBuffer(obs_dim=2, act_dim=1, capacity=100, seed=1)
    b = ReplayBuffer(obs_dim=2, act_dim=1, capacity=100, seed=1)
    _fill(a, 4)
    _fill(b, 4)
    sa, sb = a.sample(64), b.sample(64)
    assert set(sa["reward"].tolist()) <= {0.0, 1.0, 2.0, 3.0}
    np.testing.assert_array_equal(sa["reward"], sb["reward"])


def test_empty_buffer_refuses_to_sample():
    with pytest.raises(ValueError, match="empty"):
        ReplayBuffer(obs_dim=1, act_dim=1, capacity=3).sample(2)
