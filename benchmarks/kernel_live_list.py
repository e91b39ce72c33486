"""Today's (before issue 11) kernel for ``make bench``: the live list with the old cutoff 1e-8.

``landmark_rl.agents.kernels.live_list_kernel`` is the kernel that was the only one before issue
11 (unchanged: a compact list of live traces, each decayed by multiplication every step and
swap-removed below ``trace_cutoff``); ``benchmarks/kernel.py`` times it with ``trace_cutoff =
1e-8``, the old default, beside the new exact default in the same run.
"""

from __future__ import annotations

import numpy as np

from landmark_rl.agents.kernels import live_list_kernel


def run_live_list(rng, arrays, q, landmark_mask, epsilons, rule, params):
    """``live_list_kernel`` called as ``landmark_rl.agents.kernels.run_with_params`` calls the
    package's kernel (no recording); returns (steps, returns, success)."""
    empty = np.empty(0, dtype=np.int64)
    steps, returns, success, _ = live_list_kernel(
        rng,
        arrays.trans_ptr,
        arrays.trans_next,
        arrays.trans_cum,
        arrays.trans_reward,
        arrays.obs_ptr,
        arrays.obs_id,
        arrays.obs_cum,
        arrays.reward_sao,
        arrays.start_states,
        arrays.start_cum,
        arrays.init_obs_ptr,
        arrays.init_obs_id,
        arrays.init_obs_cum,
        arrays.terminal,
        arrays.goal,
        arrays.n_actions,
        np.ascontiguousarray(landmark_mask, dtype=np.bool_),
        q.reshape(-1),
        np.ascontiguousarray(epsilons, dtype=np.float64),
        int(rule),
        float(params.alpha),
        float(params.gamma),
        float(params.lam),
        int(params.max_steps),
        float(params.trace_cutoff),
        empty,
        empty,
    )
    return steps, returns, success
