"""Continuous Gymnasium spaces by discretisation (docs/continuous.md).

A ``gym:<id>`` TARGET with a ``Box`` observation space (or options ``?observe=0,2&bins=10``)
is a :class:`~landmark_rl.continuous.target.ContinuousTarget`: its observations binned by a
:class:`~landmark_rl.continuous.discretise.Discretiser` into one finite observation set, with
hidden dimensions making it partially observable. CartPole-v1, MountainCar-v0 and Acrobot-v1
have compiled dynamics (:mod:`landmark_rl.continuous.dynamics`) for the learning kernel of
:mod:`landmark_rl.agents.continuous`.
"""

from landmark_rl.continuous.discretise import Discretiser
from landmark_rl.continuous.target import DEFAULT_DISCRETISATION, ContinuousTarget

__all__ = ["DEFAULT_DISCRETISATION", "ContinuousTarget", "Discretiser"]
