"""Seed indices must not depend on the process (e.g. on str hash randomisation)."""

from __future__ import annotations

import os
import subprocess
import sys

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
