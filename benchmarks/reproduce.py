"""Benchmark of the reproduction sweep: time a fixed fraction, extrapolate the full run.

Runs run 0 of every (domain, algorithm) of the paper's spec at full episodes (20 of the 1000 runs),
one after the other in this process, after a warm-up that loads the compiled kernels. For each it
reports the wall time, the learning kernel's own steps/s (steps over the kernel's CPU time) against
the whole run's steps/s, and the identification CPU time. Then it extrapolates the wall time of
``landmark-rl reproduce --full`` on this machine:

    full ≈ runs × Σ_cells (run wall time) / workers  +  worker start-up  +  report

which assumes that run 0 is typical of its cell and that the workers are kept busy (tasks are
scheduled longest first). ``--sweep`` also times those 20 runs through the real runner (process
pool, store) as a check on the overheads.

Usage: .venv/bin/python benchmarks/reproduce.py [--workers 2] [--sweep] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

from landmark_rl.experiments import load_packaged_spec, run_sweep
from landmark_rl.experiments.runner import default_workers
from landmark_rl.experiments.spec import spec_from_mapping
from landmark_rl.experiments.store import RunAddress
from landmark_rl.experiments.worker import execute_run

#: Wall-time budget of the full reproduction on 2 cores (issue 5).
BUDGET_SECONDS = 15 * 60


def _one_run_spec(spec):
    data = {"name": f"{spec.name}-bench", **spec.normalised()}
    data["runs"] = 1
    data["learning"] = {k: v for k, v in data["learning"].items()}
    data["discovery"] = {k: v for k, v in data["discovery"].items() if v is not None}
    return spec_from_mapping(data, source="benchmark")


def _worker_startup() -> None:
    import landmark_rl.agents
    import landmark_rl.discovery
    import landmark_rl.domains  # noqa: F401


def measure_startup(workers: int) -> float:
    """Seconds to start a spawn pool and import the package in every worker."""
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn")) as pool:
        list(pool.map(_worker_startup_task, range(workers)))
    return time.perf_counter() - t0


def _worker_startup_task(_: int) -> None:
    _worker_startup()
    # A tiny run loads the numba cache, as a worker's first run does.
    from landmark_rl.agents import learn

    learn("four_rooms", "sarsa_landmark_ddcf", episodes=5, seed=0)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=None, help="cores to extrapolate for")
    parser.add_argument(
        "--sweep", action="store_true", help="also time the 20 runs through the runner"
    )
    parser.add_argument("--json", metavar="FILE", help="write the measurements as JSON")
    args = parser.parse_args(argv)
    workers = args.workers or default_workers()

    full = load_packaged_spec("paper")
    spec = _one_run_spec(full)
    # Warm-up: compile or load every kernel once, build every domain once.
    from landmark_rl.domains import load_domain

    for domain in spec.domains:
        load_domain(domain)
    warm = spec_from_mapping(
        {**{"name": "warm"}, **spec.normalised(), "episodes": dict.fromkeys(spec.domains, 3)},
        source="warm-up",
    )
    for algorithm in spec.algorithms:
        execute_run(warm, RunAddress(warm.spec_hash, spec.domains[0], algorithm, 0))

    rows = []
    print(
        f"{'domain':20s} {'algorithm':20s} {'episodes':>8s} {'M steps':>8s} {'wall s':>7s} "
        f"{'kernel M/s':>10s} {'run M/s':>8s} {'ident s':>8s}"
    )
    for domain in spec.domains:
        for algorithm in spec.algorithms:
            address = RunAddress(spec.spec_hash, domain, algorithm, 0)
            t0 = time.perf_counter()
            record = execute_run(spec, address)
            wall = time.perf_counter() - t0
            steps = int(record.data["steps"].sum())
            kernel_cpu = record.timing["learning_cpu_seconds"]
            row = {
                "domain": domain,
                "algorithm": algorithm,
                "episodes": int(spec.episodes[domain]),
                "steps": steps,
                "wall_seconds": wall,
                "kernel_steps_per_second": steps / kernel_cpu if kernel_cpu > 0 else None,
                "run_steps_per_second": steps / wall if wall > 0 else None,
                "identification_cpu_seconds": record.timing["identification_cpu_seconds"],
            }
            rows.append(row)
            print(
                f"{domain:20s} {algorithm:20s} {row['episodes']:8d} {steps / 1e6:8.1f} {wall:7.2f} "
                f"{(row['kernel_steps_per_second'] or 0) / 1e6:10.1f} "
                f"{(row['run_steps_per_second'] or 0) / 1e6:8.1f} "
                f"{row['identification_cpu_seconds']:8.3f}",
                flush=True,
            )
    total_wall = sum(r["wall_seconds"] for r in rows)
    total_steps = sum(r["steps"] for r in rows)
    kernel_cpu = sum(
        r["steps"] / r["kernel_steps_per_second"] for r in rows if r["kernel_steps_per_second"]
    )
    startup = measure_startup(workers)
    longest = max(r["wall_seconds"] for r in rows)
    compute = full.runs * total_wall / workers
    estimate = compute + startup
    result = {
        "workers": workers,
        "sampled_runs": len(rows),
        "sampled_wall_seconds": total_wall,
        "sampled_steps": total_steps,
        "kernel_steps_per_second": total_steps / kernel_cpu if kernel_cpu else None,
        "run_steps_per_second": total_steps / total_wall if total_wall else None,
        "kernel_share_of_run_time": kernel_cpu / total_wall if total_wall else None,
        "worker_startup_seconds": startup,
        "longest_run_seconds": longest,
        "full_runs": full.total_runs,
        "full_estimate_seconds": estimate,
        "budget_seconds": BUDGET_SECONDS,
        "within_budget": estimate <= BUDGET_SECONDS,
        "rows": rows,
    }
    print(
        f"\n20 sampled runs: {total_wall:.1f} s, {total_steps / 1e6:.0f} M steps; kernel "
        f"{result['kernel_steps_per_second'] / 1e6:.1f} M steps/s, whole runs "
        f"{result['run_steps_per_second'] / 1e6:.1f} M steps/s "
        f"(kernel = {result['kernel_share_of_run_time']:.0%} of run time)"
    )
    print(
        f"full reproduction ({full.total_runs} runs) on {workers} workers: "
        f"≈ {estimate / 60:.1f} min ({compute:.0f} s compute + {startup:.1f} s start-up); "
        f"budget {BUDGET_SECONDS / 60:.0f} min: "
        f"{'OK' if result['within_budget'] else 'OVER'}"
    )
    if args.sweep:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            outcome = run_sweep(spec, tmp, workers=workers, progress=False)
            seconds = time.perf_counter() - t0
        result["sweep_seconds"] = seconds
        result["sweep_runs"] = outcome.done_now
        print(
            f"the same 20 runs through the runner on {workers} workers: {seconds:.1f} s "
            f"(ideal {total_wall / workers:.1f} s + start-up; "
            f"the longest single run is {longest:.1f} s)"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
