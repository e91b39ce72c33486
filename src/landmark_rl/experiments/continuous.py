"""One run of a continuous ``gym_`` domain of a spec (docs/continuous.md).

:func:`execute_continuous_run` is the sweep's per-run function for specs whose domains are
discretised continuous Gymnasium envs: ``learn()`` on the domain with the run's seed
(:func:`~landmark_rl.experiments.worker.run_seed`), stored like any run. There are no oracle
runs: they need ground-truth landmarks, which a discretised env does not have.
"""

from __future__ import annotations

import time

from landmark_rl.agents import learn
from landmark_rl.experiments.spec import ExperimentSpec, algorithm_preset
from landmark_rl.experiments.store import RunAddress, RunRecord
from landmark_rl.experiments.worker import record_from_result, run_params, run_seed


def execute_continuous_run(spec: ExperimentSpec, address: RunAddress) -> RunRecord:
    """Run one address of a continuous spec and turn the result into a record."""
    learning, discovery = run_params(spec, address.algorithm)
    seed = run_seed(spec, address)
    cpu0, wall0 = time.process_time(), time.perf_counter()
    result = learn(
        address.domain,
        algorithm_preset(address.algorithm)[0],
        episodes=int(spec.episodes[address.domain]),
        seed=seed,
        params=learning,
        discovery=discovery,
        progress=False,
    )
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    return record_from_result(spec, address, result, seed, cpu_seconds=cpu, wall_seconds=wall)
