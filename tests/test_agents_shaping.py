"""Landmark order and potential-based shaping."""

from __future__ import annotations

import numpy as np
import pytest

from landmark_rl.agents import LearningParams, learn
from landmark_rl.agents.shaping import LandmarkOrder
from landmark_rl.domains import load_domain
from landmark_rl.paper import DOMAIN_NAMES
from test_agents_qlambda import _compare


def test_order_counts_first_visits_of_successful_episodes():
    order = LandmarkOrder(4)
    order.observe([0, 2, 0, 1, 2, 3, 1])  # first visits: 2, 1, 3
    order.observe([1, 3])
    assert order.episodes == 2
    expected = np.zeros((4, 4), dtype=np.int64)
    expected[2, 1] = expected[2, 3] = expected[1, 3] = 1  # episode 1
    expected[1, 3] += 1  # episode 2
    np.testing.assert_array_equal(order.precedence, expected)
    # positions (k + 1) / n: slot 2 → 1/3; slot 1 → 2/3 and 1/2; slot 3 → 1 and 1.
    np.testing.assert_allclose(order.potential(2.0), [0.0, 2 * (2 / 3 + 1 / 2) / 2, 2 / 3, 2.0])
    order.grow(6)
    assert order.precedence.shape == (6, 6) and order.potential(1.0)[5] == 0.0


@pytest.mark.parametrize("domain", DOMAIN_NAMES)
def test_shaped_kernel_equals_reference(domain):
    """A non-zero potential on every slot: kernel and reference agree bit for bit (the returns
    both report are the environment's reward sums) and the potential moves Q."""
    model = load_domain(domain)
    mask = np.asarray(model.designer_landmark_mask, dtype=bool)
    phi = np.linspace(0.0, 0.7, int(mask.sum()) + 1)
    _, q_shaped = _compare(model, "sarsa_landmark_memory", mask, seed=8, phi=phi, q_start=2)
    _, q_plain = _compare(model, "sarsa_landmark_memory", mask, seed=8, q_start=2)
    assert not np.array_equal(q_shaped, q_plain)


def test_zero_scale_shaping_is_sarsa_landmark_bit_for_bit():
    model = load_domain("four_rooms")
    params = LearningParams(max_steps=500)
    plain = learn(model, "sarsa_landmark", episodes=80, seed=5, params=params)
    shaped = learn(model, "sarsa_landmark", episodes=80, seed=5,
                   params=params.replace(shaping=True, shaping_scale=0.0))  # fmt: skip
    np.testing.assert_array_equal(plain.steps, shaped.steps)
    assert plain.q.tobytes() == shaped.q.tobytes()
    assert shaped.landmark_order is not None and shaped.landmark_order.episodes > 0


def test_shaping_off_by_default_and_on_changes_learning():
    model = load_domain("four_rooms")
    params = LearningParams(max_steps=500)
    assert LearningParams().shaping is False
    plain = learn(model, "sarsa_landmark_memory", episodes=150, seed=5, params=params)
    shaped = learn(model, "sarsa_landmark_memory", episodes=150, seed=5,
                   params=params.replace(shaping=True))  # fmt: skip
    assert plain.landmark_order is None
    order = shaped.landmark_order
    assert order.episodes == int(shaped.success.sum())
    assert not np.array_equal(plain.q, shaped.q)
    # The goal is the last landmark of every successful episode: its mean position is 1.
    goal_slots = [i for i, o in enumerate(shaped.landmark_slots) if o in set(
        np.asarray(model.goal_observations).tolist())]  # fmt: skip
    assert goal_slots and all(order.potential(1.0)[s] == 1.0 for s in goal_slots)


def test_shaping_with_online_identification():
    model = load_domain("virtual_office")
    params = LearningParams(max_steps=2000, shaping=True)
    result = learn(model, "sarsa_landmark_memory_ddcf_improved", episodes=250, seed=3,
                   params=params)  # fmt: skip
    order = result.landmark_order
    assert order.n_slots == len(result.landmark_slots) > 1
    assert order.episodes == int(result.success.sum())
    assert order.precedence.sum() > 0
