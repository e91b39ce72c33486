"""mushroom-rl's tabular SARSALambda on our model, run inside its venv (kernel.MUSHROOM_VENV).

Usage: ``python kernel_mushroom_driver.py MODEL.npz N_STEPS`` → prints one JSON line with
``steps`` and ``cpu_seconds``. The .npz holds a FinitePOMDP's arrays (written by
benchmarks/kernel.py), wrapped here as a mushroom-rl ``Environment`` whose state is the
observation (the agent never sees the hidden state). Parameters: the paper's (α = 0.01,
γ = 0.9, λ = 0.9, replacing traces), ε = 0.5 (the first episode's value of the linear schedule).
This process imports nothing from landmark_rl: mushroom-rl pins its own numpy.
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np
from mushroom_rl.algorithms.value import SARSALambda
from mushroom_rl.core import Core, Environment, MDPInfo
from mushroom_rl.policy import EpsGreedy
from mushroom_rl.utils.parameters import Parameter
from mushroom_rl.utils.spaces import Discrete


class POMDPEnvironment(Environment):
    """A finite POMDP (arrays of landmark_rl.model.FinitePOMDP) seen through its observations."""

    def __init__(self, data, horizon, seed=0):
        self.t_cum = np.cumsum(data["transitions"], axis=2)
        self.o_cum = np.cumsum(data["observations"], axis=2)
        self.start_cum = np.cumsum(data["start"])
        self.rewards = data["rewards"]
        self.terminal = data["terminal"]
        self.rng = np.random.default_rng(seed)
        n_actions, _, n_obs = data["observations"].shape
        info = MDPInfo(Discrete(n_obs), Discrete(n_actions), float(data["gamma"]), horizon)
        super().__init__(info)
        self.s = 0

    def _draw(self, cum):
        return min(int(np.searchsorted(cum, self.rng.random(), side="right")), len(cum) - 1)

    def reset(self, state=None):
        self.s = self._draw(self.start_cum)
        return np.array([self._draw(self.o_cum[0, self.s])])

    def step(self, action):
        a = int(action[0])
        s2 = self._draw(self.t_cum[a, self.s])
        o2 = self._draw(self.o_cum[a, s2])
        if self.rewards.ndim == 4:
            r = float(self.rewards[a, self.s, s2, o2])
        else:
            r = float(self.rewards[a, self.s, s2])
        self.s = s2
        return np.array([o2]), r, bool(self.terminal[s2]), {}


def main() -> None:
    path, n_steps = sys.argv[1], int(sys.argv[2])
    data = dict(np.load(path))
    env = POMDPEnvironment(data, horizon=int(data["max_steps"]))
    np.random.seed(0)  # noqa: NPY002 - mushroom-rl's EpsGreedy draws from numpy's global state
    policy = EpsGreedy(epsilon=Parameter(0.5))
    agent = SARSALambda(env.info, policy, Parameter(0.01), lambda_coeff=0.9, trace="replacing")
    core = Core(agent, env)
    start = time.process_time()
    core.learn(n_steps=n_steps, n_steps_per_fit=1, quiet=True)
    cpu = time.process_time() - start
    print(json.dumps({"steps": n_steps, "cpu_seconds": cpu}))


if __name__ == "__main__":
    main()
