"""The stored runs as the report reads them: one :class:`RunSummary` per run, indexed by
:class:`Results`, and the range of each quantity its intervals are clipped to (:data:`RANGES`)."""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from landmark_rl.experiments.spec import ALGORITHM_TABLE, DISCOVERY_ALGORITHMS, DOMAIN_TABLE
from landmark_rl.experiments.store import RunAddress, RunRecord, iter_records
from landmark_rl.report.stats import Estimate, Interval, bootstrap_ci, mean_ci

#: The range of each quantity the report puts an interval on: bootstrap intervals are clipped
#: to it (a run's mean steps per episode is at least 1; rates and fractions lie in [0, 1]).
RANGES: dict[str, tuple[float, float]] = {
    "mean_steps": (1.0, math.inf),
    "success_rate": (0.0, 1.0),
    "precision": (0.0, 1.0),
    "recall": (0.0, 1.0),
    "identification_cpu_seconds": (0.0, math.inf),
    "concepts": (0.0, math.inf),
    "filtered_concepts": (0.0, math.inf),
    "landmarks": (0.0, math.inf),
    "greedy_steps": (1.0, math.inf),
    "greedy_success_rate": (0.0, 1.0),
}
SARSA, LANDMARK, MDD, DDCF, NO_LANDMARKS = ALGORITHM_TABLE[:5]
AUTOMATIC = (MDD, DDCF)


@dataclass
class RunSummary:
    """The numbers of one stored run that the report uses."""

    domain: str
    algorithm: str
    run: int
    mean_steps: float
    mean_return: float
    steps: np.ndarray = field(repr=False)
    concepts: float = math.nan
    filtered_concepts: float = math.nan
    identification_cpu_seconds: float = math.nan
    precision: float = math.nan
    recall: float = math.nan
    landmarks: int = 0
    wall_seconds: float = math.nan
    success_rate: float = math.nan
    #: The greedy evaluation stored with the run (mean steps, success rate; NaN without one).
    greedy_steps: float = math.nan
    greedy_success_rate: float = math.nan


def _scalar(data: dict[str, np.ndarray], key: str) -> float:
    return float(data[key]) if key in data else math.nan


def _mean_of(data: dict[str, np.ndarray], key: str) -> float:
    values = np.asarray(data.get(key, ()), dtype=np.float64)
    return float(values.mean()) if values.size else math.nan


def summarize(address: RunAddress, record: RunRecord) -> RunSummary:
    """The numbers of one stored run that the report uses."""
    data, timing = record.data, record.timing
    steps = np.asarray(data["steps"])
    success = np.asarray(data.get("success", ()), dtype=bool)
    # Every identifier's entry (both presets): the presets' CPU ratio reads them.
    is_discovery = address.algorithm in DISCOVERY_ALGORITHMS
    return RunSummary(
        domain=address.domain,
        algorithm=address.algorithm,
        run=address.run,
        mean_steps=float(steps.mean()) if len(steps) else math.nan,
        mean_return=float(np.asarray(data["returns"]).mean()) if len(steps) else math.nan,
        steps=steps,
        concepts=_scalar(data, "discovery_mean_concepts"),
        filtered_concepts=_scalar(data, "discovery_mean_filtered_concepts"),
        identification_cpu_seconds=(
            timing.get("identification_cpu_seconds", math.nan) if is_discovery else math.nan
        ),
        precision=_scalar(data, "discovery_precision"),
        recall=_scalar(data, "discovery_recall"),
        landmarks=len(data.get("landmarks", ())),
        wall_seconds=timing.get("wall_seconds", math.nan),
        success_rate=float(success.mean()) if len(success) else math.nan,
        greedy_steps=_mean_of(data, "greedy_steps"),
        greedy_success_rate=_mean_of(data, "greedy_success"),
    )


def collect(spec_dir: str | Path, layouts: bool = False) -> list[RunSummary]:
    """Summaries of every intact run under a spec directory (``layouts``: those of its
    [layouts] sweep instead, see :func:`~landmark_rl.experiments.store.iter_records`).

    A report reads its spec directory once, through :class:`landmark_rl.report.data.SweepData`;
    this is the summaries alone, for a caller that wants nothing else."""
    return [summarize(address, record) for address, record in iter_records(spec_dir, layouts)]


class Results:
    """Runs indexed by (domain, algorithm), with the orders the report lists them in."""

    def __init__(
        self,
        summaries: Iterable[RunSummary],
        domains: Iterable[str] = (),
        algorithms: Iterable[str] = (),
    ):
        self.cells: dict[tuple[str, str], list[RunSummary]] = {}
        for s in summaries:
            self.cells.setdefault((s.domain, s.algorithm), []).append(s)
        for runs in self.cells.values():
            runs.sort(key=lambda s: s.run)
        self.domains = _ordered(domains, {d for d, _ in self.cells}, DOMAIN_TABLE)
        self.algorithms = _ordered(algorithms, {a for _, a in self.cells}, ALGORITHM_TABLE)

    def runs(self, domain: str, algorithm: str) -> list[RunSummary]:
        return self.cells.get((domain, algorithm), [])

    def values(self, domain: str, algorithm: str, attr: str) -> np.ndarray:
        return np.asarray(
            [getattr(s, attr) for s in self.runs(domain, algorithm)], dtype=np.float64
        )

    def by_run(
        self, domain: str, algorithm: str, attr: str = "mean_steps", runs: int | None = None
    ) -> dict[int, float]:
        """One quantity of a cell's runs by run index (``runs``: only the indices below it)."""
        return {
            s.run: float(getattr(s, attr))
            for s in self.runs(domain, algorithm)
            if runs is None or s.run < runs
        }

    def paired(
        self,
        domain: str,
        first: str,
        second: str,
        attr: str = "mean_steps",
        runs: int | None = None,
    ) -> tuple[np.ndarray, np.ndarray]:
        """One quantity of two entries on the run indices both have, in run order: the pairs of
        every paired comparison (under common random numbers a run index is one random stream).

        Args:
            domain: the domain (or layout) of both cells.
            first, second: the entries compared.
            attr: the :class:`RunSummary` field.
            runs: only the run indices below this (``None``: all).
        """
        a, b = self.by_run(domain, first, attr, runs), self.by_run(domain, second, attr, runs)
        common = sorted(set(a) & set(b))
        return (
            np.asarray([a[i] for i in common], dtype=np.float64),
            np.asarray([b[i] for i in common], dtype=np.float64),
        )

    def estimate(self, domain: str, algorithm: str, attr: str) -> Estimate:
        """Mean and Student-t interval (the form of the paper's "± 95% CI")."""
        return mean_ci(self.values(domain, algorithm, attr))

    def interval(self, domain: str, algorithm: str, attr: str) -> Interval:
        """Mean and bootstrap interval, clipped to the quantity's range (:data:`RANGES`)."""
        bounds = RANGES.get(attr, (-math.inf, math.inf))
        return bootstrap_ci(self.values(domain, algorithm, attr), bounds)

    @property
    def n_runs(self) -> int:
        return sum(len(v) for v in self.cells.values())


def _ordered(preferred: Iterable[str], present: set[str], table: tuple[str, ...]) -> list[str]:
    """The spec's order for names that have results, then any other names found on disk."""
    out = [n for n in dict.fromkeys(preferred) if n in present]
    rest = [n for n in present if n not in out]
    out += sorted(rest, key=lambda n: (table.index(n) if n in table else len(table), n))
    return out
