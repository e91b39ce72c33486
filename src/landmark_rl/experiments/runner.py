"""The sweep driver: every missing (domain, algorithm, run) of a spec, grouped into tasks, on a
backend.

Every run is addressed by (spec hash, domain, algorithm, run index) and seeded by
:func:`landmark_rl.experiments.worker.run_seed` (``np.random.SeedSequence(root_seed,
spawn_key=(domain_index, run_index))`` under common random numbers), the indices coming from the
fixed tables of :mod:`landmark_rl.experiments.spec`. A run's result
therefore depends only on its address and the spec, never on which worker ran it, in which order,
or on which backend. The runs themselves are done by :mod:`landmark_rl.experiments.worker`
(the driver gives the backend its :func:`~landmark_rl.experiments.worker.execute_task`); workers
write straight into the :class:`~landmark_rl.experiments.store.RunStore` (the only channel back);
a rerun finds what is stored and does only what is missing.
"""

from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from numbers import Integral
from pathlib import Path
from typing import Any

import numpy as np

from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.backends import check_options, get_backend
from landmark_rl.experiments.spec import ExperimentSpec
from landmark_rl.experiments.store import RunAddress, RunStore
from landmark_rl.experiments.worker import (
    BoundTask,
    RunFunction,
    Task,
    execute_task,
    run_params,
)
from landmark_rl.files import directory_lock

#: Largest number of runs grouped into one task when the caller does not say.
MAX_RUNS_PER_TASK = 10
#: Aim for this many tasks per worker, so the slowest task does not leave workers idle at the end.
TASKS_PER_WORKER = 4


def plan_tasks(
    spec: ExperimentSpec,
    results_dir: str | Path,
    addresses: Sequence[RunAddress],
    workers: int,
    runs_per_task: int | None = None,
    log_runs: bool = False,
) -> list[Task]:
    """Group runs into tasks: same (domain, algorithm) per task, most expensive tasks first.

    Without ``runs_per_task`` the group size is chosen so there are about
    :data:`TASKS_PER_WORKER` tasks per worker, capped at :data:`MAX_RUNS_PER_TASK` runs.
    """
    if runs_per_task is None:
        target_tasks = max(1, workers * TASKS_PER_WORKER)
        runs_per_task = max(1, min(MAX_RUNS_PER_TASK, math.ceil(len(addresses) / target_tasks)))
    if runs_per_task < 1:
        raise LandmarkRLError(f"runs_per_task must be a positive integer, got {runs_per_task}")
    cells: dict[tuple[str, str], list[RunAddress]] = {}
    for address in addresses:
        cells.setdefault((address.domain, address.algorithm), []).append(address)
    tasks = []
    for group in cells.values():
        for start in range(0, len(group), runs_per_task):
            chunk = tuple(group[start : start + runs_per_task])
            tasks.append(Task(str(results_dir), spec, chunk, log_runs))
    # Longest first (LPT) balances the workers; Sarsa(λ) runs are the longest of a domain.
    tasks.sort(key=lambda t: (-t.cost, t.addresses[0].algorithm != "sarsa_lambda"))
    return tasks


# ----------------------------------------------------------------------------- the sweep


@dataclass
class SweepOutcome:
    """What a sweep did: runs stored before, runs done now, and whether it was interrupted."""

    spec_dir: Path
    total: int
    already_done: int
    done_now: int = 0
    interrupted: bool = False
    seconds: float = 0.0
    steps: int = 0
    errors: list[str] = field(default_factory=list)

    @property
    def complete(self) -> bool:
        return self.already_done + self.done_now >= self.total


