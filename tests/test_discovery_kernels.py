"""Compiled DDCF kernels of the fourth pass against the numpy/edge-by-edge versions they replace."""

from __future__ import annotations

import itertools
from fractions import Fraction

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from landmark_rl.discovery.filtering import filter_concepts
from landmark_rl.discovery.graph import (
    InteractionGraph,
    hop_distances,
    k_clustering_counts,
    local_peaks,
)
from landmark_rl.discovery.interaction_graph import (
    adjacency_lists,
    insert_undirected_edges,
    rebuild_undirected_edges,
    recount_clustering,
)


def _state(n):
    """distances, dense adjacency, adjacency lists, degrees, k-neighbourhoods (empty graph)."""
    return (
        np.full((n, n), np.inf),
        np.zeros((n, n), dtype=bool),
        np.zeros((n, n), dtype=np.int32),
        np.zeros(n, dtype=np.int64),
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
    inc_counts = (np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64))
    reb_counts = (np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64))
    for size in batches:
        edges = rng.integers(0, n, size=(size, 2)).astype(np.int64)
        for dist, *_ in (inc, reb):
            dist[edges.ravel(), edges.ravel()] = 0.0  # the endpoints become vertices of G
        affected = [np.zeros(n, dtype=bool) for _ in range(2)]
        changed = [np.zeros(n, dtype=bool) for _ in range(2)]
        before = inc[0].copy()
        # Edge by edge, an edge inside an unchanged k-neighbourhood updates 2e^(k) itself.
        counted = np.zeros(n, dtype=bool)
        bits = [np.zeros((n, (n + 63) // 64), dtype=np.uint64) for _ in range(2)]
        insert_undirected_edges(
            *inc, edges, float(k), affected[0], changed[0], inc_counts[0], counted, bits[0]
        )
        rebuild_undirected_edges(*reb, edges, float(k), affected[1], changed[1], bits[1])
        for a, b in zip(inc, reb, strict=True):
            np.testing.assert_array_equal(a, b)
        # Every row whose distances changed is reported by both, and exactly the changed pairs.
        truly_changed = (before != inc[0]).any(axis=1)
        assert not (truly_changed & ~changed[1]).any()
        for marks in bits:
            pairs = np.unpackbits(marks.view(np.uint8), axis=1, bitorder="little")[:, :n]
            np.testing.assert_array_equal(pairs.astype(bool), before != inc[0])
        for state, mask, counts in ((inc, affected[0], inc_counts), (reb, affected[1], reb_counts)):
            recount_clustering(state[4], state[2], state[3], np.flatnonzero(mask), *counts)
        np.testing.assert_array_equal(inc_counts[0], reb_counts[0])
        np.testing.assert_array_equal(inc_counts[1], reb_counts[1])
    vertices = np.flatnonzero(np.diag(reb[0]) == 0)
    bfs = hop_distances(reb[1][np.ix_(vertices, vertices)], directed=False)
    np.testing.assert_array_equal(reb[0][np.ix_(vertices, vertices)], bfs)
    # The lists hold the same graph as the matrix, each edge once per end.
    lists, degree = adjacency_lists(reb[1])
    for x in range(n):
        assert sorted(reb[2][x, : reb[3][x]].tolist()) == lists[x, : degree[x]].tolist()


@settings(max_examples=30, deadline=None)
@given(n=st.integers(1, 200), seed=st.integers(0, 10**6), density=st.floats(0.0, 0.2))
def test_bit_set_search_across_word_boundaries(n, seed, density):
    """The search from every vertex at once (64 vertices per word) equals scipy's, for graphs
    of up to four words, isolated vertices and non-vertices included."""
    rng = np.random.default_rng(seed)
    dist, adjacency, lists, degree, within = _state(n)
    members = rng.random(n) < 0.9
    edges = rng.integers(0, n, size=(int(density * n * n / 2) + 1, 2)).astype(np.int64)
    edges = edges[members[edges[:, 0]] & members[edges[:, 1]]]
    dist[np.flatnonzero(members), np.flatnonzero(members)] = 0.0
    affected, changed = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    bits = np.zeros((n, (n + 63) // 64), dtype=np.uint64)
    rebuild_undirected_edges(
        dist, adjacency, lists, degree, within, edges, 2.0, affected, changed, bits
    )
    want = np.full((n, n), np.inf)
    index = np.flatnonzero(members)
    want[np.ix_(index, index)] = hop_distances(adjacency[np.ix_(index, index)], directed=False)
    np.testing.assert_array_equal(dist, want)
    np.testing.assert_array_equal(within, (want > 0) & (want <= 2))
    np.testing.assert_array_equal(changed, degree > 0)  # a vertex with an edge left all-inf


def _exact_filter(adjacency, k):
    """BC, CC, CR and C_f from exact fractions (pure Python), each rounded once to float."""
    n = len(adjacency)
    degree = adjacency.sum(axis=1)
    twice_edges, hood_size = k_clustering_counts(adjacency, k)
    bc, cc, cr = np.zeros(n), np.zeros(n), np.zeros(n)
    for v in range(n):
        if degree[v]:
            inverse_sum = sum(Fraction(1, int(degree[u])) for u in np.flatnonzero(adjacency[v]))
            exact_bc = Fraction(1, int(degree[v])) / inverse_sum
            bc[v] = float(exact_bc)  # Fraction → float rounds correctly
        pairs = int(hood_size[v]) * (int(hood_size[v]) - 1)
        if pairs and twice_edges[v]:
            cc[v] = float(Fraction(int(twice_edges[v]), pairs))
            cr[v] = float(exact_bc * Fraction(pairs, int(twice_edges[v])))
        else:
            cr[v] = np.inf if degree[v] else 0.0
    infinite = np.isinf(cr)
    peaks = local_peaks(
        infinite.astype(np.float64), adjacency, degree > 0, secondary=np.where(infinite, bc, cr)
    )
    return peaks, bc, cc, cr


def _random_graph(n, seed, density):
    rng = np.random.default_rng(seed)
    adjacency = rng.random((n, n)) < density
    adjacency = adjacency | adjacency.T
    np.fill_diagonal(adjacency, False)
    return adjacency


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(1, 16),
    seed=st.integers(0, 10**6),
    density=st.floats(0.0, 0.6),
    k=st.integers(1, 3),
)
def test_filter_equals_exact_rational_reference(n, seed, density, k):
    """BC and CR are the correctly rounded exact fractions, so C_f has no rounding ties."""
    adjacency = _random_graph(n, seed, density)
    got = filter_concepts(np.ones(n, dtype=bool), adjacency, k)
    for g, want in zip(got, _exact_filter(adjacency, k), strict=True):
        np.testing.assert_array_equal(g, want)


@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 30), seed=st.integers(0, 10**6), density=st.floats(0.05, 0.5))
def test_filter_independent_of_layout_and_numbering(n, seed, density):
    """Fortran order, a non-contiguous view or a relabelling of the vertices give the same bits."""
    adjacency = _random_graph(n, seed, density)
    concepts = np.ones(n, dtype=bool)
    base = filter_concepts(concepts, adjacency, 2)
    for variant in (np.asfortranarray(adjacency), np.repeat(adjacency, 2, axis=1)[:, ::2]):
        for got, want in zip(filter_concepts(concepts, variant, 2), base, strict=True):
            np.testing.assert_array_equal(got, want)
    order = np.random.default_rng(seed + 1).permutation(n)
    permuted = filter_concepts(concepts, adjacency[np.ix_(order, order)], 2)
    back = np.argsort(order)
    for got, want in zip(permuted, base, strict=True):
        np.testing.assert_array_equal(got[back], want)


def test_mathematical_cr_tie_is_exact():
    """Mathematically equal CRs are equal to the bit, so both ends of a tie are kept."""
    # A triangle 1–2–3 with a pendant 0 on 1: vertices 2 and 3 are alike.
    adjacency = np.zeros((4, 4), dtype=bool)
    for u, v in ((0, 1), (1, 2), (1, 3), (2, 3)):
        adjacency[u, v] = adjacency[v, u] = True
    peaks, _, _, cr = _exact_filter(adjacency, 1)
    got = filter_concepts(np.ones(4, dtype=bool), adjacency, 1)
    np.testing.assert_array_equal(got.filtered, peaks)
    np.testing.assert_array_equal(got.cr, cr)
    assert got.cr[2] == got.cr[3]  # symmetric pair: equal to the bit
    assert got.filtered[2] and got.filtered[3]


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


def test_bit_index_of_every_power_of_two():
    from landmark_rl.discovery.interaction_graph import _bit_index

    assert [_bit_index(np.uint64(1) << np.uint64(i)) for i in range(64)] == list(range(64))
