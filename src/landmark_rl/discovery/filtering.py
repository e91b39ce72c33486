"""Concept filtering by congestion ratio (Algorithm 2, FILTER_CONCEPTS)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from landmark_rl.discovery.graph import (
    bridging_coefficient,
    hop_distances,
    k_clustering_coefficient,
)
from landmark_rl.discovery.upkeep import congestion_peaks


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
    clustering: np.ndarray | None = None,
) -> FilterResult:
    """C_f: the concepts whose congestion ratio is a peak among their immediate neighbours.

    BC (eq. 10), CC^(k) (eq. 11) and CR^(k) = BC / CC^(k) (eq. 12) are computed on the undirected
    interaction graph without self-loops. A concept is kept when its CR is at least that of every
    neighbour (ties keep all tied concepts). Edge cases:

    * CC^(k) = 0 with BC > 0 gives CR = ``inf``; such a concept beats every finite CR, and among
      neighbours that are both ``inf`` the larger BC wins (ties again keep both).
    * An isolated concept (no edge to another observation, e.g. seen only in a one-observation
      episode) has no neighbourhood to be a peak in: it is never kept.

    Args:
        concepts: (O,) bool, the concept set C (observations seen so far).
        undirected: (O, O) bool undirected adjacency of G without self-loops.
        k: the depth of the k-clustering coefficient.
        undirected_distances: undirected hop distances of ``undirected``, if already computed.
        clustering: (O,) CC^(k) of every observation, if already computed (kept up to date
            incrementally by DDCF); otherwise computed here.
    """
    concepts = np.asarray(concepts, dtype=bool)
    n = len(concepts)
    index = np.flatnonzero(concepts)
    # Only the concepts are in G; working on that subgraph keeps the dense products small.
    # Two takes: the same C-ordered matrix as np.ix_ indexing at a fraction of its cost (the
    # layout matters: it selects the BLAS kernel, hence the summation order, of BC's product).
    sub = np.ascontiguousarray(np.asarray(undirected, dtype=bool)[index][:, index])
    sub_dist = None
    if clustering is None:
        if undirected_distances is None:
            sub_dist = hop_distances(sub, directed=False)
        else:
            sub_dist = np.asarray(undirected_distances)[np.ix_(index, index)]
    bc_sub = bridging_coefficient(sub)
    if clustering is None:
        cc_sub = k_clustering_coefficient(sub, k, sub_dist)
    else:
        cc_sub = np.asarray(clustering, dtype=np.float64)[index]
    # CR (eq. 12) and its peaks compiled (congestion_ratio and local_peaks as loops, identical).
    # BC stays the numpy product above: its floating-point sums decide CR ties, and BLAS's
    # summation order cannot be reproduced in a loop (docs/decisions.md, "Discovery").
    cr_sub, peaks_sub = congestion_peaks(
        bc_sub, np.ascontiguousarray(cc_sub, dtype=np.float64), sub
    )
    filtered = np.zeros(n, dtype=bool)
    filtered[index[peaks_sub]] = True
    bc, cc, cr = np.zeros(n), np.zeros(n), np.zeros(n)
    bc[index], cc[index], cr[index] = bc_sub, cc_sub, cr_sub
    return FilterResult(filtered, bc, cc, cr)
