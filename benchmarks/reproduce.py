"""Benchmark of the reproduction sweep: time a small sample of runs, estimate the full run.

Runs a sample of the paper spec's runs (``--sample`` run indices of every (domain, algorithm),
spread over its run indices, run 0 first, at full episodes), one after the other in this process,
after a warm-up that loads the compiled kernels. For each it reports the process CPU of the whole
run (learning, greedy evaluation, oracle diagnostics where the run has them), the learning kernel's
own steps/s and the identification CPU. Then it estimates the time of ``landmark-rl reproduce
--full`` on this machine from the measured per-run CPU:

    CPU ≈ Σ_cells (its runs × CPU of a run without oracles + its runs with oracles × oracle CPU)
    wall ≈ CPU / workers + worker start-up

(run CPU, not wall: the estimate does not depend on how loaded the machine is while sampling,
as long as the load leaves the CPU clock alone), and prints it beside the *measured* time of the
full reproduction: the process CPU summed over its stored runs (``cpu_split`` of the report,
by default the committed docs/results/report.json) and that CPU spread over the workers. The
full reproduction is never run here. ``--sweep`` also times the sampled runs through the real
runner (process pool, store) as a check on the overheads (run 0 of every cell only).

Usage: .venv/bin/python benchmarks/reproduce.py [--workers 2] [--sample 1] [--report PATH]
    [--sweep] [--json out.json]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

from landmark_rl.experiments import load_packaged_spec, run_sweep
from landmark_rl.experiments.runner import default_workers
from landmark_rl.experiments.store import RunAddress
from landmark_rl.experiments.worker import execute_run, has_oracles, oracle_entries

#: Wall-time budget of the full reproduction on an idle 2-core machine.
BUDGET_SECONDS = 10 * 60
REPORT = Path(__file__).resolve().parent.parent / "docs" / "results" / "report.json"


def _sample_spec(spec, runs=None):
    """The spec itself (its runs' own seeds), or with ``runs`` runs per entry when given."""
    if runs is None:
        return spec
    return dataclasses.replace(spec, runs=runs, entry_runs={})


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


def sample_runs(runs: int, sample: int) -> list[int]:
    """``sample`` run indices spread over ``0..runs-1`` (run 0 first: it has the oracles)."""
    sample = max(1, min(sample, runs))
    return sorted({round(i * (runs - 1) / max(sample - 1, 1)) for i in range(sample)})


def estimate_cpu(rows: list[dict], spec) -> float:
    """Process CPU of the full sweep from the sampled runs (see the module docstring)."""
    total = 0.0
    for domain in spec.domains:
        for algorithm in spec.algorithms:
            cell = [r for r in rows if (r["domain"], r["algorithm"]) == (domain, algorithm)]
            base = sum(r["cpu_seconds"] - r["oracle_cpu_seconds"] for r in cell) / len(cell)
            with_oracles = [r["oracle_cpu_seconds"] for r in cell if r["has_oracles"]]
            runs = spec.runs_of(algorithm)
            n_oracle_runs = sum(
                algorithm in oracle_entries(spec) and has_oracles(spec, run) for run in range(runs)
            )
            oracle = sum(with_oracles) / len(with_oracles) if with_oracles else 0.0
            total += runs * base + n_oracle_runs * oracle
    return total


def measured_full(report: Path) -> dict | None:
    """The full reproduction's own CPU (``cpu_split`` of its report), or None without one."""
    try:
        split = json.loads(report.read_text(encoding="utf-8"))["cpu_split"]["seconds"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return {"report": str(report), "cpu_seconds": float(split["total"]), "split": split}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=None, help="cores to estimate for")
    parser.add_argument("--sample", type=int, default=1, help="run indices sampled per cell")
    parser.add_argument(
        "--report", type=Path, default=REPORT, help="report.json of a full reproduction"
    )
    parser.add_argument(
        "--sweep", action="store_true", help="also time the sampled runs through the runner"
    )
    parser.add_argument("--json", metavar="FILE", help="write the measurements as JSON")
    args = parser.parse_args(argv)
    workers = args.workers or default_workers()

    full = load_packaged_spec("paper")
    spec = _sample_spec(full)
    # Warm-up: compile or load every kernel once, build every domain once.
    from landmark_rl.domains import load_domain

    for domain in spec.domains:
        load_domain(domain)
    warm = dataclasses.replace(spec, episodes=dict.fromkeys(spec.domains, 3))
    for algorithm in spec.algorithms:
        execute_run(warm, RunAddress(warm.spec_hash, spec.domains[0], algorithm, 0))

    rows = []
    print(
        f"{'domain':20s} {'algorithm':20s} {'run':>4s} {'M steps':>8s} {'cpu s':>7s} "
        f"{'oracle s':>8s} {'kernel M/s':>10s} {'ident s':>8s}"
    )
    for domain in spec.domains:
        for algorithm in spec.algorithms:
            for run in sample_runs(spec.runs_of(algorithm), args.sample):
                address = RunAddress(spec.spec_hash, domain, algorithm, run)
                c0, t0 = time.process_time(), time.perf_counter()
                record = execute_run(spec, address)
                cpu, wall = time.process_time() - c0, time.perf_counter() - t0
                steps = int(record.data["steps"].sum())
                kernel_cpu = record.timing["learning_cpu_seconds"]
                row = {
                    "domain": domain,
                    "algorithm": algorithm,
                    "run": run,
                    "episodes": int(spec.episodes[domain]),
                    "steps": steps,
                    "cpu_seconds": cpu,
                    "wall_seconds": wall,
                    "oracle_cpu_seconds": float(record.timing.get("oracle_cpu_seconds", 0.0)),
                    "has_oracles": "oracle_cpu_seconds" in record.timing,
                    "kernel_steps_per_second": steps / kernel_cpu if kernel_cpu > 0 else None,
                    "identification_cpu_seconds": record.timing["identification_cpu_seconds"],
                }
                rows.append(row)
                print(
                    f"{domain:20s} {algorithm:20s} {run:4d} {steps / 1e6:8.1f} {cpu:7.2f} "
                    f"{row['oracle_cpu_seconds']:8.2f} "
                    f"{(row['kernel_steps_per_second'] or 0) / 1e6:10.1f} "
                    f"{row['identification_cpu_seconds']:8.3f}",
                    flush=True,
                )
    sample_cpu = sum(r["cpu_seconds"] for r in rows)
    total_steps = sum(r["steps"] for r in rows)
    kernel_cpu = sum(
        r["steps"] / r["kernel_steps_per_second"] for r in rows if r["kernel_steps_per_second"]
    )
    startup = measure_startup(workers)
    longest = max(r["wall_seconds"] for r in rows)
    cpu_estimate = estimate_cpu(rows, spec)
    estimate = cpu_estimate / workers + startup
    measured = measured_full(args.report)
    result = {
        "workers": workers,
        "sampled_runs": len(rows),
        "sampled_cpu_seconds": sample_cpu,
        "sampled_steps": total_steps,
        "kernel_steps_per_second": total_steps / kernel_cpu if kernel_cpu else None,
        "kernel_share_of_run_cpu": kernel_cpu / sample_cpu if sample_cpu else None,
        "worker_startup_seconds": startup,
        "longest_run_seconds": longest,
        "full_runs": full.total_runs,
        "full_estimate_cpu_seconds": cpu_estimate,
        "full_estimate_seconds": estimate,
        "measured": measured,
        "budget_seconds": BUDGET_SECONDS,
        "within_budget": estimate <= BUDGET_SECONDS,
        "rows": rows,
    }
    print(
        f"\n{len(rows)} sampled runs: {sample_cpu:.1f} CPU s, {total_steps / 1e6:.0f} M steps; "
        f"kernel {result['kernel_steps_per_second'] / 1e6:.1f} M steps/s "
        f"(kernel = {result['kernel_share_of_run_cpu']:.0%} of run CPU)"
    )
    print(
        f"estimated full reproduction ({full.total_runs} runs) on {workers} workers: "
        f"{cpu_estimate:.0f} CPU s, ≈ {estimate / 60:.1f} min wall "
        f"({cpu_estimate / workers:.0f} s compute + {startup:.1f} s start-up); budget "
        f"{BUDGET_SECONDS / 60:.0f} min on an idle machine: "
        f"{'OK' if result['within_budget'] else 'OVER'}"
    )
    if measured is None:
        print(f"measured full reproduction: no report at {args.report}")
    else:
        m = measured["cpu_seconds"]
        print(
            f"measured full reproduction ({measured['report']}): {m:.0f} CPU s summed over its "
            f"runs, {m / workers / 60:.1f} min on {workers} workers without start-up; "
            f"estimate / measured CPU = {cpu_estimate / m:.2f}"
        )
    if args.sweep:
        with tempfile.TemporaryDirectory() as tmp:
            sample = _sample_spec(full, runs=1)  # run 0 of every cell, never the full sweep
            t0 = time.perf_counter()
            outcome = run_sweep(sample, tmp, workers=workers, progress=False)
            seconds = time.perf_counter() - t0
        result["sweep_seconds"] = seconds
        result["sweep_runs"] = outcome.done_now
        print(
            f"run 0 of every cell through the runner on {workers} workers: {seconds:.1f} s "
            f"({outcome.done_now} runs)"
        )
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
