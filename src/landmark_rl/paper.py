"""The paper's published facts (Demir, Çilden & Polat 2019; docs/semantics.md#targets).

The bottom layer: it imports nothing from the project. Two registries name everything else:

- :data:`DOMAINS`, one :class:`DomainEntry` per paper domain (name, Gymnasium id, episodes per run,
  Table 1 row, label), in the paper's order — the order that seeds runs
  (docs/decisions.md#seeding). The builders live with the domains
  (``landmark_rl.domains``), keyed by these names.
- :data:`ALGORITHMS`, one :class:`AlgorithmEntry` per algorithm entry of a sweep, in seeding order:
  the paper's four, then the ablation, then the improved-preset entries (appended, never
  inserted, so existing runs keep their seeds).

The flat tables below (``PAPER_TABLE1``, ``PAPER_EPISODES``, ...) are derived from them; the old
names elsewhere (``domains.DEFAULT_EPISODES``, ``experiments.spec.ALGORITHM_TABLE``, ...) are
aliases of these.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class DomainEntry:
    """One of the paper's five domains."""

    name: str
    #: Gymnasium id registered by ``landmark_rl.env``.
    gym_id: str
    #: Episodes per run in the paper's protocol (§4.2).
    episodes: int
    #: Table 1: states, actions, observations, landmark states (goal states included).
    states: int
    actions: int
    observations: int
    landmarks: int
    #: The domain's name as the paper prints it.
    label: str

    @property
    def table1(self) -> dict[str, int]:
        return {
            "states": self.states,
            "actions": self.actions,
            "observations": self.observations,
            "landmarks": self.landmarks,
        }


@dataclass(frozen=True)
class AlgorithmEntry:
    """One algorithm entry of a sweep."""

    name: str
    label: str
    #: The algorithm ``learn()`` runs (differs from ``name`` for preset entries).
    learner: str
    #: Landmark identifier it runs (``"mdd"``, ``"ddcf"``) or ``None``.
    identifier: str | None = None
    #: Discovery preset (``"paper"``, ``"improved"``) of a discovery entry, else ``None``.
    preset: str | None = None
    #: A column of the paper's Table 2.
    in_paper: bool = False
    #: ``LearningParams`` fields this entry sets over the spec's [learning] (name, value).
    learning: tuple[tuple[str, Any], ...] = ()


DOMAINS: tuple[DomainEntry, ...] = (
    DomainEntry("four_rooms", "landmark_rl/FourRooms-v0", 2000, 404, 4, 40, 4, "4 rooms"),
    DomainEntry("zigzag", "landmark_rl/Zigzag-v0", 10_000, 403, 4, 40, 4, "zigzag"),
    DomainEntry(
        "virtual_office", "landmark_rl/VirtualOffice-v0", 2000, 262, 4, 40, 4, "virtual office"
    ),
    DomainEntry(
        "large_landmark_grid",
        "landmark_rl/LargeLandmarkGrid-v0",
        10_000,
        1148,
        4,
        107,
        50,
        "large landmark grid",
    ),
    DomainEntry(
        "elevator_escape",
        "landmark_rl/ElevatorEscape-v0",
        10_000,
        674,
        5,
        245,
        12,
        "elevator escape",
    ),
)

ALGORITHMS: tuple[AlgorithmEntry, ...] = (
    AlgorithmEntry("sarsa_lambda", "Sarsa(λ)", "sarsa_lambda", in_paper=True),
    AlgorithmEntry("sarsa_landmark", "SarsaLandmark", "sarsa_landmark", in_paper=True),
    AlgorithmEntry(
        "sarsa_landmark_mdd", "SarsaLandmark+MDD", "sarsa_landmark_mdd", "mdd", "paper", True
    ),
    AlgorithmEntry(
        "sarsa_landmark_ddcf", "SarsaLandmark+DDCF", "sarsa_landmark_ddcf", "ddcf", "paper", True
    ),
    # Not in the paper: the ablation (docs/semantics.md#ablation), SarsaLandmark with an empty
    # landmark set.
    AlgorithmEntry(
        "sarsa_landmark_none", "SarsaLandmark, no landmarks (λ = 1)", "sarsa_landmark_none"
    ),
    # Not in the paper: the improved discovery preset (docs/semantics.md#improved-preset).
    AlgorithmEntry(
        "sarsa_landmark_mdd_improved",
        "SarsaLandmark+MDD (improved)",
        "sarsa_landmark_mdd",
        "mdd",
        "improved",
    ),
    AlgorithmEntry(
        "sarsa_landmark_ddcf_improved",
        "SarsaLandmark+DDCF (improved)",
        "sarsa_landmark_ddcf",
        "ddcf",
        "improved",
    ),
    # Not in the paper: baselines that put the others in context (docs/semantics.md#baselines).
    AlgorithmEntry("sarsa_state", "Sarsa(λ) on the true state", "sarsa_state"),
    AlgorithmEntry("sarsa_window", "Sarsa(λ), window k = 2", "sarsa_window"),
    AlgorithmEntry(
        "sarsa_window_3", "Sarsa(λ), window k = 3", "sarsa_window", learning=(("window", 3),)
    ),
    AlgorithmEntry("qmdp", "QMDP (known model)", "qmdp"),
    # Not in the paper: beyond trace cutting (docs/semantics.md#beyond-trace-cutting), the
    # paper's future work. The *_mdd/*_ddcf entries identify landmarks online themselves.
    *(
        AlgorithmEntry(name, label, name)
        for name, label in (
            ("q_lambda", "Watkins's Q(λ)"),
            ("q_landmark", "Q(λ) with landmarks"),
            ("q_landmark_mdd", "Q(λ) with landmarks + MDD"),
            ("q_landmark_ddcf", "Q(λ) with landmarks + DDCF"),
            ("q_landmark_mdd_improved", "Q(λ) with landmarks + MDD (improved)"),
            ("q_landmark_ddcf_improved", "Q(λ) with landmarks + DDCF (improved)"),
            ("sarsa_landmark_memory", "Landmark memory"),
            ("sarsa_landmark_memory_mdd", "Landmark memory + MDD"),
            ("sarsa_landmark_memory_ddcf", "Landmark memory + DDCF"),
            ("sarsa_landmark_memory_mdd_improved", "Landmark memory + MDD (improved)"),
            ("sarsa_landmark_memory_ddcf_improved", "Landmark memory + DDCF (improved)"),
        )
    ),
    AlgorithmEntry(
        "sarsa_landmark_shaped",
        "SarsaLandmark, order shaping",
        "sarsa_landmark",
        learning=(("shaping", True),),
    ),
    AlgorithmEntry(
        "sarsa_landmark_memory_shaped",
        "Landmark memory, order shaping",
        "sarsa_landmark_memory",
        learning=(("shaping", True),),
    ),
)

