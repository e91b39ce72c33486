"""The CPU pass: identification cost of every MDD/DDCF run, measured so noise cannot flip it.

The identification CPU seconds recorded during a sweep are a few milliseconds per run, measured
while other workers share the cores: two runs of the same sweep can order MDD and DDCF
differently. This pass measures them again after the sweep, in one process, with BLAS (and
numba) on one thread:

1. For each stored MDD/DDCF run, its discovery episodes are regenerated: the learning loop of
   ``landmark_rl.agents.learn`` for the first ``discovery.episodes`` episodes, with the run's seed,
   parameters and identifier in the loop (identification feeds the landmarks back into learning,
   so the episodes depend on it). The regenerated steps and identified landmarks must equal the
   stored ones, else the run is refused (other code or library versions made the results).
2. The recorded episodes are replayed through a fresh identifier ``repeats`` times (default 5):
   the identifier's own accounting (``DiscoveryStats.identification_cpu_seconds``: construction,
   MDD's precomputation included, and every ``observe_episode``), with the garbage collector
   off. Repeats are interleaved across the runs of a domain (repeat 1 of every run, then repeat
   2, ...) and MDD and DDCF alternate, so a slow drift of the machine's load hits both alike.
3. Steps 1–2 run twice over every domain (:data:`PASSES` independent passes, minutes apart),
   so the report can tell a verdict that two measurements share from one that flips between
   them ("not stable between runs").
4. Per run: the median of all repeats (and min, max), the median of each pass, the in-sweep
   seconds for comparison, and the identifier's machine-independent work counts
   (:data:`WORK_FIELDS`), the same on every machine and every repeat.

The result is ``<spec_dir>/cpu_pass.json``; :func:`load_or_measure` reuses it while every run's
digest, the spec hash and the repeat count still match. ``python -m landmark_rl.experiments.
cpu_pass RESULTS_DIR [--repeats K]`` runs the pass on its own (what :func:`run_cpu_pass` starts, as
a child process whose thread variables are set before numpy is imported).
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from landmark_rl.agents.api import _make_rng, _warm_up
from landmark_rl.agents.kernels import run_with_params
from landmark_rl.agents.params import rule_of
from landmark_rl.discovery import make_identifier
from landmark_rl.domains import load_domain
from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.spec import (
    DISCOVERY_ALGORITHMS,
    ExperimentSpec,
    algorithm_preset,
    load_spec,
)
from landmark_rl.experiments.store import (
    STORED_TOML,
    RunAddress,
    iter_records,
    library_versions,
    read_manifest,
)
from landmark_rl.experiments.worker import run_params, run_seed
from landmark_rl.files import read_input_bytes, write_text_atomically

#: Replays per run in each pass; the pass keeps their median.
DEFAULT_REPEATS = 3
#: Independent passes over every run (each regenerates the episodes and replays them).
PASSES = 2
#: Name of the pass's output in the spec directory.
CPU_PASS_FILE = "cpu_pass.json"
#: Bump when the measurement changes (an older file is then measured again).
CPU_PASS_VERSION = 3
#: Work counts of ``DiscoveryStats`` reported beside the seconds (machine-independent).
WORK_FIELDS = (
    "dd_evaluations",
    "dd_bag_terms",
    "dd_instance_terms",
    "graph_edges_added",
    "distance_entries_changed",
)
#: Thread variables set for the pass's process (before numpy and numba are imported).
THREAD_VARIABLES = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "NUMBA_NUM_THREADS": "1",
}


# ----------------------------------------------------------------------------- one run


def discovery_episodes(
    spec: ExperimentSpec, address: RunAddress, model: Any
) -> tuple[list[tuple[np.ndarray, np.ndarray, int, bool]], Any, np.ndarray]:
    """Regenerate the discovery episodes of a stored MDD/DDCF run.

    The loop is that of ``landmark_rl.agents.api._learn_with_discovery`` (the same kernel calls
    in the same order on the same random stream), stopped after the identification episodes.

    Returns:
        (episodes, stats, steps): each episode as (observations, actions, steps, success), the
        identifier's ``DiscoveryStats`` and the steps of those episodes (to check against the
        stored run).
    """
    learning, discovery = run_params(spec, address.algorithm)
    episodes = int(spec.episodes[address.domain])
    learning = learning.replace(episodes=episodes)
    rng = _make_rng(run_seed(spec, address))
    rule = rule_of(algorithm_preset(address.algorithm)[0])  # *_improved: same learner
    epsilons = learning.epsilons(episodes)
    q = np.zeros((model.n_observations, model.n_actions), dtype=np.float64)
    mask = np.zeros(model.n_observations, dtype=bool)
    identifier = make_identifier(DISCOVERY_ALGORITHMS[address.algorithm], model, discovery)
    _warm_up(model, rule, learning, q, mask, rng, record=True)
    recorded = []
    for episode in range(min(int(discovery.episodes), episodes)):
        batch = run_with_params(
            model, rule, learning, q, mask, epsilons[episode : episode + 1], rng, record=True
        )
        item = (
            np.array(batch.observations, dtype=np.int64),
            np.array(batch.actions, dtype=np.int64),
            int(batch.steps[0]),
            bool(batch.success[0]),
        )
        recorded.append(item)
        identifier.observe_episode(*item)
        mask = np.array(identifier.landmark_mask, dtype=bool)
    steps = np.array([item[2] for item in recorded], dtype=np.int64)
    return recorded, identifier.stats(), steps


def replay(kind: str, model: Any, discovery: Any, episodes: list[tuple]) -> Any:
    """One replay of recorded episodes through a fresh identifier; returns its DiscoveryStats."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        identifier = make_identifier(kind, model, discovery)
        for item in episodes:
            identifier.observe_episode(*item)
        return identifier.stats()
    finally:
        if enabled:
            gc.enable()


