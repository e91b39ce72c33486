"""``make bench``: speed of the learning kernels against plain numpy and mushroom-rl.

Prints one table: steps per CPU second (one core) of our compiled kernel (both algorithms, full
runs with the paper's parameters), of a plain Python + numpy implementation and of mushroom-rl's
tabular ``SARSALambda`` (in benchmarks/.venv-mushroom, created on first use), with the ratios
and the targets; then the exact default kernel beside today's live-list kernel with the old
cutoff 1e-8 (same runs, alternated); then the kernel's start-up time with a fresh and a warm
numba cache.

Usage: ``python benchmarks/run.py [--quick] [--json PATH]``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from kernel import exact_vs_live_list, kernel_speed, mushroom_speed, numpy_speed, startup_times

DOMAINS = ("four_rooms", "elevator_escape")
#: Where the exact default kernel is compared with today's (live list, cutoff 1e-8) kernel.
EXACT_DOMAINS = ("four_rooms", "elevator_escape", "large_landmark_grid", "zigzag")
ALGORITHMS = ("sarsa_lambda", "sarsa_landmark")
TARGET_STEPS = 15e6
TARGET_VS_MUSHROOM = 300
TARGET_VS_NUMPY = 50
TARGET_CACHED_STARTUP = 2.0


def _fmt(x: float | None) -> str:
    return "n/a" if x is None else f"{x / 1e6:8.3f} M" if x >= 1e5 else f"{x:10,.0f}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one repeat, fewer baseline steps")
    parser.add_argument("--json", metavar="PATH", help="also write the numbers as JSON")
    args = parser.parse_args(argv)
    repeats = 1 if args.quick else 3
    baseline_steps = 5_000 if args.quick else 20_000
    rows = []
    notes = []
    mushroom = {}
    for domain in DOMAINS:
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
            exact_rows[-1].update(exact_vs_live_list(domain, algorithm, repeats))
            print(f"compared exact / live list on {domain} {algorithm}", file=sys.stderr)
    startup = startup_times()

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
    print()
    header = (
        f"{'domain':<20} {'algorithm':<15} {'exact default':>14} {'lazy':>10} {'live list':>10} "
        f"{'today 1e-8':>11} {'default/today':>14}  same episodes / Q bits"
    )
    print(header)
    print("-" * len(header))
    for r in exact_rows:
        print(
            f"{r['domain']:<20} {r['algorithm']:<15} {_fmt(r['exact']):>14} "
            f"{_fmt(r['exact_lazy']):>10} {_fmt(r['exact_live_list']):>10} "
            f"{_fmt(r['live_list_1e-8']):>11} {r['ratio']:>14.2f}  "
            f"{'yes' if r['same_episodes'] else 'no'} / {'yes' if r['same_q'] else 'no'}"
        )
    print(
        "exact kernels (trace_cutoff 0, bit-identical): lazy (default for sarsa_lambda) and live "
        "list (default for sarsa_landmark); today 1e-8: the live list with the cutoff that was "
        "the default before issue 11. Steps per CPU second of the kernel call, taking turns seed "
        "by seed, medians"
    )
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
            json.dumps(
                {"rows": rows, "exact_vs_live_list": exact_rows, "startup": startup}, indent=2
            )
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
