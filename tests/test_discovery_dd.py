"""Diverse density (eq. (8)–(9)) against hand formulas, the p_max cap, bag labels, incremental
sums."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landmark_rl.discovery.diverse_density import (
    DiverseDensity,
)
from landmark_rl.discovery.reference import instance_probabilities, log_diverse_density
from landmark_rl.errors import LandmarkRLError

INF = math.inf
# A path 0 - 1 - 2 and an isolated vertex 3.
PATH_DIST = np.array(
    [
        [0, 1, 2, INF],
        [1, 0, 1, INF],
        [2, 1, 0, INF],
        [INF, INF, INF, 0],
    ]
)
P_MAX = 0.99


def pr(d: float, sigma: float = 1.0) -> float:
    """Pr(instance in concept) written out by hand: min(exp(-(d/sigma)^2), p_max), 0 if d = inf."""
    if d == INF:
        return 0.0
    return min(math.exp(-((d / sigma) ** 2)), P_MAX)


def hand_dd(bags: list[tuple[list[int], bool]], concept: int, sigma: float = 1.0) -> float:
    """DD by eq. (8)–(9) in plain floats."""
    dd = 1.0
    for instances, positive in bags:
        none = 1.0
        for j in instances:
            none *= 1.0 - pr(PATH_DIST[j, concept], sigma)
        dd *= (1.0 - none) if positive else none
    return dd


def code_log_dd(bags: list[tuple[list[int], bool]], sigma: float = 1.0) -> np.ndarray:
    matrix = np.zeros((len(bags), 4))
    for i, (instances, _) in enumerate(bags):
        matrix[i, instances] = 1.0
    labels = np.array([positive for _, positive in bags])
    log1m = np.log1p(-instance_probabilities(PATH_DIST, sigma, P_MAX))
    return log_diverse_density(matrix, labels, log1m)


BAG_SETS = {
    "one positive, one negative": [([0, 1], True), ([2], False)],
    "two positives overlapping": [([0, 1], True), ([1, 2], True), ([0], False)],
    "unreachable concept": [([0, 1, 2], True), ([3], False), ([1], False)],
}


@pytest.mark.parametrize("name", list(BAG_SETS))
def test_dd_matches_hand_computation(name):
    bags = BAG_SETS[name]
    got = code_log_dd(bags)
    for c in range(4):
        expected = hand_dd(bags, c)
        if expected == 0.0:
            assert got[c] == -np.inf
        else:
            assert math.isclose(got[c], math.log(expected), rel_tol=1e-12, abs_tol=1e-12)


def test_dd_hand_values_with_sigma_two():
    bags = BAG_SETS["two positives overlapping"]
    got = code_log_dd(bags, sigma=2.0)
    for c in range(3):
        assert math.isclose(got[c], math.log(hand_dd(bags, c, sigma=2.0)), rel_tol=1e-12)


def test_unreachable_concept_has_zero_dd_when_a_positive_bag_cannot_reach_it():
    got = code_log_dd(BAG_SETS["unreachable concept"])
    # Concept 3 is in no positive bag's reach: DD = 0.
    assert got[3] == -np.inf
    assert np.isfinite(got[:3]).all()


def test_p_max_cap_avoids_the_trap():
    """A concept in every positive bag and in one negative bag keeps a positive DD."""
    bags = [([1], True), ([1], True), ([0, 1], False)]
    got = code_log_dd(bags)
    assert np.isfinite(got[1])
    assert math.isclose(got[1], math.log(hand_dd(bags, 1)), rel_tol=1e-12)
    # Without the cap the own-instance probability would be 1 and DD exactly 0:
    uncapped = np.exp(-np.square(PATH_DIST[[1], :]))  # row of instance 1
    assert uncapped[0, 1] == 1.0


def test_instance_probabilities():
    p = instance_probabilities(PATH_DIST, 1.0, P_MAX)
    assert p[0, 0] == P_MAX
    assert math.isclose(p[0, 1], math.exp(-1.0))
    assert math.isclose(p[0, 2], math.exp(-4.0))
    assert p[0, 3] == 0.0


def test_adaptive_threshold_is_running_median_including_current_episode():
    dd = DiverseDensity(4)
    labels = [
        dd.add_bag([0], steps=10, success=True),  # median(10) = 10 -> positive
        dd.add_bag([0], steps=30, success=True),  # median(10, 30) = 20 -> negative
        dd.add_bag([0], steps=5, success=True),  # median(10, 30, 5) = 10 -> positive
        dd.add_bag([0], steps=1, success=False),  # failure -> negative
    ]
    assert labels == [True, False, True, False]
    assert dd.n_positive == 2


def test_fixed_threshold_and_window():
    fixed = DiverseDensity(4, step_threshold=15)
    assert fixed.add_bag([0], 15, True) and not fixed.add_bag([0], 16, True)
    windowed = DiverseDensity(4, threshold_window=2)
    for steps in (100, 100, 100):
        windowed.add_bag([0], steps, True)
    # Window (100, 50): median 75 -> 50 positive; over all episodes the median would be 100 too.
    assert windowed.add_bag([0], 50, True)
    assert windowed.threshold() == 75.0


def _bag_rows(dd: DiverseDensity) -> list[list[int]]:
    return [np.flatnonzero(row).tolist() for row in dd.bags]


def test_truncated_negative_bags_hold_the_failed_budget_only():
    whole = DiverseDensity(6, step_threshold=3)
    cut = DiverseDensity(6, step_threshold=3, truncate_negatives=True)
    episodes = [
        ([0, 1, 2, 5], 3, True),  # positive: kept whole
        ([0, 1, 2, 3, 4, 5], 5, True),  # too slow: o_0..o_3 only
        ([0, 4, 4, 4, 3, 1, 2], 6, False),  # failure: o_0..o_3 only
        ([2, 3], 1, False),  # shorter than the budget: whole
    ]
    for obs, steps, success in episodes:
        assert whole.add_bag(obs, steps, success) == cut.add_bag(obs, steps, success)
    assert _bag_rows(whole) == [[0, 1, 2, 5], [0, 1, 2, 3, 4, 5], [0, 1, 2, 3, 4], [2, 3]]
    assert _bag_rows(cut) == [[0, 1, 2, 5], [0, 1, 2, 3], [0, 4], [2, 3]]
    assert cut.labels.tolist() == whole.labels.tolist() == [True, False, False, False]


def test_truncation_follows_the_adaptive_threshold():
    dd = DiverseDensity(8, truncate_negatives=True)
    dd.add_bag([0, 1], 1, True)  # median(1) = 1: positive
    # median(1, 6) = 3.5: negative, cut after ⌊3.5⌋ = 3 steps (o_0..o_3).
    assert not dd.add_bag([0, 2, 3, 4, 5, 6, 7], 6, True)
    assert _bag_rows(dd)[1] == [0, 2, 3, 4]


def test_bad_parameters_raise():
    with pytest.raises(LandmarkRLError, match="p_max"):
        DiverseDensity(3, p_max=1.0)
    with pytest.raises(LandmarkRLError, match="sigma"):
        DiverseDensity(3, sigma=0.0)
    with pytest.raises(LandmarkRLError, match="set_distances"):
        DiverseDensity(3).log_dd(np.array([0]))


@settings(max_examples=25, deadline=None)
@given(
    st.lists(
        st.tuples(st.lists(st.integers(0, 3), min_size=1, max_size=4), st.booleans()),
        min_size=1,
        max_size=12,
    ),
    st.integers(1, 11),
)
def test_incremental_sums_equal_batch(bags, split):
    """Adding bags one by one (with queries in between and a distance change) = one batch."""
    dd = DiverseDensity(4)
    dd.set_distances(PATH_DIST * 2.0)
    for i, (instances, positive) in enumerate(bags):
        dd.add_bag(instances, steps=1 if positive else 2, success=positive)
        if i == split:
            dd.set_distances(PATH_DIST)  # invalidates the sums
        if i % 3 == 0:
            dd.log_dd(np.array([0, 2]))
    if split >= len(bags):
        dd.set_distances(PATH_DIST)
    got = dd.log_dd(np.arange(4))
    expected = log_diverse_density(
        dd.bags, dd.labels, np.log1p(-instance_probabilities(PATH_DIST, 1.0, P_MAX))
    )
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
