"""Compiled upkeep of DDCF's interaction-graph structure, one call per episode.

The same arithmetic as :func:`landmark_rl.discovery.graph.insert_edge_distances` (the numpy
reference, tested against breadth-first search) and as the counts of
:func:`landmark_rl.discovery.graph.k_clustering_coefficient` (eq. 11), written as loops so that
an episode that adds a few edges costs microseconds instead of a few numpy calls per edge.
Distances are integer-valued floats (``inf`` when unreachable) and counts are integers, so the
results are bit-identical to the numpy versions.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _relax_through(distances, a, b, changed_rows, changed_columns):
    """d(x, y) = min(d(x, y), d(x, a) + 1 + d(b, y)) for every row x that can gain (in place)."""
    n = distances.shape[0]
    for x in range(n):
        base = distances[x, a] + 1.0
        # Only rows with d(x, a) + 1 < d(x, b) can improve (triangle inequality); row b never
        # qualifies, so the row read below is the one from before this pass.
        if not base < distances[x, b]:
            continue
        for y in range(n):
            through = base + distances[b, y]
            if through < distances[x, y]:
                distances[x, y] = through
                changed_rows[x] = True
                changed_columns[y] = True


@njit(cache=True)
def insert_undirected_edges(distances, adjacency, within, edges, k, affected, changed):
    """Insert undirected edges one by one, keeping distances and k-neighbourhoods up to date.

    Args:
        distances: (n, n) float64 undirected hop distances, updated in place.
        adjacency: (n, n) bool undirected adjacency without self-loops, updated in place.
        within: (n, n) bool, ``0 < distances <= k`` (the k-neighbourhoods), updated in place.
        edges: (m, 2) int64 edges in insertion order; self-loops and known edges are skipped.
        k: the neighbourhood depth of CC^(k).
        affected: (n,) bool, set for every vertex whose k-neighbourhood or the edges inside it
            changed (its CC^(k) counts must be redone).
        changed: (n,) bool, set for every vertex whose row (= column) of distances changed.
    """
    n = distances.shape[0]
    rows = np.zeros(n, dtype=np.bool_)
    columns = np.zeros(n, dtype=np.bool_)
    for e in range(edges.shape[0]):
        u, v = edges[e, 0], edges[e, 1]
        if u == v or adjacency[u, v]:
            continue
        adjacency[u, v] = True
        adjacency[v, u] = True
        rows[:] = False
        _relax_through(distances, u, v, rows, columns)
        _relax_through(distances, v, u, rows, columns)
        for x in range(n):
            if rows[x]:
                changed[x] = True
                affected[x] = True
                for y in range(n):
                    d = distances[x, y]
                    inside = d > 0.0 and d <= k
                    within[x, y] = inside
                    within[y, x] = inside
        for z in range(n):
            if within[z, u] and within[z, v]:
                affected[z] = True  # the new edge lies inside z's k-neighbourhood


@njit(cache=True)
def insert_directed_edges(distances, edges, changed_columns):
    """Insert directed edges u → v one by one into directed hop distances (in place)."""
    n = distances.shape[0]
    rows = np.zeros(n, dtype=np.bool_)
    for e in range(edges.shape[0]):
        u, v = edges[e, 0], edges[e, 1]
        if u != v:
            _relax_through(distances, u, v, rows, changed_columns)


@njit(cache=True)
def recount_clustering(within, adjacency, vertices, twice_edges, hood_size):
    """2e^(k)(v) and n^(k)(v) of eq. 11 for the given vertices (in place).

    2e^(k)(v) = Σ_ij W[v, i] A[i, j] W[v, j] counts each edge among v's k-neighbourhood twice.
    """
    n = within.shape[0]
    hood = np.empty(n, dtype=np.int64)
    for t in range(vertices.shape[0]):
        v = vertices[t]
        # List the neighbourhood first: O(n + |hood|²) per vertex instead of O(n²).
        size = 0
        for i in range(n):
            if within[v, i]:
                hood[size] = i
                size += 1
        twice = 0
        for a in range(size):
            i = hood[a]
            for b in range(size):
                if adjacency[i, hood[b]]:
                    twice += 1
        twice_edges[v] = twice
        hood_size[v] = size
