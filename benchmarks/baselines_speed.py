"""Benchmark of the baselines' kernels against Sarsa(λ)'s: learning steps per CPU second.

Runs ``sarsa_lambda``, ``sarsa_state``, ``sarsa_window`` (k = 2 and 3) and ``qmdp`` on one domain
(default four_rooms, the paper protocol's episodes), interleaved round by round so that a change
of machine load hits every learner alike, and prints each learner's steps per second of learning
CPU (``LearningResult.summary()['steps_per_second']``: compilation excluded) and its ratio to
Sarsa(λ)'s, median over the rounds, and whether it is within 2× of Sarsa(λ)'s (ratio ≥ 0.5).
``sarsa_window`` runs on each of its two bit-identical kernels (the default marked ``*``). The
learners take different numbers of steps (their episodes have different lengths), so steps/s
also reflects the per-episode overhead.

Usage::

    .venv/bin/python benchmarks/baselines_speed.py [--domain four_rooms] [--rounds 5]
        [--episodes N]
"""

from __future__ import annotations

import argparse
import statistics

from landmark_rl.agents import LearningParams, history, learn
from landmark_rl.domains import DEFAULT_EPISODES

#: name → (algorithm, parameters, sarsa_window's kernel or None).
LEARNERS = {
    "sarsa_lambda": ("sarsa_lambda", LearningParams(), None),
    "sarsa_state": ("sarsa_state", LearningParams(), None),
    **{
        f"sarsa_window k={k} {kernel}": ("sarsa_window", LearningParams(window=k), kernel)
        for k in (2, 3)
        for kernel in history.HISTORY_KERNELS
    },
    "qmdp": ("qmdp", LearningParams(), None),
}


def run(domain: str, learner: str, episodes: int, seed: int):
    """``learn`` for one learner; sarsa_window on the learner's kernel (the default swapped)."""
    algorithm, params, kernel = LEARNERS[learner]
    default = history.DEFAULT_HISTORY_KERNEL
    history.DEFAULT_HISTORY_KERNEL = kernel or default
    try:
        return learn(domain, algorithm, episodes=episodes, seed=seed, params=params)
    finally:
        history.DEFAULT_HISTORY_KERNEL = default


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--domain", default="four_rooms")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--episodes", type=int, default=None)
    args = parser.parse_args(argv)
    episodes = args.episodes or DEFAULT_EPISODES.get(args.domain, 2000)
    speeds: dict[str, list[float]] = {name: [] for name in LEARNERS}
    for name in LEARNERS:  # compile (or load) every kernel first
        run(args.domain, name, 2, 0)
    for round_ in range(args.rounds):
        for name in LEARNERS:
            speeds[name].append(
                run(args.domain, name, episodes, round_).summary()["steps_per_second"]
            )
    base = statistics.median(speeds["sarsa_lambda"])
    print(f"{args.domain}, {episodes} episodes, {args.rounds} interleaved rounds (median)")
    print(f"{'learner':<27} {'M steps/s':>10} {'/ Sarsa(λ)':>11} {'within 2×':>10}")
    for name, values in speeds.items():
        median = statistics.median(values)
        kernel = LEARNERS[name][2]
        label = name + (" *" if kernel == history.DEFAULT_HISTORY_KERNEL else "")
        within = "yes" if median / base >= 0.5 else "no"
        print(f"{label:<27} {median / 1e6:>10.2f} {median / base:>11.3f} {within:>10}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
