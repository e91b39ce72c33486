"""CR^(k) = BC / CC^(k) (eq. (11)–(12)) on both paths of interaction_graph._congestion.

The float path (BC not an exact fraction, or integers beyond 2**53) is only reached on graphs far
larger than the test domains, so it is called directly here.
"""

from __future__ import annotations

import math

import pytest

from landmark_rl.discovery import interaction_graph


@pytest.mark.parametrize(
    "bc_num, bc_den, twice_edges, hood_size",
    [(3, 1, 4, 3), (7, 2, 6, 4), (5, 3, 2, 5)],
)
def test_exact_and_float_paths_give_bc_over_cc(bc_num, bc_den, twice_edges, hood_size):
    bc = bc_num / bc_den
    cc = twice_edges / (hood_size * (hood_size - 1))  # eq. (11)
    expected = bc / cc  # eq. (12)
    exact = interaction_graph._congestion(bc, bc_num, bc_den, twice_edges, hood_size)
    inexact = interaction_graph._congestion(bc, 0, 0, twice_edges, hood_size)  # den = 0: float path
    assert exact == pytest.approx(expected, rel=1e-15)
    assert inexact == pytest.approx(expected, rel=1e-15)


def test_no_clustering_gives_inf_or_zero():
    assert interaction_graph._congestion(2.0, 2, 1, 0, 3) == math.inf
    assert interaction_graph._congestion(0.0, 0, 1, 0, 3) == 0.0
    assert interaction_graph._congestion(1.0, 1, 1, 2, 1) == math.inf  # a single vertex: no pairs
