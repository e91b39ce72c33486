"""Run a spec's sweep: every missing (domain, algorithm, run), grouped into tasks, on a backend.

Every run is addressed by (spec hash, domain, algorithm, run index) and seeded with
``np.random.SeedSequence(root_seed, spawn_key=(domain_index, algorithm_index, run_index))``, the
indices coming from the fixed tables of :mod:`landmark_rl.experiments.spec`. A run's result
therefore depends only on its address and the spec, never on which worker ran it, in which order,
or on which backend. Workers write straight into the
:class:`~landmark_rl.experiments.store.RunStore` (the only channel back); a rerun finds what is
stored and does only what is missing.
"""

from __future__ import annotations

import math
import os
import platform
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.backends import check_options, get_backend
from landmark_rl.experiments.spec import (
    DISCOVERY_ALGORITHMS,
    ExperimentSpec,
    algorithm_index,
    algorithm_preset,
    discovery_params,
    domain_index,
    learning_params_class,
)
from landmark_rl.experiments.store import RunAddress, RunRecord, RunStore, library_versions

#: Largest number of runs grouped into one task when the caller does not say.
MAX_RUNS_PER_TASK = 10
#: Aim for this many tasks per worker, so the slowest task does not leave workers idle at the end.
TASKS_PER_WORKER = 4


def run_seed(spec: ExperimentSpec, address: RunAddress) -> np.random.SeedSequence:
    """The run's seed sequence: root seed, spawn key from the fixed name tables."""
    key = (domain_index(address.domain), algorithm_index(address.algorithm), address.run)
    return np.random.SeedSequence(spec.root_seed, spawn_key=key)


# ----------------------------------------------------------------------------- one run

_MODELS: dict[str, Any] = {}


def _model(domain: str) -> Any:
    # Building a domain takes a moment (maps, distances); a worker builds each one once.
    if domain not in _MODELS:
        from landmark_rl.domains import load_domain

        _MODELS[domain] = load_domain(domain)
    return _MODELS[domain]


def _params(spec: ExperimentSpec, algorithm: str) -> tuple[Any, Any]:
    learning_cls = learning_params_class()
    if learning_cls is None:
        raise LandmarkRLError("landmark_rl.agents.LearningParams is not available")
    learning = learning_cls(**spec.learning)
    return learning, discovery_params(spec.discovery, algorithm)


def execute_run(spec: ExperimentSpec, address: RunAddress) -> RunRecord:
    """Run one address with ``landmark_rl.agents.learn`` and turn the result into a record."""
    from landmark_rl.agents import learn

    model = _model(address.domain)
    learning, discovery = _params(spec, address.algorithm)
    seed = run_seed(spec, address)
    episodes = int(spec.episodes[address.domain])
    cpu0, wall0 = time.process_time(), time.perf_counter()
    result = learn(
        model,
        algorithm_preset(address.algorithm)[0],  # *_improved: the same learner, another preset
        episodes=episodes,
        seed=seed,
        params=learning,
        discovery=discovery,
        progress=False,
    )
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    record = record_from_result(spec, address, result, seed, cpu_seconds=cpu, wall_seconds=wall)
    if address.algorithm in DISCOVERY_ALGORITHMS:
        oracle0 = time.process_time()
        record.data.update(oracle_runs(spec, address, model, learning, result.landmarks))
        record.timing["oracle_cpu_seconds"] = time.process_time() - oracle0
    return record


#: The oracle runs of a discovery run (SarsaLandmark given a fixed landmark set from episode 0),
#: by the key under which their per-episode steps are stored.
ORACLE_RUNS = {
    "oracle_identified_steps": "the run's final identified set, false landmarks included",
    "oracle_clean_steps": "the run's final identified set minus its false landmarks",
    "oracle_truth_steps": "every ground-truth landmark (model.landmark_observations)",
}


