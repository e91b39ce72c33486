"""``make bench``: speed of the learning kernels against plain numpy and mushroom-rl.

Prints one table: steps per CPU second (one core) of our compiled kernel (both algorithms, full
runs with the paper's parameters), of a plain Python + numpy implementation and of mushroom-rl's
tabular ``SARSALambda`` (in benchmarks/.venv-mushroom, created on first use), with the ratios
and the targets; then, on every paper domain and rule, every exact kernel (the default now and
before issue 17 among them) beside the no-learning floor measured in the same run (same
simulation and ε-greedy policy, no update: benchmarks/kernel_floor.py), with the ratios and the
issue-17 targets marked met/missed; then the kernel's start-up time with a fresh and a warm
numba cache.

Usage: ``python benchmarks/run.py [--quick] [--json PATH]``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from kernel import kernel_speed, kernels_vs_floor, mushroom_speed, numpy_speed, startup_times

DOMAINS = ("four_rooms", "elevator_escape")
#: Where the exact kernels are compared with each other and the no-learning floor.
EXACT_DOMAINS = (
    "four_rooms",
    "zigzag",
    "virtual_office",
    "large_landmark_grid",
    "elevator_escape",
)
ALGORITHMS = ("sarsa_lambda", "sarsa_landmark")
TARGET_STEPS = 15e6
TARGET_VS_MUSHROOM = 300
TARGET_VS_NUMPY = 50
TARGET_CACHED_STARTUP = 2.0
#: Issue 17: four_rooms Sarsa(λ) steps per second, and the default's share of the floor.
TARGET_FOUR_ROOMS_SARSA_LAMBDA = 25e6
TARGET_VS_FLOOR = 0.3


def _fmt(x: float | None) -> str:
    return "n/a" if x is None else f"{x / 1e6:8.3f} M" if x >= 1e5 else f"{x:10,.0f}"


def _m(x: float) -> str:
    return f"{x / 1e6:.2f} M"


def print_baselines(rows: list[dict]) -> None:
    """The table of our kernel against plain numpy and mushroom-rl."""
    header = (
        f"{'domain':<16} {'algorithm':<15} {'kernel steps/s':>15} {'numpy steps/s':>14} "
        f"{'mushroom steps/s':>17} {'× numpy':>9} {'× mushroom':>11}"
    )
    print(header)
    print("-" * len(header))
    for r in rows:
        vm = "n/a" if r["vs_mushroom"] is None else f"{r['vs_mushroom']:,.0f}"
        print(
            f"{r['domain']:<16} {r['algorithm']:<15} {_fmt(r['kernel']):>15} "
            f"{_fmt(r['numpy']):>14} {_fmt(r['mushroom']):>17} {r['vs_numpy']:>9,.0f} {vm:>11}"
        )
    print(
        f"targets: ≥ {TARGET_STEPS / 1e6:.0f} M steps/s per core, ≥ {TARGET_VS_NUMPY}× numpy, "
        f"≥ {TARGET_VS_MUSHROOM}× mushroom-rl"
    )


def print_kernels_vs_floor(exact_rows: list[dict]) -> None:
    """The table of the exact kernels against the no-learning floor, targets marked."""
    kernel_names = [k[len("kernel_") :] for k in exact_rows[0] if k.startswith("kernel_")]
    header = (
        f"{'domain':<20} {'algorithm':<15} {'floor':>9} "
        + " ".join(f"{name:>9}" for name in kernel_names)
        + f" {'default':>9} {'previous':>9} {'def/prev':>8} {'def/floor':>9}  targets"
    )
    print(header)
    print("-" * len(header))
    all_met = True
    for r in exact_rows:
        met = [r["default_vs_floor"] >= TARGET_VS_FLOOR]
        marks = [f"≥{TARGET_VS_FLOOR} floor {'met' if met[0] else 'MISSED'}"]
        if (r["domain"], r["algorithm"]) == ("four_rooms", "sarsa_lambda"):
            met.append(r["default"] >= TARGET_FOUR_ROOMS_SARSA_LAMBDA)
            target = TARGET_FOUR_ROOMS_SARSA_LAMBDA / 1e6
            marks.append(f"≥{target:.0f} M {'met' if met[1] else 'MISSED'}")
        all_met &= all(met)
        print(
            f"{r['domain']:<20} {r['algorithm']:<15} {_m(r['floor']):>9} "
            + " ".join(f"{_m(r['kernel_' + name]):>9}" for name in kernel_names)
            + f" {r['default_kernel']:>9} {r['previous_kernel']:>9} "
            f"{r['default_vs_previous']:>8.2f} {r['default_vs_floor']:>9.2f}  {', '.join(marks)}"
        )
    print(
        "Steps per CPU second of the kernel call (full runs, paper parameters, taking turns seed "
        "by seed, medians); every kernel exact (same episodes and Q bits, checked); floor: the "
        "same simulation and ε-greedy policy on the run's final Q, no learning; default/previous: "
        "the rule's default kernel now and before issue 17. Issue-17 targets: "
        f"{'all met' if all_met else 'not all met'}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one repeat, fewer baseline steps")
    parser.add_argument("--json", metavar="PATH", help="also write the numbers as JSON")
    parser.add_argument(
        "--kernels-only",
        action="store_true",
        help="only the table of the exact kernels against the no-learning floor",
    )
    args = parser.parse_args(argv)
    repeats = 1 if args.quick else 3
    baseline_steps = 5_000 if args.quick else 20_000
    rows = []
    notes = []
    mushroom = {}
    for domain in () if args.kernels_only else DOMAINS:
        mushroom[domain] = mushroom_speed(domain, baseline_steps)
        if mushroom[domain]["steps_per_second"] is None:
            notes.append(f"mushroom-rl on {domain} unavailable: {mushroom[domain]['why']}")
        for algorithm in ALGORITHMS:
            ours = kernel_speed(domain, algorithm, repeats)
            base = numpy_speed(domain, algorithm, baseline_steps)
            # mushroom-rl has Sarsa(λ) only: its row serves both algorithms.
            mush = mushroom[domain]["steps_per_second"]
            rows.append(
                {
                    "domain": domain,
                    "algorithm": algorithm,
                    "kernel": ours["steps_per_second"],
                    "kernel_mean_steps": ours["mean_steps"],
                    "numpy": base["steps_per_second"],
                    "mushroom": mush,
                    "vs_numpy": ours["steps_per_second"] / base["steps_per_second"],
                    "vs_mushroom": ours["steps_per_second"] / mush if mush else None,
                }
            )
            print(f"measured {domain} {algorithm}", file=sys.stderr)
    exact_rows = []
    for domain in DOMAINS if args.quick else EXACT_DOMAINS:
        for algorithm in ALGORITHMS:
            exact_rows.append({"domain": domain, "algorithm": algorithm})
            exact_rows[-1].update(kernels_vs_floor(domain, algorithm, repeats))
            print(f"compared the kernels and the floor on {domain} {algorithm}", file=sys.stderr)
    startup = {} if args.kernels_only else startup_times()

    if not args.kernels_only:
        print_baselines(rows)
        print()
    print_kernels_vs_floor(exact_rows)
    if not args.kernels_only:
        for label in ("cold", "cached"):
            s = startup[label]
            print(
                f"start-up ({label:>6} numba cache): imports {s['imports']:.2f} s, model "
                f"{s['model']:.2f} s, first learn() {s['first_learn']:.2f} s, whole process "
                f"{s['process']:.2f} s"
            )
        cached = startup["cached"]["imports"] + startup["cached"]["first_learn"]
        target = TARGET_CACHED_STARTUP
        print(f"cached start-up (imports + first learn) {cached:.2f} s, target < {target} s")
    for note in notes:
        print(note)
    if args.json:
        Path(args.json).write_text(
            json.dumps({"rows": rows, "kernels_vs_floor": exact_rows, "startup": startup}, indent=2)
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
