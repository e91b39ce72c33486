"""Concept filtering by congestion ratio (Algorithm 2, FILTER_CONCEPTS)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from landmark_rl.discovery.graph import bridging_fractions, k_clustering_counts
from landmark_rl.discovery.interaction_graph import congestion_filter


class FilterResult(NamedTuple):
    """The outcome of FILTER_CONCEPTS over the whole observation space.

    Attributes:
        filtered: (O,) bool, the filtered concept set C_f.
        bc, cc, cr: (O,) float64 BC, CC^(k) and CR^(k) (0 for observations outside the graph).
    """

    filtered: np.ndarray
    bc: np.ndarray
    cc: np.ndarray
    cr: np.ndarray


def filter_concepts(
    concepts: np.ndarray,
    undirected: np.ndarray,
    k: int,
    undirected_distances: np.ndarray | None = None,
) -> FilterResult:
    """C_f: the concepts whose congestion ratio is a peak among their immediate neighbours.

    BC (eq. (10)), CC^(k) (eq. (11)) and CR^(k) = BC / CC^(k) (eq. (12)) are computed on the
    undirected interaction graph without self-loops, restricted to the concepts. A concept is kept
    when its CR is at least that of every neighbour (ties keep all tied concepts). Edge cases:

    * CC^(k) = 0 with BC > 0 gives CR = ``inf``; such a concept beats every finite CR, and among
      neighbours that are both ``inf`` the larger BC wins (ties again keep both).
    * An isolated concept (no edge to another observation, e.g. seen only in a one-observation
      episode) has no neighbourhood to be a peak in: it is never kept.

    BC and CR are the correctly rounded values of exact fractions of integers (see
    :mod:`landmark_rl.discovery.interaction_graph`), so C_f depends on the graph alone: not on
    the BLAS build, summation order, memory layout or vertex numbering. DDCF keeps the same
    quantities up to date incrementally and gets bit-identical results.

    Args:
        concepts: (O,) bool, the concept set C (observations seen so far).
        undirected: (O, O) bool undirected adjacency of G without self-loops.
        k: the depth of the k-clustering coefficient.
        undirected_distances: undirected hop distances of ``undirected``, if already computed.
    """
    concepts = np.asarray(concepts, dtype=bool)
    n = len(concepts)
    index = np.flatnonzero(concepts)
    sub = np.asarray(undirected, dtype=bool)[np.ix_(index, index)]
    sub_dist = None
    if undirected_distances is not None:
        sub_dist = np.asarray(undirected_distances)[np.ix_(index, index)]
    twice_edges, hood_size = k_clustering_counts(sub, k, sub_dist)
    bc_sub, num, den, neighbours, degree = bridging_fractions(sub)
    cc_sub, cr_sub = np.empty(len(index)), np.empty(len(index))
    everyone = np.ones(len(index), dtype=bool)
    peaks_sub = np.zeros(len(index), dtype=bool)
    congestion_filter(
        neighbours, degree, bc_sub, num, den, twice_edges, hood_size, everyone, cc_sub, cr_sub,
        peaks_sub,
    )  # fmt: skip
    filtered = np.zeros(n, dtype=bool)
    filtered[index[peaks_sub]] = True
    bc, cc, cr = np.zeros(n), np.zeros(n), np.zeros(n)
    bc[index], cc[index], cr[index] = bc_sub, cc_sub, cr_sub
    return FilterResult(filtered, bc, cc, cr)
