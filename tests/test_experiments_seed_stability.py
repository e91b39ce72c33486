"""Seed indices must not depend on the process (e.g. on str hash randomisation)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from landmark_rl.experiments.spec import domain_index

NAMES = ("some_new_domain", "another_one")


def test_domain_index_of_an_unlisted_domain_is_the_same_in_another_process():
    code = (
        "from landmark_rl.experiments.spec import domain_index; "
        f"print(*[domain_index(n) for n in {NAMES!r}])"
    )
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    ).stdout.split()
    here = [domain_index(n) for n in NAMES]
    assert [int(x) for x in out] == here
    assert all(i >= 1000 for i in here) and here[0] != here[1]


def test_entries_appended_to_the_minigrid_spec_keep_the_old_runs_seeds():
    """The learners beyond trace cutting were appended to experiments/minigrid.toml: every run of
    the entries it had before keeps its seed (its root seed and spawn key)."""
    import tomllib
    from pathlib import Path

    pytest.importorskip("minigrid")
    from landmark_rl.agents.beyond import BEYOND_ALGORITHMS
    from landmark_rl.experiments.spec import spec_from_mapping
    from landmark_rl.experiments.store import RunAddress
    from landmark_rl.experiments.worker import run_seed

    path = Path(__file__).resolve().parents[1] / "experiments" / "minigrid.toml"
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    new = spec_from_mapping(data, str(path))
    appended = {"sarsa_landmark_shaped", "sarsa_landmark_memory_shaped", *BEYOND_ALGORITHMS}
    old_algorithms = [a for a in data["algorithms"] if a not in appended]
    assert len(old_algorithms) < len(data["algorithms"])
    old = spec_from_mapping({**data, "algorithms": old_algorithms}, str(path))
    assert set(old.algorithms) < set(new.algorithms)
    for domain in old.domains:
        for algorithm in old.algorithms:
            for run in (0, old.runs_of(algorithm) - 1):
                a_old = RunAddress(old.spec_hash, domain, algorithm, run)
                a_new = RunAddress(new.spec_hash, domain, algorithm, run)
                s_old, s_new = run_seed(old, a_old), run_seed(new, a_new)
                assert (s_old.entropy, s_old.spawn_key) == (s_new.entropy, s_new.spawn_key)
