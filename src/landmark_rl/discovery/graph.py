"""The interaction graph G (Definition 2), hop distances and the local graph metrics of §3.4.

Everything here works on dense boolean adjacency matrices over observation indices: the paper's
domains have at most a few hundred observations, and dense matrix products make the metrics a
handful of vectorised operations. Structural metrics (degree, BC, CC^(k), CR) are taken on the
undirected graph without self-loops (docs/semantics.md#ddcf): a wall bump o → o says nothing about
how o connects the rest of the graph.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components, shortest_path

from landmark_rl.discovery.interaction_graph import (
    add_transitions,
    adjacency_lists,
    refresh_bridging,
)
from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import observation_adjacency


def hop_distances(adjacency: np.ndarray, *, directed: bool) -> np.ndarray:
    """All-pairs shortest-path hop counts of a boolean adjacency matrix (``inf`` if unreachable).

    Args:
        adjacency: (n, n) bool, ``adjacency[u, v]`` when there is an edge u → v.
        directed: follow edges only forwards; ``False`` treats every edge as two-way.

    Returns:
        (n, n) float64 distances, 0 on the diagonal.
    """
    adjacency = np.asarray(adjacency, dtype=bool)
    if adjacency.shape[0] == 0:
        return np.zeros((0, 0))
    return shortest_path(csr_matrix(adjacency), unweighted=True, directed=directed)


def observation_transition_graph(model) -> np.ndarray:
    """The model's observation transition graph, computed afresh with sparse products.

    Equal to ``model.observation_graph`` (o → o2 when a non-terminal state emitting o reaches,
    under some action a, a state s2 with O(o2 | a, s2) > 0), but neither read from nor stored in
    the model's cache, so that MDD pays for its precomputation in every run; sparse products over
    the model's stored rows (:func:`landmark_rl.model.observation_adjacency`), so nothing of size
    S × S is formed.

    Args:
        model: a :class:`~landmark_rl.model.FinitePOMDP`.

    Returns:
        (O, O) bool adjacency.
    """
    return observation_adjacency(model).toarray()


def undirected_simple(adjacency: np.ndarray) -> np.ndarray:
    """The undirected graph without self-loops of a directed adjacency matrix."""
    adjacency = np.asarray(adjacency, dtype=bool)
    undirected = adjacency | adjacency.T
    np.fill_diagonal(undirected, False)
    return undirected


def bridging_fractions(undirected: np.ndarray) -> tuple[np.ndarray, ...]:
    """(BC, its exact numerator, denominator, neighbours, degree) of every vertex, from scratch.

    The denominator is 0 where the integers would not stay below 2⁵³ and BC was summed in
    floats instead (see :func:`landmark_rl.discovery.interaction_graph.refresh_bridging`).
    ``neighbours`` and ``degree`` are the adjacency lists it was computed on
    (``interaction_graph.adjacency_lists``).
    """
    undirected = np.ascontiguousarray(undirected, dtype=bool)
    n = undirected.shape[0]
    neighbours, degree = adjacency_lists(undirected)
    bc_degree = np.full(n, -1, dtype=np.int64)
    bc = np.zeros(n)
    num = np.zeros(n, dtype=np.int64)
    den = np.ones(n, dtype=np.int64)
    everyone = np.arange(n, dtype=np.int64)
    redone = np.zeros(n, dtype=bool)
    refresh_bridging(neighbours, degree, everyone, bc_degree, bc, num, den, redone)
    return bc, num, den, neighbours, degree


def k_clustering_counts(
    undirected: np.ndarray, k: int, distances: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(2e^(k), n^(k)) of every vertex, the integer counts of eq. (11) (see below), int64."""
    if isinstance(k, bool) or int(k) != k or k < 1:
        raise LandmarkRLError(f"k must be a positive integer, got {k!r}")
    undirected = np.asarray(undirected, dtype=bool)
    if distances is None:
        distances = hop_distances(undirected, directed=False)
    within = distances <= k
    np.fill_diagonal(within, False)
    # ((W A) ∘ W) summed over a row counts each edge among the neighbourhood twice: that is 2e.
    # Sparse integer products: exact counts, single-threaded (a dense BLAS product of these
    # sparse 0/1 matrices costs more CPU, most of it in idle BLAS threads).
    w = csr_matrix(within, dtype=np.int64)
    twice_edges = np.asarray(
        (w @ csr_matrix(undirected, dtype=np.int64)).multiply(w).sum(axis=1), dtype=np.int64
    ).reshape(-1)
    return twice_edges, np.count_nonzero(within, axis=1).astype(np.int64)


