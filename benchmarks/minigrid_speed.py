"""Compiled kernel vs the generic Gymnasium loop on the same MiniGrid layout (issue 18).

Both run Sarsa(λ) with the paper's parameters through :func:`landmark_rl.agents.learn`, in this
one process, one after the other: the kernel on the compiled FinitePOMDP, the Gymnasium loop on
the real MiniGrid env (``landmark_rl.domains.minigrid.discrete_env``: the same layout, its views
mapped to the model's observation ids). Rates are steps per CPU second of learning (compilation
of the layout and of the kernel excluded); the Gymnasium loop runs fewer episodes (its early
episodes are the long ones, so its rate is if anything flattered by them being long).

    PYTHONPATH=src python benchmarks/minigrid_speed.py [--target minigrid:MiniGrid-FourRooms-v0]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

#: The issue's acceptance bar: the kernel at least this many times the Gymnasium loop.
REQUIRED_RATIO = 1000.0


def measure(target: str, kernel_episodes: int, gym_episodes: int, repeats: int) -> dict:
    from landmark_rl.agents import learn
    from landmark_rl.domains import minigrid

    started = time.perf_counter()
    layout = minigrid.load_layout(target)
    compile_seconds = time.perf_counter() - started
    learn(layout.model, "sarsa_lambda", episodes=1, seed=0)  # numba compile / cache load
    kernel, gym = [], []
    for seed in range(repeats):
        result = learn(layout.model, "sarsa_lambda", episodes=kernel_episodes, seed=seed)
        kernel.append(result.steps.sum() / result.learning_cpu_seconds)
        env = minigrid.discrete_env(target)
        cpu = time.process_time()
        result = learn(env, "sarsa_lambda", episodes=gym_episodes, seed=seed)
        gym.append(result.steps.sum() / (time.process_time() - cpu))
        env.close()
    k, g = statistics.median(kernel), statistics.median(gym)
    return {
        "target": target,
        "states": layout.model.n_states,
        "observations": layout.model.n_observations,
        "compile_seconds": round(compile_seconds, 2),
        "kernel_steps_per_cpu_second": round(k),
        "gym_steps_per_cpu_second": round(g),
        "ratio": round(k / g, 1),
        "kernel_episodes": kernel_episodes,
        "gym_episodes": gym_episodes,
        "repeats": repeats,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument(
        "--target",
        action="append",
        help="a minigrid: TARGET (repeatable; default: the layouts of experiments/minigrid.toml)",
    )
    parser.add_argument("--kernel-episodes", type=int, default=1000)
    parser.add_argument("--gym-episodes", type=int, default=20)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", action="store_true", help="print one JSON object per layout")
    args = parser.parse_args(argv)
    targets = args.target or [
        "minigrid:MiniGrid-FourRooms-v0?seed=0",
        "minigrid:MiniGrid-MultiRoom-N4-S5-v1?seed=0",
        "minigrid:MiniGrid-DoorKey-6x6-v0?seed=0",
        "minigrid:MiniGrid-LavaCrossingS9N1-v0?seed=0",
    ]
    failed = False
    if not args.json:
        print("| layout | states | kernel steps/CPU s | Gymnasium steps/CPU s | ratio |")
        print("|---|---:|---:|---:|---:|")
    for target in targets:
        row = measure(target, args.kernel_episodes, args.gym_episodes, args.repeats)
        failed |= row["ratio"] < REQUIRED_RATIO
        if args.json:
            print(json.dumps(row))
        else:
            print(
                f"| {target} | {row['states']} | {row['kernel_steps_per_cpu_second']:,} | "
                f"{row['gym_steps_per_cpu_second']:,} | {row['ratio']:,}× |"
            )
    if failed:
        print(f"ratio below {REQUIRED_RATIO:g}× on some layout", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
