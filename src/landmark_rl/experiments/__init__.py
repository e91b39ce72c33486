"""Reproduction sweeps: TOML specs, a resumable runner, the per-run result store and backends.

>>> from landmark_rl.experiments import load_packaged_spec, run_sweep
>>> spec = load_packaged_spec("quick")
>>> outcome = run_sweep(spec, "results")          # doctest: +SKIP

See :mod:`~landmark_rl.experiments.spec`, :mod:`~landmark_rl.experiments.runner` (the sweep
driver), :mod:`~landmark_rl.experiments.worker` (one run and its oracles, a task of runs),
:mod:`~landmark_rl.experiments.store` and :mod:`~landmark_rl.experiments.backends`;
the stored format is documented in ``docs/results-schema.md``.
"""

from landmark_rl.experiments.runner import SweepOutcome, plan_tasks, run_sweep
from landmark_rl.experiments.spec import (
    ALGORITHM_TABLE,
    DOMAIN_TABLE,
    RESULTS_SCHEMA_VERSION,
    ExperimentSpec,
    load_packaged_spec,
    load_spec,
    packaged_spec_path,
    parse_spec,
)
from landmark_rl.experiments.store import CorruptRunError, RunAddress, RunRecord, RunStore
from landmark_rl.experiments.worker import run_seed

__all__ = [
    "ALGORITHM_TABLE",
    "DOMAIN_TABLE",
    "RESULTS_SCHEMA_VERSION",
    "CorruptRunError",
    "ExperimentSpec",
    "RunAddress",
    "RunRecord",
    "RunStore",
    "SweepOutcome",
    "load_packaged_spec",
    "load_spec",
    "packaged_spec_path",
    "parse_spec",
    "plan_tasks",
    "run_seed",
    "run_sweep",
]
