"""One spec directory as the report reads it, in one pass over its stored runs.

:meth:`SweepData.load` reads the manifest, the ground truth the runs were made with
(``truth.json``, :func:`~landmark_rl.experiments.store.load_truth`), every run record (the
committed maps' and the [layouts] sweep's, one :func:`~landmark_rl.experiments.store.iter_records`
pass) and the CPU pass (``cpu_pass.json``, used when it is current for the runs just read). The
report's sections take the :class:`SweepData`, so none of them reads a run record again; only what
needs a domain's model (the optimum, the domain figures) builds it, through
:func:`~landmark_rl.experiments.store.stored_domain`, which refuses a changed domain.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from landmark_rl.domains.layout_pools import parse_layout_name
from landmark_rl.experiments import cpu_pass as cpu
from landmark_rl.experiments.spec import ALGORITHM_TABLE, LEGACY_SEEDING, SWEEP_MARK
from landmark_rl.experiments.store import (
    RunAddress,
    RunRecord,
    iter_records,
    load_truth,
    read_manifest,
)
from landmark_rl.model import DomainTruth
from landmark_rl.report.results import DDCF, MDD, Results, RunSummary, summarize

#: The paper preset's automatic entries: the diagnostics (oracles, timeline, CPU) are theirs.
AUTOMATIC = (MDD, DDCF)
#: Oracle means stored with every MDD/DDCF run: diagnostics name → run file key.
ORACLE_KEYS = {
    "identified_from_start": "oracle_identified_steps",
    "clean_from_start": "oracle_clean_steps",
    "truth_from_start": "oracle_truth_steps",
}
#: The CPU split of a sweep: timing keys of the stored runs summed, by what they measure.
CPU_PARTS = {
    "learning": "learning_cpu_seconds",
    "identification": "identification_cpu_seconds",
    "oracles": "oracle_cpu_seconds",
}
#: Work counts shown beside the seconds (``experiments.cpu_pass.WORK_FIELDS``).
WORK_SHOWN = ("dd_instance_terms", "dd_bag_terms", "distance_entries_changed")


def is_identifying_plugin(algorithm: str, data: dict[str, np.ndarray]) -> bool:
    """Whether a stored run is a plug-in's that returned landmarks (scored against the ground
    truth, so its record holds ``discovery_precision``): it is in the identification figures
    and the timeline beside MDD and DDCF."""
    return (
        algorithm not in ALGORITHM_TABLE and SWEEP_MARK not in algorithm
    ) and "discovery_precision" in data


@dataclass
class DiscoveryRun:
    """What the diagnostics use of one stored MDD/DDCF run (or identifying plug-in's run)."""

    domain: str
    algorithm: str
    run: int
    mean_steps: float
    oracle: dict[str, float] = field(default_factory=dict)
    landmarks: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    landmark_episodes: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    in_sweep_seconds: float = math.nan
    work: dict[str, float] = field(default_factory=dict)


@dataclass(frozen=True)
class SweepData:
    """Everything a report uses of one spec directory.

    Attributes:
        spec_dir: the spec directory.
        manifest: its manifest (spec hash, name, normalised spec).
        truth: domain → the ground truth its runs were made with (``truth.json``).
        results: the runs on the spec's own domains, in the spec's orders.
        layouts: the runs of its [layouts] sweep (domains are layout names; empty without one).
        discovery_runs: the paper preset's MDD/DDCF runs with their oracles and landmarks, and
            the runs of plug-ins that returned landmarks (:func:`is_identifying_plugin`).
        cpu_split: process CPU seconds of the stored runs summed by part (learning,
            identification, oracles, other, total), with fractions and a note.
        cpu_pass: the CPU pass (``cpu_pass.json``) when it is current for these runs, else
            ``None``.
    """

    spec_dir: Path
    manifest: dict[str, Any]
    truth: dict[str, DomainTruth]
    results: Results
    layouts: Results
    discovery_runs: list[DiscoveryRun]
    cpu_split: dict[str, Any]
    cpu_pass: dict[str, Any] | None

    @property
    def spec(self) -> dict[str, Any]:
        """The normalised spec of the manifest."""
        return self.manifest.get("spec", {})

    @property
    def seeding(self) -> str:
        """The seeding design; a store made before the seeding key existed used independent
        streams per entry."""
        return str(self.spec.get("seeding", LEGACY_SEEDING))

    @classmethod
    def load(cls, spec_dir: str | Path) -> SweepData:
        """Read a spec directory: manifest, ground truth, every run record in one pass, the CPU
        pass."""
        spec_dir = Path(spec_dir)
        manifest = read_manifest(spec_dir)
        spec = manifest.get("spec", {})
        reader = _Reader()
        for address, record in iter_records(spec_dir, layouts=None):
            reader.add(address, record)
        stored = cpu.read_stored(spec_dir)
        current = stored is not None and cpu.is_current(
            stored, manifest.get("spec_hash"), reader.measured_digests
        )
        return cls(
            spec_dir=spec_dir,
            manifest=manifest,
            truth=load_truth(spec_dir),
            results=Results(reader.summaries, spec.get("domains", ()), spec.get("algorithms", ())),
            layouts=Results(reader.layout_summaries),
            discovery_runs=reader.discovery_runs(),
            cpu_split=reader.cpu_split(),
            cpu_pass=stored if current else None,
        )


class _Reader:
    """What the one pass over the records collects, record by record."""

    def __init__(self) -> None:
        self.summaries: list[RunSummary] = []
        self.layout_summaries: list[RunSummary] = []
        self.measured_digests: dict[tuple[str, str, int], str] = {}
        self._discovery: list[DiscoveryRun] = []
        self._oracle_sources: list[tuple[DiscoveryRun, dict[str, str]]] = []
        self._mean_steps: dict[tuple[str, str, int], float] = {}
        self._totals = dict.fromkeys((*CPU_PARTS, "other", "total"), 0.0)

    def add(self, address: RunAddress, record: RunRecord) -> None:
        summary = summarize(address, record)
        if parse_layout_name(address.domain) is not None:  # a run of the [layouts] sweep
            self.layout_summaries.append(summary)
            return
        self.summaries.append(summary)
        key = (address.domain, address.algorithm, address.run)
        self._mean_steps[key] = summary.mean_steps
        if cpu.measures(address.algorithm):
            self.measured_digests[key] = record.digest
        timing = record.timing
        parts = {k: float(timing.get(name, 0.0) or 0.0) for k, name in CPU_PARTS.items()}
        run_cpu = float(timing.get("run_cpu_seconds", 0.0) or 0.0)
        for k, v in parts.items():
            self._totals[k] += v
        # The run's process CPU beyond learning and identification (warm-up, records).
        self._totals["other"] += max(0.0, run_cpu - parts["learning"] - parts["identification"])
        self._totals["total"] += run_cpu + parts["oracles"]
        if address.algorithm in AUTOMATIC or is_identifying_plugin(address.algorithm, record.data):
            self._add_discovery(address, record, summary.mean_steps)

    def _add_discovery(self, address: RunAddress, record: RunRecord, mean_steps: float) -> None:
        data = record.data
        run = DiscoveryRun(
            domain=address.domain,
            algorithm=address.algorithm,
            run=address.run,
            mean_steps=mean_steps,
            oracle={
                name: float(np.asarray(data[key]).mean())
                for name, key in ORACLE_KEYS.items()
                if key in data and np.asarray(data[key]).size
            },
            landmarks=np.asarray(data.get("landmarks", ()), dtype=np.int64),
            landmark_episodes=np.asarray(data.get("landmark_episodes", ()), dtype=np.int64),
            in_sweep_seconds=float(record.timing.get("identification_cpu_seconds", math.nan)),
            work={
                name: float(data[f"discovery_{name}"])
                for name in WORK_SHOWN
                if f"discovery_{name}" in data
            },
        )
        sources = record.meta.get("oracle_sources") if isinstance(record.meta, dict) else None
        if isinstance(sources, dict):
            self._oracle_sources.append((run, sources))
        self._discovery.append(run)

    def discovery_runs(self) -> list[DiscoveryRun]:
        """The MDD/DDCF runs, sorted; an oracle a run did not compute because it *is* the run of
        another entry of the same (domain, run index) under common random numbers
        (``oracle_sources`` in the run's metadata, ``experiments.worker.shared_oracle_entries``)
        is read from that entry's stored run."""
        names = {key: name for name, key in ORACLE_KEYS.items()}
        for run, shared in self._oracle_sources:
            for key, entry in shared.items():
                value = self._mean_steps.get((run.domain, str(entry), run.run))
                if key in names and value is not None:
                    run.oracle[names[key]] = value
        return sorted(self._discovery, key=lambda r: (r.domain, r.algorithm, r.run))

    def cpu_split(self) -> dict[str, Any]:
        totals = self._totals
        total = totals["total"]
        return {
            "seconds": totals,
            "fractions": {k: (v / total if total > 0 else None) for k, v in totals.items()},
            "note": "process CPU seconds summed over the stored runs (sweep only: the CPU pass "
            "and the report are not included); other = a run's CPU beyond learning and "
            "identification (kernel warm-up, building the record)",
        }