def oracle_runs(
    spec: ExperimentSpec,
    address: RunAddress,
    model: Any,
    learning: Any,
    identified: np.ndarray,
) -> dict[str, np.ndarray]:
    """Oracle diagnostics of one MDD/DDCF run: SarsaLandmark given fixed landmark sets.

    Each oracle is ``learn(model, "sarsa_landmark", landmarks=mask)`` with the landmark set
    given before the first episode and kept, the run's own episode count and learning
    parameters, and the run's own seed (``run_seed(spec, address)``: the same random stream as
    the identified run, common random numbers for the paired differences of the report). The
    sets: the run's final identified set (``identified``); that set intersected with the ground
    truth (its false landmarks removed: ``oracle_clean_landmarks``); every ground-truth landmark
    observation. Two equal sets give the same run, which is then run once.

    Returns:
        The arrays to store with the run: ``oracle_*_steps`` (int64 per episode, see
        :data:`ORACLE_RUNS`) and ``oracle_clean_landmarks``.
    """
    from landmark_rl.agents import learn

    truth = np.asarray(model.landmark_observations, dtype=np.int64)
    identified = np.asarray(sorted(int(o) for o in np.asarray(identified).ravel()), dtype=np.int64)
    clean = np.intersect1d(identified, truth)
    episodes = int(spec.episodes[address.domain])
    sets = {
        "oracle_identified_steps": identified,
        "oracle_clean_steps": clean,
        "oracle_truth_steps": np.unique(truth),
    }
    done: dict[bytes, np.ndarray] = {}
    out: dict[str, np.ndarray] = {"oracle_clean_landmarks": clean}
    for key, landmarks in sets.items():
        mask = np.zeros(model.n_observations, dtype=bool)
        mask[landmarks] = True
        if mask.tobytes() not in done:
            result = learn(
                model,
                "sarsa_landmark",
                episodes=episodes,
                seed=run_seed(spec, address),
                params=learning,
                landmarks=mask,
                progress=False,
            )
            done[mask.tobytes()] = np.asarray(result.steps, dtype=np.int64)
        out[key] = done[mask.tobytes()]
    return out


