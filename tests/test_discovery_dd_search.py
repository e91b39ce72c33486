"""The compiled identification round (discovery.dd_search): full ≡ incremental DD accounting,
bag labels against numpy's quantile, and the distance → probability lookup."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landmark_rl.agents import learn
from landmark_rl.discovery import DiscoveryParams, make_identifier
from landmark_rl.discovery.diverse_density import DiverseDensity
from landmark_rl.discovery.reference import instance_probabilities
from landmark_rl.errors import LandmarkRLError
from test_discovery_incremental import grid, random_walks


def replay(kind: str, params: DiscoveryParams, walks) -> list[tuple]:
    """Every round's outputs: new landmarks, log DD, peaks, ρ."""
    model = grid()
    identifier = make_identifier(kind, model, params)
    rounds = []
    for observations, success in walks:
        new = identifier.observe_episode(observations, None, len(observations) - 1, success)
        rounds.append(
            (
                new.tolist(),
                identifier.last_log_dd.copy(),
                identifier.last_peaks.copy(),
                identifier.rho.copy(),
            )
        )
    return rounds, identifier.stats()


@pytest.mark.parametrize("kind", ["mdd", "ddcf"])
@pytest.mark.parametrize(
    "options",
    [
        {},
        {"distances": "directed"},
        {"peak_radius": 2, "min_support": 0.3},
        {"peak_neighbourhood": "adjacent"},
        {"peak_neighbourhood": "contracted", "threshold_window": 10},
    ],
)
def test_full_recomputation_equals_incremental_to_the_bit(kind, options):
    """Both accounting modes add the same numbers in the same order: identical every round."""
    walks = random_walks(grid(), 3, 80)
    params = DiscoveryParams(theta=3.0, static_filter_distance=0.0, **options)
    incremental, stats_i = replay(kind, params, walks)
    full, stats_f = replay(
        kind, DiscoveryParams(**{**params.to_dict(), "dd_update": "full"}), walks
    )
    assert any(r[0] for r in incremental), "the case should identify some landmark"
    for a, b in zip(incremental, full, strict=True):
        assert a[0] == b[0]
        np.testing.assert_array_equal(a[1], b[1])
        np.testing.assert_array_equal(a[2], b[2])
        np.testing.assert_array_equal(a[3], b[3])
    assert stats_i.landmarks == stats_f.landmarks
    assert stats_i.landmark_episodes == stats_f.landmark_episodes


@pytest.mark.parametrize("domain", ["four_rooms", "virtual_office"])
@pytest.mark.parametrize("kind", ["mdd", "ddcf"])
def test_full_and_incremental_learning_runs_are_identical(domain, kind):
    from landmark_rl.domains import load_domain

    model = load_domain(domain)
    runs = [
        learn(
            model, f"sarsa_landmark_{kind}", episodes=120, seed=1,
            discovery=DiscoveryParams(episodes=100, dd_update=mode),
        )
        for mode in ("incremental", "full")
    ]  # fmt: skip
    a, b = runs
    np.testing.assert_array_equal(a.steps, b.steps)
    assert a.landmark_episodes == b.landmark_episodes
    assert a.discovery.landmarks == b.discovery.landmarks
    assert a.discovery.mean_filtered_concepts == b.discovery.mean_filtered_concepts


def test_dd_update_must_be_known():
    with pytest.raises(LandmarkRLError, match="dd_update"):
        DiscoveryParams(dd_update="sometimes")


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.tuples(st.integers(1, 60), st.booleans()), min_size=1, max_size=40),
    st.sampled_from([None, 1, 3, 10]),
    st.sampled_from([0.0, 0.25, 0.5, 0.9, 1.0]),
)
def test_bag_labels_follow_numpy_quantile(episodes, window, quantile):
    dd = DiverseDensity(3, threshold_quantile=quantile, threshold_window=window)
    lengths = []
    for steps, success in episodes:
        lengths.append(steps)
        recent = lengths[-window:] if window else lengths
        expected = success and steps <= np.quantile(recent, quantile)
        assert dd.add_bag([0, steps % 3], steps, success) == expected
        assert dd.threshold() == np.quantile(recent, quantile)
    assert dd.n_bags == len(episodes)
    assert dd.n_positive == int(dd.labels.sum())


def test_bags_are_the_distinct_observations():
    dd = DiverseDensity(5)
    dd.add_bag([3, 1, 3, 1, 4], 4, True)
    dd.add_bag([0], 0, False)
    np.testing.assert_array_equal(dd.bags, [[0, 1, 0, 1, 1], [1, 0, 0, 0, 0]])
    np.testing.assert_array_equal(dd.positive_support(), [0, 1, 0, 1, 1])


def test_storage_grows_past_its_first_capacity():
    dd = DiverseDensity(4)
    rng = np.random.default_rng(0)
    bags = [rng.integers(0, 4, size=int(rng.integers(1, 30))) for _ in range(70)]
    for b in bags:
        dd.add_bag(b, len(b), True)
    expected = np.zeros((70, 4))
    for i, b in enumerate(bags):
        expected[i, b] = 1.0
    np.testing.assert_array_equal(dd.bags, expected)


@pytest.mark.parametrize("sigma", [1.0, 2.5])
def test_probability_lookup_equals_numpy(sigma):
    """Looked-up hop counts and computed distances are both the scalar C-library values
    (bit for bit, whatever SIMD numpy uses), and numpy's to rounding."""
    distances = np.array([[0.0, 1.0, 2.0], [3.0, np.inf, 25.0], [0.5, 1.7, 40.0]])
    dd = DiverseDensity(3, sigma=sigma)
    dd.set_distances(distances)
    scalar = np.array(
        [
            [0.0 if np.isinf(d) else math.log1p(-min(math.exp(-((d / sigma) ** 2)), dd.p_max))
             for d in row]
            for row in distances
        ]
    )  # fmt: skip
    np.testing.assert_array_equal(dd._log1m_t.T, scalar)
    expected = np.log1p(-instance_probabilities(distances, sigma, dd.p_max))
    np.testing.assert_allclose(dd._log1m_t.T, expected, rtol=1e-14, atol=0)
