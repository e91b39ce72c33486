"""Learning parameters, algorithm names and ε schedules shared by kernels, reference and API."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from landmark_rl.errors import LandmarkRLError
from landmark_rl.paper import DISCOVERY_ENTRIES, LEARN_ALGORITHMS

#: Every algorithm ``learn()`` accepts: the paper's Table 2 in its order, then the ablation
#: ``sarsa_landmark_none`` (SarsaLandmark's rule, eq. (4)–(6), with an empty landmark set, i.e.
#: Sarsa with λ = 1; it separates the effect of λ = 1 from that of the landmarks).
ALGORITHMS = LEARN_ALGORITHMS

#: The ablation: SarsaLandmark without any landmark (never given any, never identifies any).
NO_LANDMARKS_ALGORITHM = "sarsa_landmark_none"

#: Algorithms whose landmarks are identified during learning (by ``landmark_rl.discovery``).
DISCOVERY_ALGORITHMS = {
    name: kind for name, kind in DISCOVERY_ENTRIES.items() if name in ALGORITHMS
}

#: Trace rule codes the kernels understand.
RULE_SARSA_LAMBDA = 0  # eq. (1)–(3)
RULE_SARSA_LANDMARK = 1  # eq. (4)–(6)

#: Default trace cutoff: 0, the exact algorithm (docs/semantics.md#learning). A positive cutoff sets
#: traces below it to zero, an opt-in approximation; see docs/decisions.md#exact-learner.
DEFAULT_TRACE_CUTOFF = 0.0


#: The baselines (docs/semantics.md#baselines): Sarsa(λ) on the true state and on a window of
#: observations, and QMDP, which learns nothing (it uses the model).
BASELINE_ALGORITHMS = ("sarsa_state", "sarsa_window", "qmdp")
#: The algorithms that learn with Sarsa(λ)'s trace rule and take no landmarks.
SARSA_LAMBDA_ALGORITHMS = ("sarsa_lambda", *BASELINE_ALGORITHMS)


def rule_of(algorithm: str) -> int:
    """Trace rule code of an algorithm name (raises LandmarkRLError for unknown names)."""
    check_algorithm(algorithm)
    return RULE_SARSA_LAMBDA if algorithm in SARSA_LAMBDA_ALGORITHMS else RULE_SARSA_LANDMARK


#: The learners that take landmark-order shaping (the landmark learners of the beyond path).
SHAPING_ALGORITHMS: tuple[str, ...] = tuple(
    a
    for a in ALGORITHMS
    if a in ("sarsa_landmark", "sarsa_landmark_mdd", "sarsa_landmark_ddcf")
    or a.startswith(("q_landmark", "sarsa_landmark_memory"))
)
#: The landmark-memory learners, and those of them that identify their landmarks online.
MEMORY_ALGORITHMS: tuple[str, ...] = tuple(
    a for a in ALGORITHMS if a.startswith("sarsa_landmark_memory")
)
ONLINE_MEMORY_ALGORITHMS: tuple[str, ...] = tuple(
    a for a in MEMORY_ALGORITHMS if a.removesuffix("_improved").endswith(("_mdd", "_ddcf"))
)

#: Learning parameters that only some learners read → those learners. Given to any other
#: learner, the value would be accepted and ignored; :func:`check_parameters_apply` refuses it.
PARAMETER_LEARNERS: dict[str, tuple[str, ...]] = {
    "window": ("sarsa_window",),
    "window_actions": ("sarsa_window",),
    "window_cap": ("sarsa_window",),
    "qmdp_epsilon": ("qmdp",),
    "shaping": SHAPING_ALGORITHMS,
    "shaping_scale": SHAPING_ALGORITHMS,
    "memory_split": ONLINE_MEMORY_ALGORITHMS,
    "memory_cap": MEMORY_ALGORITHMS,
    # λ decays the traces of Sarsa(λ)'s and Q(λ)'s rule only (eq. (2)); the landmark rule keeps
    # λ = 1 between landmarks and cuts at them (eq. (5)). QMDP is refused by QMDP_UNUSED.
    "lam": tuple(
        a for a in ALGORITHMS if (a in SARSA_LAMBDA_ALGORITHMS and a != "qmdp") or a == "q_lambda"
    ),
}
#: Why a parameter is ignored by the learners outside its PARAMETER_LEARNERS entry, when the
#: bare "it would be ignored" does not say it.
PARAMETER_IGNORED_BECAUSE = {
    "lam": "the landmark rule keeps λ = 1 between landmarks and cuts traces at them, eq. (5)",
}
#: Learning parameters QMDP does not read: it does not learn (its Q is the MDP's Q*) and acts
#: with ``qmdp_epsilon`` in every episode.
QMDP_UNUSED: tuple[str, ...] = (
    "alpha",
    "lam",
    "epsilon_start",
    "epsilon_end",
    "epsilon_schedule",
    "trace_cutoff",
)


def _short_list(names: tuple[str, ...]) -> str:
    """``names`` joined by commas, a family written ``q_landmark*`` when all of it is there."""
    shown: list[str] = []
    for name in names:
        if any(name.startswith(f"{s.removesuffix('*')}_") for s in shown if s.endswith("*")):
            continue
        family = [a for a in ALGORITHMS if a.startswith(f"{name}_")]
        whole = bool(family) and all(a in names for a in family)
        shown.append(f"{name}*" if whole else name)
    return ", ".join(shown)


def check_parameters_apply(
    algorithm: str, fields: Any, flag: Callable[[str], str] = lambda field: field
) -> None:
    """LandmarkRLError, in one line, when a learning parameter among ``fields`` (names of
    :class:`LearningParams` fields given a value) is one ``algorithm`` does not read.

    Args:
        algorithm: the learner (a name ``learn()`` takes).
        fields: the parameters the user set (for a command line: those given a non-default value).
        flag: how the message spells a field (``--qmdp-epsilon`` on the command line).
    """
    for field in fields:
        if algorithm == "qmdp" and field in QMDP_UNUSED:
            raise LandmarkRLError(
                f"{flag(field)} does not apply to qmdp: it does not learn (its Q is the MDP's Q*) "
                f"and acts with {flag('qmdp_epsilon')} in every episode"
            )
        learners = PARAMETER_LEARNERS.get(field)
        if learners is not None and algorithm not in learners:
            because = PARAMETER_IGNORED_BECAUSE.get(field)
            raise LandmarkRLError(
                f"{flag(field)} applies to {_short_list(learners)} only, not {algorithm} "
                f"(it would be ignored{': ' + because if because else ''})"
            )


def check_algorithm(algorithm: str) -> str:
    """Return ``algorithm`` if it is known, else raise LandmarkRLError listing the known ones."""
    if algorithm not in ALGORITHMS:
        raise LandmarkRLError(
            f"algorithm: unknown algorithm {algorithm!r}; expected one of {', '.join(ALGORITHMS)}"
        )
    return algorithm


def _linear(episode: np.ndarray, n_episodes: int, start: float, end: float) -> np.ndarray:
    # Endpoints are hit exactly: ε = start in the first episode and ε = end in the last one.
    if n_episodes == 1:
        return np.full(episode.shape, start)
    frac = episode / (n_episodes - 1)
    eps = start + (end - start) * frac
    eps[episode == n_episodes - 1] = end
    return eps


def _constant(episode: np.ndarray, n_episodes: int, start: float, end: float) -> np.ndarray:
    return np.full(episode.shape, start, dtype=np.float64)


#: ε schedules by name: ``f(episode_indices, n_episodes, epsilon_start, epsilon_end) -> ε``.
#: Register another one here to make it available to ``LearningParams`` and the CLI.
EPSILON_SCHEDULES: dict[str, Callable[[np.ndarray, int, float, float], np.ndarray]] = {
    "linear": _linear,
    "constant": _constant,
}


def _check_range(name: str, value: Any, lo: float, hi: float, lo_open: bool = False) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise LandmarkRLError(f"{name}: expected a number, got {value!r}") from None
    ok = math.isfinite(x) and (lo < x if lo_open else lo <= x) and x <= hi
    if not ok:
        interval = f"{'(' if lo_open else '['}{lo:g}, {hi:g}]"
        raise LandmarkRLError(f"{name} must lie in {interval}, got {value!r}")
    return x


#: Caps on ``episodes`` and ``max_steps`` (per-episode arrays and recorded trajectories are
#: allocated at these lengths; past them a run would end in a MemoryError).
MAX_EPISODES = 10_000_000
MAX_STEPS = 10_000_000
#: Caps on ``window`` and ``window_cap`` (``sarsa_window``'s table holds window_cap · A values).
MAX_WINDOW = 64
MAX_WINDOW_ROWS = 100_000_000

#: Fields added after results were stored: the spec hash leaves them out at their defaults.
NEW_FIELDS: tuple[str, ...] = ("window", "window_actions", "window_cap", "qmdp_epsilon")
NEW_FIELDS += ("shaping", "shaping_scale", "memory_split", "memory_cap", "memory_start")
#: How the rows of a newly identified landmark start in ``sarsa_landmark_memory``.
MEMORY_SPLITS = ("copy", "zero")
#: How a key (observation, landmark) of the landmark memory starts: as its rows stand
#: (``"table"``: 0, or the split's copy) or, when first used, from the current values of the
#: observation's "no landmark yet" key (``"unsplit"``).
MEMORY_STARTS = ("table", "unsplit")
#: Cap on ``memory_cap`` (the landmark memory holds memory_cap · A values).
MAX_MEMORY_ROWS = 100_000_000


def check_positive_int(name: str, value: Any, cap: int | None = None) -> int:
    """``value`` as an int when it is a positive integer no larger than ``cap``, else one
    LandmarkRLError line naming ``name`` (a field, or a command-line flag)."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or int(value) <= 0:
        raise LandmarkRLError(f"{name} must be a positive integer, got {value!r}")
    if cap is not None and int(value) > cap:
        raise LandmarkRLError(f"{name} is {int(value)}, more than the cap {cap}")
    return int(value)


