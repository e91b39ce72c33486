"""Incremental upkeep of DDCF (distances, C_f, DD sums) against from-scratch computations, the
running quantile, MDD's fresh observation graph, and the "graph" peak rule with its support."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landmark_rl.discovery import DiscoveryParams, make_identifier
from landmark_rl.discovery.dd_search import sorted_quantile
from landmark_rl.discovery.diverse_density import DiverseDensity
from landmark_rl.discovery.filtering import filter_concepts
from landmark_rl.discovery.graph import (
    hop_distances,
    insert_edge_distances,
    observation_transition_graph,
    undirected_simple,
)
from landmark_rl.discovery.reference import instance_probabilities, log_diverse_density
from landmark_rl.model import FinitePOMDP, Presentation


def grid(n: int = 4) -> FinitePOMDP:
    """An n×n grid, actions N E S W, observation = state, goal in the last cell."""
    S = n * n
    T = np.zeros((4, S, S))
    moves = [(-1, 0), (0, 1), (1, 0), (0, -1)]
    for s in range(S):
        r, c = divmod(s, n)
        for a, (dr, dc) in enumerate(moves):
            r2, c2 = min(max(r + dr, 0), n - 1), min(max(c + dc, 0), n - 1)
            T[a, s, r2 * n + c2] = 1.0
    O = np.zeros((4, S, S))
    O[:, np.arange(S), np.arange(S)] = 1.0
    start = np.zeros(S)
    start[0] = 1.0
    terminal = np.zeros(S, dtype=bool)
    terminal[-1] = True
    return FinitePOMDP(
        T, O, np.zeros((4, S, S)), start, terminal, presentation=Presentation("grid")
    )


def random_walks(
    model: FinitePOMDP, seed: int, episodes: int, max_steps: int = 40
) -> list[tuple[np.ndarray, bool]]:
    """Random-walk trajectories of random length; success when the goal was reached."""
    rng = np.random.default_rng(seed)
    S = model.n_states
    out = []
    for _ in range(episodes):
        s, path = 0, [0]
        for _ in range(int(rng.integers(0, max_steps))):
            s = int(np.argmax(model.transitions[int(rng.integers(4)), s]))
            path.append(s)
            if model.terminal[s]:
                break
        out.append((np.array(path), bool(model.terminal[s]) and s == S - 1))
    return out


@settings(max_examples=40, deadline=None)
@given(
    st.integers(2, 12).flatmap(
        lambda n: st.tuples(
            st.just(n),
            st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=40),
        )
    ),
    st.booleans(),
)
def test_edge_insertion_equals_breadth_first_search(case, directed):
    n, edges = case
    adjacency = np.zeros((n, n), dtype=bool)
    distances = np.full((n, n), np.inf)
    np.fill_diagonal(distances, 0.0)
    for u, v in edges:
        if u == v:
            continue
        adjacency[u, v] = True
        if not directed:
            adjacency[v, u] = True
        before = distances.copy()
        rows, columns = insert_edge_distances(distances, u, v, directed=directed)
        np.testing.assert_array_equal(distances, hop_distances(adjacency, directed=directed))
        changed = distances != before
        assert rows.tolist() == np.flatnonzero(changed.any(axis=1)).tolist()
        assert columns.tolist() == np.flatnonzero(changed.any(axis=0)).tolist()


@pytest.mark.parametrize("distances", ["undirected", "directed"])
@pytest.mark.parametrize(
    ("seed", "size", "max_steps"),
    [(0, 4, 40), (1, 4, 40), (2, 4, 40), (3, 4, 40), (4, 9, 400), (5, 9, 400)],
)
def test_ddcf_upkeep_equals_recomputation_from_scratch(distances, seed, size, max_steps):
    """After every episode: distances, BC/CC/CR and C_f identical to a recomputation from
    scratch, DD equal (to rounding) to a batch over all bags. The 9×9 grid's long walks bring
    more than REBUILD_EDGES new edges in their first episodes (the search from every vertex)."""
    model = grid(size)
    params = DiscoveryParams(distances=distances)
    identifier = make_identifier("ddcf", model, params)
    for observations, success in random_walks(model, seed, 60, max_steps):
        identifier.observe_episode(observations, None, len(observations) - 1, success)
        seen = np.flatnonzero(identifier.graph.seen)
        sub = identifier.graph.adjacency[np.ix_(seen, seen)]
        undirected = undirected_simple(sub)
        expected_u = hop_distances(undirected, directed=False)
        np.testing.assert_array_equal(identifier._undirected_dist[np.ix_(seen, seen)], expected_u)
        expected_d = hop_distances(sub, directed=True) if distances == "directed" else expected_u
        np.testing.assert_array_equal(identifier._dist[np.ix_(seen, seen)], expected_d)
        full = np.zeros((model.n_observations,) * 2, dtype=bool)
        full[np.ix_(seen, seen)] = undirected
        scratch = filter_concepts(identifier.graph.seen, full, params.k)
        for got, want in zip(identifier.last_filter, scratch, strict=True):
            np.testing.assert_array_equal(got, want)
        if identifier.dd.n_positive:
            index = np.flatnonzero(~np.isnan(identifier.last_log_dd))
            dist = np.full((model.n_observations,) * 2, np.inf)
            dist[np.ix_(seen, seen)] = expected_d
            log1m = np.log1p(-instance_probabilities(dist, params.sigma, params.p_max))
            batch = log_diverse_density(identifier.dd.bags, identifier.dd.labels, log1m)
            np.testing.assert_allclose(identifier.last_log_dd[index], batch[index], rtol=1e-12)


@settings(max_examples=200, deadline=None)
@given(
    st.lists(st.integers(1, 5000), min_size=1, max_size=60),
    st.one_of(st.sampled_from([0.0, 0.25, 0.5, 0.75, 1.0]), st.floats(0.0, 1.0)),
)
def test_sorted_quantile_is_numpy_quantile(values, q):
    ordered = np.array(sorted(values), dtype=np.int64)
    assert sorted_quantile(ordered, len(values), q) == float(np.quantile(values, q))


def _former_python_sorted_quantile(values: list[int], q: float) -> float:
    """The plain-Python copy diverse_density.py had before the compiled one became the only one
    (kept here, unchanged, as the record of what the Python threshold returned)."""
    n = len(values)
    virtual = (n - 1) * q
    if virtual >= n - 1:
        return float(values[-1])
    below = math.floor(virtual)
    gamma = virtual - below
    a, b = values[below], values[below + 1]
    diff = b - a
    return float(b - diff * (1.0 - gamma)) if gamma >= 0.5 else float(a + diff * gamma)


@settings(max_examples=300, deadline=None)
@given(
    st.lists(st.integers(0, 10**7), min_size=1, max_size=80),
    st.one_of(st.sampled_from([0.0, 0.25, 0.5, 0.75, 1.0]), st.floats(0.0, 1.0)),
    st.integers(0, 5),
)
def test_one_sorted_quantile_gives_what_both_former_copies_gave(values, q, spare):
    """The compiled function on a prefix of a longer buffer (as both callers pass it) equals the
    former Python copy, and the threshold of a DiverseDensity fed these lengths equals it too."""
    ordered = sorted(values)
    buffer = np.array(ordered + [10**9] * spare, dtype=np.int64)  # entries past n are ignored
    expected = _former_python_sorted_quantile(ordered, q)
    assert sorted_quantile(buffer, len(values), q) == expected
    dd = DiverseDensity(3, threshold_quantile=q)
    for steps in values:
        dd.add_bag(np.array([0, 1]), steps, True)
    assert dd.threshold() == expected


def test_positive_support_counts_own_occurrences():
    dd = DiverseDensity(4, step_threshold=10)
    dd.add_bag([0, 1], 5, True)
    dd.add_bag([1, 2], 5, True)
    dd.add_bag([3], 50, True)  # too long: negative
    np.testing.assert_allclose(dd.positive_support(), [0.5, 1.0, 0.5, 0.0])
    assert DiverseDensity(2).positive_support().tolist() == [0.0, 0.0]


def test_fresh_observation_graph_equals_the_models():
    np.testing.assert_array_equal(observation_transition_graph(grid()), grid().observation_graph)
    from landmark_rl import domains

    for name in ("four_rooms", "elevator_escape"):
        model = domains.load_domain(name)
        np.testing.assert_array_equal(observation_transition_graph(model), model.observation_graph)


@pytest.mark.parametrize("kind", ["mdd", "ddcf"])
@pytest.mark.parametrize("radius, support", [(1, 0.0), (2, 0.5), (3, 0.5), (3, 0.9)])
def test_graph_peaks_are_local_maxima_of_all_concepts_within_radius(kind, radius, support):
    """Brute force: a searched concept peaks iff no seen concept within r hops has higher DD,
    its DD is positive and at least `support` of the positive bags contain it. DD is computed
    only where a decision needs it; every value computed is right."""
    model = grid()
    params = DiscoveryParams(peak_radius=radius, min_support=support)
    identifier = make_identifier(kind, model, params)
    for observations, success in random_walks(model, 7, 50):
        identifier.observe_episode(observations, None, len(observations) - 1, success)
        if not identifier.dd.n_positive:
            continue
        seen = np.flatnonzero(identifier.seen)
        hops = hop_distances(identifier._neighbours(), directed=False)
        got = identifier.last_log_dd
        log1m = np.log1p(-instance_probabilities(identifier._distances(), 1.0, params.p_max))
        batch = log_diverse_density(identifier.dd.bags, identifier.dd.labels, log1m)
        support_of = identifier.dd.positive_support()
        evaluated = np.flatnonzero(~np.isnan(got))
        np.testing.assert_allclose(got[evaluated], batch[evaluated], rtol=1e-12)
        for c in np.flatnonzero(identifier.last_search):
            near = [u for u in seen if 0 < hops[c, u] <= radius]
            if identifier.last_peaks[c]:
                # A peak was compared with every concept within the radius.
                assert not np.isnan(got[[c, *near]]).any()
                assert np.isfinite(got[c]) and support_of[c] >= support
                assert all(got[u] <= got[c] for u in near), (c, got[c], near)
            else:
                # Rejected for one of the rule's reasons, on values that were computed.
                higher = any(got[u] > got[c] for u in near if not np.isnan(got[u]))
                assert support_of[c] < support or np.isneginf(got[c]) or higher, (c, got[c], near)


def _bit_rows(marks: np.ndarray) -> np.ndarray:
    """(n, n) bool → (n, ⌈n/64⌉) uint64 bit sets, bit j of row i = marks[i, j]."""
    n = marks.shape[0]
    padded = np.zeros((n, 64 * ((n + 63) // 64)), dtype=bool)
    padded[:, :n] = marks
    return np.packbits(padded, axis=1, bitorder="little").view(np.uint64)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(2, 140), seed=st.integers(0, 10**6), rounds=st.integers(1, 6))
def test_cached_terms_after_a_change_of_distances_equal_recomputation(n, seed, rounds):
    """bag_terms: a change of distances marks exactly the (concept, instance) pairs whose
    probability changed and touches no sum; a sum asked for afterwards equals a recomputation
    from all bags, to the bit, whether it was up to date, behind or marked."""
    rng = np.random.default_rng(seed)
    dd = DiverseDensity(n)
    distances = rng.integers(0, 6, size=(n, n)).astype(float)
    dd.set_distances(distances)
    for _ in range(rounds):
        for _ in range(int(rng.integers(0, 8))):
            bag = rng.integers(0, n, size=int(rng.integers(1, 2 * n + 1)))
            dd.add_bag(bag, int(rng.integers(1, 30)), bool(rng.random() < 0.6))
        # Ask for a few sums so that some columns are up to date, others behind.
        dd.log_dd(np.flatnonzero(rng.random(n) < 0.5))
        before = dd._log1m_t.copy()
        pending_before = _unpack(dd._pending, n)
        sums_before, valid_before = dd._sums.copy(), dd._valid_upto.copy()
        columns = np.flatnonzero(rng.random(n) < 0.5)
        rows = np.flatnonzero(rng.random(n) < 0.5)
        new = distances.copy()
        new[np.ix_(rows, columns)] = rng.integers(0, 8, size=(len(rows), len(columns)))
        new[np.ix_(rows, columns)] = np.where(
            rng.random((len(rows), len(columns))) < 0.2, np.inf, new[np.ix_(rows, columns)]
        )
        distances = new
        marks = np.zeros((n, n), dtype=bool)
        marks[np.ix_(columns, rows)] = True  # bit j of row c: d(j, c) may have changed
        dd.update_distance_columns(distances, columns, _bit_rows(marks))
        reference = DiverseDensity(n)
        reference._instances, reference._offsets = dd._instances, dd._offsets
        reference._labels, reference._counts = dd._labels, dd._counts
        reference.state = reference._bundle()  # the compiled kernels' view of the shared bags
        reference.set_distances(distances)
        np.testing.assert_array_equal(dd._log1m_t, reference._log1m_t)
        np.testing.assert_array_equal(
            _unpack(dd._pending, n), pending_before | (before != dd._log1m_t)
        )
        np.testing.assert_array_equal(dd._sums, sums_before)
        np.testing.assert_array_equal(dd._valid_upto, valid_before)
        # Whatever was kept, behind or marked, a sum asked for equals the full recomputation.
        asked = np.flatnonzero(rng.random(n) < 0.7)
        want = reference.log_dd(asked, full=True)
        np.testing.assert_array_equal(dd.log_dd(asked), want)
        assert not _unpack(dd._pending, n)[asked].any()
    index = np.arange(n)
    np.testing.assert_array_equal(dd.log_dd(index), reference.log_dd(index, full=True))


def _unpack(bits: np.ndarray, n: int) -> np.ndarray:
    """(n, ⌈n/64⌉) uint64 bit sets → (n, n) bool."""
    return np.unpackbits(bits.view(np.uint8), axis=1, bitorder="little")[:, :n].astype(bool)


@pytest.mark.parametrize("seed", range(3))
def test_ddcf_incremental_dd_equals_full_every_round(seed):
    """DDCF's cached column refresh gives, every round, the log DD and peaks of dd_update="full"
    to the bit (G gains edges in most rounds of these random walks)."""
    model = grid(5)
    runs = [
        make_identifier("ddcf", model, DiscoveryParams(dd_update=mode))
        for mode in ("incremental", "full")
    ]
    for observations, success in random_walks(model, seed, 80):
        for identifier in runs:
            identifier.observe_episode(observations, None, len(observations) - 1, success)
        inc, full = runs
        if inc.dd.n_positive:
            np.testing.assert_array_equal(inc.last_log_dd, full.last_log_dd)
            np.testing.assert_array_equal(inc.last_peaks, full.last_peaks)
    assert inc.landmark_episodes == full.landmark_episodes