def k_clustering_coefficient(
    undirected: np.ndarray, k: int, distances: np.ndarray | None = None
) -> np.ndarray:
    """k-clustering coefficient CC^(k)(v) of every vertex (eq. (11), Jiang & Claramunt 2004).

    The k-neighbourhood of v is every vertex u ≠ v within k hops of v; n^(k) is its size and
    e^(k) the number of edges among its vertices (edges to v itself do not count, so CC^(1) is
    the classic Watts–Strogatz coefficient). CC^(k) = 2 e^(k) / (n^(k) (n^(k) − 1)), and 0 when
    n^(k) < 2 (too few neighbours to be clustered at all).

    Args:
        undirected: (n, n) bool undirected adjacency without self-loops.
        k: neighbourhood depth, ≥ 1.
        distances: undirected hop distances of ``undirected`` if already known.
    """
    twice_edges, hood_size = k_clustering_counts(undirected, k, distances)
    pairs = hood_size * (hood_size - 1.0)
    return np.divide(twice_edges, pairs, out=np.zeros(len(pairs)), where=pairs > 0)


def local_peaks(
    values: np.ndarray,
    adjacency: np.ndarray,
    candidates: np.ndarray,
    secondary: np.ndarray | None = None,
) -> np.ndarray:
    """Candidates whose value is at least that of every neighbouring candidate.

    Neighbours that are not candidates are ignored (they are outside the set being searched), so
    a candidate with no candidate neighbour is a peak. Ties count as peaks (``≥``), so a plateau
    yields all its members. With ``secondary``, values are compared lexicographically as
    ``(values, secondary)``: equal primary values are told apart by the secondary one.

    Args:
        values: (n,) primary values (may contain ``±inf``; NaN only at non-candidates).
        adjacency: (n, n) bool, symmetric, no self-loops.
        candidates: (n,) bool, the set being searched.
        secondary: optional (n,) tie-break values.

    Returns:
        (n,) bool mask of the peaks (a subset of ``candidates``).
    """
    values = np.asarray(values, dtype=np.float64)
    candidates = np.asarray(candidates, dtype=bool)
    neighbour = np.asarray(adjacency, dtype=bool) & candidates[None, :] & candidates[:, None]
    other = values[None, :]
    mine = values[:, None]
    with np.errstate(invalid="ignore"):
        beaten = other > mine
        if secondary is not None:
            sec = np.asarray(secondary, dtype=np.float64)
            beaten |= (other == mine) & (sec[None, :] > sec[:, None])
    return candidates & ~(neighbour & beaten).any(axis=1)


class InteractionGraph:
    """The agent's interaction graph G over observations, grown from its own transitions.

    An edge o → o' exists when the agent has experienced a transition from o to o' (Definition 2;
    every edge has weight 1, so shortest paths are hop counts). :meth:`add_trajectory_edges`
    reports the edges an episode adds, so that distances can be brought up to date edge by edge.

    Args:
        n_observations: size of the observation space.
    """

    def __init__(self, n_observations: int) -> None:
        self.n_observations = int(n_observations)
        self.adjacency = np.zeros((self.n_observations, self.n_observations), dtype=bool)
        self.seen = np.zeros(self.n_observations, dtype=bool)
        self.version = 0  # bumped whenever an edge is added

    def add_trajectory(self, observations: np.ndarray) -> bool:
        """Add the transitions o_t → o_{t+1} of one episode; True when some edge is new."""
        return len(self.add_trajectory_edges(observations)) > 0

    def add_trajectory_edges(self, observations: np.ndarray) -> np.ndarray:
        """Add the transitions of one episode and return the new edges.

        Returns:
            (m, 2) int64 array of the edges (o, o') that were not in G before, in order of first
            occurrence in the episode (empty when nothing is new).
        """
        observations = np.ascontiguousarray(observations, dtype=np.int64)
        if observations.ndim != 1:
            raise LandmarkRLError(f"observations: expected a 1-D array, got {observations.shape}")
        if len(observations) and not (
            0 <= observations.min() and observations.max() < self.n_observations
        ):
            raise LandmarkRLError(
                f"observations: indices must lie in 0..{self.n_observations - 1}, "
                f"got {observations.min()}..{observations.max()}"
            )
        pairs = np.empty((max(len(observations) - 1, 0), 2), dtype=np.int64)
        count = add_transitions(self.adjacency, self.seen, observations, pairs)
        if count:
            self.version += 1
        return pairs[:count]

    def undirected(self) -> np.ndarray:
        """(O, O) bool: G as an undirected graph without self-loops."""
        return undirected_simple(self.adjacency)


