"""Sarsa(λ) and SarsaLandmark on a discretised continuous Gymnasium env (docs/continuous.md).

Three environments (CartPole-v1, MountainCar-v0, Acrobot-v1) run in :func:`continuous_kernel`:
their dynamics compiled (:mod:`landmark_rl.continuous.dynamics`) and the learning update of
:func:`landmark_rl.agents.kernels.lazy_kernel` built from the same inlined helpers of
:mod:`landmark_rl.agents.step` (``catch_up``, ``trace_table``, ``track_big``, the ε-greedy
draws), over the discretised observation index. :func:`reference_run` is its plain-Python
reference (the reference learner
:class:`~landmark_rl.agents.reference.TabularSarsa`, Python discretisation); both give identical
episodes and Q bits for a seed. Any other Box env runs through :func:`python_loop_run`, a loop over
``env.step`` with the reference learner (said once on stderr).

Random stream, per episode: the start state (:func:`~landmark_rl.continuous.dynamics.reset_state`,
one ``rng.random()`` per drawn component), the first action, then per step the next action unless
the step terminated (draws as in :mod:`landmark_rl.agents.kernels`). An episode ends at
termination (δ = r − Q(o, a)) or, bootstrapped, at the env's time limit or ``max_steps``.

Success (the env has no goal states): CartPole, reaching its time limit without falling;
MountainCar and Acrobot, terminating (reaching the goal); any other env, ``info["is_success"]``
when given, else terminating with a reward > 0.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
from numba import njit

from landmark_rl.agents.params import DISCOVERY_ALGORITHMS, LearningParams, rule_of
from landmark_rl.agents.reference import TabularSarsa, episode_outputs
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
from landmark_rl.discovery import DiscoveryParams, make_identifier
from landmark_rl.errors import LandmarkRLError

#: How success is decided per compiled env (:attr:`LearningResult.success_rule`).
SUCCESS_RULES = {
    dynamics.CARTPOLE: "reached_time_limit",
    dynamics.MOUNTAINCAR: "terminated",
    dynamics.ACROBOT: "terminated",
}
PYTHON_LOOP_RULE = "info_is_success_or_terminated_positive_reward"

_said_slow: set[str] = set()


class Batch(NamedTuple):
    """What a batch of episodes produced (as :class:`landmark_rl.agents.kernels.BatchResult`)."""

    steps: np.ndarray
    returns: np.ndarray
    success: np.ndarray
    observations: np.ndarray | None
    actions: np.ndarray | None


@njit(cache=True)
def continuous_kernel(  # pragma: no cover - compiled
    rng,
    kind,
    observe,
    low,
    high,
    bins,
    time_limit,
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
    """:func:`landmark_rl.agents.kernels.lazy_kernel` on a compiled continuous env.

    The same lazy exact update (traces by age, pairs catching up when read; bit-identical to the
    reference), with the episode's start and steps taken from :mod:`dynamics` and observations
    discretised by :func:`observation_index`. Returns (steps, returns, success, trajectory
    length, error) with error = 1 when an observation was NaN (nothing is learned from it).
    """
    n_episodes = epsilons.shape[0]
    steps = np.zeros(n_episodes, dtype=np.int64)
    returns = np.zeros(n_episodes, dtype=np.float64)
    success = np.zeros(n_episodes, dtype=np.bool_)
    n_actions = q.shape[0] // landmark.shape[0]
    recording = record_obs.shape[0] > 0
    landmark_rule, decay = trace_decay(rule, gamma, lam)
    table, table_settle, n_table, check_from = trace_table(decay, max_steps, trace_cutoff)
    n_pairs = q.shape[0]
    visit = np.full(n_pairs, -1, dtype=np.int64)
    done = np.zeros(n_pairs, dtype=np.int64)
    live = np.empty(n_pairs, dtype=np.int64)
    n_live = 0
    todo = np.empty(n_pairs + n_actions + 1, dtype=np.int64)
    steps_of = np.zeros(max_steps + 1, dtype=np.float64)
    state = np.zeros(4, dtype=np.float64)
    obs = np.zeros(6, dtype=np.float64)
    limit = time_limit if time_limit < max_steps else max_steps
    t = 0
    for episode in range(n_episodes):
        epsilon = epsilons[episode]
        big = 0.0
        dynamics.reset_state(kind, rng, state, obs)
        o = observation_index(obs, observe, low, high, bins)
        if o < 0:
            return steps, returns, success, t, 1
        a = select_action(rng, q, o, n_actions, epsilon)
        if recording:
            record_obs[0] = o
        t = 0
        total = 0.0
        while True:
            r, is_done = dynamics.step(kind, state, a, obs)
            o2 = observation_index(obs, observe, low, high, bins)
            if o2 < 0:
                return steps, returns, success, t, 1
            total += r
            t += 1
            if recording:
                record_act[t - 1] = a
                record_obs[t] = o2
            pair = o * n_actions + a
            at_landmark = landmark_rule and landmark[o]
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
                delta = r - q[pair]
            else:
                if greedy:
                    a2 = greedy_action(rng, q, o2, n_actions)
                delta = r + gamma * q[row + a2] - q[pair]
            step = alpha * delta
            steps_of[t] = step
            big = track_big(big, step)
            if at_landmark:
                for i in range(n_live):
                    visit[live[i]] = -1
                n_live = 0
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
            o = o2
            a = a2
        for i in range(n_live):
            p = live[i]
            catch_up(p, t, visit, done, q, steps_of, table, table_settle, n_table, check_from, big)
            visit[p] = -1
        n_live = 0
        steps[episode] = t
        returns[episode] = total
    return steps, returns, success, t, 0


def _check_q(target: ContinuousTarget, q: np.ndarray) -> None:
    shape = (target.n_observations, target.n_actions)
    if q.shape != shape or q.dtype != np.float64 or not q.flags.c_contiguous:
        raise LandmarkRLError(f"q must be a C-contiguous float64 array of shape {shape}")


def compiled_run(
    target: ContinuousTarget,
    rule: int,
    params: LearningParams,
    q: np.ndarray,
    landmark: np.ndarray,
    epsilons: np.ndarray,
    rng: np.random.Generator,
    record: bool = False,
) -> Batch:
    """One compiled batch of episodes (one ε each) on a compiled env, updating ``q`` in place."""
    if target.kind is None:
        raise LandmarkRLError(f"{target.env_id} has no compiled dynamics")
    _check_q(target, q)
    d = target.discretiser
    max_steps = int(params.max_steps)
    record_obs = np.empty(max_steps + 1 if record else 0, dtype=np.int64)
    record_act = np.empty(max_steps if record else 0, dtype=np.int64)
    epsilons = np.ascontiguousarray(epsilons, dtype=np.float64).reshape(-1)
    steps, returns, success, length, error = continuous_kernel(
        rng, int(target.kind), d.observe, d.low, d.high, d.bins,
        int(dynamics.TIME_LIMIT[target.kind]), np.ascontiguousarray(landmark, dtype=np.bool_),
        q.reshape(-1), epsilons, int(rule), float(params.alpha), float(params.gamma),
        float(params.lam), max_steps, float(params.trace_cutoff), record_obs, record_act,
    )  # fmt: skip
    if error:
        raise LandmarkRLError(
            f"{target.name}: an observation was NaN; a NaN observation has no bin"
        )
    if record and len(epsilons):
        return Batch(
            steps, returns, success, record_obs[: length + 1].copy(), record_act[:length].copy()
        )
    return Batch(steps, returns, success, None, None)


def reference_run(
    target: ContinuousTarget,
    rule: int,
    params: LearningParams,
    q: np.ndarray,
    landmark: np.ndarray,
    epsilons: np.ndarray,
    rng: np.random.Generator,
    record: bool = False,
) -> Batch:
    """:func:`compiled_run` in plain Python: the reference learner and the Python discretiser
    over the same compiled dynamics (checked against Gymnasium on their own)."""
    if target.kind is None:
        raise LandmarkRLError(f"{target.env_id} has no compiled dynamics")
    _check_q(target, q)
    kind = int(target.kind)
    learner = TabularSarsa(target.n_observations, target.n_actions, rule, params, landmark, q)
    time_limit = dynamics.TIME_LIMIT[kind]
    limit = min(time_limit, int(params.max_steps))
    n = len(epsilons)
    steps, returns, success = episode_outputs(n)
    state = np.zeros(4)
    obs = np.zeros(6)
    n_obs = dynamics.OBS_SIZE[kind]
    observations: list[int] = []
    actions: list[int] = []
    for episode in range(n):
        epsilon = float(epsilons[episode])
        learner.start_episode()
        dynamics.reset_state(kind, rng, state, obs)
        o = target.discretiser.index(obs[:n_obs])
        a = learner.select_action(rng, o, epsilon)
        observations, actions = [o], []
        t, total = 0, 0.0
        while True:
            r, terminated = dynamics.step(kind, state, a, obs)
            o2 = target.discretiser.index(obs[:n_obs])
            total += r
            t += 1
            observations.append(o2)
            actions.append(a)
            a2 = 0 if terminated else learner.select_action(rng, o2, epsilon)
            learner.update(o, a, r, o2, a2, bool(terminated))
            if terminated:
                success[episode] = kind != dynamics.CARTPOLE
                break
            if t >= limit:
                success[episode] = kind == dynamics.CARTPOLE and t >= time_limit
                break
            o, a = o2, a2
        steps[episode] = t
        returns[episode] = total
    q[...] = learner.q_table()
    if record and n:
        return Batch(steps, returns, success, np.array(observations), np.array(actions))
    return Batch(steps, returns, success, None, None)


def python_loop_run(
    target: ContinuousTarget,
    rule: int,
    params: LearningParams,
    q: np.ndarray,
    landmark: np.ndarray,
    epsilons: np.ndarray,
    rng: np.random.Generator,
    record: bool = False,
) -> Batch:
    """Episodes through the env's own ``step`` with the reference learner (any Box env).

    The env is reset with a seed drawn from ``rng`` at every episode, so a batch split into
    pieces gives the same episodes as one batch.
    """
    _check_q(target, q)
    env = target.env
    learner = TabularSarsa(target.n_observations, target.n_actions, rule, params, landmark, q)
    n = len(epsilons)
    steps, returns, success = episode_outputs(n)
    observations: list[int] = []
    actions: list[int] = []
    index = target.discretiser.index
    for episode in range(n):
        epsilon = float(epsilons[episode])
        learner.start_episode()
        raw, _ = env.reset(seed=int(rng.integers(0, 2**31 - 1)))
        o = index(raw)
        a = learner.select_action(rng, o, epsilon)
        observations, actions = [o], []
        t, total = 0, 0.0
        while True:
            raw, r, terminated, truncated, info = env.step(target.env_action(a))
            o2 = index(raw)
            r = float(r)
            total += r
            t += 1
            observations.append(o2)
            actions.append(a)
            a2 = 0 if terminated else learner.select_action(rng, o2, epsilon)
            learner.update(o, a, r, o2, a2, bool(terminated))
            if terminated or truncated or t >= params.max_steps:
                if "is_success" in info:
                    success[episode] = bool(info["is_success"])
                else:
                    success[episode] = bool(terminated) and r > 0
                break
            o, a = o2, a2
        steps[episode] = t
        returns[episode] = total
    q[...] = learner.q_table()
    if record and n:
        return Batch(steps, returns, success, np.array(observations), np.array(actions))
    return Batch(steps, returns, success, None, None)


class ObservationSpace:
    """What an identifier reads of a model, for a discretised env: sizes, and no ground truth
    (no goal or landmark observations are known, so precision and recall are not computable)."""

    def __init__(self, n_observations: int, n_actions: int) -> None:
        self.n_observations = n_observations
        self.n_actions = n_actions
        self.goal_observations = np.zeros(0, dtype=np.int64)
        self.landmark_observations = np.zeros(0, dtype=np.int64)


Runner = Callable[..., Batch]


def learn_continuous(
    target: ContinuousTarget,
    algorithm: str,
    params: LearningParams,
    mask: np.ndarray,
    epsilons: np.ndarray,
    rng: np.random.Generator,
    discovery: Any,
    advance: Callable[[int], None],
) -> dict[str, Any]:
    """All episodes of one run on a continuous target; the parts of a ``LearningResult``.

    Returns a dict with ``steps, returns, success, q, mask, landmark_episodes, discovery,
    cpu, success_rule``.

    Raises:
        LandmarkRLError: ``sarsa_landmark_mdd`` (MDD needs the true observation graph, which a
            discretised env does not have).
    """
    if algorithm == "sarsa_landmark_mdd":
        raise LandmarkRLError(
            f"{target.name}: sarsa_landmark_mdd needs the true observation graph, which a "
            "discretised continuous env does not have; use sarsa_landmark_ddcf"
        )
    rule = rule_of(algorithm)
    runner: Runner
    if target.compiled:
        runner = compiled_run
        success_rule = SUCCESS_RULES[int(target.kind)]  # type: ignore[arg-type]
    else:
        runner = python_loop_run
        success_rule = PYTHON_LOOP_RULE
        if target.env_id not in _said_slow:
            _said_slow.add(target.env_id)
            print(
                f"note: {target.env_id} has no compiled dynamics; its episodes run through the "
                "Gymnasium loop in Python (about 100x slower)",
                file=sys.stderr,
            )
    q = np.zeros((target.n_observations, target.n_actions), dtype=np.float64)
    n = len(epsilons)
    steps, returns, success = episode_outputs(n)
    landmark_episodes = {int(o): 0 for o in np.flatnonzero(mask)}
    stats = None
    cpu = 0.0
    if target.compiled:
        runner(target, rule, params, q, mask, np.empty(0), rng)  # compile outside the timing
    start = 0
    if algorithm in DISCOVERY_ALGORITHMS:
        if discovery is None:
            discovery = DiscoveryParams()
        elif isinstance(discovery, dict):
            discovery = DiscoveryParams(**discovery)
        space: Any = ObservationSpace(target.n_observations, target.n_actions)
        identifier = make_identifier(DISCOVERY_ALGORITHMS[algorithm], space, discovery)
        start = min(int(discovery.episodes), n)
        for episode in range(start):
            t0 = time.process_time()
            batch = runner(
                target, rule, params, q, mask, epsilons[episode : episode + 1], rng, record=True
            )
            cpu += time.process_time() - t0
            steps[episode] = batch.steps[0]
            returns[episode] = batch.returns[0]
            success[episode] = batch.success[0]
            identifier.observe_episode(
                batch.observations, batch.actions, int(batch.steps[0]), bool(batch.success[0])
            )
            mask = identifier.landmark_mask
            advance(1)
        landmark_episodes = {int(o): int(e) for o, e in identifier.landmark_episodes.items()}
        # No ground truth: precision and recall are not computable (NaN), not 0.
        nan = float("nan")
        stats = dataclasses.replace(
            identifier.stats(),
            precision=nan,
            recall=nan,
            precision_with_goals=nan,
            recall_with_goals=nan,
        )
    chunk = max(1, -(-(n - start) // 100))
    for lo in range(start, n, chunk):
        t0 = time.process_time()
        batch = runner(target, rule, params, q, mask, epsilons[lo : lo + chunk], rng)
        cpu += time.process_time() - t0
        hi = lo + len(batch.steps)
        steps[lo:hi], returns[lo:hi], success[lo:hi] = batch.steps, batch.returns, batch.success
        advance(hi - lo)
    return {
        "steps": steps,
        "returns": returns,
        "success": success,
        "q": q,
        "mask": np.asarray(mask, dtype=bool),
        "landmark_episodes": landmark_episodes,
        "discovery": stats,
        "cpu": cpu,
        "success_rule": success_rule,
    }