def record_from_result(
    spec: ExperimentSpec,
    address: RunAddress,
    result: Any,
    seed: np.random.SeedSequence,
    *,
    cpu_seconds: float,
    wall_seconds: float,
) -> RunRecord:
    """Split a ``LearningResult`` into deterministic arrays, timings and metadata."""
    landmarks = np.asarray(
        sorted(int(o) for o in np.asarray(result.landmarks).ravel()), dtype=np.int64
    )
    identified_at = dict(getattr(result, "landmark_episodes", {}) or {})
    # -1 marks a landmark given before learning (SarsaLandmark) rather than identified.
    landmark_episodes = np.asarray(
        [int(identified_at.get(int(o), -1)) for o in landmarks], dtype=np.int64
    )
    data: dict[str, np.ndarray] = {
        "steps": np.asarray(result.steps, dtype=np.int64),
        "returns": np.asarray(result.returns, dtype=np.float64),
        "success": np.asarray(getattr(result, "success", ()), dtype=bool),
        "q": np.asarray(result.q, dtype=np.float64),
        "landmarks": landmarks,
        "landmark_episodes": landmark_episodes,
    }
    identification_cpu = 0.0
    stats = getattr(result, "discovery", None)
    if stats is not None:
        for name, value in _stats_items(stats):
            if _is_timing(name):
                # Only the identifier's total: structure_cpu_seconds is a part of it.
                if name == "identification_cpu_seconds":
                    identification_cpu = float(value)
                continue
            array = np.asarray(value)
            if array.dtype.kind in "biuf":
                data[f"discovery_{name}"] = array.astype(
                    np.float64 if array.dtype.kind == "f" else np.int64
                )
    timing = {
        "wall_seconds": float(getattr(result, "wall_seconds", wall_seconds) or wall_seconds),
        "learning_cpu_seconds": float(getattr(result, "learning_cpu_seconds", cpu_seconds) or 0.0),
        "identification_cpu_seconds": identification_cpu,
        "run_cpu_seconds": cpu_seconds,
    }
    meta = {
        "root_seed": spec.root_seed,
        "spawn_key": list(seed.spawn_key),
        "episodes": int(spec.episodes[address.domain]),
        "learning": dict(spec.learning),
        "discovery": (
            discovery_params(spec.discovery, address.algorithm).to_dict()
            if address.algorithm in DISCOVERY_ALGORITHMS
            else None
        ),
        "versions": library_versions(),
        "host": platform.node(),
        "pid": os.getpid(),
        "finished_at": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    return RunRecord(data=data, timing=timing, meta=meta)


def _is_timing(name: str) -> bool:
    return any(word in name for word in ("seconds", "cpu", "time"))


def _stats_items(stats: Any) -> list[tuple[str, Any]]:
    """Scalar and array fields of a DiscoveryStats (dataclass, NamedTuple, mapping or object)."""
    import dataclasses

    if dataclasses.is_dataclass(stats):
        items = [(f.name, getattr(stats, f.name)) for f in dataclasses.fields(stats)]
    elif hasattr(stats, "_asdict"):
        items = list(stats._asdict().items())
    elif isinstance(stats, dict):
        items = list(stats.items())
    else:
        items = [(k, v) for k, v in vars(stats).items() if not k.startswith("_")]
    out = []
    for name, value in items:
        if isinstance(value, (bool, int, float, np.integer, np.floating)) or (
            isinstance(value, np.ndarray) and value.dtype.kind in "biuf"
        ):
            out.append((name, value))
        elif isinstance(value, (list, tuple)) and all(
            isinstance(v, (int, float, np.number)) for v in value
        ):
            integral = all(isinstance(v, (int, np.integer)) for v in value)  # empty: int64 too
            out.append((name, np.asarray(value, dtype=np.int64 if integral else np.float64)))
    return out


# ----------------------------------------------------------------------------- tasks


@dataclass(frozen=True)
class Task:
    """A group of runs one worker does in a row (sharing its domain build and compiled kernels)."""

    results_dir: str
    spec: ExperimentSpec
    addresses: tuple[RunAddress, ...]

    @property
    def cost(self) -> float:
        return sum(self.spec.episodes[a.domain] for a in self.addresses)


#: Which function a worker calls per run; tests replace it through ``run_task(..., executor=)``.
RunFunction = Callable[[ExperimentSpec, RunAddress], RunRecord]


def run_task(task: Task, executor: RunFunction | None = None) -> int:
    """Worker entry point: do each run of the task that is not stored yet; return how many ran.

    Runs already complete (a resumed or duplicated task) are skipped, so a task may be retried.
    """
    store = RunStore(task.results_dir, task.spec)
    run = execute_run if executor is None else executor
    done = 0
    for address in task.addresses:
        if store.is_complete(address):
            continue
        store.write(address, run(task.spec, address))
        done += 1
    return done


def plan_tasks(
    spec: ExperimentSpec,
    results_dir: str | Path,
    addresses: Sequence[RunAddress],
    workers: int,
    runs_per_task: int | None = None,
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
            tasks.append(Task(str(results_dir), spec, chunk))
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

    Ctrl-C stops the workers and returns with ``interrupted=True``; every finished run is stored,
    and rerunning does only the rest.
    """
    check_options(backend, address, local)
    run_backend = get_backend(backend)
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise LandmarkRLError(f"--workers must be a positive integer, got {workers}")
    if executor is None:
        _params(spec, spec.algorithms[0])  # fail early, in the parent, if the agents are missing
    store = RunStore(results_dir, spec)
    store.prepare()
    todo = store.missing()
    outcome = SweepOutcome(
        spec_dir=store.root, total=spec.total_runs, already_done=spec.total_runs - len(todo)
    )
    if not todo:
        return outcome
    tasks = plan_tasks(spec, results_dir, todo, workers, runs_per_task)
    if executor is not None:
        tasks = [_BoundTask(t, executor) for t in tasks]  # type: ignore[misc]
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
    except KeyboardInterrupt:
        outcome.interrupted = True
    finally:
        monitor.poll(force=True)
        outcome.seconds = time.perf_counter() - start
    return outcome


@dataclass(frozen=True)
class _BoundTask:
    """A task together with a replacement per-run function (tests, benchmarks)."""

    task: Task
    executor: RunFunction

    @property
    def cost(self) -> float:
        return self.task.cost

    @property
    def addresses(self) -> tuple[RunAddress, ...]:
        return self.task.addresses


def execute_task(task: Task | _BoundTask) -> int:
    """What a backend calls in the worker (module-level, so every backend can pickle it)."""
    if isinstance(task, _BoundTask):
        return run_task(task.task, task.executor)
    return run_task(task)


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
        self.progress = None
        self.bar = None
        self.started = time.perf_counter()
        self.last_poll = 0.0

    def __enter__(self) -> _Monitor:
        if self.show:
            from rich.console import Console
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
                TimeElapsedColumn(),
                TextColumn("left"),
                TimeRemainingColumn(),
                console=Console(stderr=True),
                transient=False,
            )
            self.progress.start()
            self.bar = self.progress.add_task(
                f"{self.store.spec.name} [{self.store.spec_hash}]",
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
                rate=f"{_si(rate)} steps/s",
            )


def _si(value: float) -> str:
    for unit, scale in (("G", 1e9), ("M", 1e6), ("k", 1e3)):
        if value >= scale:
            return f"{value / scale:.1f}{unit}"
    return f"{value:.0f}"
