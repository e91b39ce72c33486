"""FinitePOMDP facts owned by the model itself: the fingerprint that addresses results."""

from __future__ import annotations

import numpy as np

import landmark_rl.domains as domains
import landmark_rl.experiments.spec as spec_module
from landmark_rl.experiments.spec import parse_spec
from landmark_rl.model import FinitePOMDP

SPEC = """
name = "fp"
root_seed = 3
runs = 1
domains = ["four_rooms"]
algorithms = ["sarsa_lambda"]
[episodes]
four_rooms = 5
"""


def _chain(step_reward: float = 0.0) -> FinitePOMDP:
    T = np.zeros((1, 2, 2))
    T[0, 0, 1] = T[0, 1, 1] = 1.0
    O = np.zeros((1, 2, 2))
    O[0, 0, 0] = O[0, 1, 1] = 1.0
    R = np.full((1, 2, 2), step_reward)
    return FinitePOMDP(T, O, R, start=[1, 0], terminal=[False, True])


def test_fingerprint_is_stable_and_sees_every_change():
    base = _chain()
    assert base.fingerprint == _chain().fingerprint  # content, not identity
    changed = {
        "reward": _chain(-1.0),
        "discount": base.replace(discount=0.5),
        "names": base.replace(observation_names=("x", "y")),
        "designer": base.replace(designer_landmarks=(1,)),
    }
    prints = {what: model.fingerprint for what, model in changed.items()}
    assert base.fingerprint not in prints.values()
    assert len(set(prints.values())) == len(prints)


def test_spec_hash_changes_when_a_domain_changes(monkeypatch):
    original = parse_spec(SPEC, source="fp.toml").spec_hash
    assert parse_spec(SPEC, source="fp.toml").spec_hash == original
    real = domains.load_domain("four_rooms")
    # Patched where the spec looks it up (a module-level import of experiments/spec.py).
    monkeypatch.setattr(spec_module, "load_domain", lambda name: real.replace(discount=0.5))
    assert parse_spec(SPEC, source="fp.toml").spec_hash != original