def _check_replayable(stored: _Stored, stats: Any, steps: np.ndarray) -> None:
    if not np.array_equal(stored.steps_head[: len(steps)], steps) or not np.array_equal(
        np.asarray(sorted(stats.landmarks), dtype=np.int64), stored.landmarks
    ):
        raise LandmarkRLError(
            f"cpu pass: {stored.address.label()}: the regenerated discovery episodes differ "
            "from the "
            "stored run (made by other code or library versions?); rerun the sweep"
        )


# ----------------------------------------------------------------------------- the pass


def measure(spec_dir: str | Path, repeats: int = DEFAULT_REPEATS, progress: bool = False) -> dict:
    """Measure every stored MDD/DDCF run of a spec directory (see the module docstring)."""
    if isinstance(repeats, bool) or not isinstance(repeats, int) or repeats < 1:
        raise LandmarkRLError(f"cpu pass: repeats must be a positive integer, got {repeats!r}")
    spec_dir = Path(spec_dir)
    manifest = read_manifest(spec_dir)
    spec = load_spec(spec_dir / STORED_TOML)
    if spec.spec_hash != manifest.get("spec_hash"):
        raise LandmarkRLError(
            f"cpu pass: {spec_dir}: its spec.toml gives spec hash {spec.spec_hash}, not the "
            f"manifest's {manifest.get('spec_hash')} (other code or domains?)"
        )
    by_domain: dict[str, list[_Stored]] = {}
    for item in _discovery_records(spec_dir):
        by_domain.setdefault(item.address.domain, []).append(item)
    started = time.perf_counter()
    # (domain, algorithm, run) → (stored run, seconds per pass, last stats, episodes count)
    measured: dict[tuple[str, str, int], tuple[_Stored, list[list[float]], Any, int]] = {}
    for pass_index in range(PASSES):
        for domain, items in by_domain.items():
            model = load_domain(domain)
            # Runs with the same index (MDD's and DDCF's) are measured together, their replays
            # alternating; only their episodes are held in memory at a time.
            groups: dict[int, list[_Stored]] = {}
            for item in items:
                groups.setdefault(item.address.run, []).append(item)
            for run in sorted(groups):
                group = sorted(groups[run], key=lambda item: item.address.algorithm)
                prepared: list[tuple[_Stored, list[tuple], Any, list[float], list[Any]]] = []
                for item in group:
                    episodes, stats, steps = discovery_episodes(spec, item.address, model)
                    _check_replayable(item, stats, steps)
                    prepared.append((item, episodes, _params_of(spec, item.address), [], []))
                for _ in range(repeats):
                    for item, episodes, discovery, seconds, last in prepared:
                        kind = DISCOVERY_ALGORITHMS[item.address.algorithm]
                        stats = replay(kind, model, discovery, episodes)
                        _check_replayable(item, stats, np.array([e[2] for e in episodes]))
                        seconds.append(float(stats.identification_cpu_seconds))
                        last[:] = [stats]
                for item, episodes, _discovery, seconds, last in prepared:
                    key = (item.address.domain, item.address.algorithm, item.address.run)
                    entry = measured.setdefault(key, (item, [], last[0], len(episodes)))
                    entry[1].append(seconds)
            if progress:
                print(
                    f"cpu pass {pass_index + 1}/{PASSES}: {domain}: {len(items)} runs × "
                    f"{repeats} ({time.perf_counter() - started:.0f} s)",
                    file=sys.stderr,
                )
    rows = []
    for (domain, algorithm, run), (item, passes, last, n_episodes) in measured.items():
        seconds = [x for one in passes for x in one]
        rows.append(
            {
                "domain": domain,
                "algorithm": algorithm,
                "run": run,
                "digest": item.digest,
                "seconds": seconds,
                "pass_medians": [float(np.median(one)) for one in passes],
                "median_seconds": float(np.median(seconds)),
                "min_seconds": float(np.min(seconds)),
                "max_seconds": float(np.max(seconds)),
                "in_sweep_seconds": item.in_sweep_seconds,
                "episodes": n_episodes,
                "work": {name: int(getattr(last, name)) for name in WORK_FIELDS},
            }
        )
    return {
        "version": CPU_PASS_VERSION,
        "spec_hash": manifest.get("spec_hash"),
        "repeats": repeats,
        "passes": PASSES,
        "threads": {name: os.environ.get(name) for name in THREAD_VARIABLES},
        "versions": library_versions(),
        "seconds": time.perf_counter() - started,
        "runs": rows,
    }


