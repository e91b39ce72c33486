"""The paper's published numbers (Demir, Çilden & Polat 2019; docs/semantics.md#targets), in one
place.

Everything the report puts "beside ours" comes from here. Domain and algorithm names are the
project's registry names.
"""

from __future__ import annotations

# Table 1 lives with the domains it describes; re-exported here for the report.
from landmark_rl.domains import PAPER_TABLE1  # noqa: F401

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

#: The paper's protocol (§4.2).
PAPER_EPISODES: dict[str, int] = {
    "four_rooms": 2000,
    "zigzag": 10_000,
    "virtual_office": 2000,
    "large_landmark_grid": 10_000,
    "elevator_escape": 10_000,
}
PAPER_RUNS = 50

#: Display names as the paper prints them.
DOMAIN_LABELS: dict[str, str] = {
    "four_rooms": "4 rooms",
    "zigzag": "zigzag",
    "virtual_office": "virtual office",
    "large_landmark_grid": "large landmark grid",
    "elevator_escape": "elevator escape",
}
ALGORITHM_LABELS: dict[str, str] = {
    "sarsa_lambda": "Sarsa(λ)",
    "sarsa_landmark": "SarsaLandmark",
    "sarsa_landmark_mdd": "SarsaLandmark+MDD",
    "sarsa_landmark_ddcf": "SarsaLandmark+DDCF",
    # Not in the paper: the ablation (docs/semantics.md#ablation), SarsaLandmark with an empty
    # landmark set.
    "sarsa_landmark_none": "SarsaLandmark, no landmarks (λ = 1)",
    # Not in the paper: the improved discovery preset (docs/semantics.md#improved-preset).
    "sarsa_landmark_mdd_improved": "SarsaLandmark+MDD (improved)",
    "sarsa_landmark_ddcf_improved": "SarsaLandmark+DDCF (improved)",
}

#: The domains §4.3 calls "the large problems" (where the automatic variants beat SarsaLandmark).
PAPER_LARGE_DOMAINS = ("large_landmark_grid", "elevator_escape")

#: Figures 4 and 5 are bar charts without printed values; the text states only their shape.
PAPER_FIGURE_CLAIMS = {
    "figure4": "DDCF needs much less CPU time than MDD on every domain.",
    "figure5": "DDCF is more precise than MDD on every domain; its recall is generally higher "
    "(recall on large_landmark_grid is low for both).",
}
