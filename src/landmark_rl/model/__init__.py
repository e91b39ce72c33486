"""The one tabular model every part of landmark-rl runs on: a finite POMDP.

* :mod:`~landmark_rl.model.pomdp` — :class:`FinitePOMDP`, its storage and accessors;
* :mod:`~landmark_rl.model.sparse` — building and checking its COO/CSR arrays;
* :mod:`~landmark_rl.model.truth` — its ground truth as plain data (:class:`DomainTruth`) and its
  fingerprint;
* :mod:`~landmark_rl.model.kernel_layout` — :class:`KernelArrays` for compiled code and the
  sampling protocol :func:`sample_row`, with the plain-Python episode start and environment step
  (:func:`sample_start`, :func:`sample_step`);
* :mod:`~landmark_rl.model.parts` — the bundles the constructor takes besides the arrays:
  :class:`ModelNames` (state, action, observation names) and :class:`Presentation` (name, layout,
  model card: what the fingerprint leaves out);
* :mod:`~landmark_rl.model.layout` — :class:`GridLayout`, where a grid world's states are.
"""

from landmark_rl.model.kernel_layout import (
    KernelArrays,
    kernel_arrays,
    sample_row,
    sample_start,
    sample_step,
)
from landmark_rl.model.layout import GridLayout
from landmark_rl.model.parts import ModelNames, Presentation
from landmark_rl.model.pomdp import FinitePOMDP, observation_adjacency
from landmark_rl.model.sparse import (
    MAX_ABS_REWARD,
    MAX_DENSE_ENTRIES,
    PROBABILITY_TOLERANCE,
    ModelError,
)
from landmark_rl.model.truth import DomainTruth

__all__ = [
    "MAX_ABS_REWARD",
    "MAX_DENSE_ENTRIES",
    "PROBABILITY_TOLERANCE",
    "DomainTruth",
    "FinitePOMDP",
    "GridLayout",
    "KernelArrays",
    "ModelError",
    "ModelNames",
    "Presentation",
    "kernel_arrays",
    "observation_adjacency",
    "sample_row",
    "sample_start",
    "sample_step",
]
