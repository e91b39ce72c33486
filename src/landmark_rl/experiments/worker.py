"""The worker side of a sweep: one run, its oracle runs and its record; a task of runs.

A backend (:mod:`landmark_rl.experiments.backends`) calls :func:`execute_task` in each worker
process; the sweep driver (:mod:`landmark_rl.experiments.runner`) hands it to the backend, so
that neither the backends nor this module import the driver. Every run is seeded from its address
alone (:func:`run_seed`) and written straight into the
:class:`~landmark_rl.experiments.store.RunStore`, the only channel back.
"""

from __future__ import annotations

import dataclasses
import os
import platform
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from landmark_rl.agents import learn
from landmark_rl.agents.params import LearningParams
from landmark_rl.agents.plugins import run_plugin
from landmark_rl.continuous.target import is_domain_name
from landmark_rl.domains.layout_pools import is_layout_name
from landmark_rl.experiments.spec import (
    DISCOVERY_ALGORITHMS,
    ExperimentSpec,
    algorithm_index,
    algorithm_preset,
    discovery_params,
    domain_index,
    entry_learning,
    register_targets,
    spec_model,
)
from landmark_rl.experiments.store import (
    RunAddress,
    RunRecord,
    RunStore,
    check_domains,
    library_versions,
)
from landmark_rl.files import writer_lock


def seed_key(spec: ExperimentSpec, address: RunAddress) -> tuple[int, ...]:
    """The spawn key of a run under the spec's seeding design (docs/semantics.md#seeding).

    ``common``: (domain index, run index) — every entry of a (domain, run) shares the stream.
    ``per_algorithm`` (the former design): (domain index, algorithm index, run index). A pool
    layout (``[layouts]``) has a domain index of its own, made of (domain, layout index)
    (:func:`~landmark_rl.experiments.spec.domain_index`): its seed depends on (domain, layout,
    run index) only.
    """
    components = [domain_index(address.domain)]
    if spec.seeding == "per_algorithm":
        components.append(algorithm_index(address.algorithm))
    components.append(address.run)
    return tuple(components)


def run_seed(spec: ExperimentSpec, address: RunAddress) -> np.random.SeedSequence:
    """The run's seed sequence: root seed and spawn key :func:`seed_key` (the one seed maker).

    The identifiers draw no random numbers (their choices are functions of the episodes), so an
    entry that takes the same decisions as another consumes the stream the same way.
    """
    return np.random.SeedSequence(spec.root_seed, spawn_key=seed_key(spec, address))


# ----------------------------------------------------------------------------- one run

#: Every run ends with a greedy evaluation of its final policy (``LearningResult.evaluate``):
#: this many episodes, on the run's seed extended by ``GREEDY_STREAM`` (an own stream, common to
#: the entries of a (domain, run) under common seeding), stored as ``greedy_steps``/``_success``.
GREEDY_EPISODES = 100
GREEDY_STREAM = 1 << 30

_MODELS: dict[tuple[str, str | None], Any] = {}


def _model(spec: ExperimentSpec, domain: str) -> Any:
    # Building a domain takes a moment (maps, distances); a worker builds each one once. A file
    # target is keyed by its path too: two specs may give files of one name.
    key = (domain, spec.targets.get(domain))
    if key not in _MODELS:
        _MODELS[key] = spec_model(spec, domain)
    return _MODELS[key]


def run_params(spec: ExperimentSpec, algorithm: str) -> tuple[Any, Any]:
    """(``LearningParams``, ``DiscoveryParams`` or ``None``) of one algorithm of the spec."""
    learning = LearningParams(**{**spec.learning, **entry_learning(algorithm)})
    return learning, discovery_params(spec.discovery, algorithm)


