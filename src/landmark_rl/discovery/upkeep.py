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
def insert_undirected_edges(distances, adjacency, within, edges, k, affected, changed, twice_edges):
    """Insert undirected edges one by one, keeping distances and k-neighbourhoods up to date.

    Args:
        distances: (n, n) float64 undirected hop distances, updated in place.
        adjacency: (n, n) bool undirected adjacency without self-loops, updated in place.
        within: (n, n) bool, ``0 < distances <= k`` (the k-neighbourhoods), updated in place.
        edges: (m, 2) int64 edges in insertion order; self-loops and known edges are skipped.
        k: the neighbourhood depth of CC^(k).
        affected: (n,) bool, set for every vertex whose k-neighbourhood changed (its CC^(k)
            counts must be redone).
        changed: (n,) bool, set for every vertex whose row (= column) of distances changed.
        twice_edges: (n,) int64 2e^(k) of eq. 11: a vertex whose k-neighbourhood stays the same
            but gains the new edge inside it gets + 2 here (exact) instead of a recount, unless
            it is already marked ``affected``.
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
                for y in range(n):
                    d = distances[x, y]
                    inside = d > 0.0 and d <= k
                    # Only a changed k-neighbourhood changes the counts, not a shorter distance
                    # beyond k (most changed rows on noisy graphs).
                    if inside != within[x, y]:
                        within[x, y] = inside
                        within[y, x] = inside
                        affected[x] = True
                        affected[y] = True
        for z in range(n):
            if within[z, u] and within[z, v] and not affected[z]:
                # The new edge lies inside z's unchanged k-neighbourhood: one more edge among
                # its members (a recount would give the same integer).
                twice_edges[z] += 2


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
def _adjacency_lists(adjacency):
    """CSR adjacency lists of a dense boolean matrix: the neighbours of x, ascending, are
    ``neighbours[start[x]:start[x + 1]]``."""
    n = adjacency.shape[0]
    start = np.zeros(n + 1, dtype=np.int64)
    for x in range(n):
        count = 0
        for y in range(n):
            if adjacency[x, y]:
                count += 1
        start[x + 1] = start[x] + count
    neighbours = np.empty(start[n], dtype=np.int64)
    for x in range(n):
        t = start[x]
        for y in range(n):
            if adjacency[x, y]:
                neighbours[t] = y
                t += 1
    return start, neighbours


@njit(cache=True)
def recount_clustering(within, adjacency, vertices, twice_edges, hood_size):
    """2e^(k)(v) and n^(k)(v) of eq. 11 for the given vertices (in place).

    2e^(k)(v) = Σ_ij W[v, i] A[i, j] W[v, j] counts each edge among v's k-neighbourhood twice,
    here as Σ over the neighbourhood's members i of how many of i's neighbours lie in it.
    """
    n = within.shape[0]
    if vertices.shape[0] == 0:
        return
    # Adjacency lists, built once per call: O(n² + Σ_v (n + Σ_{i ∈ hood(v)} deg i)) instead of
    # O(Σ_v (n + |hood(v)|²)); on noisy graphs neighbourhoods of 30–70 vertices are common.
    start, neighbours = _adjacency_lists(adjacency)
    for t in range(vertices.shape[0]):
        v = vertices[t]
        size = 0
        twice = 0
        for i in range(n):
            if within[v, i]:
                size += 1
                for s in range(start[i], start[i + 1]):
                    if within[v, neighbours[s]]:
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
    set for every vertex whose k-neighbourhood changed or contains both ends of a new edge:
    every vertex whose CC^(k) counts can have changed (the counts themselves are not touched).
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
    start, neighbours = _adjacency_lists(adjacency)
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


#: Integers below 2⁵³ are exact in float64, so the quotient of two of them is correctly rounded.
_EXACT = 2**53


@njit(cache=True)
def _gcd(a, b):
    while b:
        a, b = b, a % b
    return a


@njit(cache=True)
def _times(a, b):
    """a · b for a, b ≥ 0, or −1 when the product would not be below 2⁵³."""
    if a == 0 or b == 0:
        return 0
    if a > (_EXACT - 1) // b:
        return -1
    return a * b


@njit(cache=True)
def _bridging(adjacency, degree, v, scratch):
    """BC(v) of eq. 10 and the reduced fraction num/den it is the rounding of (den = 0: inexact).

    BC(v) = d(v)⁻¹ / Σ_{v' ∈ N(v)} d(v')⁻¹ = L / (d(v) · Σ L / d(v')) with L the lcm of the
    neighbours' degrees: integers, so when they stay below 2⁵³ the float is the correctly
    rounded exact value (equal fractions give equal floats, whatever the vertex numbering,
    memory layout or BLAS). Otherwise (never on the paper's domains) the sum of 1/d(v') is taken
    in a fixed order, by decreasing degree, which depends on the neighbours' degrees alone.
    """
    d = degree[v]
    if d == 0:
        return 0.0, 0, 1  # an isolated vertex bridges nothing
    size = 0
    for u in range(adjacency.shape[0]):
        if adjacency[v, u]:
            # Insertion by decreasing degree: a canonical order of the neighbour degrees.
            k = degree[u]
            i = size
            while i > 0 and scratch[i - 1] < k:
                scratch[i] = scratch[i - 1]
                i -= 1
            scratch[i] = k
            size += 1
    lcm = 1
    for t in range(size):
        lcm = _times(lcm // _gcd(lcm, scratch[t]), scratch[t])
        if lcm < 0:
            break
    if lcm > 0:
        total = 0
        for t in range(size):
            total += lcm // scratch[t]
            if total >= _EXACT:
                total = -1
                break
        den = _times(d, total) if total > 0 else -1
        if den > 0:
            g = _gcd(lcm, den)
            return (lcm // g) / (den // g), lcm // g, den // g
    inverse_sum = 0.0
    for t in range(size):
        inverse_sum += 1.0 / scratch[t]
    return (1.0 / d) / inverse_sum, 0, 0


@njit(cache=True)
def refresh_bridging(adjacency, touched, degree, bc, bc_num, bc_den):
    """Bring degrees and BC (eq. 10) up to date after edges were added at ``touched`` (in place).

    A vertex's BC depends on its neighbours and their degrees only, so it is recomputed when its
    own degree changed or a neighbour's did; every vertex's value is exactly what a computation
    from scratch gives (:func:`_bridging` is a function of the graph alone).

    Args:
        adjacency: (n, n) bool undirected adjacency without self-loops.
        touched: int64 vertices whose adjacency rows may have changed (both ends of every new
            edge); all vertices, with ``degree`` all −1, for a computation from scratch.
        degree: (n,) int64 degrees, updated.
        bc, bc_num, bc_den: (n,) BC and its exact fraction (``bc_den`` 0 when inexact), updated.
    """
    n = adjacency.shape[0]
    redo = np.zeros(n, dtype=np.bool_)
    for t in range(touched.shape[0]):
        x = touched[t]
        d = 0
        for y in range(n):
            if adjacency[x, y]:
                d += 1
        if d != degree[x]:
            degree[x] = d
            redo[x] = True
            for y in range(n):
                if adjacency[x, y]:
                    redo[y] = True
    scratch = np.empty(n, dtype=np.int64)
    for x in range(n):
        if redo[x]:
            bc[x], bc_num[x], bc_den[x] = _bridging(adjacency, degree, x, scratch)


@njit(cache=True)
def _congestion(bc, num, den, twice_edges, hood_size):
    """CR^(k) = BC / CC^(k) (eq. 12), CC^(k) = 2e / (n(n − 1)) (eq. 11); inf when CC = 0 < BC.

    From the exact fractions when the integers stay below 2⁵³ (the correctly rounded ratio:
    mathematically tied CRs are bit-equal), else BC / CC in floats.
    """
    pairs = hood_size * (hood_size - 1)
    if twice_edges == 0 or pairs == 0:
        return np.inf if bc > 0.0 else 0.0
    if den > 0:
        g1 = _gcd(num, twice_edges)
        g2 = _gcd(pairs, den)
        top = _times(num // g1, pairs // g2)
        bottom = _times(den // g2, twice_edges // g1)
        if top >= 0 and bottom > 0:
            return top / bottom
    return bc / (twice_edges / pairs)


@njit(cache=True)
def congestion_filter(adjacency, degree, bc, bc_num, bc_den, twice_edges, hood_size, cc, cr):
    """CC^(k), CR^(k) (eq. 11–12) of every vertex and C_f, the CR peaks (Algorithm 2).

    A vertex with an edge is kept when its (CR = inf, BC if CR = inf else CR), compared
    lexicographically, is at least that of every neighbour (ties keep all of them).

    Args:
        adjacency: (n, n) bool undirected adjacency without self-loops.
        degree, bc, bc_num, bc_den: as kept by :func:`refresh_bridging`.
        twice_edges, hood_size: (n,) int64 2e^(k) and n^(k) (:func:`recount_clustering`).
        cc, cr: (n,) float64 outputs.

    Returns:
        (n,) bool, the filtered concepts.
    """
    n = adjacency.shape[0]
    primary = np.empty(n)
    secondary = np.empty(n)
    for i in range(n):
        pairs = hood_size[i] * (hood_size[i] - 1)
        cc[i] = twice_edges[i] / pairs if pairs > 0 else 0.0
        cr[i] = _congestion(bc[i], bc_num[i], bc_den[i], twice_edges[i], hood_size[i])
        infinite = cr[i] == np.inf
        primary[i] = 1.0 if infinite else 0.0
        secondary[i] = bc[i] if infinite else cr[i]
    peaks = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        if degree[i] == 0:
            continue  # an isolated concept has no neighbourhood to be a peak in
        beaten = False
        for j in range(n):
            if adjacency[i, j] and (
                primary[j] > primary[i]
                or (primary[j] == primary[i] and secondary[j] > secondary[i])
            ):
                beaten = True
                break
        peaks[i] = not beaten
    return peaks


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
