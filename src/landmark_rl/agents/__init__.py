"""Learning: Sarsa(λ) and SarsaLandmark in compiled kernels, a plain-Python reference, ``learn()``.

``learn(target, algorithm, ...)`` is the entry point; see :mod:`landmark_rl.agents.api`.
"""

from landmark_rl.agents.api import LearningResult, learn, load_result
from landmark_rl.agents.params import (
    ALGORITHMS,
    DEFAULT_TRACE_CUTOFF,
    DISCOVERY_ALGORITHMS,
    EPSILON_SCHEDULES,
    LearningParams,
)

__all__ = [
    "ALGORITHMS",
    "DEFAULT_TRACE_CUTOFF",
    "DISCOVERY_ALGORITHMS",
    "EPSILON_SCHEDULES",
    "LearningParams",
    "LearningResult",
    "learn",
    "load_result",
]
