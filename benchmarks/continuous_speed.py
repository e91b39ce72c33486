"""Benchmark: compiled continuous episodes against the Gymnasium loop on CartPole, in one run.

For each target (the plain ``gym:CartPole-v1`` default discretisation and a small masked one),
three speeds in steps per CPU second:

- ``compiled``: Sarsa(λ) learning in :func:`landmark_rl.agents.continuous.compiled_run`;
- ``gym_loop``: the same learning through Gymnasium's ``env.step`` in Python
  (:func:`landmark_rl.agents.continuous.python_loop_run`, the reference learner, which updates
  every (observation, action) pair's trace per step);
- ``gym_step_only``: Gymnasium's ``env.step`` with random actions and the discretisation, no
  learning at all (the ceiling of any Python loop over Gymnasium).

The ratio compiled / gym_loop is the acceptance number (≥ 200); compiled / gym_step_only is
printed too. Usage::

    .venv/bin/python benchmarks/continuous_speed.py [--episodes 2000] [--gym-seconds 5] [--json F]
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from landmark_rl.agents.api import make_gym_env
from landmark_rl.agents.continuous import compiled_run, python_loop_run
from landmark_rl.agents.params import RULE_SARSA_LAMBDA, LearningParams

TARGETS = ("gym:CartPole-v1", "gym:CartPole-v1?observe=0,2&bins=10")


def _timed(run, target, params, epsilons, seed):
    q = np.zeros((target.n_observations, target.n_actions))
    mask = np.zeros(target.n_observations, dtype=bool)
    t0 = time.process_time()
    batch = run(target, RULE_SARSA_LAMBDA, params, q, mask, epsilons, np.random.default_rng(seed))
    cpu = time.process_time() - t0
    return int(batch.steps.sum()), cpu


def _gym_step_only(target, seconds: float) -> tuple[int, float]:
    env = target.env
    rng = np.random.default_rng(0)
    steps = 0
    t0 = time.process_time()
    env.reset(seed=0)
    while time.process_time() - t0 < seconds:
        obs, _, terminated, truncated, _ = env.step(int(rng.integers(target.n_actions)))
        target.discretiser.index(obs)
        steps += 1
        if terminated or truncated:
            env.reset()
    return steps, time.process_time() - t0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=2000, help="compiled episodes")
    parser.add_argument("--gym-seconds", type=float, default=5.0, help="CPU budget per gym loop")
    parser.add_argument("--json", help="also write the numbers to this JSON file")
    args = parser.parse_args(argv)
    params = LearningParams()
    rows = []
    for name in TARGETS:
        target = make_gym_env(name)
        compiled_run(target, RULE_SARSA_LAMBDA, params, np.zeros((target.n_observations,
                     target.n_actions)), np.zeros(target.n_observations, bool), np.empty(0),
                     np.random.default_rng(0))  # fmt: skip
        c_steps, c_cpu = _timed(compiled_run, target, params, params.epsilons(args.episodes), 1)
        # As many Gymnasium-loop episodes as fit the budget (first ones: short, untrained).
        g_steps, g_cpu, n = 0, 0.0, 1
        while g_cpu < args.gym_seconds:
            g_steps, g_cpu = _timed(python_loop_run, target, params, params.epsilons(n), 1)
            n *= 2
        s_steps, s_cpu = _gym_step_only(target, args.gym_seconds)
        row = {
            "target": name,
            "observations": target.n_observations,
            "compiled_steps_per_s": c_steps / c_cpu,
            "gym_loop_steps_per_s": g_steps / g_cpu,
            "gym_step_only_steps_per_s": s_steps / s_cpu,
        }
        row["ratio_vs_gym_loop"] = row["compiled_steps_per_s"] / row["gym_loop_steps_per_s"]
        row["ratio_vs_gym_step_only"] = (
            row["compiled_steps_per_s"] / row["gym_step_only_steps_per_s"]
        )
        rows.append(row)
        print(
            f"{name}: O={row['observations']}  compiled {row['compiled_steps_per_s']:,.0f}/s  "
            f"gym loop {row['gym_loop_steps_per_s']:,.0f}/s  "
            f"gym step only {row['gym_step_only_steps_per_s']:,.0f}/s  "
            f"ratio {row['ratio_vs_gym_loop']:,.0f}x (vs step only "
            f"{row['ratio_vs_gym_step_only']:,.1f}x)"
        )
    if args.json:
        with open(args.json, "w", encoding="utf-8") as handle:
            json.dump(rows, handle, indent=2)
    # The acceptance target: the plain default discretisation.
    return 0 if rows[0]["ratio_vs_gym_loop"] >= 200 else 1


if __name__ == "__main__":
    raise SystemExit(main())