def _params_of(spec: ExperimentSpec, address: RunAddress) -> Any:
    return run_params(spec, address.algorithm)[1]


@dataclass(frozen=True)
class _Stored:
    """What the pass needs of a stored MDD/DDCF run (not its whole record)."""

    address: RunAddress
    digest: str
    steps_head: np.ndarray
    landmarks: np.ndarray
    in_sweep_seconds: float


def measures(algorithm: str) -> bool:
    """Whether the pass measures the runs of an entry: MDD and DDCF of every discovery preset
    (the paper preset's for the Figure 4 claim, the others for their cost against it, same
    runs; docs/decisions.md#cpu-pass-presets)."""
    return algorithm in DISCOVERY_ALGORITHMS


def _discovery_records(spec_dir: Path, head: int = 100_000) -> list[_Stored]:
    """The stored runs the pass measures, each with its first ``head`` episodes' steps."""
    return [
        _Stored(
            address,
            record.digest,
            np.asarray(record.data["steps"])[:head].copy(),
            np.asarray(record.data.get("landmarks", ()), dtype=np.int64),
            float(record.timing.get("identification_cpu_seconds", float("nan"))),
        )
        for address, record in iter_records(spec_dir)
        if measures(address.algorithm)
    ]


def is_current(
    content: Any,
    spec_hash: str | None,
    digests: Mapping[tuple[str, str, int], str],
    repeats: int | None = None,
) -> bool:
    """Whether a stored pass covers exactly the runs now stored, with the same settings.

    Args:
        content: the stored pass (``cpu_pass.json``).
        spec_hash: the spec directory's (its manifest's).
        digests: (domain, algorithm, run) → data digest of every stored run the pass measures
            (:func:`measures`).
        repeats: the repeat count asked for; ``None`` accepts any.
    """
    try:
        if (
            content.get("version") != CPU_PASS_VERSION
            or content.get("spec_hash") != spec_hash
            or (repeats is not None and content.get("repeats") != repeats)
        ):
            return False
        stored = {(r["domain"], r["algorithm"], r["run"]): r["digest"] for r in content["runs"]}
    except (AttributeError, KeyError, TypeError):
        return False
    return stored == dict(digests)


