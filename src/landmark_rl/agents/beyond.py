"""Learners beyond trace cutting: Q(λ), Q(λ) with landmarks, landmark memory, order shaping.

:func:`learn_beyond` is the path of ``learn()`` for the algorithms of :data:`BEYOND_ALGORITHMS`
and for SarsaLandmark with ``shaping = True``. Landmarks are given (the model's designer
landmarks unless the caller names others), none, or identified online by MDD/DDCF: the first
``discovery.episodes`` episodes run one at a time, recorded, and the identifier sees each; the
rest run in one compiled batch (one at a time when shaping, whose potential follows every
successful episode). The rules are in docs/semantics.md#beyond-trace-cutting.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from landmark_rl.agents.beyond_kernel import beyond_kernel
from landmark_rl.agents.params import LearningParams
from landmark_rl.agents.reference import episode_outputs
from landmark_rl.agents.shaping import LandmarkOrder
from landmark_rl.discovery import DiscoveryParams, make_identifier
from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP


@dataclass(frozen=True)
class BeyondConfig:
    """How one algorithm name runs in :func:`beyond_kernel`.

    Attributes:
        q_learning: Watkins's Q(λ) (max target, traces cut after exploratory actions).
        landmark_cut: traces cut at landmarks and λ = 1 (SarsaLandmark's eq. (5)).
        memory: table key (observation, last landmark of the episode).
        landmarks: ``"given"``, ``"none"`` or ``"online"``.
        identifier: ``"mdd"`` / ``"ddcf"`` for online landmarks.
        preset: discovery preset used when the caller gives no ``DiscoveryParams``.
    """

    q_learning: bool
    landmark_cut: bool
    memory: bool
    landmarks: str
    identifier: str | None = None
    preset: str = "paper"


def _online(base: str, q_learning: bool, memory: bool) -> dict[str, BeyondConfig]:
    out = {}
    for kind in ("mdd", "ddcf"):
        for preset in ("paper", "improved"):
            name = f"{base}_{kind}" + ("" if preset == "paper" else f"_{preset}")
            out[name] = BeyondConfig(q_learning, True, memory, "online", kind, preset)
    return out


#: Every algorithm of this module → how it runs (names as in landmark_rl.paper.ALGORITHMS).
BEYOND_ALGORITHMS: dict[str, BeyondConfig] = {
    "q_lambda": BeyondConfig(True, False, False, "none"),
    "q_landmark": BeyondConfig(True, True, False, "given"),
    **_online("q_landmark", True, False),
    "sarsa_landmark_memory": BeyondConfig(False, True, True, "given"),
    **_online("sarsa_landmark_memory", False, True),
}

#: The entries of this module that identify landmarks online → their discovery preset. As for
#: SarsaLandmark's ``*_improved`` entries, a spec's [discovery] values apply to them with the
#: preset's changes on top (``experiments.spec.discovery_params``); ``learn()`` without
#: ``discovery`` uses the preset alone.
ONLINE_PRESETS: dict[str, str] = {
    name: config.preset
    for name, config in BEYOND_ALGORITHMS.items()
    if config.landmarks == "online"
}

#: SarsaLandmark's algorithms that take this path when ``shaping`` is on.
_SHAPED_SARSA_LANDMARK = {
    "sarsa_landmark": BeyondConfig(False, True, False, "given"),
    "sarsa_landmark_mdd": BeyondConfig(False, True, False, "online", "mdd"),
    "sarsa_landmark_ddcf": BeyondConfig(False, True, False, "online", "ddcf"),
}


def beyond_config(algorithm: str, params: LearningParams) -> BeyondConfig | None:
    """The configuration of ``algorithm`` on this path, or ``None`` when it runs elsewhere."""
    if algorithm in BEYOND_ALGORITHMS:
        return BEYOND_ALGORITHMS[algorithm]
    if params.shaping and algorithm in _SHAPED_SARSA_LANDMARK:
        return _SHAPED_SARSA_LANDMARK[algorithm]
    return None


class _Memory:
    """The Q table over (landmark slot, observation) and the slots of the landmarks."""

    def __init__(self, algorithm: str, model: FinitePOMDP, params: LearningParams, memory: bool):
        self.algorithm = algorithm
        self.n_o, self.n_a = model.n_observations, model.n_actions
        self.memory = memory
        self.split = params.memory_split
        self.cap = params.memory_cap
        self.slot_of = np.zeros(self.n_o, dtype=np.int64)
        self.slot_obs = [-1]  # slot → its landmark observation (slot 0: none)
        self.q = np.zeros((self.n_o, self.n_a), dtype=np.float64)
        self.used = np.zeros(self.n_o, dtype=np.bool_)  # keys entered (memory_start)

    @property
    def n_slots(self) -> int:
        return len(self.slot_obs)

    def add_landmarks(self, mask: np.ndarray) -> None:
        """Give a slot to every landmark of ``mask`` that has none; with memory, its rows start
        as a copy of the "no landmark yet" rows (``memory_split = "copy"``) or at 0."""
        new = [int(o) for o in np.flatnonzero(mask) if self.slot_of[o] == 0]
        if not new:
            return
        if self.memory:
            rows = (self.n_slots + len(new)) * self.n_o
            if rows > self.cap:
                raise LandmarkRLError(
                    f"{self.algorithm}: the landmark memory needs {rows} table rows "
                    f"({self.n_slots + len(new) - 1} landmarks x {self.n_o} observations), more "
                    f"than memory_cap = {self.cap}"
                )
            base = self.q[: self.n_o]
            block = base.copy() if self.split == "copy" else np.zeros_like(base)
            self.q = np.ascontiguousarray(np.concatenate([self.q] + [block] * len(new)))
            self.used = np.concatenate([self.used, np.zeros(len(new) * self.n_o, dtype=np.bool_)])
        for o in new:
            self.slot_of[o] = self.n_slots
            self.slot_obs.append(o)


def _run(config, params, model, mask, memory, phi, epsilons, rng, alpha, record, max_steps=None):
    cap = params.max_steps if max_steps is None else max_steps
    decay = params.gamma if config.landmark_cut else params.gamma * params.lam
    rec_o = np.empty(cap + 1 if record else 0, dtype=np.int64)
    rec_a = np.empty(cap if record else 0, dtype=np.int64)
    steps, returns, success, length = beyond_kernel(
        rng, model.kernel_arrays, np.ascontiguousarray(mask, dtype=np.bool_), memory.slot_of,
        np.ascontiguousarray(phi, dtype=np.float64), memory.q.reshape(-1),
        np.ascontiguousarray(epsilons, dtype=np.float64), bool(config.q_learning),
        bool(config.landmark_cut), bool(config.memory), float(alpha), float(params.gamma),
        float(decay), int(cap), float(params.trace_cutoff), rec_o, rec_a,
        bool(config.memory and params.memory_start == "unsplit"), memory.used,
    )  # fmt: skip
    if not record:
        return steps, returns, success, None, None
    return steps, returns, success, rec_o[: length + 1].copy(), rec_a[:length].copy()


def learn_beyond(
    model: FinitePOMDP,
    algorithm: str,
    config: BeyondConfig,
    params: LearningParams,
    mask: np.ndarray,
    landmarks_given: bool,
    epsilons: np.ndarray,
    rng: np.random.Generator,
    discovery: Any,
    advance: Any,
) -> dict[str, Any]:
    """Run ``algorithm`` on ``model``; returns the fields of its ``LearningResult`` as a dict.

    Args:
        mask: the given landmarks (used when ``config.landmarks == "given"``).
        landmarks_given: the caller named landmarks (refused for ``none`` / ``online``).
        discovery: ``DiscoveryParams``, a dict of them, or ``None`` (the config's preset).
    """
    if landmarks_given and config.landmarks != "given":
        what = "runs without landmarks" if config.landmarks == "none" else "identifies its own"
        raise LandmarkRLError(f"landmarks: {algorithm} {what}; do not pass any")
    n = len(epsilons)
    memory = _Memory(algorithm, model, params, config.memory)
    order = LandmarkOrder(1)
    identifier = None
    n_online = 0
    if config.landmarks == "online":
        if discovery is None:
            discovery = DiscoveryParams.preset(config.preset)
        elif isinstance(discovery, dict):
            discovery = DiscoveryParams(**discovery)
        assert config.identifier is not None
        identifier = make_identifier(config.identifier, model, discovery)
        n_online = min(int(discovery.episodes), n)
        mask = np.zeros(model.n_observations, dtype=bool)
    elif config.landmarks == "none":
        mask = np.zeros(model.n_observations, dtype=bool)
    mask = np.asarray(mask, dtype=bool).copy()
    memory.add_landmarks(mask)
    order.grow(memory.n_slots)
    scale = params.shaping_scale * max(model.max_abs_reward, 1e-300)
    steps, returns, success = episode_outputs(n)
    # Compile (or load) outside the timed learning CPU.
    _run(config, params, model, mask, memory, np.zeros(memory.n_slots), np.empty(0), rng, 0.0, True)
    cpu = 0.0
    episode = 0
    while episode < n:
        if params.shaping or episode < n_online:
            phi = order.potential(scale) if params.shaping else np.zeros(memory.n_slots)
            t0 = time.process_time()
            st, rt, sc, obs, acts = _run(
                config, params, model, mask, memory, phi, epsilons[episode : episode + 1], rng,
                params.alpha, True,
            )  # fmt: skip
            cpu += time.process_time() - t0
            steps[episode], returns[episode], success[episode] = st[0], rt[0], sc[0]
            assert obs is not None
            if params.shaping and sc[0]:
                # The landmarks this episode ran with, before the identifier adds any.
                order.observe([int(memory.slot_of[o]) for o in obs if mask[o]])
            if identifier is not None and episode < n_online:
                identifier.observe_episode(obs, acts, int(st[0]), bool(sc[0]))
                current = identifier.landmark_mask
                mask = np.array(current() if callable(current) else current, dtype=bool)
                memory.add_landmarks(mask)
                order.grow(memory.n_slots)
            advance(1)
            episode += 1
            continue
        phi = np.zeros(memory.n_slots)
        t0 = time.process_time()
        st, rt, sc, _, _ = _run(
            config, params, model, mask, memory, phi, epsilons[episode:], rng, params.alpha, False
        )
        cpu += time.process_time() - t0
        steps[episode:], returns[episode:], success[episode:] = st, rt, sc
        advance(n - episode)
        episode = n
    if identifier is not None:
        landmark_episodes = {int(o): int(e) for o, e in dict(identifier.landmark_episodes).items()}
        stats = identifier.stats()
    else:
        landmark_episodes = {int(o): 0 for o in np.flatnonzero(mask)}
        stats = None
    frozen_q, frozen_mask = memory.q.copy(), mask.copy()
    frozen = _Memory(algorithm, model, params, config.memory)
    frozen.slot_of, frozen.slot_obs = memory.slot_of.copy(), list(memory.slot_obs)
    frozen_used = memory.used.copy()

    def evaluate(n_eval: int, eval_rng: np.random.Generator, max_steps: int):
        frozen.q, frozen.used = frozen_q.copy(), frozen_used.copy()
        out = _run(
            config, params, model, frozen_mask, frozen, np.zeros(frozen.n_slots),
            np.zeros(n_eval), eval_rng, 0.0, False, max_steps,
        )  # fmt: skip
        return out[0], out[2]

    return {
        "steps": steps,
        "returns": returns,
        "success": success,
        "q": memory.q,
        "mask": mask,
        "landmark_episodes": landmark_episodes,
        "discovery": stats,
        "cpu": cpu,
        "rows": "landmark_memory" if config.memory else "observations",
        "evaluator": evaluate,
        "landmark_slots": np.array(memory.slot_obs, dtype=np.int64),
        "landmark_order": order if params.shaping else None,
    }