@dataclass(frozen=True)
class LearningParams:
    """Parameters of Sarsa(λ) and SarsaLandmark (defaults: the paper's §4.2).

    Attributes:
        alpha: step size α in (0, 1].
        gamma: discount γ in [0, 1].
        lam: trace decay λ in [0, 1] (Sarsa(λ) only; SarsaLandmark uses λ = 1, eq. (5)).
        epsilon_start: ε in the first episode, in [0, 1] (the constant ε for ``"constant"``).
        epsilon_end: ε in the last episode, in [0, 1] (ignored by ``"constant"``).
        epsilon_schedule: a name in :data:`EPSILON_SCHEDULES` (``"linear"`` or ``"constant"``).
        episodes: number of episodes, > 0; ``None`` means the domain's default
            (``landmark_rl.domains.DEFAULT_EPISODES``, else 2000).
        max_steps: actions per episode before it is truncated, > 0.
        trace_cutoff: traces below this are set to 0, in [0, 1); 0 (default) is exact, a
            positive value an approximation (see docs/decisions.md#exact-learner).
        window: observations in the table key of ``sarsa_window`` (k ≥ 1; k = 1 is Sarsa(λ)).
        window_actions: ``sarsa_window``'s key also holds the k - 1 actions between them.
        window_cap: most distinct windows (table rows) ``sarsa_window`` may see before it
            stops with an error.
        qmdp_epsilon: ε of every ``qmdp`` episode, in [0, 1] (QMDP does not learn, so it has
            no schedule).
        shaping: landmark-order shaping for SarsaLandmark and the landmark memory
            (docs/semantics.md#beyond-trace-cutting); off by default.
        shaping_scale: Φ of the last landmark is shaping_scale · max|reward| · its mean
            position in successful episodes, ≥ 0.
        memory_split: rows of a landmark identified online start as a copy of the
            "no landmark yet" rows (``"copy"``) or at 0 (``"zero"``).
        memory_cap: most table rows (slots × observations) the landmark memory may hold.
        memory_start: a key (o, landmark) of the landmark memory starts as its row stands
            (``"table"``) or, the first time the learner is in it, as a copy of the current
            values of (o, no landmark yet) (``"unsplit"``).
    """

    alpha: float = 0.01
    gamma: float = 0.9
    lam: float = 0.9
    epsilon_start: float = 0.5
    epsilon_end: float = 0.0
    epsilon_schedule: str = "linear"
    episodes: int | None = None
    max_steps: int = 5000
    trace_cutoff: float = DEFAULT_TRACE_CUTOFF
    window: int = 2
    window_actions: bool = True
    window_cap: int = 1_000_000
    qmdp_epsilon: float = 0.0
    shaping: bool = False
    shaping_scale: float = 1.0
    memory_split: str = "copy"
    memory_cap: int = 2_000_000
    memory_start: str = "table"

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "alpha", _check_range("alpha", self.alpha, 0.0, 1.0, lo_open=True))
        set_(self, "gamma", _check_range("gamma", self.gamma, 0.0, 1.0))
        set_(self, "lam", _check_range("lam", self.lam, 0.0, 1.0))
        set_(self, "epsilon_start", _check_range("epsilon_start", self.epsilon_start, 0.0, 1.0))
        set_(self, "epsilon_end", _check_range("epsilon_end", self.epsilon_end, 0.0, 1.0))
        if (
            not isinstance(self.epsilon_schedule, str)
            or self.epsilon_schedule not in EPSILON_SCHEDULES
        ):
            known = ", ".join(EPSILON_SCHEDULES)
            raise LandmarkRLError(
                f"epsilon_schedule: unknown schedule {self.epsilon_schedule!r}; expected one of "
                f"{known}"
            )
        if self.episodes is not None:
            set_(self, "episodes", check_positive_int("episodes", self.episodes, MAX_EPISODES))
        set_(self, "max_steps", check_positive_int("max_steps", self.max_steps, MAX_STEPS))
        cutoff = _check_range("trace_cutoff", self.trace_cutoff, 0.0, 1.0)
        if cutoff >= 1.0:
            raise LandmarkRLError(f"trace_cutoff must lie in [0, 1), got {self.trace_cutoff!r}")
        set_(self, "trace_cutoff", cutoff)
        set_(self, "window", check_positive_int("window", self.window, MAX_WINDOW))
        if not isinstance(self.window_actions, (bool, np.bool_)):
            raise LandmarkRLError(
                f"window_actions must be true or false, got {self.window_actions!r}"
            )
        set_(self, "window_actions", bool(self.window_actions))
        set_(self, "window_cap", check_positive_int("window_cap", self.window_cap, MAX_WINDOW_ROWS))
        set_(self, "qmdp_epsilon", _check_range("qmdp_epsilon", self.qmdp_epsilon, 0.0, 1.0))
        if not isinstance(self.shaping, (bool, np.bool_)):
            raise LandmarkRLError(f"shaping must be true or false, got {self.shaping!r}")
        set_(self, "shaping", bool(self.shaping))
        set_(self, "shaping_scale", _check_range("shaping_scale", self.shaping_scale, 0.0, 1e6))
        if self.memory_split not in MEMORY_SPLITS:
            raise LandmarkRLError(
                f"memory_split: expected one of {', '.join(MEMORY_SPLITS)}, got "
                f"{self.memory_split!r}"
            )
        set_(self, "memory_cap", check_positive_int("memory_cap", self.memory_cap, MAX_MEMORY_ROWS))
        if self.memory_start not in MEMORY_STARTS:
            raise LandmarkRLError(
                f"memory_start: expected one of {', '.join(MEMORY_STARTS)}, got "
                f"{self.memory_start!r}"
            )

    def epsilons(self, n_episodes: int | None = None) -> np.ndarray:
        """ε of every episode 0..n-1 (float64 array), from the schedule."""
        n = (self.episodes or 2000) if n_episodes is None else int(n_episodes)
        schedule = EPSILON_SCHEDULES[self.epsilon_schedule]
        eps = np.asarray(
            schedule(np.arange(n, dtype=np.float64), n, self.epsilon_start, self.epsilon_end),
            dtype=np.float64,
        )
        return np.clip(eps, 0.0, 1.0)

    def replace(self, **changes: Any) -> LearningParams:
        """A copy with some fields changed (validated again)."""
        fields = asdict(self)
        fields.update(changes)
        return LearningParams(**fields)

    def to_dict(self) -> dict[str, Any]:
        """The parameters as plain JSON-able data."""
        return asdict(self)
