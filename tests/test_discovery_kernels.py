"""Compiled DDCF kernels of the fourth pass against the numpy/edge-by-edge versions they replace."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from landmark_rl.discovery.graph import (
    InteractionGraph,
    bridging_coefficient,
    congestion_ratio,
    hop_distances,
    k_clustering_coefficient,
    local_peaks,
)
from landmark_rl.discovery.upkeep import (
    congestion_peaks,
    insert_undirected_edges,
    rebuild_undirected_edges,
    recount_clustering,
)


def _state(n):
    return (
        np.full((n, n), np.inf),
        np.zeros((n, n), dtype=bool),
        np.zeros((n, n), dtype=bool),
    )


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(2, 14),
    seed=st.integers(0, 10**6),
    batches=st.lists(st.integers(1, 30), min_size=1, max_size=5),
    k=st.integers(1, 3),
)
def test_rebuild_equals_edge_by_edge_and_bfs(n, seed, batches, k):
    rng = np.random.default_rng(seed)
    inc, reb = _state(n), _state(n)
    inc_counts = (np.zeros(n), np.zeros(n))
    reb_counts = (np.zeros(n), np.zeros(n))
    for size in batches:
        edges = rng.integers(0, n, size=(size, 2)).astype(np.int64)
        for dist, *_ in (inc, reb):
            dist[edges.ravel(), edges.ravel()] = 0.0  # the endpoints become vertices of G
        affected = [np.zeros(n, dtype=bool) for _ in range(2)]
        changed = [np.zeros(n, dtype=bool) for _ in range(2)]
        before = inc[0].copy()
        insert_undirected_edges(*inc, edges, float(k), affected[0], changed[0])
        rebuild_undirected_edges(*reb, edges, float(k), affected[1], changed[1])
        for a, b in zip(inc, reb, strict=True):
            np.testing.assert_array_equal(a, b)
        # Every row whose distances changed is reported by both.
        truly_changed = (before != inc[0]).any(axis=1)
        assert not (truly_changed & ~changed[1]).any()
        for state, mask, counts in ((inc, affected[0], inc_counts), (reb, affected[1], reb_counts)):
            recount_clustering(state[2], state[1], np.flatnonzero(mask), *counts)
        np.testing.assert_array_equal(inc_counts[0], reb_counts[0])
        np.testing.assert_array_equal(inc_counts[1], reb_counts[1])
    vertices = np.flatnonzero(np.diag(reb[0]) == 0)
    bfs = hop_distances(reb[1][np.ix_(vertices, vertices)], directed=False)
    np.testing.assert_array_equal(reb[0][np.ix_(vertices, vertices)], bfs)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 16), seed=st.integers(0, 10**6), density=st.floats(0.0, 0.6))
def test_congestion_peaks_equals_numpy(n, seed, density):
    rng = np.random.default_rng(seed)
    sub = rng.random((n, n)) < density
    sub = sub | sub.T
    np.fill_diagonal(sub, False)
    bc = bridging_coefficient(sub)
    cc = k_clustering_coefficient(sub, 1)
    cr_expected = congestion_ratio(bc, cc)
    infinite = np.isinf(cr_expected)
    peaks_expected = local_peaks(
        infinite.astype(np.float64),
        sub,
        sub.any(axis=1),
        secondary=np.where(infinite, bc, cr_expected),
    )
    cr, peaks = congestion_peaks(bc, cc, sub)
    np.testing.assert_array_equal(cr, cr_expected)
    np.testing.assert_array_equal(peaks, peaks_expected)


@given(st.lists(st.integers(0, 5), min_size=0, max_size=30))
def test_trajectory_edges_in_order_of_first_occurrence(observations):
    graph = InteractionGraph(6)
    graph.add_trajectory_edges(np.array([0, 1, 0], dtype=np.int64))
    known = graph.adjacency.copy()
    new = graph.add_trajectory_edges(np.array(observations, dtype=np.int64))
    expected = []
    for u, v in itertools.pairwise(observations):
        if not known[u, v] and (u, v) not in expected:
            expected.append((u, v))
    assert [tuple(e) for e in new.tolist()] == expected
    assert graph.seen[observations].all()
    for u, v in expected:
        assert graph.adjacency[u, v]
