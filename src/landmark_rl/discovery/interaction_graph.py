"""DDCF's interaction graph G (Definition 2) and its concept filter, kept up to date (compiled).

One call per episode (:func:`ddcf_episode`) adds the agent's transitions to G and brings D_G, the
counts of CC^(k) (eq. (11)), BC (eq. (10)), CR (eq. (12)) and C_f (Algorithm 2) up to date;
:mod:`landmark_rl.discovery.graph` computes the same from scratch with numpy.

The same arithmetic as :func:`landmark_rl.discovery.graph.insert_edge_distances` (the numpy
reference, tested against breadth-first search) and as the counts of
:func:`landmark_rl.discovery.graph.k_clustering_coefficient` (eq. (11)), written as loops so that
an episode that adds a few edges costs microseconds instead of a few numpy calls per edge.
Distances are integer-valued floats (``inf`` when unreachable) and counts are integers, so the
results are bit-identical to the numpy versions.

The undirected graph is kept twice: as a dense boolean matrix (constant-time "is this an
edge?") and as adjacency lists, ``neighbours[x, :degree[x]]`` in order of insertion, which the
graph only ever appends to (G grows, it never loses an edge). Every loop over a vertex's
neighbours reads the lists: O(degree) instead of a scan of a matrix row. Nothing computed here
depends on the order within a list (counts, breadth-first distances, sorted degree sequences).
"""

from __future__ import annotations

import numpy as np
from numba import njit, types
from numba.experimental import structref

_DE_BRUIJN = 0x03F79D71B4CB0A89  # a de Bruijn sequence B(2, 6)
#: For each power of two 2^i: i, at the index given by the top 6 bits of 2^i · _DE_BRUIJN.
_DE_BRUIJN_POSITIONS = np.zeros(64, dtype=np.int64)
for _i in range(64):
    _DE_BRUIJN_POSITIONS[((1 << _i) * _DE_BRUIJN % 2**64) >> 58] = _i
_ONE = np.uint64(1)
_ZERO = np.uint64(0)