def default_workers() -> int:
    """All cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def run_sweep(
    spec: ExperimentSpec,
    results_dir: str | Path,
    *,
    backend: str = "local",
    workers: int | None = None,
    address: str | None = None,
    local: bool = False,
    runs_per_task: int | None = None,
    progress: bool = True,
    executor: RunFunction | None = None,
    backend_options: dict[str, Any] | None = None,
    log_runs: bool = False,
) -> SweepOutcome:
    """Run every missing run of ``spec`` into ``results_dir`` and return what happened.

    Args:
        spec: the experiment spec.
        results_dir: results root; the runs go to ``results_dir/<spec_hash>/``.
        backend: ``local`` (process pool), ``ray`` or ``slurm`` (submitit).
        workers: parallel workers (default: all cores); for slurm, the array parallelism.
        address: Ray cluster address (``ray`` backend); none starts a local Ray instance.
        local: ``slurm`` backend only: run the jobs with submitit's LocalExecutor.
        runs_per_task: runs grouped per task (default: see :func:`plan_tasks`).
        progress: show a progress bar (rich) on stderr.
        executor: the per-run function (default :func:`execute_run`); must be importable by
            the workers (a module-level function).
        backend_options: extra options for the backend (slurm: submitit parameters).
        log_runs: write each run's per-episode log as it is stored
            (:func:`~landmark_rl.experiments.worker.log_run`); changes no result.

    Ctrl-C stops the workers and returns with ``interrupted=True``; every finished run is stored,
    and rerunning does only the rest.
    """
    if not isinstance(spec, ExperimentSpec):
        raise LandmarkRLError(
            f"run_sweep: spec must be an ExperimentSpec (load_spec(path), "
            f"load_packaged_spec(name)), got {type(spec).__name__}"
        )
    check_options(backend, address, local)
    run_backend = get_backend(backend)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, Integral)):
        # int(2.5) would run 2 workers without a word.
        raise LandmarkRLError(f"--workers must be a positive integer, got {workers!r}")
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise LandmarkRLError(f"--workers must be a positive integer, got {workers}")
    if executor is None:
        run_params(spec, spec.algorithms[0])  # fail early, in the parent, if the agents are missing
    store = RunStore(results_dir, spec)
    with directory_lock(store.root, root=results_dir):
        return _sweep_locked(
            store, spec, results_dir, run_backend, workers, address, local, runs_per_task,
            progress, executor, backend_options, log_runs,
        )  # fmt: skip


def _sweep_locked(
    store, spec, results_dir, run_backend, workers, address, local, runs_per_task, progress,
    executor, backend_options, log_runs=False,
) -> SweepOutcome:  # fmt: skip
    """:func:`run_sweep` while holding the directory's lock (one sweep per directory)."""
    store.prepare()
    todo = store.missing()
    outcome = SweepOutcome(
        spec_dir=store.root, total=spec.total_runs, already_done=spec.total_runs - len(todo)
    )
    if not todo:
        return outcome
    tasks = plan_tasks(spec, results_dir, todo, workers, runs_per_task, log_runs)
    if executor is not None:
        tasks = [BoundTask(t, executor) for t in tasks]  # type: ignore[misc]
    monitor = _Monitor(store, todo, outcome, progress)
    start = time.perf_counter()
    try:
        with monitor:
            run_backend(
                tasks,
                work=execute_task,
                workers=workers,
                poll=monitor.poll,
                address=address,
                local=local,
                log_dir=store.root / ".logs",
                options=backend_options or {},
            )
    except KeyboardInterrupt:  # Ctrl-C, or SIGTERM (the CLI turns it into this)
        outcome.interrupted = True
    finally:
        monitor.poll(force=True)
        outcome.seconds = time.perf_counter() - start
        store.remove_stale_temporaries()  # of workers stopped mid-write (none alive by now)
    return outcome


class _Monitor:
    """Watches the store for new run files and drives the progress bar (runs, steps/s, ETA).

    The bar advances by a run's episode count rather than by runs, so the time left weighs a
    10 000-episode run five times a 2000-episode one.
    """

    def __init__(self, store: RunStore, todo: list[RunAddress], outcome: SweepOutcome, show: bool):
        self.store = store
        self.pending = {store.path(a): a for a in todo}
        self.work_total = sum(store.spec.episodes[a.domain] for a in store.addresses())
        self.work_done = self.work_total - sum(store.spec.episodes[a.domain] for a in todo)
        self.outcome = outcome
        self.show = show and sys.stderr is not None
        self.progress: Any = None  # a rich Progress while shown
        self.bar: Any = None
        self.started = time.perf_counter()
        self.last_poll = 0.0

    def __enter__(self) -> _Monitor:
        if self.show:
            # Only the driver's display needs rich; every worker process imports this package.
            from rich.console import Console
            from rich.markup import escape
            from rich.progress import (
                BarColumn,
                Progress,
                TextColumn,
                TimeElapsedColumn,
                TimeRemainingColumn,
            )

            self.progress = Progress(
                TextColumn("[bold]{task.description}"),
                BarColumn(),
                TextColumn("{task.fields[runs]} runs"),
                TextColumn("{task.fields[rate]}"),
                # Labelled: a log (no terminal) shows the columns as plain text, where two bare
                # durations side by side do not say which is which.
                TextColumn("elapsed"),
                TimeElapsedColumn(),
                TextColumn("left"),
                TimeRemainingColumn(),
                console=Console(stderr=True),
                transient=False,
            )
            self.progress.start()
            self.bar = self.progress.add_task(
                # Escaped: a hash beginning with a letter ("[a1b2…]") would read as a rich style.
                escape(f"{self.store.spec.name} [{self.store.spec_hash}]"),
                total=self.work_total,
                completed=self.work_done,
                runs=f"{self.outcome.already_done}/{self.outcome.total}",
                rate="",
            )
        return self

    def __exit__(self, *exc: object) -> None:
        if self.progress is not None:
            self.poll(force=True)
            self.progress.stop()

    def poll(self, force: bool = False) -> None:
        now = time.perf_counter()
        if not force and now - self.last_poll < 0.5:
            return
        self.last_poll = now
        finished = [p for p in self.pending if p.exists()]
        for path in finished:
            address = self.pending.pop(path)
            self.work_done += self.store.spec.episodes[address.domain]
            self.outcome.done_now += 1
            try:
                with np.load(path, allow_pickle=False) as npz:
                    self.outcome.steps += int(npz["steps"].sum())
            except (OSError, ValueError, KeyError):
                pass
        if self.progress is not None and self.bar is not None:
            elapsed = max(now - self.started, 1e-9)
            rate = self.outcome.steps / elapsed
            self.progress.update(
                self.bar,
                completed=self.work_done,
                runs=f"{self.outcome.already_done + self.outcome.done_now}/{self.outcome.total}",
                rate=f"{_with_unit_prefix(rate)} steps/s",
            )


def _with_unit_prefix(value: float) -> str:
    for unit, scale in (("G", 1e9), ("M", 1e6), ("k", 1e3)):
        if value >= scale:
            return f"{value / scale:.1f}{unit}"
    return f"{value:.0f}"
