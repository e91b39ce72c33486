"""``sarsa_window`` on a compiled continuous env: Sarsa(λ) keyed by the last k discretised bins.

The window h_t = (o_{t-k+1}, a_{t-k+1}, …, a_{t-1}, o_t) is built over the discretised observation
index (actions only with ``LearningParams.window_actions``), with the hash map, window codes and
growing table of :mod:`landmark_rl.agents.history`; the episodes, random stream and lazy exact
update are those of :func:`landmark_rl.agents.continuous.continuous_kernel` (rule Sarsa(λ)) with
the observation's row replaced by the window's row (docs/semantics.md#sarsa-window).
:func:`reference_window_run` is its plain-Python reference (the reference learner
:class:`~landmark_rl.agents.reference.WindowSarsa`, the Python discretiser); both give identical
episodes and Q bits for a seed.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numba import njit

from landmark_rl.agents.continuous import SUCCESS_RULES, Batch
from landmark_rl.agents.history import (
    HistoryTable,
    decoded_windows,
    move_window,
    rehash,
    start_window,
    window_code,
    window_code_radix,
    window_row,
)
from landmark_rl.agents.params import LearningParams
from landmark_rl.agents.reference import WindowSarsa, episode_outputs
from landmark_rl.agents.step import (
    catch_up,
    explore_action,
    explores,
    greedy_action,
    select_action,
    trace_decay,
    trace_table,
    track_big,
)
from landmark_rl.continuous import dynamics
from landmark_rl.continuous.discretise import observation_index
from landmark_rl.continuous.target import ContinuousTarget
from landmark_rl.errors import LandmarkRLError


@njit(cache=True)
def continuous_window_kernel(  # pragma: no cover - compiled
    rng,
    kind,
    observe,
    low,
    high,
    bins,
    time_limit,
    n_observations,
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
    """:func:`~landmark_rl.agents.continuous.continuous_kernel` (Sarsa(λ)) keyed by windows.

    Returns (steps, returns, success, rows in use, status, episodes run): status 0 done, 1 more
    than ``max_rows`` windows, 2 the table needs to grow before the next episode, 3 a NaN
    observation.
    """
    n_episodes = epsilons.shape[0]
    steps = np.zeros(n_episodes, dtype=np.int64)
    returns = np.zeros(n_episodes, dtype=np.float64)
    success = np.zeros(n_episodes, dtype=np.bool_)
    cap = keys.shape[0]
    n_actions = q.shape[0] // cap
    obs_base = n_observations + 1
    act_base = n_actions + 1
    _, decay = trace_decay(0, gamma, lam)
    table, table_settle, n_table, check_from = trace_table(decay, max_steps, trace_cutoff)
    slots, bits = rehash(keys, n_rows, cap)
    n_pairs = q.shape[0]
    visit = np.full(n_pairs, -1, dtype=np.int64)
    done = np.zeros(n_pairs, dtype=np.int64)
    live = np.empty(n_pairs, dtype=np.int64)
    n_live = 0
    todo = np.empty(n_actions + 1, dtype=np.int64)
    steps_of = np.zeros(max_steps + 1, dtype=np.float64)
    hist_o = np.empty(window, dtype=np.int64)
    hist_a = np.empty(window, dtype=np.int64)
    state = np.zeros(4, dtype=np.float64)
    obs = np.zeros(6, dtype=np.float64)
    limit = time_limit if time_limit < max_steps else max_steps
    room = limit + 1  # an episode adds at most this many windows
    for episode in range(n_episodes):
        if cap < n_rows + room and cap < max_rows:
            return steps, returns, success, n_rows, 2, episode
        epsilon = epsilons[episode]
        big = 0.0
        dynamics.reset_state(kind, rng, state, obs)
        o = observation_index(obs, observe, low, high, bins)
        if o < 0:
            return steps, returns, success, n_rows, 3, episode
        start_window(hist_o, hist_a, window, o, obs_base, act_base)
        code = window_code(hist_o, hist_a, window, with_actions, obs_base, act_base)
        h, n_rows = window_row(code, slots, keys, bits, n_rows, max_rows)
        if h < 0:
            return steps, returns, success, n_rows, 1, episode
        a = select_action(rng, q, h, n_actions, epsilon)
        t = 0
        total = 0.0
        while True:
            r, is_done = dynamics.step(kind, state, a, obs)
            o2 = observation_index(obs, observe, low, high, bins)
            if o2 < 0:
                return steps, returns, success, n_rows, 3, episode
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
            todo[0] = pair
            n_todo = 1
            a2 = 0
            row = h2 * n_actions
            greedy = False
            if not is_done:
                if explores(rng, epsilon):
                    a2 = explore_action(rng, n_actions)
                    todo[1] = row + a2
                    n_todo = 2
                else:
                    greedy = True
                    for b in range(n_actions):
                        todo[1 + b] = row + b
                    n_todo = 1 + n_actions
            for i in range(n_todo):
                catch_up(
                    todo[i], t - 1, visit, done, q, steps_of, table, table_settle, n_table,
                    check_from, big,
                )  # fmt: skip
            if is_done:
                delta = r - q[pair]
            else:
                if greedy:
                    a2 = greedy_action(rng, q, h2, n_actions)
                delta = r + gamma * q[row + a2] - q[pair]
            step = alpha * delta
            steps_of[t] = step
            big = track_big(big, step)
            if visit[pair] < 0:
                live[n_live] = pair
                n_live += 1
            visit[pair] = t
            done[pair] = t - 1
            if is_done:
                success[episode] = kind != dynamics.CARTPOLE
                break
            if t >= limit:
                success[episode] = kind == dynamics.CARTPOLE and t >= time_limit
                break
            h = h2
            a = a2
        for i in range(n_live):
            p = live[i]
            catch_up(p, t, visit, done, q, steps_of, table, table_settle, n_table, check_from, big)
            visit[p] = -1
        n_live = 0
        steps[episode] = t
        returns[episode] = total
    return steps, returns, success, n_rows, 0, n_episodes


def _check_window(target: ContinuousTarget, params: LearningParams) -> None:
    if target.kind is None:
        raise LandmarkRLError(
            f"{target.env_id}: sarsa_window runs only on the compiled envs (CartPole-v1, "
            "MountainCar-v0, Acrobot-v1)"
        )
    radix = window_code_radix(
        target.n_observations, target.n_actions, params.window, params.window_actions
    )
    if radix >= 2**63:
        raise LandmarkRLError(
            f"window: {params.window} observations of {target.name} have {radix:.3g} codes, more "
            "than int64 holds; use a shorter window or fewer bins"
        )


def compiled_window_run(
    target: ContinuousTarget,
    params: LearningParams,
    table: HistoryTable,
    epsilons: np.ndarray,
    rng: np.random.Generator,
) -> Batch:
    """One compiled batch of ``sarsa_window`` episodes (one ε each), updating ``table`` in place.

    Raises:
        LandmarkRLError: no compiled dynamics, window codes beyond int64, more than
            ``params.window_cap`` distinct windows, or a NaN observation.
    """
    _check_window(target, params)
    kind = int(target.kind)  # type: ignore[arg-type]
    d = target.discretiser
    epsilons = np.ascontiguousarray(epsilons, dtype=np.float64).reshape(-1)
    max_rows = int(params.window_cap)
    limit = min(int(dynamics.TIME_LIMIT[kind]), int(params.max_steps))
    parts = []
    first = 0
    while True:
        steps, returns, success, n_rows, status, ran = continuous_window_kernel(
            rng, kind, d.observe, d.low, d.high, d.bins, int(dynamics.TIME_LIMIT[kind]),
            int(target.n_observations), table.q_flat, table.keys, int(table.n_rows),
            epsilons[first:], float(params.alpha), float(params.gamma), float(params.lam),
            int(params.max_steps), float(params.trace_cutoff), int(params.window),
            bool(params.window_actions), max_rows,
        )  # fmt: skip
        if status == 1:
            raise LandmarkRLError(
                f"sarsa_window: more than window_cap={max_rows} distinct windows of "
                f"{params.window} observations were seen; raise window_cap or shorten the window"
            )
        if status == 3:
            raise LandmarkRLError(
                f"{target.name}: an observation was NaN; a NaN observation has no bin"
            )
        table.n_rows = int(n_rows)
        parts.append((steps[:ran], returns[:ran], success[:ran]))
        first += int(ran)
        if status == 0:
            break
        table.grow(min(max_rows, 2 * (table.n_rows + limit + 1)))
    out = [np.concatenate([p[i] for p in parts]) for i in range(3)]
    return Batch(out[0], out[1], out[2], None, None)


def reference_window_run(
    target: ContinuousTarget,
    params: LearningParams,
    epsilons: np.ndarray,
    rng: np.random.Generator,
) -> tuple[Batch, np.ndarray, list[tuple[int, ...]]]:
    """:func:`compiled_window_run` in plain Python from an empty table.

    Returns (batch, q, windows): q is (rows, A) with rows in first-seen order, ``windows[row]``
    the window's observations (then actions), -1 for the padding.
    """
    _check_window(target, params)
    kind = int(target.kind)  # type: ignore[arg-type]
    learner = WindowSarsa(target.n_actions, params)
    time_limit = dynamics.TIME_LIMIT[kind]
    limit = min(time_limit, int(params.max_steps))
    n = len(epsilons)
    steps, returns, success = episode_outputs(n)
    state = np.zeros(4)
    obs = np.zeros(6)
    n_obs = dynamics.OBS_SIZE[kind]
    for episode in range(n):
        epsilon = float(epsilons[episode])
        learner.start_episode()
        dynamics.reset_state(kind, rng, state, obs)
        seen_o = [target.discretiser.index(obs[:n_obs])]
        seen_a: list[int] = []
        h = learner.row(seen_o, seen_a)
        a = learner.select_action(rng, h, epsilon)
        t, total = 0, 0.0
        while True:
            r, terminated = dynamics.step(kind, state, a, obs)
            o2 = target.discretiser.index(obs[:n_obs])
            total += r
            t += 1
            h2 = 0
            if not terminated:
                seen_o.append(o2)
                seen_a.append(a)
                h2 = learner.row(seen_o, seen_a)
            a2 = 0 if terminated else learner.select_action(rng, h2, epsilon)
            learner.update(h, a, r, h2, a2, bool(terminated))
            if terminated:
                success[episode] = kind != dynamics.CARTPOLE
                break
            if t >= limit:
                success[episode] = kind == dynamics.CARTPOLE and t >= time_limit
                break
            h, a = h2, a2
        steps[episode] = t
        returns[episode] = total
    windows = sorted(learner.rows, key=learner.rows.__getitem__)
    return Batch(steps, returns, success, None, None), learner.q_table(), windows


def learn_continuous_window(
    target: ContinuousTarget,
    params: LearningParams,
    epsilons: np.ndarray,
    rng: np.random.Generator,
    advance: Callable[[int], None],
) -> dict[str, Any]:
    """All ``sarsa_window`` episodes of one run on a compiled continuous target.

    Returns the parts of a ``LearningResult`` as
    :func:`~landmark_rl.agents.continuous.learn_continuous` does, plus ``windows``: (rows, k)
    observations of each row's window (then its k - 1 actions with ``window_actions``), oldest
    first, -1 for the padding.
    """
    table = HistoryTable.empty(target.n_actions)
    compiled_window_run(target, params, table, np.empty(0), rng)  # compile outside the timing
    n = len(epsilons)
    steps, returns, success = episode_outputs(n)
    cpu = 0.0
    chunk = max(1, -(-n // 100))
    for lo in range(0, n, chunk):
        t0 = time.process_time()
        batch = compiled_window_run(target, params, table, epsilons[lo : lo + chunk], rng)
        cpu += time.process_time() - t0
        hi = lo + len(batch.steps)
        steps[lo:hi], returns[lo:hi], success[lo:hi] = batch.steps, batch.returns, batch.success
        advance(hi - lo)
    windows = decoded_windows(
        table, target.n_observations, target.n_actions, params.window, params.window_actions
    )
    return {
        "steps": steps,
        "returns": returns,
        "success": success,
        "q": table.q.copy(),
        "mask": np.zeros(target.n_observations, dtype=bool),
        "landmark_episodes": {},
        "discovery": None,
        "cpu": cpu,
        "success_rule": SUCCESS_RULES[int(target.kind)],  # type: ignore[arg-type]
        "windows": windows,
    }