def execute_run(spec: ExperimentSpec, address: RunAddress) -> RunRecord:
    """Run one address with ``landmark_rl.agents.learn`` and turn the result into a record."""
    if is_domain_name(address.domain):
        return execute_continuous_run(spec, address)
    model = _model(spec, address.domain)
    learning, discovery = run_params(spec, address.algorithm)
    seed = run_seed(spec, address)
    episodes = int(spec.episodes[address.domain])
    cpu0, wall0 = time.process_time(), time.perf_counter()
    if address.algorithm in spec.plugins:
        result = run_plugin(
            spec.plugins[address.algorithm], model, params=learning, episodes=episodes, seed=seed
        )
    else:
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
    record.meta["learning"].update(entry_learning(address.algorithm))
    greedy0 = time.process_time()
    greedy = result.evaluate(
        GREEDY_EPISODES,
        np.random.SeedSequence(seed.entropy, spawn_key=(*seed.spawn_key, GREEDY_STREAM)),
    )
    record.data.update(greedy_steps=greedy.steps, greedy_success=greedy.success)
    record.timing["greedy_cpu_seconds"] = time.process_time() - greedy0
    # The oracle diagnostics are read for the committed maps only; on pool layouts they would
    # double the [layouts] sweep's cost for numbers no table shows.
    if (
        address.algorithm in oracle_entries(spec)
        and has_oracles(spec, address.run)
        and not is_layout_name(address.domain)
    ):
        oracle0 = time.process_time()
        arrays, sources = oracle_runs(spec, address, model, learning, result.landmarks)
        record.data.update(arrays)
        if sources:
            record.meta["oracle_sources"] = sources
        record.timing["oracle_cpu_seconds"] = time.process_time() - oracle0
    return record


def oracle_entries(spec: ExperimentSpec) -> tuple[str, ...]:
    """The entries of the spec whose runs also run their oracle diagnostics.

    None when the spec says ``oracles = false``. Under common seeding only the paper preset's
    MDD/DDCF (the entries the report's oracle table reads); under the former per-algorithm design
    every discovery entry, as that design always did.
    """
    if not spec.oracles:
        return ()
    if spec.seeding == "per_algorithm":
        return tuple(a for a in spec.algorithms if a in DISCOVERY_ALGORITHMS)
    return tuple(
        a
        for a in spec.algorithms
        if a in DISCOVERY_ALGORITHMS and algorithm_preset(a)[1] == "paper"
    )


def has_oracles(spec: ExperimentSpec, run: int) -> bool:
    """Whether run index ``run`` gets oracles (``oracles = N``: the runs with index < N)."""
    if spec.oracles is True or spec.oracles is False:
        return bool(spec.oracles)
    return run < int(spec.oracles)


def shared_oracle_entries(spec: ExperimentSpec, model: Any) -> dict[bytes, str]:
    """Landmark masks whose oracle *is* a run of another entry of the spec: mask bytes → entry.

    Under common seeding the oracle ``learn(model, "sarsa_landmark", landmarks=mask)`` on the
    run's seed is, call for call, the ``sarsa_landmark`` run of the same (domain, run) when the
    mask is the one that entry is given (``model.designer_landmark_mask``), and the
    ``sarsa_landmark_none`` run when the mask is empty (the same rule, the same empty mask, the
    same stream). Under per-algorithm seeding the streams differ, so nothing is shared.
    """
    if spec.seeding == "per_algorithm":
        return {}
    shared: dict[bytes, str] = {}
    if "sarsa_landmark_none" in spec.algorithms:
        shared[np.zeros(model.n_observations, dtype=bool).tobytes()] = "sarsa_landmark_none"
    if "sarsa_landmark" in spec.algorithms:
        shared[np.asarray(model.designer_landmark_mask, dtype=bool).tobytes()] = "sarsa_landmark"
    return shared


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
) -> tuple[dict[str, np.ndarray], dict[str, str]]:
    """Oracle diagnostics of one MDD/DDCF run: SarsaLandmark given fixed landmark sets.

    Each oracle is ``learn(model, "sarsa_landmark", landmarks=mask)`` with the landmark set
    given before the first episode and kept, the run's own episode count and learning
    parameters, and the run's own seed (``run_seed(spec, address)``: the same random stream as
    the identified run). The sets: the run's final identified set (``identified``); that set
    intersected with the ground truth (its false landmarks removed: ``oracle_clean_landmarks``);
    every ground-truth landmark observation. Two equal sets give the same run, which is then run
    once; a set whose oracle is a run of another entry of the spec
    (:func:`shared_oracle_entries`) is not run at all: its steps are that entry's run of the same
    (domain, run index), which the report reads.

    Returns:
        The arrays to store with the run (``oracle_*_steps``, int64 per episode, see
        :data:`ORACLE_RUNS`, and ``oracle_clean_landmarks``), and for each oracle read from
        another entry, its key → that entry (stored as the run's ``oracle_sources``).
    """
    truth = np.asarray(model.landmark_observations, dtype=np.int64)
    identified = np.asarray(sorted(int(o) for o in np.asarray(identified).ravel()), dtype=np.int64)
    clean = np.intersect1d(identified, truth)
    episodes = int(spec.episodes[address.domain])
    sets = {
        "oracle_identified_steps": identified,
        "oracle_clean_steps": clean,
        "oracle_truth_steps": np.unique(truth),
    }
    shared = shared_oracle_entries(spec, model)
    done: dict[bytes, np.ndarray] = {}
    out: dict[str, np.ndarray] = {"oracle_clean_landmarks": clean}
    sources: dict[str, str] = {}
    for key, landmarks in sets.items():
        mask = np.zeros(model.n_observations, dtype=bool)
        mask[landmarks] = True
        if mask.tobytes() in shared:
            sources[key] = shared[mask.tobytes()]
            continue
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
    return out, sources


