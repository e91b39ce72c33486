"""The paper's published numbers, for the report: an alias of :mod:`landmark_rl.paper`.

Everything the report puts "beside ours" comes from there (docs/semantics.md#targets).
"""

from __future__ import annotations

from landmark_rl.paper import (
    ALGORITHM_LABELS,
    DOMAIN_LABELS,
    PAPER_EPISODES,
    PAPER_FIGURE_CLAIMS,
    PAPER_LARGE_DOMAINS,
    PAPER_RUNS,
    PAPER_TABLE1,
    PAPER_TABLE2,
    PAPER_TABLE3,
)

__all__ = [
    "ALGORITHM_LABELS",
    "DOMAIN_LABELS",
    "PAPER_EPISODES",
    "PAPER_FIGURE_CLAIMS",
    "PAPER_LARGE_DOMAINS",
    "PAPER_RUNS",
    "PAPER_TABLE1",
    "PAPER_TABLE2",
    "PAPER_TABLE3",
]