#: Domain names in the paper's (and the seeding) order.
DOMAIN_NAMES: tuple[str, ...] = tuple(d.name for d in DOMAINS)
#: Table 1 of the paper: sizes and landmark states (goal states included).
PAPER_TABLE1: dict[str, dict[str, int]] = {d.name: d.table1 for d in DOMAINS}
#: Episodes per run in the paper's protocol (§4.2).
PAPER_EPISODES: dict[str, int] = {d.name: d.episodes for d in DOMAINS}
#: Runs per (domain, algorithm) cell in the paper.
PAPER_RUNS = 50
GYM_IDS: dict[str, str] = {d.name: d.gym_id for d in DOMAINS}
#: Display names as the paper prints them.
DOMAIN_LABELS: dict[str, str] = {d.name: d.label for d in DOMAINS}

#: Every algorithm entry of a sweep, in seeding order.
ALGORITHM_NAMES: tuple[str, ...] = tuple(a.name for a in ALGORITHMS)
#: The algorithms ``learn()`` accepts (entries that are their own learner).
LEARN_ALGORITHMS: tuple[str, ...] = tuple(a.name for a in ALGORITHMS if a.learner == a.name)
ALGORITHM_LABELS: dict[str, str] = {a.name: a.label for a in ALGORITHMS}
#: Entries that run a landmark identifier → its kind (``"mdd"`` / ``"ddcf"``).
DISCOVERY_ENTRIES: dict[str, str] = {a.name: a.identifier for a in ALGORITHMS if a.identifier}
#: Discovery presets an entry can run with.
DISCOVERY_PRESETS: tuple[str, ...] = ("paper", "improved")
#: Preset entries → (algorithm ``learn`` runs, preset).
PRESET_ENTRIES: dict[str, tuple[str, str]] = {
    a.name: (a.learner, a.preset)
    for a in ALGORITHMS
    if a.preset is not None and a.preset != "paper"
}

#: Table 2: mean steps per episode over all episodes of a run, (mean, 95% CI half-width), 50 runs.
PAPER_TABLE2: dict[str, dict[str, tuple[float, float]]] = {
    "four_rooms": {
        "sarsa_lambda": (84.54, 6.69),
        "sarsa_landmark": (71.25, 4.92),
        "sarsa_landmark_mdd": (72.22, 5.11),
        "sarsa_landmark_ddcf": (70.55, 5.30),
    },
    "zigzag": {
        "sarsa_lambda": (3006.68, 30.34),
        "sarsa_landmark": (335.79, 8.10),
        "sarsa_landmark_mdd": (593.43, 10.63),
        "sarsa_landmark_ddcf": (455.25, 10.45),
    },
    "virtual_office": {
        "sarsa_lambda": (150.08, 8.29),
        "sarsa_landmark": (48.76, 2.45),
        "sarsa_landmark_mdd": (85.21, 7.73),
        "sarsa_landmark_ddcf": (61.83, 5.27),
    },
    "large_landmark_grid": {
        "sarsa_lambda": (1543.29, 12.89),
        "sarsa_landmark": (621.79, 4.43),
        "sarsa_landmark_mdd": (416.45, 3.70),
        "sarsa_landmark_ddcf": (419.88, 3.66),
    },
    "elevator_escape": {
        "sarsa_lambda": (963.70, 14.64),
        "sarsa_landmark": (412.35, 7.20),
        "sarsa_landmark_mdd": (376.78, 5.97),
        "sarsa_landmark_ddcf": (379.10, 6.00),
    },
}

#: Table 3: number of concepts the DD search uses (MDD: |C|, DDCF: |C_f|).
PAPER_TABLE3: dict[str, dict[str, int]] = {
    "four_rooms": {"mdd": 37, "ddcf": 15},
    "zigzag": {"mdd": 37, "ddcf": 11},
    "virtual_office": {"mdd": 30, "ddcf": 11},
    "large_landmark_grid": {"mdd": 104, "ddcf": 53},
    "elevator_escape": {"mdd": 59, "ddcf": 31},
}

#: The domains §4.3 calls "the large problems" (where the automatic variants beat SarsaLandmark).
PAPER_LARGE_DOMAINS = ("large_landmark_grid", "elevator_escape")

#: Figures 4 and 5 are bar charts without printed values; the text states only their shape.
PAPER_FIGURE_CLAIMS = {
    "figure4": "DDCF needs much less CPU time than MDD on every domain.",
    "figure5": "DDCF is more precise than MDD on every domain; its recall is generally higher "
    "(recall on large_landmark_grid is low for both).",
}