def _is_current(content: Any, spec_dir: Path, repeats: int | None) -> bool:
    """:func:`is_current` against the runs stored now (read here)."""
    try:
        spec_hash = read_manifest(spec_dir).get("spec_hash")
    except LandmarkRLError:
        return False
    now = {
        (r.address.domain, r.address.algorithm, r.address.run): r.digest
        for r in _discovery_records(spec_dir, head=0)
    }
    return is_current(content, spec_hash, now, repeats)


def read_stored(spec_dir: str | Path) -> Any:
    """The content of a spec directory's ``cpu_pass.json``, ``None`` when it is missing or not
    JSON (whether it is current is :func:`is_current`'s question)."""
    try:
        raw = read_input_bytes(Path(spec_dir) / CPU_PASS_FILE, 64 * 2**20, "a CPU pass file")
        return json.loads(raw)
    except (OSError, ValueError, RecursionError, LandmarkRLError):
        return None


def write(spec_dir: str | Path, content: dict) -> Path:
    path = Path(spec_dir) / CPU_PASS_FILE
    write_text_atomically(path, json.dumps(content, indent=1) + "\n")
    return path


def load(spec_dir: str | Path, repeats: int | None = None) -> dict | None:
    """The stored pass of a spec directory when it is current, else ``None``.

    Current: same pass version and spec hash, the same runs with the same digests and, unless
    ``repeats`` is ``None``, the same number of repeats."""
    content = read_stored(spec_dir)
    if content is None:
        return None
    return content if _is_current(content, Path(spec_dir), repeats) else None


def run_cpu_pass(
    spec_dir: str | Path, repeats: int = DEFAULT_REPEATS, progress: bool = True
) -> dict | None:
    """The pass of a spec directory: reused when current, else measured in a child process.

    The child process has its thread variables (:data:`THREAD_VARIABLES`) set before numpy is
    imported, so BLAS and numba use one thread whatever the caller's process has loaded.
    Returns ``None`` when the directory holds no MDD/DDCF run.
    """
    spec_dir = Path(spec_dir)
    current = load(spec_dir, repeats)
    if current is not None:
        return current
    if not _discovery_records(spec_dir):
        return None
    env = {**os.environ, **THREAD_VARIABLES}
    command = [sys.executable, "-m", "landmark_rl.experiments.cpu_pass", str(spec_dir)]
    command += ["--repeats", str(repeats)]
    if not progress:
        command.append("--quiet")
    # Its own session: a Ctrl-C (or `timeout -s INT`) sent to the command's process group
    # reaches this process alone, which stops the child with SIGTERM: the child then ends
    # quietly (before its handler is set, SIGTERM's default action ends it silently) instead of
    # printing a KeyboardInterrupt traceback from wherever it was, mid-import say.
    child = subprocess.Popen(command, env=env, start_new_session=True)
    try:
        returncode = child.wait()
    except BaseException:
        child.terminate()
        child.wait()
        raise
    if returncode != 0:
        raise LandmarkRLError(f"cpu pass on {spec_dir} failed (exit status {returncode})")
    content = load(spec_dir, repeats)
    if content is None:
        raise LandmarkRLError(f"cpu pass on {spec_dir} wrote no current {CPU_PASS_FILE}")
    return content


def _stop(signum: int, frame: object) -> None:
    """SIGTERM from the command that started the pass: unwind (atomic writes clean up)."""
    raise KeyboardInterrupt


def main(argv: Iterable[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m landmark_rl.experiments.cpu_pass", description=__doc__.splitlines()[0]
    )
    parser.add_argument("spec_dir", help="a spec directory (results/<spec hash>)")
    parser.add_argument("--repeats", type=int, default=DEFAULT_REPEATS)
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(list(argv) if argv is not None else None)
    for name, value in THREAD_VARIABLES.items():
        if os.environ.get(name) != value:
            print(f"cpu pass: warning: {name} is not {value}", file=sys.stderr)
    main_thread = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGTERM, _stop) if main_thread else None
    try:
        content = measure(args.spec_dir, args.repeats, progress=not args.quiet)
        path = write(args.spec_dir, content)
    except LandmarkRLError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # stopped by the command that started it, which says so
        return 128 + signal.SIGTERM
    finally:
        if main_thread:
            signal.signal(signal.SIGTERM, previous)
    if not args.quiet:
        print(f"cpu pass: {path} ({content['seconds']:.0f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
