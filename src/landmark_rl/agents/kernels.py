"""Compiled episode kernels: simulate a FinitePOMDP and learn with Sarsa(λ) or SarsaLandmark.

Everything per step runs in numba-compiled code. The random stream is a ``np.random.Generator``
passed in (numba shares its state with numpy), consumed only through ``rng.random()`` in exactly
the order of :mod:`landmark_rl.agents.reference`, so both give identical episodes for a seed:

1. start state (``sample_row`` on the start distribution), first observation (``observations[0]``);
2. ε-greedy action: ``u = rng.random()``; explore if ``u < ε`` with action
   ``int(rng.random() * A)``; otherwise greedy, and when several actions tie for the maximum,
   ``ties[int(rng.random() * n_ties)]``;
3. each step: successor state, then observation (``sample_row`` each), then — unless the
   successor is terminal — the next action (step 2).

Four interchangeable kernels (:data:`KERNELS`), bit-identical to each other and, by default
(``trace_cutoff = 0``), to the reference with no cutoff: every episode and every Q bit. A
positive ``trace_cutoff`` drops traces below it (the reference applies the same rule), an opt-in
approximation. :func:`lazy_kernel` reads traces from a table by age and applies Q updates lazily,
pair by pair, when a Q value is read; :func:`live_list_kernel` updates the live traces eagerly;
:func:`window_kernel` and :func:`window_wt_kernel` (the default, :data:`DEFAULT_KERNEL`) update
the traces of the last ``WINDOW`` steps eagerly in one loop and older ones lazily.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from landmark_rl.agents.params import RULE_SARSA_LAMBDA, RULE_SARSA_LANDMARK, LearningParams
from landmark_rl.agents.step import (  # noqa: F401  (re-exported: tests and callers import them here)
    WINDOW,
    batch_outputs,
    catch_up,
    env_step,
    explore_action,
    explores,
    greedy_action,
    sample_row,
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


@njit(cache=True)
def lazy_kernel(  # pragma: no cover - compiled
    rng,
    env,
    landmark,
    q,
    epsilons,
    rule,
    alpha,
    gamma,
    lam,
    max_steps,
    trace_cutoff,
    record_obs,
    record_act,
):
    """Run ``len(epsilons)`` episodes on ``env`` (``model.kernel_arrays``), updating the flat Q
    table (O*A,) in place.

    Returns (steps, returns, success, trajectory_length). When ``record_obs`` is non-empty
    (length ``max_steps + 1``, with ``record_act`` of length ``max_steps``) the observations
    o_0..o_T and actions a_0..a_{T-1} of the last episode are written there.

    Traces by age. A replacing trace is 1 at a visit and is then multiplied by the same
    ``decay`` every step until the next visit (or a landmark, which zeroes it), so its value is
    ``table[age]`` with ``table[k] = fl(table[k-1] · decay)``: the same multiplications as the
    reference makes, hence bit-identical values. The table ends at the first value that is 0 or
    below ``trace_cutoff`` (the reference drops the trace there).

    Lazy updates. Eq. (3)/(6) adds α·δ_t·η_t(p) to every pair at every step; here α·δ_t is
    stored (``steps_of``) and a pair *catches up* (:func:`catch_up`) — receives its pending
    additions ``q[p] += α·δ_τ · table[τ - visit[p]]`` in time order, the reference's very
    operations on this pair — only when its Q is about to be read: the current pair and, when
    the next action is greedy, the next observation's row (only Q(o', a') when it explores)
    before δ; every live pair at a landmark (before the other traces are zeroed) and at the end
    of the episode. Each addition touches one pair, so the order across pairs does not matter:
    Q, steps and returns equal the reference's bit for bit, and a pair that is not read costs
    nothing per step.

    Exact skips (each addition skipped would have returned q unchanged):
    - a trace aged past the table is 0; α·δ = 0 adds ±0 (Q is never -0.0);
    - from the first age whose trace is below 2^-30 on, a pair's remaining additions are
      skipped once |q[p]| ≥ max(big·table[age]·2^55, 2^-1000), where ``big`` ≥ every |α·δ_τ| of
      the episode so far (NaN, which disables the skip, after a NaN or infinite α·δ): every
      later increment is then below half an ulp of q[p] even after rounding (traces only
      shrink). This also keeps the slow subnormal arithmetic away unless Q itself is tiny.
    """
    steps, returns, success, start_ptr = batch_outputs(env, epsilons.shape[0])
    n_actions, n_states, trans_ptr, trans_next, trans_cum, obs_ptr, obs_id, obs_cum, terminal, \
        reward, n_obs = sim_arrays(env)  # fmt: skip
    recording = record_obs.shape[0] > 0
    landmark_rule, decay = trace_decay(rule, gamma, lam)
    table, table_settle, n_table, check_from = trace_table(decay, max_steps, trace_cutoff)
    n_pairs = q.shape[0]
    # visit[p]: time of p's last visit this episode (-1: no trace); done[p]: the last time
    # whose update p has received; live: the pairs with a trace (to catch up at the end).
    visit = np.full(n_pairs, -1, dtype=np.int64)
    done = np.zeros(n_pairs, dtype=np.int64)
    live = np.empty(n_pairs, dtype=np.int64)
    n_live = 0
    todo = np.empty(n_pairs + n_actions + 1, dtype=np.int64)  # pairs to catch up before δ
    steps_of = np.zeros(max_steps + 1, dtype=np.float64)  # α·δ_t of step t = 1..T
    t = 0
    for episode in range(epsilons.shape[0]):
        epsilon = epsilons[episode]
        big = 0.0  # max |α·δ| of the episode so far
        s, o = start_episode(rng, env, start_ptr)
        a = select_action(rng, q, o, n_actions, epsilon)
        if recording:
            record_obs[0] = o
        t = 0
        total = 0.0
        while True:
            s2, o2, r, is_done = env_step(
                rng, s, a, n_actions, n_states, trans_ptr, trans_next, trans_cum, obs_ptr, obs_id,
                obs_cum, terminal, reward, n_obs,
            )  # fmt: skip
            total += r
            t += 1
            if recording:
                record_act[t - 1] = a
                record_obs[t] = o2
            pair = o * n_actions + a
            at_landmark = landmark_rule and landmark[o]
            # Q as the reference has it after step t - 1 for every pair read below: the current
            # pair and the next observation's row; at a landmark every live pair, as its trace
            # is about to be zeroed.
            if at_landmark:
                for i in range(n_live):
                    todo[i] = live[i]
                n_todo = n_live
            else:
                todo[0] = pair
                n_todo = 1
            a2 = 0
            row = o2 * n_actions
            greedy = False
            if not is_done:
                # The ε-greedy draw first (as select_action): exploring reads Q(o', a') only.
                if explores(rng, epsilon):
                    a2 = explore_action(rng, n_actions)
                    if not at_landmark:
                        todo[1] = row + a2
                        n_todo = 2
                else:
                    greedy = True
                    if not at_landmark:
                        for b in range(n_actions):
                            todo[1 + b] = row + b
                        n_todo = 1 + n_actions
            for i in range(n_todo):
                catch_up(
                    todo[i], t - 1, visit, done, q, steps_of, table, table_settle, n_table,
                    check_from, big,
                )  # fmt: skip
            if is_done:
                # Q of a terminal observation is 0.
                delta = r - q[pair]
            else:
                if greedy:
                    a2 = greedy_action(rng, q, o2, n_actions)
                delta = r + gamma * q[row + a2] - q[pair]
            step = alpha * delta
            steps_of[t] = step
            big = track_big(big, step)
            if at_landmark:
                # eq. (5), landmark case: every other trace is set to 0.
                for i in range(n_live):
                    visit[live[i]] = -1
                n_live = 0
            # eq. (1) / (4): the replacing trace, table[0] = 1, from this step on.
            if visit[pair] < 0:
                live[n_live] = pair
                n_live += 1
            visit[pair] = t
            done[pair] = t - 1
            if is_done:
                success[episode] = env.goal[s2]
                break
            if t >= max_steps:
                # Truncated, not terminal: the update above bootstrapped from Q(o', a').
                break
            s = s2
            o = o2
            a = a2
        # End of the episode: every pair receives its updates up to t; traces are cleared.
        for i in range(n_live):
            p = live[i]
            catch_up(p, t, visit, done, q, steps_of, table, table_settle, n_table, check_from, big)
            visit[p] = -1
        n_live = 0
        steps[episode] = t
        returns[episode] = total
    return steps, returns, success, t


@njit(cache=True)
def window_kernel(  # pragma: no cover - compiled
    rng,
    env,
    landmark,
    q,
    epsilons,
    rule,
    alpha,
    gamma,
    lam,
    max_steps,
    trace_cutoff,
    record_obs,
    record_act,
):
    """:func:`lazy_kernel`'s contract: young traces updated eagerly in a SIMD window, old lazily.

    A pair's trace is *young* for the ``WINDOW`` steps after its visit (fewer when the trace table
    is shorter): its Q and its trace then live in two contiguous slot arrays, and every step runs
    one loop over the slots, ``e = e · decay; q_slot = q_slot + α·δ · e`` (the reference's two
    operations, no fused multiply-add, vectorised by LLVM). After ``WINDOW`` steps the slot's Q goes
    back to ``q`` and the pair becomes lazy: its later additions (``α·δ_τ · table[τ - visit]``,
    bit-identical to the repeated product) are applied in time order by :func:`catch_up` when its
    Q is read, at a landmark and at the end of the episode, with the exact "settled" skip of
    :func:`lazy_kernel`. The window's pairs leave in visit order through a ring of the pairs of the
    last ``WINDOW`` steps (a revisited pair's old entry is stale: its visit time changed). Reads
    take a pair's Q from its slot when it has one, else from ``q`` after its catch-up.

    Why faster: most of an exact trace's additions that can change Q fall in its first ~200
    steps (γλ = 0.81); there the slot loop costs a fraction of a cycle per pair, where the lazy
    catch-up is a dependent chain with a data-dependent exit per pair read. Bits are unchanged:
    each pair still receives the reference's additions, in time order.
    """
    steps, returns, success, start_ptr = batch_outputs(env, epsilons.shape[0])
    n_actions, n_states, trans_ptr, trans_next, trans_cum, obs_ptr, obs_id, obs_cum, terminal, \
        reward, n_obs = sim_arrays(env)  # fmt: skip
    recording = record_obs.shape[0] > 0
    landmark_rule, decay = trace_decay(rule, gamma, lam)
    table, table_settle, n_table, check_from = trace_table(decay, max_steps, trace_cutoff)
    n_pairs = q.shape[0]
    K, mask_r, ring, slot_of, slot_pair, slot_e, slot_q = window_arrays(n_pairs, n_table)
    n_slots = 0
    visit = np.full(n_pairs, -1, dtype=np.int64)
    done = np.zeros(n_pairs, dtype=np.int64)
    live = np.empty(n_pairs, dtype=np.int64)
    n_live = 0
    vals = np.empty(n_actions, dtype=np.float64)
    steps_of = np.zeros(max_steps + 1, dtype=np.float64)
    t = 0
    for episode in range(epsilons.shape[0]):
        epsilon = epsilons[episode]
        big = 0.0
        s, o = start_episode(rng, env, start_ptr)
        a = select_action(rng, q, o, n_actions, epsilon)  # no traces yet: q is current
        if recording:
            record_obs[0] = o
        t = 0
        total = 0.0
        while True:
            s2, o2, r, is_done = env_step(
                rng, s, a, n_actions, n_states, trans_ptr, trans_next, trans_cum, obs_ptr, obs_id,
                obs_cum, terminal, reward, n_obs,
            )  # fmt: skip
            total += r
            t += 1
            if recording:
                record_act[t - 1] = a
                record_obs[t] = o2
            pair = o * n_actions + a
            at_landmark = landmark_rule and landmark[o]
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
            row = o2 * n_actions
            if is_done:
                delta = r - q_pair
            else:
                explore = explores(rng, epsilon)
                if explore:
                    a2 = explore_action(rng, n_actions)
                # Q(o', ·) as of step t - 1: only Q(o', a') when exploring.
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
            if at_landmark:
                # Every other trace is set to 0: bring every pair up to t - 1 first.
                for i in range(n_slots):
                    p = slot_pair[i]
                    q[p] = slot_q[i]
                    done[p] = t - 1
                    slot_of[p] = -1
                n_slots = 0
                for i in range(n_live):
                    p = live[i]
                    catch_up(
                        p, t - 1, visit, done, q, steps_of, table, table_settle, n_table,
                        check_from, big,
                    )  # fmt: skip
                    visit[p] = -1
                n_live = 0
            else:
                # The pair that entered the window K steps ago leaves it: lazy from now on.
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
                # The current pair leaves the window; it re-enters with trace 1 below.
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
            # eq. (1)/(4): the replacing trace.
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
            o = o2
            a = a2
        # End of the episode: the window's values back to q, every lazy pair up to t.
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
    return steps, returns, success, t


#: ``done`` of a pair with nothing pending in :func:`window_wt_kernel` (later than any time).
_NONE_PENDING = 1 << 62


@njit(cache=True)
def window_wt_kernel(  # pragma: no cover - compiled
    rng,
    env,
    landmark,
    q,
    epsilons,
    rule,
    alpha,
    gamma,
    lam,
    max_steps,
    trace_cutoff,
    record_obs,
    record_act,
):
    """:func:`window_kernel` with ``q`` kept current for every pair (the window writes through).

    Same window of young traces and lazy old ones, but the slot loop updates the young pairs' Q in
    ``q`` itself (a gather and a scatter per slot), and ``done[p]`` is ``_NONE_PENDING``
    for a pair in the window or without a trace: a read is then ``q[p]`` after one test
    (``done[p] < t - 1`` → catch up), with no slot look-up, and ε-greedy reads the Q row in
    place. It pays the gather and scatter per slot and saves the look-ups per read: measured the
    faster kernel on every paper domain and rule but Sarsa(λ) on zigzag
    (docs/decisions.md#kernels).
    """
    steps, returns, success, start_ptr = batch_outputs(env, epsilons.shape[0])
    n_actions, n_states, trans_ptr, trans_next, trans_cum, obs_ptr, obs_id, obs_cum, terminal, \
        reward, n_obs = sim_arrays(env)  # fmt: skip
    recording = record_obs.shape[0] > 0
    landmark_rule, decay = trace_decay(rule, gamma, lam)
    table, table_settle, n_table, check_from = trace_table(decay, max_steps, trace_cutoff)
    n_pairs = q.shape[0]
    K, mask_r, ring, slot_of, slot_pair, slot_e, _ = window_arrays(n_pairs, n_table)
    slot_pair_u = slot_pair.view(np.uint64)  # the same pairs, indices ≥ 0
    n_slots = 0
    visit = np.full(n_pairs, -1, dtype=np.int64)
    done = np.full(n_pairs, _NONE_PENDING, dtype=np.int64)
    live = np.empty(n_pairs, dtype=np.int64)
    n_live = 0
    steps_of = np.zeros(max_steps + 1, dtype=np.float64)
    t = 0
    for episode in range(epsilons.shape[0]):
        epsilon = epsilons[episode]
        big = 0.0
        s, o = start_episode(rng, env, start_ptr)
        a = select_action(rng, q, o, n_actions, epsilon)
        if recording:
            record_obs[0] = o
        t = 0
        total = 0.0
        while True:
            s2, o2, r, is_done = env_step(
                rng, s, a, n_actions, n_states, trans_ptr, trans_next, trans_cum, obs_ptr, obs_id,
                obs_cum, terminal, reward, n_obs,
            )  # fmt: skip
            total += r
            t += 1
            if recording:
                record_act[t - 1] = a
                record_obs[t] = o2
            pair = o * n_actions + a
            up = np.uint64(pair)  # the pair as an index ≥ 0: no wraparound on its look-ups
            at_landmark = landmark_rule and landmark[o]
            a2 = 0
            row = o2 * n_actions
            explore = False
            if not is_done:
                explore = explores(rng, epsilon)
                if explore:
                    a2 = explore_action(rng, n_actions)
            # Q as of step t - 1 of the current pair and of Q(o', ·) (only Q(o', a') when
            # exploring); the read itself is in place.
            n_read = 0 if is_done else 1 if explore else n_actions
            for i in range(-1, n_read):
                p = pair if i < 0 else row + a2 if explore else row + i
                if done[p] < t - 1:
                    catch_up(
                        p, t - 1, visit, done, q, steps_of, table, table_settle, n_table,
                        check_from, big,
                    )  # fmt: skip
            if is_done:
                delta = r - q[up]
            else:
                if not explore:
                    a2 = greedy_action(rng, q, o2, n_actions)
                delta = r + gamma * q[row + a2] - q[up]
            q_pair = q[up]
            step = alpha * delta
            steps_of[t] = step
            big = track_big(big, step)
            if at_landmark:
                for i in range(n_slots):
                    slot_of[slot_pair[i]] = -1
                    visit[slot_pair[i]] = -1
                n_slots = 0
                for i in range(n_live):
                    p = live[i]
                    if done[p] < t - 1:
                        catch_up(
                            p, t - 1, visit, done, q, steps_of, table, table_settle, n_table,
                            check_from, big,
                        )  # fmt: skip
                    visit[p] = -1
                    done[p] = _NONE_PENDING
                n_live = 0
            else:
                if t > K:
                    p = ring[np.uint64((t - K) & mask_r)]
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
                                slot_of[last_p] = j
                j = slot_of[up]
                if j >= 0:
                    slot_of[up] = -1
                    n_slots -= 1
                    if j < n_slots:
                        last_p = slot_pair[n_slots]
                        slot_pair[j] = last_p
                        slot_e[j] = slot_e[n_slots]
                        slot_of[last_p] = j
                # eq. (2)/(5) then (3)/(6) for every young trace, on q in place: one pass, a
                # gather and a scatter per slot, measured faster than a contiguous copy of the
                # window's Q written back after the loop (two passes). The pair is read as
                # unsigned so the gather has no negative-index wraparound (measured faster).
                for i in range(n_slots):
                    e = slot_e[i] * decay
                    slot_e[i] = e
                    pu = slot_pair_u[i]
                    q[pu] = q[pu] + step * e
            if visit[up] < 0:
                live[n_live] = pair
                n_live += 1
            visit[up] = t
            done[up] = _NONE_PENDING
            qn = q_pair + step * 1.0
            q[up] = qn
            slot_of[up] = n_slots
            slot_pair[n_slots] = pair
            slot_e[n_slots] = 1.0
            n_slots += 1
            ring[np.uint64(t & mask_r)] = pair
            if is_done:
                success[episode] = env.goal[s2]
                break
            if t >= max_steps:
                break
            s = s2
            o = o2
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
    return steps, returns, success, t


@njit(cache=True)
def live_list_kernel(  # pragma: no cover - compiled
    rng,
    env,
    landmark,
    q,
    epsilons,
    rule,
    alpha,
    gamma,
    lam,
    max_steps,
    trace_cutoff,
    record_obs,
    record_act,
):
    """:func:`lazy_kernel`'s contract, with eager updates: the live traces as a compact list.

    Every step multiplies each live trace by the decay, swap-removes it once it is 0 (or below
    ``trace_cutoff``) and adds α·δ·η to its pair: plainly the reference's operations, restricted
    to the pairs whose trace is not 0, so with ``trace_cutoff = 0`` it is exact too. Short
    lists (SarsaLandmark, whose traces die at every landmark) keep it quick; the window kernels
    beat it on the paper domains (docs/decisions.md#kernels).
    """
    steps, returns, success, start_ptr = batch_outputs(env, epsilons.shape[0])
    n_actions, n_states, trans_ptr, trans_next, trans_cum, obs_ptr, obs_id, obs_cum, terminal, \
        reward, n_obs = sim_arrays(env)  # fmt: skip
    recording = record_obs.shape[0] > 0
    landmark_rule, decay = trace_decay(rule, gamma, lam)
    n_pairs = q.shape[0]
    # Live traces as a compact list: pair index and trace value by slot, and the slot of each
    # pair (-1 when its trace is 0). Dropping swaps the last slot in.
    live_trace = np.zeros(n_pairs, dtype=np.float64)
    slot_of = np.full(n_pairs, -1, dtype=np.int64)
    live = np.empty(n_pairs, dtype=np.int64)
    n_live = 0
    t = 0
    for episode in range(epsilons.shape[0]):
        epsilon = epsilons[episode]
        for i in range(n_live):
            slot_of[live[i]] = -1
        n_live = 0
        s, o = start_episode(rng, env, start_ptr)
        a = select_action(rng, q, o, n_actions, epsilon)
        if recording:
            record_obs[0] = o
        t = 0
        total = 0.0
        while True:
            s2, o2, r, is_done = env_step(
                rng, s, a, n_actions, n_states, trans_ptr, trans_next, trans_cum, obs_ptr, obs_id,
                obs_cum, terminal, reward, n_obs,
            )  # fmt: skip
            total += r
            t += 1
            if recording:
                record_act[t - 1] = a
                record_obs[t] = o2
            pair = o * n_actions + a
            a2 = 0
            if is_done:
                # Q of a terminal observation is 0.
                delta = r - q[pair]
            else:
                a2 = select_action(rng, q, o2, n_actions, epsilon)
                delta = r + gamma * q[o2 * n_actions + a2] - q[pair]
            step = alpha * delta
            if landmark_rule and landmark[o]:
                # eq. (5), landmark case: every other trace is set to 0.
                for i in range(n_live):
                    slot_of[live[i]] = -1
                n_live = 0
            else:
                # Take the current pair out first; it gets the replacing trace below.
                j = slot_of[pair]
                if j >= 0:
                    n_live -= 1
                    last = live[n_live]
                    live[j] = last
                    live_trace[j] = live_trace[n_live]
                    slot_of[last] = j
                    slot_of[pair] = -1
                i = 0
                # eq. (2) / (5) then eq. (3) / (6) for every other live pair, in one pass.
                while i < n_live:
                    p = live[i]
                    e = live_trace[i] * decay
                    if e < trace_cutoff or e == 0.0:
                        n_live -= 1
                        last = live[n_live]
                        live[i] = last
                        live_trace[i] = live_trace[n_live]
                        slot_of[last] = i
                        slot_of[p] = -1
                    else:
                        live_trace[i] = e
                        q[p] += step * e
                        i += 1
            # eq. (1) / (4): replacing trace, then its share of eq. (3) / (6).
            slot_of[pair] = n_live
            live[n_live] = pair
            live_trace[n_live] = 1.0
            n_live += 1
            q[pair] += step * 1.0
            if is_done:
                success[episode] = env.goal[s2]
                break
            if t >= max_steps:
                # Truncated, not terminal: the update above bootstrapped from Q(o', a').
                break
            s = s2
            o = o2
            a = a2
        steps[episode] = t
        returns[episode] = total
    return steps, returns, success, t


#: The compiled kernels, interchangeable bit for bit.
KERNELS = {
    "lazy": lazy_kernel,
    "live_list": live_list_kernel,
    "window": window_kernel,
    "window_wt": window_wt_kernel,
}
#: The kernel :func:`run_episodes` uses when none is named, per rule: one kernel for every model,
#: ``window_wt``, measured the fastest on 9 of the 10 paper domain × rule pairs and within 5 % of
#: ``window`` on the tenth (zigzag, Sarsa(λ)), where no structural feature of the model (successors
#: per row, observation noise, table size) separates it from four_rooms, on which ``window`` is
#: 1.7× slower (docs/decisions.md#kernels). Every kernel gives the same bits, so the choice
#: changes speed only.
DEFAULT_KERNEL = {RULE_SARSA_LAMBDA: "window_wt", RULE_SARSA_LANDMARK: "window_wt"}
#: The kernel for traces that decay to 0 in one step (γλ = 0 for Sarsa(λ)): ``live_list``, 5.0–5.7×
#: faster than ``window_wt`` there on all five paper domains (which pays its slot bookkeeping for
#: traces that never age), 0.43–0.65× as fast at λ ≥ 0.5 (docs/decisions.md#kernel-choice).
ONE_STEP_TRACE_KERNEL = "live_list"


def chosen_kernel(rule: int, gamma: float, lam: float) -> str:
    """The kernel :func:`run_episodes` runs when none is named: :data:`ONE_STEP_TRACE_KERNEL`
    when a trace's decay per step (eq. (2), or γ off landmarks by eq. (5)) is 0, else
    :data:`DEFAULT_KERNEL` of the rule. Every kernel gives the same bits."""
    _, decay = trace_decay(rule, gamma, lam)
    return ONE_STEP_TRACE_KERNEL if decay == 0.0 else DEFAULT_KERNEL[rule]


class BatchResult(NamedTuple):
    """What a batch of episodes produced."""

    steps: np.ndarray  # int64 (n,)
    returns: np.ndarray  # float64 (n,), undiscounted
    success: np.ndarray  # bool (n,), ended in a goal state
    observations: np.ndarray | None  # o_0..o_T of the last episode when recorded
    actions: np.ndarray | None  # a_0..a_{T-1} of the last episode when recorded


class TraceSettings(NamedTuple):
    """The constants of a batch's updates: α, γ, λ, the step cap and the trace cut-off."""

    alpha: float
    gamma: float
    lam: float
    max_steps: int
    trace_cutoff: float

    @classmethod
    def of(
        cls, params: LearningParams, alpha: float | None = None, max_steps: int | None = None
    ) -> TraceSettings:
        """``params``' values; ``alpha`` / ``max_steps`` replace them (greedy evaluation runs
        with α = 0 and its own step cap)."""
        return cls(
            params.alpha if alpha is None else alpha,
            params.gamma,
            params.lam,
            params.max_steps if max_steps is None else max_steps,
            params.trace_cutoff,
        )


def run_episodes(
    rng: np.random.Generator,
    arrays: KernelArrays,
    q: np.ndarray,
    landmark_mask: np.ndarray,
    epsilons: np.ndarray,
    *,
    rule: int,
    trace: TraceSettings,
    record: bool = False,
    kernel: str | None = None,
) -> BatchResult:
    """Run one compiled batch of episodes (one ε per episode), updating ``q`` (O, A) in place.

    Args:
        rng: the random stream (advanced in place).
        arrays: ``model.kernel_arrays``.
        q: C-contiguous float64 (O, A) Q table, updated in place.
        landmark_mask: (O,) bool, the landmark observations SarsaLandmark uses.
        epsilons: float64 (n,), ε of each episode of the batch.
        rule: :data:`RULE_SARSA_LAMBDA` or :data:`RULE_SARSA_LANDMARK`.
        trace: α, γ, λ, ``max_steps`` and ``trace_cutoff`` (:meth:`TraceSettings.of`).
        record: record the trajectory of the (last) episode; use with one episode.
        kernel: a name in :data:`KERNELS`; ``None`` → :func:`chosen_kernel`. All give
            identical results (exact with ``trace_cutoff = 0``); only speed differs.
    """
    alpha, gamma, lam, max_steps, trace_cutoff = trace
    n_obs, n_actions = arrays.n_observations, arrays.n_actions
    if q.shape != (n_obs, n_actions) or q.dtype != np.float64 or not q.flags.c_contiguous:
        raise LandmarkRLError(
            f"q must be a C-contiguous float64 array of shape {(n_obs, n_actions)}"
        )
    landmark_mask = np.ascontiguousarray(landmark_mask, dtype=np.bool_)
    if landmark_mask.shape != (n_obs,):
        raise LandmarkRLError(
            f"landmark mask must have shape ({n_obs},), got {landmark_mask.shape}"
        )
    if rule not in (RULE_SARSA_LAMBDA, RULE_SARSA_LANDMARK):
        raise LandmarkRLError(f"rule must be {RULE_SARSA_LAMBDA} or {RULE_SARSA_LANDMARK}")
    epsilons = np.ascontiguousarray(epsilons, dtype=np.float64).reshape(-1)
    if record:
        record_obs = np.empty(max_steps + 1, dtype=np.int64)
        record_act = np.empty(max_steps, dtype=np.int64)
    else:
        record_obs = np.empty(0, dtype=np.int64)
        record_act = np.empty(0, dtype=np.int64)
    if kernel is None:
        kernel = chosen_kernel(rule, gamma, lam)
    if kernel not in KERNELS:
        raise LandmarkRLError(f"kernel must be one of {', '.join(KERNELS)}, got {kernel!r}")
    steps, returns, success, length = KERNELS[kernel](
        rng,
        arrays,
        landmark_mask,
        q.reshape(-1),
        epsilons,
        int(rule),
        float(alpha),
        float(gamma),
        float(lam),
        int(max_steps),
        float(trace_cutoff),
        record_obs,
        record_act,
    )
    if record and len(epsilons):
        return BatchResult(
            steps, returns, success, record_obs[: length + 1].copy(), record_act[:length].copy()
        )
    return BatchResult(steps, returns, success, None, None)


def run_with_params(
    model, rule, params, q, landmark_mask, epsilons, rng, record=False, kernel=None
):
    """:func:`run_episodes` on ``model`` with the rule's constants taken from ``params``.

    Args:
        model: a FinitePOMDP (its ``kernel_arrays`` are used).
        params: a :class:`~landmark_rl.agents.params.LearningParams`.
        The others as in :func:`run_episodes`.
    """
    return run_episodes(
        rng,
        model.kernel_arrays,
        q,
        landmark_mask,
        epsilons,
        rule=rule,
        trace=TraceSettings.of(params),
        record=record,
        kernel=kernel,
    )
