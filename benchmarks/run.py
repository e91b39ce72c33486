"""``make bench``: speed of the learning kernels against plain numpy and mushroom-rl.

Prints one table: steps per CPU second (one core) of our compiled kernel (both algorithms, full
runs with the paper's parameters), of a plain Python + numpy implementation and of mushroom-rl's
tabular ``SARSALambda`` (in its own venv under the temporary directory, made on first use), with
the ratios and the targets; then, on every paper domain and rule, every exact kernel and the one
chosen for the model beside its exact-update roofline, the inlined no-learning floor and the pure
simulation measured in the same run (benchmarks/roofline.py, benchmarks/kernel_floor.py), with
the ratios and the targets marked met/missed; then the kernel's start-up time with a fresh and a
warm numba cache.

Usage: ``python benchmarks/run.py [--quick] [--kernels-only] [--domains D,...] [--repeats N]
[--markdown] [--json PATH]``.
"""

from __future__ import annotations

import argparse
import json
import statistics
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
#: The chosen kernel's share of its exact-update roofline and of the inlined floor.
TARGET_VS_ROOFLINE = 0.6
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
    """The exact kernels beside the roofline, the inlined floor and the pure simulation."""
    kernel_names = [k[len("kernel_") :] for k in exact_rows[0] if k.startswith("kernel_")]
    header = (
        f"{'domain':<20} {'algorithm':<15} "
        + " ".join(f"{name:>9}" for name in kernel_names)
        + f" {'chosen':>9} {'kernel':>9} {'roofline':>9} {'floor':>9} {'pure sim':>9} "
        f"{'adds/step':>9} {'k/roof':>6} {'k/floor':>7}  targets"
    )
    print(header)
    print("-" * len(header))
    all_met = True
    for r in exact_rows:
        met = (
            r["chosen_vs_roofline"] >= TARGET_VS_ROOFLINE,
            r["chosen_vs_floor"] >= TARGET_VS_FLOOR,
        )
        all_met &= all(met)
        marks = [
            f"≥{TARGET_VS_ROOFLINE} roofline {'met' if met[0] else 'MISSED'}",
            f"≥{TARGET_VS_FLOOR} floor {'met' if met[1] else 'MISSED'}",
        ]
        print(
            f"{r['domain']:<20} {r['algorithm']:<15} "
            + " ".join(f"{_m(r['kernel_' + name]):>9}" for name in kernel_names)
            + f" {r['chosen_kernel']:>9} {_m(r['chosen']):>9} {_m(r['roofline']):>9} "
            f"{_m(r['floor']):>9} {_m(r['pure']):>9} {r['changed_additions_per_step']:>9.1f} "
            f"{r['chosen_vs_roofline']:>6.2f} {r['chosen_vs_floor']:>7.2f}  {', '.join(marks)}"
        )
    add_ns = statistics.median(r["addition_ns"] for r in exact_rows)
    print(
        "Steps per CPU second of the kernel call (full runs, paper parameters; every measurement "
        "of a seed taken side by side, medians over seeds: compare within this run only). "
        "Every kernel exact (same episodes and Q bits, checked); kernel: the one run_episodes "
        "uses when none is named (agents.kernels.chosen_kernel). floor: the same simulation and "
        "ε-greedy policy, every helper inlined, on the run's final Q, no learning; pure sim: "
        "the floor with ε = 1; roofline: the floor plus the Q additions that change a value "
        "(adds/step, counted on the reference's twin) at the cost of one in a tight compiled "
        f"loop ({add_ns:.3f} ns): the limit of an exact kernel. "
        f"Targets: {'all met' if all_met else 'not all met'}"
    )


def markdown_kernels_vs_floor(exact_rows: list[dict]) -> str:
    """The README's table of the chosen kernel against its limits (M steps per CPU second)."""
    names = {"sarsa_lambda": "Sarsa(λ)", "sarsa_landmark": "SarsaLandmark"}
    lines = [
        "| domain | rule | kernel | roofline | inlined floor | pure simulation | changed "
        "additions / step | kernel / roofline | kernel / floor |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in exact_rows:
        lines.append(
            f"| {r['domain']} | {names.get(r['algorithm'], r['algorithm'])} | "
            f"{r['chosen'] / 1e6:.1f} | {r['roofline'] / 1e6:.1f} | {r['floor'] / 1e6:.1f} | "
            f"{r['pure'] / 1e6:.1f} | {r['changed_additions_per_step']:.1f} | "
            f"{r['chosen_vs_roofline']:.2f} | {r['chosen_vs_floor']:.2f} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one repeat, fewer baseline steps")
    parser.add_argument("--json", metavar="PATH", help="also write the numbers as JSON")
    parser.add_argument(
        "--kernels-only",
        action="store_true",
        help="only the table of the exact kernels against the no-learning floor",
    )
    parser.add_argument(
        "--domains", help="comma-separated domains of the exact-kernel table (default: all five)"
    )
    parser.add_argument("--repeats", type=int, help="seeds per measurement (default 3, quick 1)")
    parser.add_argument(
        "--markdown", action="store_true", help="also print the README's table of the kernels"
    )
    args = parser.parse_args(argv)
    repeats = args.repeats or (1 if args.quick else 3)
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
    exact_domains = (
        args.domains.split(",") if args.domains else DOMAINS if args.quick else EXACT_DOMAINS
    )
    for domain in exact_domains:
        for algorithm in ALGORITHMS:
            exact_rows.append({"domain": domain, "algorithm": algorithm})
            exact_rows[-1].update(kernels_vs_floor(domain, algorithm, repeats))
            print(f"measured the exact kernels on {domain} {algorithm}", file=sys.stderr)
    startup = {} if args.kernels_only else startup_times()

    if not args.kernels_only:
        print_baselines(rows)
        print()
    print_kernels_vs_floor(exact_rows)
    if args.markdown:
        print()
        print(markdown_kernels_vs_floor(exact_rows))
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
