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


@njit(cache=True)
def rebuild_undirected_edges(distances, adjacency, within, edges, k, affected, changed):
    """Insert a batch of undirected edges and redo all distances by breadth-first search.

    The same contract and the same (exact, integer-valued) results as
    :func:`insert_undirected_edges`; cheaper when an episode brings many edges at once (a long
    first episode adds hundreds, each of which would relax O(changed rows × O) entries), since a
    search from every vertex of G costs O(O · (O + |E|)) whatever the batch size. ``affected`` is
    set for every vertex whose k-neighbourhood changed or contains both ends of a new edge — a
    subset of what the edge-by-edge version marks, and still every vertex whose CC^(k) counts
    can have changed.
    """
    n = distances.shape[0]
    m = edges.shape[0]
    fresh = np.zeros(m, dtype=np.bool_)
    for e in range(m):
        u, v = edges[e, 0], edges[e, 1]
        if u != v and not adjacency[u, v]:
            adjacency[u, v] = True
            adjacency[v, u] = True
            fresh[e] = True
    # Adjacency lists (ascending) of the updated graph.
    degree = np.zeros(n, dtype=np.int64)
    for x in range(n):
        for y in range(n):
            if adjacency[x, y]:
                degree[x] += 1
    start = np.zeros(n + 1, dtype=np.int64)
    for x in range(n):
        start[x + 1] = start[x] + degree[x]
    neighbours = np.empty(start[n], dtype=np.int64)
    for x in range(n):
        t = start[x]
        for y in range(n):
            if adjacency[x, y]:
                neighbours[t] = y
                t += 1
    row = np.empty(n)
    queue = np.empty(n, dtype=np.int64)
    for s in range(n):
        if distances[s, s] != 0.0:
            continue  # not a vertex of G yet: its row stays all inf
        for y in range(n):
            row[y] = np.inf
        row[s] = 0.0
        queue[0] = s
        head, tail = 0, 1
        while head < tail:
            x = queue[head]
            head += 1
            step = row[x] + 1.0
            for t in range(start[x], start[x + 1]):
                y = neighbours[t]
                if row[y] == np.inf:
                    row[y] = step
                    queue[tail] = y
                    tail += 1
        differs = False
        hood_changed = False
        for y in range(n):
            if row[y] != distances[s, y]:
                differs = True
                distances[s, y] = row[y]
                inside = row[y] > 0.0 and row[y] <= k
                if inside != within[s, y]:
                    within[s, y] = inside
                    hood_changed = True
        if differs:
            changed[s] = True
        if hood_changed:
            affected[s] = True
    for e in range(m):
        if not fresh[e]:
            continue
        u, v = edges[e, 0], edges[e, 1]
        for z in range(n):
            if within[z, u] and within[z, v]:
                affected[z] = True  # the new edge lies inside z's k-neighbourhood


@njit(cache=True)
def congestion_peaks(bc, cc, sub):
    """CR^(k) (eq. 12) and its peaks among immediate neighbours (Algorithm 2), on the subgraph.

    The arithmetic and comparisons of :func:`~landmark_rl.discovery.graph.congestion_ratio` and
    :func:`~landmark_rl.discovery.graph.local_peaks` with (CR = inf, BC-or-CR) compared
    lexicographically, written as loops (identical results, no n² temporaries).

    Args:
        bc, cc: (m,) BC and CC^(k) of the subgraph's vertices.
        sub: (m, m) bool undirected adjacency of the subgraph without self-loops.

    Returns:
        (cr, peaks): (m,) float64 CR and (m,) bool, the vertices with an edge whose
        (CR = inf, BC if inf else CR) is at least that of every neighbour.
    """
    m = bc.shape[0]
    cr = np.empty(m)
    primary = np.empty(m)
    secondary = np.empty(m)
    for i in range(m):
        if cc[i] == 0.0:
            cr[i] = np.inf if bc[i] > 0.0 else 0.0
        else:
            cr[i] = bc[i] / cc[i]
        infinite = cr[i] == np.inf or cr[i] == -np.inf
        primary[i] = 1.0 if infinite else 0.0
        secondary[i] = bc[i] if infinite else cr[i]
    candidate = np.zeros(m, dtype=np.bool_)
    for i in range(m):
        for j in range(m):
            if sub[i, j]:
                candidate[i] = True
                break
    peaks = np.zeros(m, dtype=np.bool_)
    for i in range(m):
        if not candidate[i]:
            continue
        beaten = False
        for j in range(m):
            if not (sub[i, j] and candidate[j]):
                continue
            if primary[j] > primary[i] or (
                primary[j] == primary[i] and secondary[j] > secondary[i]
            ):
                beaten = True
                break
        peaks[i] = not beaten
    return cr, peaks


@njit(cache=True)
def add_transitions(adjacency, seen, observations, pairs):
    """Mark o_0 … o_T seen and add the edges o_t → o_{t+1} to G (in place).

    Returns:
        m: the number of edges that were new, written to ``pairs[:m]`` in order of first
        occurrence in the episode.
    """
    m = 0
    for t in range(observations.shape[0]):
        seen[observations[t]] = True
    for t in range(observations.shape[0] - 1):
        u, v = observations[t], observations[t + 1]
        if not adjacency[u, v]:
            adjacency[u, v] = True
            pairs[m, 0] = u
            pairs[m, 1] = v
            m += 1
    return m
