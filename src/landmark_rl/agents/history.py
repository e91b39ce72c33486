"""Sarsa(λ) over a window of the last k observations (and actions): the compiled kernel.

The table key of ``sarsa_window`` is the history window h_t = (o_{t-k+1}, a_{t-k+1}, …,
a_{t-1}, o_t) (actions only with ``window_actions``; before the episode's start the window is
padded with a symbol no observation or action uses). The Q table grows only with the windows
seen: a window gets a row, in the order first seen, through an open-addressing hash map of its
code (a mixed-radix integer) to the row index, grown between episodes; past
``window_cap`` rows the kernel stops and :func:`run_window_episodes` refuses with one line.

The learning rule, the random stream and every floating-point operation are those of
:func:`landmark_rl.agents.kernels.window_kernel` (Sarsa(λ)'s default kernel) with the
observation's row replaced by the window's row, so with k = 1 the run is bit-identical to
``sarsa_lambda`` (rows permuted to first-seen order) and, for any k, to the plain-Python
reference :func:`landmark_rl.agents.reference.reference_window_run`.

## Description
The agent sees the POMDP's observations and keys its Q table on the last k of them (and the
actions between): a fixed-memory agent, between Sarsa(λ) (k = 1) and the fully observable one.

## Observation space (of the learner)
``Discrete(rows seen)``: window codes (O+1)^k (A+1)^(k-1) at most, only those seen get a row.

## Action space
The model's ``Discrete(A)``.

## Rewards, starting state, episode end
The model's: R(s, a, s'[, o']); s_0 from the start distribution; a terminal state or
``max_steps`` actions (truncation, bootstrapped).

## Arguments
``LearningParams``: ``window`` (k), ``window_actions``, ``window_cap``, and α, γ, λ, ε as for
Sarsa(λ).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

from landmark_rl.agents.step import (
    advance,
    batch_outputs,
    catch_up,
    explore_action,
    explores,
    greedy_action,
    select_action,
    sim_arrays,
    start_episode,
    trace_decay,
    trace_table,
    track_big,
    window_arrays,
)
from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import KernelArrays

if TYPE_CHECKING:
    from landmark_rl.agents.params import LearningParams

#: Rows the table starts with (it doubles when full).
INITIAL_ROWS = 256
#: 2^64 / golden ratio as a wrapping int64 (Fibonacci hashing: the top bits of code · this).
_HASH_MULTIPLIER = np.int64(11400714819323198485 - 2**64)


def window_code_radix(n_observations: int, n_actions: int, window: int, with_actions: bool) -> int:
    """The number of distinct window codes, (O+1)^k · (A+1)^(k-1) (or (O+1)^k)."""
    n = (n_observations + 1) ** window
    if with_actions:
        n *= (n_actions + 1) ** (window - 1)
    return n


@njit(cache=True, inline="always")
def window_code(hist_o, hist_a, window, with_actions, obs_base, act_base):  # pragma: no cover
    """The mixed-radix code of the window o_{t-k+1}, a_{t-k+1}, …, a_{t-1}, o_t."""
    c = 0
    for i in range(window):
        c = c * obs_base + hist_o[i]
        if with_actions and i < window - 1:
            c = c * act_base + hist_a[i]
    return c


@njit(cache=True, inline="always")
def find_slot(code, slots, keys, bits):  # pragma: no cover - compiled
    """(row of ``code`` or -1, its slot in the hash map): linear probing."""
    mask = slots.shape[0] - 1
    i = ((code * _HASH_MULTIPLIER) >> (64 - bits)) & mask
    while True:
        r = slots[i]
        if r < 0:
            return -1, i
        if keys[r] == code:
            return r, i
        i = (i + 1) & mask


@njit(cache=True, inline="always")
def window_row(code, slots, keys, bits, n_rows, max_rows):  # pragma: no cover - compiled
    """(row of the window ``code``, rows in use): a new window gets the next row; row -1 when
    ``max_rows`` rows (or the table's capacity) are in use already."""
    h, i = find_slot(code, slots, keys, bits)
    if h >= 0:
        return h, n_rows
    if n_rows == max_rows or n_rows == keys.shape[0]:
        return -1, n_rows
    keys[n_rows] = code
    slots[i] = n_rows
    return n_rows, n_rows + 1


@njit(cache=True, inline="always")
def start_window(hist_o, hist_a, window, o, obs_base, act_base):  # pragma: no cover - compiled
    """The window at an episode's start: padding, then o_0."""
    hist_o[:] = obs_base - 1
    hist_a[:] = act_base - 1
    hist_o[window - 1] = o


@njit(cache=True, inline="always")
def move_window(hist_o, hist_a, window, a, o2):  # pragma: no cover - compiled
    """The window after action a and observation o'."""
    for i in range(window - 1):
        hist_o[i] = hist_o[i + 1]
        hist_a[i] = hist_a[i + 1]
    hist_o[window - 1] = o2
    if window > 1:
        hist_a[window - 2] = a


@njit(cache=True)
def rehash(keys, n_rows, cap):  # pragma: no cover - compiled
    """A hash map of twice ``cap`` slots holding rows 0..n_rows-1."""
    bits = 1
    while (1 << bits) < 2 * cap:
        bits += 1
    slots = np.full(1 << bits, -1, dtype=np.int64)
    for r in range(n_rows):
        _, i = find_slot(keys[r], slots, keys, bits)
        slots[i] = r
    return slots, bits


@njit(cache=True)
def history_window_kernel(  # pragma: no cover - compiled
    rng,
    env,
    q,
    keys,
    n_rows,
    epsilons,
    alpha,
    gamma,
    lam,
    max_steps,
    trace_cutoff,
    window,
    with_actions,
    max_rows,
):
    """Sarsa(λ) keyed by the history window: :func:`~landmark_rl.agents.kernels.window_kernel`
    (rule 0) with row ``h`` of the window instead of row ``o``.

    Args: ``q`` flat (capacity · A,), ``keys`` (capacity,) the code of each row, ``n_rows``
    rows in use; the rest as the window kernel. Returns ``(steps, returns, success, n_rows,
    status, episodes_run)``. ``status`` 1: ``max_rows`` windows were exceeded (the results are
    not to be used); 2: before episode ``episodes_run`` the table had less room than one episode
    can fill (``max_steps + 1`` rows): the caller grows it and runs the remaining episodes, which
    continue the same stream bit for bit (no state but Q, the table and the generator outlives
    an episode). The table never grows inside the loop, so its arrays stay fixed there.
    """
    steps, returns, success, start_ptr = batch_outputs(env, epsilons.shape[0])
    sim = sim_arrays(env)
    n_actions = env.n_actions
    obs_base = env.n_observations + 1
    act_base = n_actions + 1
    _, decay = trace_decay(0, gamma, lam)
    table, table_settle, n_table, check_from = trace_table(decay, max_steps, trace_cutoff)
    cap = keys.shape[0]
    n_pairs = cap * n_actions
    K, mask_r, ring, slot_of, slot_pair, slot_e, slot_q = window_arrays(n_pairs, n_table)
    slots, bits = rehash(keys, n_rows, cap)
    n_slots = 0
    visit = np.full(n_pairs, -1, dtype=np.int64)
    done = np.zeros(n_pairs, dtype=np.int64)
    live = np.empty(n_pairs, dtype=np.int64)
    n_live = 0
    vals = np.empty(n_actions, dtype=np.float64)
    steps_of = np.zeros(max_steps + 1, dtype=np.float64)
    hist_o = np.empty(window, dtype=np.int64)
    hist_a = np.empty(window, dtype=np.int64)
    t = 0
    room = max_steps + 1
    for episode in range(epsilons.shape[0]):
        if cap < n_rows + room and cap < max_rows:
            return steps, returns, success, n_rows, 2, episode
        epsilon = epsilons[episode]
        big = 0.0
        s, o = start_episode(rng, env, start_ptr)
        start_window(hist_o, hist_a, window, o, obs_base, act_base)
        code = window_code(hist_o, hist_a, window, with_actions, obs_base, act_base)
        h, n_rows = window_row(code, slots, keys, bits, n_rows, max_rows)
        if h < 0:
            return steps, returns, success, n_rows, 1, episode
        a = select_action(rng, q, h, n_actions, epsilon)  # no traces yet: q is current
        t = 0
        total = 0.0
        while True:
            s2, o2, r, is_done = advance(rng, sim, s, a)
            total += r
            t += 1
            pair = h * n_actions + a
            h2 = 0
            if not is_done:
                # The window moves on by (a, o'); its row is looked up or added.
                move_window(hist_o, hist_a, window, a, o2)
                code = window_code(hist_o, hist_a, window, with_actions, obs_base, act_base)
                h2, n_rows = window_row(code, slots, keys, bits, n_rows, max_rows)
                if h2 < 0:
                    return steps, returns, success, n_rows, 1, episode
            # Q(pair) as of step t - 1.
            j = slot_of[pair]
            if j >= 0:
                q_pair = slot_q[j]
            else:
                catch_up(
                    pair, t - 1, visit, done, q, steps_of, table, table_settle, n_table,
                    check_from, big,
                )  # fmt: skip
                q_pair = q[pair]
            a2 = 0
            row = h2 * n_actions
            if is_done:
                delta = r - q_pair
            else:
                explore = explores(rng, epsilon)
                if explore:
                    a2 = explore_action(rng, n_actions)
                for b in range(a2 if explore else 0, a2 + 1 if explore else n_actions):
                    p2 = row + b
                    j = slot_of[p2]
                    if j >= 0:
                        vals[b] = slot_q[j]
                    else:
                        catch_up(
                            p2, t - 1, visit, done, q, steps_of, table, table_settle, n_table,
                            check_from, big,
                        )  # fmt: skip
                        vals[b] = q[p2]
                if not explore:
                    a2 = greedy_action(rng, vals, 0, n_actions)
                delta = r + gamma * vals[a2] - q_pair
            step = alpha * delta
            steps_of[t] = step
            big = track_big(big, step)
            if t > K:
                p = ring[(t - K) & mask_r]
                if visit[p] == t - K:
                    j = slot_of[p]
                    if j >= 0:
                        q[p] = slot_q[j]
                        done[p] = t - 1
                        slot_of[p] = -1
                        n_slots -= 1
                        if j < n_slots:
                            last_p = slot_pair[n_slots]
                            slot_pair[j] = last_p
                            slot_e[j] = slot_e[n_slots]
                            slot_q[j] = slot_q[n_slots]
                            slot_of[last_p] = j
            j = slot_of[pair]
            if j >= 0:
                slot_of[pair] = -1
                n_slots -= 1
                if j < n_slots:
                    last_p = slot_pair[n_slots]
                    slot_pair[j] = last_p
                    slot_e[j] = slot_e[n_slots]
                    slot_q[j] = slot_q[n_slots]
                    slot_of[last_p] = j
            for i in range(n_slots):
                e = slot_e[i] * decay
                slot_e[i] = e
                slot_q[i] = slot_q[i] + step * e
            if visit[pair] < 0:
                live[n_live] = pair
                n_live += 1
            visit[pair] = t
            done[pair] = t
            slot_of[pair] = n_slots
            slot_pair[n_slots] = pair
            slot_e[n_slots] = 1.0
            slot_q[n_slots] = q_pair + step * 1.0
            n_slots += 1
            ring[t & mask_r] = pair
            if is_done:
                success[episode] = env.goal[s2]
                break
            if t >= max_steps:
                break
            s = s2
            h = h2
            a = a2
        for i in range(n_slots):
            p = slot_pair[i]
            q[p] = slot_q[i]
            done[p] = t
            slot_of[p] = -1
        n_slots = 0
        for i in range(n_live):
            p = live[i]
            catch_up(p, t, visit, done, q, steps_of, table, table_settle, n_table, check_from, big)
            visit[p] = -1
        n_live = 0
        steps[episode] = t
        returns[episode] = total
    return steps, returns, success, n_rows, 0, epsilons.shape[0]


#: ``done`` of a pair with nothing pending in :func:`history_window_wt_kernel`.
_NONE_PENDING = 1 << 62
#: Steps a trace stays young in :func:`history_window_wt_kernel` (Sarsa(λ)'s kernels: ``WINDOW``
#: = 1024). The write-through scatter costs a store per young trace per step, and a history
#: table has many more distinct pairs in its last 1024 steps than Sarsa(λ)'s (four_rooms, k = 3:
#: 416 young traces per step against 49). Past ~170 steps (γλ = 0.81) a pair's additions rarely
#: change its Q, so its lazy catch-up is mostly one exact "settled" test; 160-256 measured
#: alike, 192 a little faster for k = 3 (docs/history.md, "sarsa_window kernel speed").
WT_WINDOW = 192


@njit(cache=True)
def history_window_wt_kernel(  # pragma: no cover - compiled
    rng,
    env,
    q,
    keys,
    n_rows,
    epsilons,
    alpha,
    gamma,
    lam,
    max_steps,
    trace_cutoff,
    window,
    with_actions,
    max_rows,
):
    """:func:`history_window_kernel`'s contract on the write-through window of
    :func:`~landmark_rl.agents.kernels.window_wt_kernel` (rule 0): the same bits, another cost.

    Traces are young for :data:`WT_WINDOW` steps, not ``WINDOW``: how long a trace stays in the
    eager window does not change any bit (a pair leaving it gets its later additions from
    :func:`~landmark_rl.agents.step.catch_up`, in time order), only what a step costs.
    """
    steps, returns, success, start_ptr = batch_outputs(env, epsilons.shape[0])
    sim = sim_arrays(env)
    n_actions = env.n_actions
    obs_base = env.n_observations + 1
    act_base = n_actions + 1
    _, decay = trace_decay(0, gamma, lam)
    table, table_settle, n_table, check_from = trace_table(decay, max_steps, trace_cutoff)
    cap = keys.shape[0]
    n_pairs = cap * n_actions
    young = n_table if n_table < WT_WINDOW else WT_WINDOW  # any length ≤ n_table is exact
    K, mask_r, ring, slot_of, slot_pair, slot_e, slot_q = window_arrays(n_pairs, young)
    slots, bits = rehash(keys, n_rows, cap)
    n_slots = 0
    visit = np.full(n_pairs, -1, dtype=np.int64)
    done = np.full(n_pairs, _NONE_PENDING, dtype=np.int64)
    live = np.empty(n_pairs, dtype=np.int64)
    n_live = 0
    steps_of = np.zeros(max_steps + 1, dtype=np.float64)
    hist_o = np.empty(window, dtype=np.int64)
    hist_a = np.empty(window, dtype=np.int64)
    t = 0
    room = max_steps + 1
    for episode in range(epsilons.shape[0]):
        if cap < n_rows + room and cap < max_rows:
            return steps, returns, success, n_rows, 2, episode
        epsilon = epsilons[episode]
        big = 0.0
        s, o = start_episode(rng, env, start_ptr)
        start_window(hist_o, hist_a, window, o, obs_base, act_base)
        code = window_code(hist_o, hist_a, window, with_actions, obs_base, act_base)
        h, n_rows = window_row(code, slots, keys, bits, n_rows, max_rows)
        if h < 0:
            return steps, returns, success, n_rows, 1, episode
        a = select_action(rng, q, h, n_actions, epsilon)
        t = 0
        total = 0.0
        while True:
            s2, o2, r, is_done = advance(rng, sim, s, a)
            total += r
            t += 1
            pair = h * n_actions + a
            h2 = 0
            if not is_done:
                move_window(hist_o, hist_a, window, a, o2)
                code = window_code(hist_o, hist_a, window, with_actions, obs_base, act_base)
                h2, n_rows = window_row(code, slots, keys, bits, n_rows, max_rows)
                if h2 < 0:
                    return steps, returns, success, n_rows, 1, episode
            a2 = 0
            row = h2 * n_actions
            explore = False
            if not is_done:
                explore = explores(rng, epsilon)
                if explore:
                    a2 = explore_action(rng, n_actions)
            n_read = 0 if is_done else 1 if explore else n_actions
            for i in range(-1, n_read):
                p = pair if i < 0 else row + a2 if explore else row + i
                if done[p] < t - 1:
                    catch_up(
                        p, t - 1, visit, done, q, steps_of, table, table_settle, n_table,
                        check_from, big,
                    )  # fmt: skip
            if is_done:
                delta = r - q[pair]
            else:
                if not explore:
                    a2 = greedy_action(rng, q, h2, n_actions)
                delta = r + gamma * q[row + a2] - q[pair]
            q_pair = q[pair]
            step = alpha * delta
            steps_of[t] = step
            big = track_big(big, step)
            if t > K:
                p = ring[(t - K) & mask_r]
                if visit[p] == t - K:
                    j = slot_of[p]
                    if j >= 0:
                        done[p] = t - 1
                        slot_of[p] = -1
                        n_slots -= 1
                        if j < n_slots:
                            last_p = slot_pair[n_slots]
                            slot_pair[j] = last_p
                            slot_e[j] = slot_e[n_slots]
                            slot_q[j] = slot_q[n_slots]
                            slot_of[last_p] = j
            j = slot_of[pair]
            if j >= 0:
                slot_of[pair] = -1
                n_slots -= 1
                if j < n_slots:
                    last_p = slot_pair[n_slots]
                    slot_pair[j] = last_p
                    slot_e[j] = slot_e[n_slots]
                    slot_q[j] = slot_q[n_slots]
                    slot_of[last_p] = j
            for i in range(n_slots):
                e = slot_e[i] * decay
                slot_e[i] = e
                slot_q[i] = slot_q[i] + step * e
            for i in range(n_slots):
                q[slot_pair[i]] = slot_q[i]
            if visit[pair] < 0:
                live[n_live] = pair
                n_live += 1
            visit[pair] = t
            done[pair] = _NONE_PENDING
            qn = q_pair + step * 1.0
            q[pair] = qn
            slot_of[pair] = n_slots
            slot_pair[n_slots] = pair
            slot_e[n_slots] = 1.0
            slot_q[n_slots] = qn
            n_slots += 1
            ring[t & mask_r] = pair
            if is_done:
                success[episode] = env.goal[s2]
                break
            if t >= max_steps:
                break
            s = s2
            h = h2
            a = a2
        for i in range(n_slots):
            slot_of[slot_pair[i]] = -1
        n_slots = 0
        for i in range(n_live):
            p = live[i]
            if done[p] < t:
                catch_up(
                    p, t, visit, done, q, steps_of, table, table_settle, n_table, check_from, big
                )
            visit[p] = -1
            done[p] = _NONE_PENDING
        n_live = 0
        steps[episode] = t
        returns[episode] = total
    return steps, returns, success, n_rows, 0, epsilons.shape[0]


#: The history kernels, interchangeable bit for bit.
HISTORY_KERNELS = {"window": history_window_kernel, "window_wt": history_window_wt_kernel}
#: The faster one on the paper domains but zigzag with k = 2 (benchmarks/baselines_speed.py,
#: docs/history.md, "sarsa_window kernel speed"). A shorter window does not speed up the eager
#: kernel: its slot loop is not where its time goes.
DEFAULT_HISTORY_KERNEL = "window_wt"


@dataclass
class HistoryTable:
    """The growing Q table of ``sarsa_window``: rows are windows in the order first seen.

    Attributes:
        q_flat: float64 (capacity · A,), the rows in use first.
        keys: int64 (capacity,), the window code of each row.
        n_rows: rows in use.
        n_actions: A.
    """

    q_flat: np.ndarray
    keys: np.ndarray
    n_rows: int
    n_actions: int

    @classmethod
    def empty(cls, n_actions: int, rows: int = INITIAL_ROWS) -> HistoryTable:
        return cls(np.zeros(rows * n_actions), np.zeros(rows, dtype=np.int64), 0, int(n_actions))

    @property
    def q(self) -> np.ndarray:
        """(rows in use, A) view of the table."""
        return self.q_flat[: self.n_rows * self.n_actions].reshape(self.n_rows, self.n_actions)

    def grow(self, rows: int) -> None:
        """Room for ``rows`` rows (new ones: Q = 0)."""
        if rows <= len(self.keys):
            return
        q = np.zeros(rows * self.n_actions)
        q[: len(self.q_flat)] = self.q_flat
        keys = np.zeros(rows, dtype=np.int64)
        keys[: len(self.keys)] = self.keys
        self.q_flat, self.keys = q, keys

    def copy(self) -> HistoryTable:
        return HistoryTable(self.q_flat.copy(), self.keys.copy(), self.n_rows, self.n_actions)


def decode_window(
    code: int, n_observations: int, n_actions: int, window: int, with_actions: bool
) -> tuple[list[int], list[int]]:
    """(observations, actions) of a window code, oldest first; the padding is -1."""
    obs: list[int] = []
    acts: list[int] = []
    c = int(code)
    for i in range(window - 1, -1, -1):
        o = c % (n_observations + 1)
        c //= n_observations + 1
        obs.append(-1 if o == n_observations else o)
        if with_actions and i > 0:
            a = c % (n_actions + 1)
            c //= n_actions + 1
            acts.append(-1 if a == n_actions else a)
    return obs[::-1], acts[::-1]


def decoded_windows(
    table: HistoryTable, n_observations: int, n_actions: int, window: int, with_actions: bool
) -> np.ndarray:
    """The table's rows as (observations, actions) windows, one row each (-1 = padding)."""
    decoded = [
        decode_window(c, n_observations, n_actions, window, with_actions)
        for c in table.keys[: table.n_rows]
    ]
    return np.array([o + a for o, a in decoded], dtype=np.int64).reshape(table.n_rows, -1)


def run_window_episodes(
    rng: np.random.Generator,
    arrays: KernelArrays,
    table: HistoryTable,
    epsilons: np.ndarray,
    params: LearningParams,
    *,
    alpha: float,
    max_steps: int,
    kernel: str | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run one compiled batch of ``sarsa_window`` episodes, updating ``table`` in place.

    ``params`` gives γ, λ, ``trace_cutoff``, ``window``, ``window_actions`` and ``window_cap``;
    ``alpha`` and ``max_steps`` are separate because greedy evaluation runs with α = 0 and its
    own step cap. Returns (steps, returns, success).

    Raises:
        LandmarkRLError: the window codes do not fit in int64, or more than ``max_rows``
            distinct windows were seen.
    """
    gamma, lam, trace_cutoff = params.gamma, params.lam, params.trace_cutoff
    window, with_actions, max_rows = params.window, params.window_actions, params.window_cap
    radix = window_code_radix(arrays.n_observations, arrays.n_actions, window, with_actions)
    if radix >= 2**63:
        raise LandmarkRLError(
            f"window: {window} observations{' and actions' if with_actions else ''} of this "
            f"model have {radix:.3g} codes, more than int64 holds; use a shorter window"
        )
    epsilons = np.ascontiguousarray(epsilons, dtype=np.float64).reshape(-1)
    name = DEFAULT_HISTORY_KERNEL if kernel is None else kernel
    if name not in HISTORY_KERNELS:
        raise LandmarkRLError(f"kernel must be one of {', '.join(HISTORY_KERNELS)}, got {kernel!r}")
    run_kernel = HISTORY_KERNELS[name]
    parts = []
    first = 0
    while True:
        steps, returns, success, n_rows, status, ran = run_kernel(
            rng, arrays, table.q_flat, table.keys, int(table.n_rows), epsilons[first:],
            float(alpha), float(gamma), float(lam), int(max_steps), float(trace_cutoff),
            int(window), bool(with_actions), int(max_rows),
        )  # fmt: skip
        if status == 1:
            raise LandmarkRLError(
                f"sarsa_window: more than window_cap={max_rows} distinct windows of {window} "
                "observations were seen; raise window_cap or shorten the window"
            )
        table.n_rows = int(n_rows)
        parts.append((steps[:ran], returns[:ran], success[:ran]))
        first += int(ran)
        if status == 0:
            break
        table.grow(min(int(max_rows), 2 * (table.n_rows + int(max_steps) + 1)))
    return tuple(np.concatenate([p[i] for p in parts]) for i in range(3))  # type: ignore[return-value]