@structref.register
class GraphStateType(types.StructRef):
    """The numba type of :class:`GraphState` (field types taken from the constructor)."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(kind)) for name, kind in fields)


class GraphState(structref.StructRefProxy):
    """DDCF's structural state, one argument of :func:`ddcf_episode`, built once per identifier.

    The fields (:data:`GRAPH_ARRAYS`, then ``k`` and ``rebuild_edges``) are the identifier's
    own arrays, shared and updated in place: G (directed ``adjacency`` and ``seen``), the
    undirected distances D_G and the undirected G as a matrix and as adjacency lists
    (``neighbours``, ``degree``), the pairs 1..k hops apart (``within``), the change marks of an
    episode (``changed``, ``affected``, ``pair_bits``), the integer counts of CC^(k)
    (``twice_edges``, ``hood_size``), BC (``bc_degree``, ``bc``, ``bc_num``, ``bc_den``), CC, CR
    and C_f (``filtered``). A structref: numba types it from one attribute per call.
    """

    __slots__ = ()


#: The arrays of a :class:`GraphState`, in constructor order.
GRAPH_ARRAYS = (
    "adjacency", "seen", "distances", "undirected", "neighbours", "degree", "within", "changed",
    "affected", "pair_bits", "twice_edges", "hood_size", "bc_degree", "bc", "bc_num", "bc_den",
    "cc", "cr", "filtered",
)  # fmt: skip
structref.define_proxy(GraphState, GraphStateType, (*GRAPH_ARRAYS, "k", "rebuild_edges"))


@njit(cache=True)
def _new_graph_state(a, k, rebuild_edges):  # pragma: no cover - compiled
    return GraphState(
        a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7], a[8], a[9], a[10], a[11], a[12], a[13],
        a[14], a[15], a[16], a[17], a[18], k, rebuild_edges,
    )  # fmt: skip


def new_graph_state(arrays: tuple, k: float, rebuild_edges: int) -> GraphState:
    """A :class:`GraphState` of the given arrays (:data:`GRAPH_ARRAYS` order, shared), the
    neighbourhood size k of CC^(k) and the edge count past which D_G is searched again."""
    if len(arrays) != len(GRAPH_ARRAYS):
        raise ValueError(f"graph state: expected the {len(GRAPH_ARRAYS)} arrays in their order")
    return _new_graph_state(tuple(arrays), float(k), int(rebuild_edges))


@njit(cache=True)
def adjacency_lists(adjacency):
    """Adjacency lists of a dense boolean matrix, in the layout the kernels here read.

    Returns:
        (neighbours, degree): ``neighbours[x, :degree[x]]`` are the neighbours of x, ascending;
        ``neighbours`` is (n, n) int32 so that the lists can grow in place.
    """
    n = adjacency.shape[0]
    neighbours = np.zeros((n, n), dtype=np.int32)
    degree = np.zeros(n, dtype=np.int64)
    for x in range(n):
        for y in range(n):
            if adjacency[x, y]:
                neighbours[x, degree[x]] = y
                degree[x] += 1
    return neighbours, degree


@njit(cache=True)
def _add_edge(adjacency, neighbours, degree, u, v):
    """Add the undirected edge u–v to both representations; False for a loop or a known edge."""
    if u == v or adjacency[u, v]:
        return False
    adjacency[u, v] = True
    adjacency[v, u] = True
    neighbours[u, degree[u]] = v
    degree[u] += 1
    neighbours[v, degree[v]] = u
    degree[v] += 1
    return True


@njit(cache=True)
def _relax_through(
    distances, a, b, changed_rows, changed_columns, pair_bits, within, k, affected
):  # fmt: skip
    """d(x, y) = min(d(x, y), d(x, a) + 1 + d(b, y)) for every row x that can gain (in place).

    Every changed entry (x, y) is also marked as bit y of ``pair_bits[x]``. Distances only
    shrink, so a pair can only enter a k-neighbourhood: when a new distance is ≤ k, ``within``
    (symmetric) gains the pair and both ends are marked ``affected`` (``k`` = 0: not kept).
    """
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
                pair_bits[x, y // 64] |= _ONE << np.uint64(y % 64)
                if through <= k and not within[x, y]:
                    within[x, y] = True
                    within[y, x] = True
                    affected[x] = True
                    affected[y] = True


@njit(cache=True)
def insert_undirected_edges(
    distances, adjacency, neighbours, degree, within, edges, k, affected, changed, twice_edges,
    counted, pair_bits,
):  # fmt: skip
    """Insert undirected edges one by one, keeping distances and k-neighbourhoods up to date.

    Args:
        distances: (n, n) float64 undirected hop distances, updated in place.
        adjacency, neighbours, degree: the undirected graph without self-loops, as a dense
            (n, n) bool matrix and as adjacency lists (:func:`adjacency_lists`), updated.
        within: (n, n) bool, ``0 < distances <= k`` (the k-neighbourhoods), updated in place.
        edges: (m, 2) int64 edges in insertion order; self-loops and known edges are skipped.
        k: the neighbourhood depth of CC^(k).
        affected: (n,) bool, set for every vertex whose k-neighbourhood changed (its CC^(k)
            counts must be redone).
        changed: (n,) bool, set for every vertex whose row (= column) of distances changed.
        twice_edges: (n,) int64 2e^(k) of eq. (11): a vertex whose k-neighbourhood stays the same
            but gains the new edge inside it gets + 2 here (exact) instead of a recount, unless
            it is already marked ``affected``.
        counted: (n,) bool, set for every vertex whose ``twice_edges`` was changed here.
        pair_bits: (n, ⌈n/64⌉) uint64: bit y of row x is set for every entry (x, y) of
            ``distances`` that changed.
    """
    n = distances.shape[0]
    columns = np.zeros(n, dtype=np.bool_)
    for e in range(edges.shape[0]):
        u, v = edges[e, 0], edges[e, 1]
        if not _add_edge(adjacency, neighbours, degree, u, v):
            continue
        # Only a changed k-neighbourhood changes the counts, not a shorter distance beyond k
        # (most changed entries on noisy graphs): the relaxation keeps `within` itself.
        _relax_through(distances, u, v, changed, columns, pair_bits, within, k, affected)
        _relax_through(distances, v, u, changed, columns, pair_bits, within, k, affected)
        for z in range(n):
            if within[z, u] and within[z, v] and not affected[z]:
                # The new edge lies inside z's unchanged k-neighbourhood: one more edge among
                # its members (a recount would give the same integer).
                twice_edges[z] += 2
                counted[z] = True


@njit(cache=True)
def insert_directed_edges(distances, edges, changed_columns):
    """Insert directed edges u → v one by one into directed hop distances (in place)."""
    n = distances.shape[0]
    rows = np.zeros(n, dtype=np.bool_)
    pair_bits = np.zeros((n, (n + 63) // 64), dtype=np.uint64)
    unused = np.zeros((1, 1), dtype=np.bool_)  # k = 0: never read
    for e in range(edges.shape[0]):
        u, v = edges[e, 0], edges[e, 1]
        if u != v:
            _relax_through(distances, u, v, rows, changed_columns, pair_bits, unused, 0.0, rows)


@njit(cache=True)
def _bit_index(bit):
    """Position of the single set bit of a uint64: a de Bruijn product (wraps modulo 2⁶⁴)
    maps each of the 64 powers of two to a distinct top-6-bit pattern."""
    return _DE_BRUIJN_POSITIONS[(bit * np.uint64(_DE_BRUIJN)) >> np.uint64(58)]


@njit(cache=True)
def rebuild_undirected_edges(
    distances, adjacency, neighbours, degree, within, edges, k, affected, changed, pair_bits
):
    """Insert a batch of undirected edges and redo all distances by breadth-first search.

    The same contract and the same (exact, integer-valued) results as
    :func:`insert_undirected_edges`; cheaper when an episode brings many edges at once (a long
    first episode adds hundreds, each of which would relax O(changed rows × O) entries). The
    search runs from every vertex of G at once, on bit sets: the ball of radius r around x is
    the union of x's ball of radius r − 1 and its neighbours', one OR of O/64 words per edge
    and level, and the vertices that enter x's ball at level r are at distance r. A ball that
    stops growing holds x's whole component and is final. G only grows, so distances only
    shrink: of the vertices entering at level r, those that were at distance r before are
    masked out by one AND per word, and only the changed entries are visited one by one.
    ``affected`` is set for every vertex whose k-neighbourhood changed or contains both ends of
    a new edge: every vertex whose CC^(k) counts can have changed (the counts are not touched).
    Every changed entry (x, y) of ``distances`` is marked as bit y of ``pair_bits[x]``.
    """
    n = distances.shape[0]
    m = edges.shape[0]
    fresh = np.zeros(m, dtype=np.bool_)
    for e in range(m):
        fresh[e] = _add_edge(adjacency, neighbours, degree, edges[e, 0], edges[e, 1])
    words = (n + 63) // 64
    # was_at[x, r]: the vertices at distance r from x before, as a bit set (r ≤ the largest
    # finite distance): a vertex entering x's ball at level r that was there changed nothing.
    longest = 0
    for x in range(n):
        for y in range(n):
            d = distances[x, y]
            if d < n and d > longest:  # finite (a hop count is below n)
                longest = int(d)
    was_at = np.zeros((n, longest + 1, words), dtype=np.uint64)
    for x in range(n):
        for y in range(n):
            d = distances[x, y]
            if d < n:
                was_at[x, int(d), y // 64] |= _ONE << np.uint64(y % 64)
    ball = np.zeros((n, words), dtype=np.uint64)
    grown = np.zeros((n, words), dtype=np.uint64)
    growing = np.empty(n, dtype=np.int64)
    n_growing = 0
    for x in range(n):
        if distances[x, x] == 0.0:  # a vertex of G (the others keep rows of inf)
            ball[x, x // 64] = _ONE << np.uint64(x % 64)
            growing[n_growing] = x
            n_growing += 1
    level = 0
    while n_growing > 0:
        level += 1
        for g in range(n_growing):
            x = growing[g]
            for w in range(words):
                grown[x, w] = ball[x, w]
            for t in range(degree[x]):
                y = neighbours[x, t]
                for w in range(words):
                    grown[x, w] |= ball[y, w]
        # Balls are committed after all of this level's unions: each read radius r − 1.
        still = 0
        for g in range(n_growing):
            x = growing[g]
            grew = False
            for w in range(words):
                bits = grown[x, w] & ~ball[x, w]
                if bits == _ZERO:
                    continue
                grew = True
                ball[x, w] = grown[x, w]
                if level <= longest:
                    bits &= ~was_at[x, level, w]  # entered at its old distance: unchanged
                while bits != _ZERO:
                    bit = bits & (~bits + _ONE)
                    bits ^= bit
                    y = w * 64 + _bit_index(bit)
                    distances[x, y] = level
                    changed[x] = True
                    pair_bits[x, w] |= bit
                    inside = level <= k
                    if inside != within[x, y]:
                        within[x, y] = inside
                        affected[x] = True
            if grew:  # otherwise x's component is complete
                growing[still] = x
                still += 1
        n_growing = still
    for e in range(m):
        if not fresh[e]:
            continue
        u, v = edges[e, 0], edges[e, 1]
        for z in range(n):
            if within[z, u] and within[z, v]:
                affected[z] = True  # the new edge lies inside z's k-neighbourhood


@njit(cache=True)
def recount_clustering(within, neighbours, degree, vertices, twice_edges, hood_size):
    """2e^(k)(v) and n^(k)(v) of eq. (11) for the given vertices (in place).

    2e^(k)(v) = Σ_ij W[v, i] A[i, j] W[v, j] counts each edge among v's k-neighbourhood twice,
    here as Σ over the neighbourhood's members i of how many of i's neighbours lie in it:
    O(n + Σ_{i ∈ hood(v)} deg i) per vertex.
    """
    n = within.shape[0]
    for t in range(vertices.shape[0]):
        v = vertices[t]
        size = 0
        twice = 0
        for i in range(n):
            if within[v, i]:
                size += 1
                for s in range(degree[i]):
                    if within[v, neighbours[i, s]]:
                        twice += 1
        twice_edges[v] = twice
        hood_size[v] = size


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
def _bridging(neighbours, degree, v, scratch):
    """BC(v) of eq. (10) and the reduced fraction num/den it is the rounding of (den = 0: inexact).

    BC(v) = d(v)⁻¹ / Σ_{v' ∈ N(v)} d(v')⁻¹ = L / (d(v) · Σ L / d(v')) with L the lcm of the
    neighbours' degrees: integers, so when they stay below 2⁵³ the float is the correctly
    rounded exact value (equal fractions give equal floats, whatever the vertex numbering,
    memory layout or BLAS). Otherwise (never on the paper's domains) the sum of 1/d(v') is taken
    in a fixed order, by decreasing degree, which depends on the neighbours' degrees alone.
    """
    d = degree[v]
    if d == 0:
        return 0.0, 0, 1  # an isolated vertex bridges nothing
    # The lcm and the sum are integers: the order of the neighbours does not matter.
    lcm = 1
    for s in range(d):
        k = degree[neighbours[v, s]]
        if lcm % k:
            step = lcm // _gcd(lcm, k)
            lcm = _times(step, k)
            if lcm < 0:
                break
    if lcm > 0:
        total = 0
        for s in range(d):
            total += lcm // degree[neighbours[v, s]]
            if total >= _EXACT:
                total = -1
                break
        den = _times(d, total) if total > 0 else -1
        if den > 0:
            g = _gcd(lcm, den)
            return (lcm // g) / (den // g), lcm // g, den // g
    size = 0
    for s in range(d):
        # Insertion by decreasing degree: a canonical order of the neighbour degrees.
        k = degree[neighbours[v, s]]
        i = size
        while i > 0 and scratch[i - 1] < k:
            scratch[i] = scratch[i - 1]
            i -= 1
        scratch[i] = k
        size += 1
    inverse_sum = 0.0
    for t in range(size):
        inverse_sum += 1.0 / scratch[t]
    return (1.0 / d) / inverse_sum, 0, 0


@njit(cache=True)
def refresh_bridging(neighbours, degree, touched, bc_degree, bc, bc_num, bc_den, redone):
    """Bring BC (eq. (10)) up to date after edges were added at ``touched`` (in place).

    A vertex's BC depends on its neighbours and their degrees only, so it is recomputed when its
    own degree changed or a neighbour's did; every vertex's value is exactly what a computation
    from scratch gives (:func:`_bridging` is a function of the graph alone).

    Args:
        neighbours, degree: adjacency lists of the undirected graph without self-loops.
        touched: int64 vertices whose lists may have grown (both ends of every new edge); all
            vertices, with ``bc_degree`` all −1, for a computation from scratch.
        bc_degree: (n,) int64, the degree each vertex had when its BC was last computed, updated.
        bc, bc_num, bc_den: (n,) BC and its exact fraction (``bc_den`` 0 when inexact), updated.
        redone: (n,) bool, set for every vertex whose BC was recomputed (the others are kept).
    """
    n = degree.shape[0]
    redo = np.zeros(n, dtype=np.bool_)
    for t in range(touched.shape[0]):
        x = touched[t]
        if degree[x] != bc_degree[x]:
            bc_degree[x] = degree[x]
            redo[x] = True
            for s in range(degree[x]):
                redo[neighbours[x, s]] = True
    scratch = np.empty(n, dtype=np.int64)
    for x in range(n):
        if redo[x]:
            bc[x], bc_num[x], bc_den[x] = _bridging(neighbours, degree, x, scratch)
            redone[x] = True


@njit(cache=True)
def _congestion(bc, num, den, twice_edges, hood_size):
    """CR^(k) = BC / CC^(k) (eq. (12)), CC^(k) = 2e / (n(n − 1)) (eq. (11)); inf when CC = 0 < BC.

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
def _peak_key(bc, cr, i):
    """(CR = inf, BC if CR = inf else CR): the lexicographic key of Algorithm 2's comparison."""
    if cr[i] == np.inf:
        return 1.0, bc[i]
    return 0.0, cr[i]


@njit(cache=True)
def congestion_filter(
    neighbours, degree, bc, bc_num, bc_den, twice_edges, hood_size, dirty, cc, cr, peaks
):  # fmt: skip
    """CC^(k), CR^(k) (eq. (11)–(12)) and C_f, the CR peaks (Algorithm 2), where they can change.

    A vertex with an edge is kept when its (CR = inf, BC if CR = inf else CR), compared
    lexicographically, is at least that of every neighbour (ties keep all of them). CC and CR
    are recomputed for the ``dirty`` vertices (whose BC or counts changed), the peak test for
    them and their neighbours (the only tests that read a changed value; a new edge changes the
    degree of both its ends, so they are dirty). All vertices dirty: from scratch.

    Args:
        neighbours, degree: adjacency lists of the undirected graph without self-loops.
        bc, bc_num, bc_den: as kept by :func:`refresh_bridging`.
        twice_edges, hood_size: (n,) int64 2e^(k) and n^(k) (:func:`recount_clustering`).
        dirty: (n,) bool, the vertices whose BC, 2e^(k) or n^(k) changed since the last call.
        cc, cr: (n,) float64, updated.
        peaks: (n,) bool, the filtered concepts, updated.
    """
    n = degree.shape[0]
    recheck = np.zeros(n, dtype=np.bool_)
    for i in range(n):
        if not dirty[i]:
            continue
        pairs = hood_size[i] * (hood_size[i] - 1)
        cc[i] = twice_edges[i] / pairs if pairs > 0 else 0.0
        cr[i] = _congestion(bc[i], bc_num[i], bc_den[i], twice_edges[i], hood_size[i])
        recheck[i] = True
        for s in range(degree[i]):
            recheck[neighbours[i, s]] = True
    for i in range(n):
        if not recheck[i]:
            continue
        if degree[i] == 0:
            peaks[i] = False  # an isolated concept has no neighbourhood to be a peak in
            continue
        primary, secondary = _peak_key(bc, cr, i)
        beaten = False
        for s in range(degree[i]):
            other_primary, other_secondary = _peak_key(bc, cr, neighbours[i, s])
            if other_primary > primary or (
                other_primary == primary and other_secondary > secondary
            ):
                beaten = True
                break
        peaks[i] = not beaten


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


@njit(cache=True)
def ddcf_episode(observations, graph, pairs, first):
    """One episode of DDCF's structural upkeep: G, D_G, CC^(k) counts, BC, CR and C_f.

    Adds the episode's transitions to G (``graph``, a :class:`GraphState`: directed
    ``adjacency``, ``seen``; the new edges go to ``pairs``), makes every newly seen observation
    a vertex (distance 0 to itself), inserts the new undirected edges edge by edge or, past
    ``rebuild_edges`` of them, by one search from every vertex, recounts CC^(k) where it can
    have changed, refreshes BC where a degree changed and recomputes CR and its peaks
    (``filtered``). Everything is updated in place.

    ``changed`` marks the vertices whose row (= column) of ``distances`` changed and bit y of
    ``pair_bits[x]`` every changed entry (x, y) (both cleared first).

    Returns:
        (m, updated): the number of new directed edges, written to ``pairs[:m]``, and whether
        anything changed (False when the episode brought neither an edge nor an observation
        and this is not the first call: then nothing was touched).
    """
    adjacency, seen, distances, undirected = (
        graph.adjacency, graph.seen, graph.distances, graph.undirected
    )  # fmt: skip
    neighbours, degree, within, changed = (
        graph.neighbours,
        graph.degree,
        graph.within,
        graph.changed,
    )
    affected, pair_bits, twice_edges, hood_size = (
        graph.affected, graph.pair_bits, graph.twice_edges, graph.hood_size
    )  # fmt: skip
    bc_degree, bc, bc_num, bc_den = graph.bc_degree, graph.bc, graph.bc_num, graph.bc_den
    cc, cr, filtered, k = graph.cc, graph.cr, graph.filtered, graph.k
    n = seen.shape[0]
    changed[:] = False
    affected[:] = False
    pair_bits[:] = _ZERO
    dirty = np.zeros(n, dtype=np.bool_)
    if first:
        dirty[:] = True
    appeared = False
    for t in range(observations.shape[0]):
        o = observations[t]
        if not seen[o]:
            distances[o, o] = 0.0
            changed[o] = True  # its diagonal became 0
            pair_bits[o, o // 64] |= _ONE << np.uint64(o % 64)
            appeared = True
    m = add_transitions(adjacency, seen, observations, pairs)
    if m == 0 and not appeared and not first:
        return m, False
    edges = pairs[:m]
    if m > graph.rebuild_edges:
        rebuild_undirected_edges(
            distances, undirected, neighbours, degree, within, edges, k, affected, changed,
            pair_bits,
        )  # fmt: skip
    elif m > 0:
        insert_undirected_edges(
            distances, undirected, neighbours, degree, within, edges, k, affected, changed,
            twice_edges, dirty, pair_bits,
        )  # fmt: skip
    vertices = np.flatnonzero(affected)
    recount_clustering(within, neighbours, degree, vertices, twice_edges, hood_size)
    dirty[vertices] = True
    refresh_bridging(neighbours, degree, edges.ravel(), bc_degree, bc, bc_num, bc_den, dirty)
    congestion_filter(
        neighbours, degree, bc, bc_num, bc_den, twice_edges, hood_size, dirty, cc, cr, filtered
    )
    return m, True