def execute_continuous_run(spec: ExperimentSpec, address: RunAddress) -> RunRecord:
    """Run one address of a continuous ``gym_`` domain (docs/continuous.md).

    As :func:`execute_run`, with no oracle runs: they need ground-truth landmarks, which a
    discretised env does not have. The Gymnasium version is kept in the record's metadata (the
    Python-loop envs depend on it; the compiled ones are checked against it by the replay tests).
    """
    import gymnasium

    learning, discovery = run_params(spec, address.algorithm)
    seed = run_seed(spec, address)
    cpu0, wall0 = time.process_time(), time.perf_counter()
    result = learn(
        address.domain,  # learn() builds the discretised target from its domain name
        algorithm_preset(address.algorithm)[0],
        episodes=int(spec.episodes[address.domain]),
        seed=seed,
        params=learning,
        discovery=discovery,
        progress=False,
    )
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    record = record_from_result(spec, address, result, seed, cpu_seconds=cpu, wall_seconds=wall)
    record.meta["versions"]["gymnasium"] = gymnasium.__version__
    return record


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
    discovery_used = discovery_params(spec.discovery, address.algorithm)
    meta = {
        "root_seed": spec.root_seed,
        "spawn_key": list(seed.spawn_key),
        "seeding": spec.seeding,
        "episodes": int(spec.episodes[address.domain]),
        "learning": dict(spec.learning),
        "discovery": None if discovery_used is None else discovery_used.to_dict(),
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
    """A group of runs one worker does in a row (sharing its domain build and compiled kernels).

    ``log_runs``: after each run is stored, write its per-run log (:func:`log_run`).
    """

    results_dir: str
    spec: ExperimentSpec
    addresses: tuple[RunAddress, ...]
    log_runs: bool = False

    @property
    def cost(self) -> float:
        return sum(self.spec.episodes[a.domain] for a in self.addresses)


#: Which function a worker calls per run; tests replace it through ``run_task(..., executor=)``.
RunFunction = Callable[[ExperimentSpec, RunAddress], RunRecord]


def run_task(task: Task, executor: RunFunction | None = None) -> int:
    """Worker entry point: do each run of the task that is not stored yet; return how many ran.

    Runs already complete (a resumed or duplicated task) are skipped, so a task may be retried.
    """
    if task.addresses:
        # The driver prepared the spec directory of its own build of the domains; a worker
        # whose code builds one of them differently must not add runs of another model there.
        register_targets(task.spec.targets)  # a worker's spec is unpickled, not constructed
        check_domains(
            Path(task.results_dir) / task.addresses[0].spec_hash, (a.domain for a in task.addresses)
        )
    store = RunStore(task.results_dir, task.spec)
    run = execute_run if executor is None else executor
    done = 0
    with writer_lock(store.root):
        for address in task.addresses:
            if store.is_complete(address):
                continue
            record = run(task.spec, address)
            store.write(address, record)
            if task.log_runs:
                log_run(store.root, address, record)
            done += 1
    return done


# ----------------------------------------------------------------------------- per-run logs
#: Directory of the per-run logs inside a spec directory (``reproduce --log-runs``).
LOG_DIR = "logs"
#: Subdirectory of :data:`LOG_DIR` with the TensorBoard event files (one directory per run).
TENSORBOARD_DIR = "tensorboard"


def log_paths(spec_root: Path, address: RunAddress) -> tuple[Path, Path]:
    """(CSV file, TensorBoard directory) of one run's log; the run file's place under
    :data:`LOG_DIR` (``logs/<domain>/<algorithm>/run_0000.csv``)."""
    relative = address.relative_path()
    return (
        spec_root / LOG_DIR / relative.with_suffix(".csv"),
        spec_root / LOG_DIR / TENSORBOARD_DIR / relative.with_suffix(""),
    )


def log_run(spec_root: Path, address: RunAddress, record: RunRecord) -> list[Path]:
    """Write a stored run's per-episode log: a CSV (episode, steps, return, success), and
    TensorBoard scalars ``steps``, ``return``, ``success`` when the ``tensorboard`` package is
    installed (the extra ``tensorboard``).

    The log is read from the run's record after it was stored: it changes no result and no
    spec hash. Each file appears whole (written atomically) or not at all.
    """
    import csv

    from landmark_rl.files import atomic_open

    csv_path, board_dir = log_paths(Path(spec_root), address)
    steps = np.asarray(record.data["steps"], dtype=np.int64)
    returns = np.asarray(record.data["returns"], dtype=np.float64)
    success = np.asarray(record.data.get("success", ()), dtype=bool)
    with atomic_open(csv_path, "w", newline="", root=spec_root) as handle:
        writer = csv.writer(handle)
        writer.writerow(["episode", "steps", "return", "success"])
        for i in range(len(steps)):
            ok = int(success[i]) if len(success) == len(steps) else ""
            writer.writerow([i, int(steps[i]), repr(float(returns[i])), ok])
    written = [csv_path]
    if tensorboard_available():
        written.append(write_tensorboard(board_dir, steps, returns, success))
    return written


def tensorboard_available() -> bool:
    """Whether the ``tensorboard`` package (its event-file writer) can be imported."""
    try:
        from tensorboard.compat.proto.event_pb2 import Event  # noqa: F401
        from tensorboard.compat.proto.summary_pb2 import Summary  # noqa: F401
        from tensorboard.summary.writer.event_file_writer import EventFileWriter  # noqa: F401
    except ImportError:
        return False
    return True


def write_tensorboard(
    directory: Path, steps: np.ndarray, returns: np.ndarray, success: np.ndarray
) -> Path:
    """TensorBoard scalars of one run (x axis: the episode), written into a hidden sibling
    directory that replaces ``directory`` when complete."""
    import secrets
    import shutil

    from tensorboard.compat.proto.event_pb2 import Event
    from tensorboard.compat.proto.summary_pb2 import Summary
    from tensorboard.summary.writer.event_file_writer import EventFileWriter

    tmp = directory.with_name(f".{directory.name}.{secrets.token_hex(4)}.tmp")
    try:
        writer = EventFileWriter(str(tmp))
        for i in range(len(steps)):
            values = [
                Summary.Value(tag="steps", simple_value=float(steps[i])),
                Summary.Value(tag="return", simple_value=float(returns[i])),
            ]
            if len(success) == len(steps):
                values.append(Summary.Value(tag="success", simple_value=float(success[i])))
            writer.add_event(Event(step=i, wall_time=0.0, summary=Summary(value=values)))
        writer.close()
        if directory.exists():
            shutil.rmtree(directory)  # a rerun's log replaces the old one
        os.replace(tmp, directory)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return directory


@dataclass(frozen=True)
class BoundTask:
    """A task together with a replacement per-run function (tests, benchmarks)."""

    task: Task
    executor: RunFunction

    @property
    def cost(self) -> float:
        return self.task.cost

    @property
    def addresses(self) -> tuple[RunAddress, ...]:
        return self.task.addresses


def execute_task(task: Task | BoundTask) -> int:
    """What a backend calls in the worker (module-level, so every backend can pickle it)."""
    if isinstance(task, BoundTask):
        return run_task(task.task, task.executor)
    return run_task(task)
