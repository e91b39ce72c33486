"""The one tabular model every part of landmark-rl runs on: a finite POMDP (see pomdp.py)."""

from landmark_rl.model.pomdp import (
    MAX_ABS_REWARD,
    MAX_DENSE_ENTRIES,
    PROBABILITY_TOLERANCE,
    FinitePOMDP,
    GridLayout,
    KernelArrays,
    ModelError,
    corridor,
    observation_adjacency,
    sample_row,
)

__all__ = [
    "MAX_ABS_REWARD",
    "MAX_DENSE_ENTRIES",
    "PROBABILITY_TOLERANCE",
    "FinitePOMDP",
    "GridLayout",
    "KernelArrays",
    "ModelError",
    "corridor",
    "observation_adjacency",
    "sample_row",
]
