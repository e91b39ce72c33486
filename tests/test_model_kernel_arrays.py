"""FinitePOMDP.kernel_arrays and the sampling protocol, checked against the dense model.

The kernel-vs-reference tests share these arrays and the protocol, so a mistake in either would
pass them unnoticed; here both are derived independently from the dense arrays.
"""

from __future__ import annotations

import numpy as np
import pytest

from landmark_rl.agents.kernels import sample_row as compiled_sample_row
from landmark_rl.model import FinitePOMDP
from landmark_rl.model import sample_row as python_sample_row


def sparse_random_pomdp(seed: int, S: int = 7, A: int = 3, O: int = 5) -> FinitePOMDP:
    """Random sparse rows (some with one entry), rewards depending on s, a, s2 only."""
    rs = np.random.default_rng(seed)
    T = rs.random((A, S, S)) * (rs.random((A, S, S)) < 0.4)
    T[:, :, S - 1] += 0.01
    T[:, S - 1, :] = 0.0
    T[:, S - 1, S - 1] = 1.0
    T /= T.sum(axis=2, keepdims=True)
    Ob = rs.random((A, S, O)) * (rs.random((A, S, O)) < 0.5)
    Ob[:, :, 0] += 0.02
    Ob /= Ob.sum(axis=2, keepdims=True)
    R = rs.normal(size=(A, S, S))
    start = rs.random(S) * (rs.random(S) < 0.7) + np.eye(S)[0]
    start[S - 1] = 0.0
    terminal = np.eye(S, dtype=bool)[S - 1]
    return FinitePOMDP(T, Ob, R, start / start.sum(), terminal)


def decode(ptr, ids, cum, n_rows, n_cols):
    """Dense rows back from a CSR of cumulative probabilities."""
    dense = np.zeros((n_rows, n_cols))
    for r in range(n_rows):
        lo, hi = ptr[r], ptr[r + 1]
        dense[r, ids[lo:hi]] = np.diff(np.concatenate(([0.0], cum[lo:hi])))
    return dense


def check_rows(ptr, cum, n_rows):
    for r in range(n_rows):
        lo, hi = ptr[r], ptr[r + 1]
        assert hi > lo, f"row {r} is empty"
        assert cum[hi - 1] == 1.0, f"row {r} ends at {cum[hi - 1]!r}, not exactly 1.0"
        assert (np.diff(cum[lo:hi]) > 0).all(), f"row {r} is not strictly increasing"


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_kernel_arrays_decode_to_the_dense_model(seed):
    model = sparse_random_pomdp(seed)
    k = model.kernel_arrays
    S, A, O = model.n_states, model.n_actions, model.n_observations
    # Row s * A + a holds T(· | s, a) and O(· | a, s2 = s).
    T_rows = np.transpose(model.transitions, (1, 0, 2)).reshape(S * A, S)
    O_rows = np.transpose(model.observations, (1, 0, 2)).reshape(S * A, O)
    check_rows(k.trans_ptr, k.trans_cum, S * A)
    check_rows(k.obs_ptr, k.obs_cum, S * A)
    np.testing.assert_allclose(decode(k.trans_ptr, k.trans_next, k.trans_cum, S * A, S), T_rows,
                               atol=1e-12)  # fmt: skip
    np.testing.assert_allclose(decode(k.obs_ptr, k.obs_id, k.obs_cum, S * A, O), O_rows,
                               atol=1e-12)  # fmt: skip
    # Only positive entries are listed.
    assert len(k.trans_next) == np.count_nonzero(T_rows)
    assert len(k.obs_id) == np.count_nonzero(O_rows)
    start_ptr = np.array([0, len(k.start_states)])
    check_rows(start_ptr, k.start_cum, 1)
    np.testing.assert_allclose(decode(start_ptr, k.start_states, k.start_cum, 1, S)[0],
                               model.start, atol=1e-12)  # fmt: skip
    check_rows(k.init_obs_ptr, k.init_obs_cum, S)
    np.testing.assert_allclose(decode(k.init_obs_ptr, k.init_obs_id, k.init_obs_cum, S, O),
                               model.observations[0], atol=1e-12)  # fmt: skip
    # R(s, a, s2) of each listed transition.
    rows = np.repeat(np.arange(S * A), np.diff(k.trans_ptr))
    expected = model.rewards[rows % A, rows // A, k.trans_next]
    np.testing.assert_array_equal(k.trans_reward, expected)
    np.testing.assert_array_equal(k.terminal, model.terminal)
    np.testing.assert_array_equal(k.goal, model.goal)


@pytest.mark.parametrize("sampler", [python_sample_row, compiled_sample_row])
def test_sample_row_takes_the_first_entry_whose_cumulative_exceeds_u(sampler):
    # The protocol, derived independently: one u per multi-entry row, searchsorted(side="right").
    k = sparse_random_pomdp(5).kernel_arrays
    ptr, cum = k.trans_ptr, k.trans_cum
    rng = np.random.default_rng(123)
    shadow = np.random.default_rng()
    n_rows = len(ptr) - 1
    multi = 0
    for draw in range(3000):
        row = draw % n_rows
        lo, hi = int(ptr[row]), int(ptr[row + 1])
        shadow.bit_generator.state = rng.bit_generator.state
        got = sampler(rng, ptr, cum, row)
        if hi - lo == 1:
            expected = lo  # a single entry is taken without drawing
            assert rng.bit_generator.state == shadow.bit_generator.state
        else:
            multi += 1
            u = shadow.random()
            expected = lo + int(np.searchsorted(cum[lo:hi], u, side="right"))
            assert rng.bit_generator.state == shadow.bit_generator.state  # exactly one draw
        assert got == expected, (row, got, expected)
    assert multi > 1000
