"""Benchmark of the baselines' kernels against Sarsa(λ)'s: learning steps per CPU second.

Runs ``sarsa_lambda``, ``sarsa_state``, ``sarsa_window`` (k = 2 and 3) and ``qmdp`` on one domain
(default four_rooms, the paper protocol's episodes), interleaved round by round so that a change
of machine load hits every learner alike, and prints each learner's steps per second of learning
CPU (``LearningResult.summary()['steps_per_second']``: compilation excluded) and its ratio to
Sarsa(λ)'s, median over the rounds. The learners take different numbers of steps (their episodes
have different lengths), so steps/s also reflects the per-episode overhead.

Usage::

    .venv/bin/python benchmarks/baselines_speed.py [--domain four_rooms] [--rounds 5]
        [--episodes N]
"""

from __future__ import annotations

import argparse
import statistics

from landmark_rl.agents import LearningParams, learn
from landmark_rl.domains import DEFAULT_EPISODES

LEARNERS = {
    "sarsa_lambda": LearningParams(),
    "sarsa_state": LearningParams(),
    "sarsa_window k=2": LearningParams(window=2),
    "sarsa_window k=3": LearningParams(window=3),
    "qmdp": LearningParams(),
}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--domain", default="four_rooms")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--episodes", type=int, default=None)
    args = parser.parse_args(argv)
    episodes = args.episodes or DEFAULT_EPISODES.get(args.domain, 2000)
    speeds: dict[str, list[float]] = {name: [] for name in LEARNERS}
    for name, params in LEARNERS.items():  # compile (or load) every kernel first
        learn(args.domain, name.split()[0], episodes=2, seed=0, params=params)
    for round_ in range(args.rounds):
        for name, params in LEARNERS.items():
            result = learn(
                args.domain, name.split()[0], episodes=episodes, seed=round_, params=params
            )
            speeds[name].append(result.summary()["steps_per_second"])
    base = statistics.median(speeds["sarsa_lambda"])
    print(f"{args.domain}, {episodes} episodes, {args.rounds} interleaved rounds (median)")
    print(f"{'learner':<18} {'M steps/s':>10} {'/ Sarsa(λ)':>11}")
    for name, values in speeds.items():
        median = statistics.median(values)
        print(f"{name:<18} {median / 1e6:>10.2f} {median / base:>11.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
