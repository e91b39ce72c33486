"""BC, CC^(k), CR (eq. (10)–(12)), peaks, FILTER_CONCEPTS and the interaction graph, checked
against networkx and small hand-made graphs."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest

from landmark_rl.discovery.filtering import filter_concepts
from landmark_rl.discovery.graph import (
    InteractionGraph,
    contracted_adjacency,
    hop_distances,
    k_clustering_coefficient,
    local_peaks,
    undirected_simple,
)
from landmark_rl.discovery.reference import bridging_coefficient, congestion_ratio
from landmark_rl.errors import LandmarkRLError


def random_graph(seed: int) -> tuple[nx.Graph, np.ndarray]:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 25))
    g = nx.gnp_random_graph(n, float(rng.uniform(0.05, 0.5)), seed=seed)
    return g, nx.to_numpy_array(g, nodelist=range(n)).astype(bool)


def nx_bc(g: nx.Graph, v: int) -> float:
    if g.degree(v) == 0:
        return 0.0
    return (1.0 / g.degree(v)) / sum(1.0 / g.degree(u) for u in g.neighbors(v))


def nx_cc_k(g: nx.Graph, v: int, k: int) -> float:
    hood = [u for u in nx.single_source_shortest_path_length(g, v, cutoff=k) if u != v]
    n = len(hood)
    if n < 2:
        return 0.0
    return 2.0 * g.subgraph(hood).number_of_edges() / (n * (n - 1))


@pytest.mark.parametrize("seed", range(30))
def test_bc_cc_cr_match_networkx(seed):
    g, adj = random_graph(seed)
    bc = bridging_coefficient(adj)
    for v in g.nodes:
        assert math.isclose(bc[v], nx_bc(g, v), rel_tol=1e-12)
    for k in (1, 2, 3):
        cc = k_clustering_coefficient(adj, k)
        for v in g.nodes:
            assert math.isclose(cc[v], nx_cc_k(g, v, k), rel_tol=1e-12, abs_tol=1e-15)
    np.testing.assert_allclose(
        k_clustering_coefficient(adj, 1), [nx.clustering(g, v) for v in g.nodes], atol=1e-12
    )
    cc = k_clustering_coefficient(adj, 2)
    cr = congestion_ratio(bc, cc)
    for v in g.nodes:
        if cc[v] > 0:
            assert math.isclose(cr[v], bc[v] / cc[v], rel_tol=1e-12)
        elif g.degree(v) > 0:
            assert cr[v] == math.inf
        else:
            assert cr[v] == 0.0


@pytest.mark.parametrize("seed", range(10))
def test_hop_distances_match_networkx(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 15))
    directed = rng.random((n, n)) < 0.2
    np.fill_diagonal(directed, False)
    d = hop_distances(directed, directed=True)
    lengths = dict(nx.all_pairs_shortest_path_length(nx.DiGraph(directed)))
    for u in range(n):
        for v in range(n):
            assert d[u, v] == lengths[u].get(v, math.inf)


def test_k_must_be_positive():
    with pytest.raises(LandmarkRLError, match="k must be"):
        k_clustering_coefficient(np.zeros((2, 2), dtype=bool), 0)


def test_undirected_simple_drops_self_loops_and_direction():
    adj = np.array([[True, True, False], [False, False, False], [False, True, True]])
    u = undirected_simple(adj)
    assert not u.diagonal().any()
    assert u[0, 1] and u[1, 0] and u[1, 2] and u[2, 1] and not u[0, 2]


def test_local_peaks_ties_and_outside_neighbours():
    # Path 0-1-2-3-4 with values 1, 3, 3, 2, 5.
    adj = np.zeros((5, 5), dtype=bool)
    for a in range(4):
        adj[a, a + 1] = adj[a + 1, a] = True
    values = np.array([1.0, 3.0, 3.0, 2.0, 5.0])
    everything = np.ones(5, dtype=bool)
    assert local_peaks(values, adj, everything).tolist() == [False, True, True, False, True]
    # Vertices 2 and 4 outside the searched set: 3 has no searched neighbour left, so it is a
    # peak; non-candidates are never peaks.
    some = np.array([True, True, False, True, False])
    assert local_peaks(values, adj, some).tolist() == [False, True, False, True, False]
    # A secondary value breaks the tie between 1 and 2.
    secondary = np.array([0.0, 1.0, 2.0, 0.0, 0.0])
    assert local_peaks(values, adj, everything, secondary).tolist() == [
        False, False, True, False, True,
    ]  # fmt: skip


def test_filter_concepts_star_with_pendant_and_isolated():
    """A bridge vertex between two triangles is the CR peak; an isolated vertex is never kept."""
    g = nx.Graph([(0, 1), (1, 2), (0, 2), (2, 3), (3, 4), (4, 5), (5, 6), (4, 6)])
    g.add_node(7)  # isolated
    adj = nx.to_numpy_array(g, nodelist=range(8)).astype(bool)
    concepts = np.ones(8, dtype=bool)
    result = filter_concepts(concepts, adj, k=1)
    # Vertex 3 has CC^(1) = 0 and BC > 0: CR = inf, a peak among its neighbours.
    assert result.cr[3] == math.inf
    assert result.filtered[3]
    assert not result.filtered[7]
    assert result.bc[7] == 0 and result.cr[7] == 0

    # Brute-force Algorithm 2 with the same lexicographic rule for inf values.
    def key(u: int) -> tuple[bool, float]:
        infinite = math.isinf(result.cr[u])
        return infinite, result.bc[u] if infinite else result.cr[u]

    for v in range(7):
        expected = all(key(v) >= key(u) for u in g.neighbors(v))
        assert result.filtered[v] == expected


def test_filter_concepts_infinite_cr_ties_broken_by_bc():
    # Path 0-1-2-3: with k = 1 every vertex has CC = 0, so every CR is inf and BC decides.
    adj = np.zeros((4, 4), dtype=bool)
    for a in range(3):
        adj[a, a + 1] = adj[a + 1, a] = True
    result = filter_concepts(np.ones(4, dtype=bool), adj, k=1)
    assert np.isinf(result.cr).all()
    # BC: ends 1/(1/2) = 2, middles (1/2)/(1 + 1/2) = 1/3: the ends are peaks.
    np.testing.assert_allclose(result.bc, [2.0, 1 / 3, 1 / 3, 2.0])
    assert result.filtered.tolist() == [True, False, False, True]


def test_filter_concepts_only_looks_at_concepts():
    adj = np.zeros((5, 5), dtype=bool)
    adj[0, 1] = adj[1, 0] = True
    concepts = np.array([True, True, False, False, False])
    result = filter_concepts(concepts, adj, k=2)
    assert not result.filtered[2:].any()
    # Two vertices joined by one edge: equal CR (inf), both kept (ties are peaks).
    assert result.filtered[:2].all()


def test_contracted_adjacency():
    # Path 0-1-2-3-4; members 0, 2, 4 -> 0~2 through 1, 2~4 through 3, not 0~4.
    adj = np.zeros((5, 5), dtype=bool)
    for a in range(4):
        adj[a, a + 1] = adj[a + 1, a] = True
    members = np.array([True, False, True, False, True])
    c = contracted_adjacency(adj, members)
    assert c[0, 2] and c[2, 0] and c[2, 4] and not c[0, 4]
    assert not c[1].any() and not c[:, 3].any()
    # All members: the plain adjacency.
    np.testing.assert_array_equal(contracted_adjacency(adj, np.ones(5, dtype=bool)), adj)


def test_interaction_graph_counts_new_edges_only():
    g = InteractionGraph(4)
    assert g.add_trajectory(np.array([0, 1, 1, 2]))
    assert g.version == 1
    assert not g.add_trajectory(np.array([1, 2]))  # nothing new
    assert g.version == 1
    assert g.add_trajectory(np.array([2, 1]))  # the reverse direction is a new edge
    assert g.adjacency[1, 1]  # self-loop kept in G ...
    assert not g.undirected()[1, 1]  # ... but not in the structural graph
    assert not g.add_trajectory(np.array([3]))  # one observation: no transition
    assert g.seen.tolist() == [True, True, True, True]