def insert_edge_distances(
    distances: np.ndarray, u: int, v: int, *, directed: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Bring all-pairs hop distances up to date, in place, after inserting the edge u → v.

    A shortest path that uses the new edge uses it once: d'(a, b) = min(d(a, b), d(a, u) + 1 +
    d(v, b)), and for an undirected edge also through v → u. Only rows a with d(a, u) + 1 <
    d(a, v) can improve through u → v (otherwise d(a, u) + 1 + d(v, b) ≥ d(a, v) + d(v, b) ≥
    d(a, b)), so the work is O(n) per changed row instead of a breadth-first search from every
    vertex. Exact for unweighted graphs.

    Args:
        distances: (n, n) float64 hop distances (``inf`` when unreachable, 0 on the diagonal of
            every vertex in the graph); updated in place.
        u, v: the endpoints (u ≠ v).
        directed: whether the distances follow edge directions.

    Returns:
        (rows, columns): sorted indices of the rows and of the columns in which some distance
        changed (equal for undirected distances).
    """
    changed_rows, changed_columns = [], []
    ends = ((u, v),) if directed else ((u, v), (v, u))
    for a, b in ends:
        # The rows improving through u → v and through v → u are disjoint, and what the second
        # pass reads of the first pass's result (row u) only gained paths of no use to it, so
        # two passes give the simultaneous update of every pair.
        rows = np.flatnonzero(distances[:, a] + 1.0 < distances[:, b])
        if not rows.size:
            continue
        block = distances[rows]
        through = distances[rows, a, None] + 1.0 + distances[None, b, :]
        shorter = through < block
        block[shorter] = through[shorter]
        distances[rows] = block
        changed_rows.append(rows[shorter.any(axis=1)])
        changed_columns.append(np.flatnonzero(shorter.any(axis=0)))
    if not changed_rows:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty
    return np.unique(np.concatenate(changed_rows)), np.unique(np.concatenate(changed_columns))


def contracted_adjacency(undirected: np.ndarray, members: np.ndarray) -> np.ndarray:
    """Adjacency among ``members`` after contracting every path through non-members.

    Two members are neighbours when they are adjacent, or joined by a path whose inner vertices
    are all non-members (the graph minor on the members). This is the neighbourhood of a sparse
    search set such as C_f, whose members are rarely adjacent to one another.

    Args:
        undirected: (n, n) bool symmetric adjacency without self-loops.
        members: (n,) bool.

    Returns:
        (n, n) bool symmetric adjacency, nonzero only between members.
    """
    undirected = np.asarray(undirected, dtype=bool)
    members = np.asarray(members, dtype=bool)
    outside = np.flatnonzero(~members)
    result = undirected & members[:, None] & members[None, :]
    if outside.size:
        n_comp, labels = connected_components(
            csr_matrix(undirected[np.ix_(outside, outside)]), directed=False
        )
        touches = np.zeros((len(members), n_comp), dtype=np.float64)
        rows, cols = np.nonzero(undirected[:, outside])
        touches[rows, labels[cols]] = 1.0
        touches[~members] = 0.0
        result |= (touches @ touches.T) > 0
    np.fill_diagonal(result, False)
    return result
