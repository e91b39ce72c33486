"""The per-bag terms of DD (eq. (9)) kept per concept, and re-marked after a change of distances.

When G gains an edge, the distances from some instances j to some concepts c change, and with
them log(1 − Pr(j ∈ c)). A concept's log DD (eq. (8)) is the sum of one term per bag (eq. (9)), and
a bag's term for c changes only when the bag contains an instance whose probability for c changed
— on elevator_escape about one bag in six. So every concept keeps its terms ``terms[c, b]``
(:func:`landmark_rl.discovery.dd_search.evaluate` writes them as it adds them up), and a change of
distances only marks, per concept, the instances whose probability changed (``pending``). When
the concept's DD is next needed, the bags holding a marked instance are recomputed and all terms
added again in bag order: the numbers added, and their order, are those of a recomputation from
all bags (:func:`landmark_rl.discovery.dd_search._log_dd_from`), so the sums are bit-identical to it
and to ``dd_update="full"``. A concept the search never looks at again costs nothing.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from landmark_rl.discovery.dd_search import _log1m_probability
from landmark_rl.discovery.interaction_graph import _bit_index


@njit(cache=True)
def mark_changed_columns(distances, columns, pair_bits, table, sigma, p_max, lt, pending):
    """Take new distances for the given concept columns; mark the instances that changed.

    Args:
        distances: (O, O) float64 instance → concept distances.
        columns: int64 concept indices whose distances may have changed.
        pair_bits: (O, ⌈O/64⌉) uint64, bit j of ``pair_bits[c]`` set when the distance from
            instance j to concept c may have changed (the other instances are not looked at).
        table, sigma, p_max: as for :func:`landmark_rl.discovery.dd_search.refresh_columns`.
        lt: (O, O) float64 ``lt[c, j]`` = log(1 − Pr(j ∈ c)), updated in place.
        pending: (O, ⌈O/64⌉) uint64, bit j of row c set for every instance whose probability
            for c changed since c's terms were last brought up to date; updated.
    """
    for t in range(columns.shape[0]):
        c = columns[t]
        for w in range(pair_bits.shape[1]):
            marked = pair_bits[c, w]
            while marked:
                bit = marked & (~marked + np.uint64(1))  # the lowest marked instance
                marked ^= bit
                j = w * 64 + _bit_index(bit)
                value = _log1m_probability(distances[j, c], table, sigma, p_max)
                if value != lt[c, j]:
                    lt[c, j] = value
                    pending[c, w] |= bit
