"""Landmark memory: kernel ≡ reference, key splitting on online identification, the cap."""

from __future__ import annotations

import json

import numpy as np
import pytest

from landmark_rl.agents import LearningParams, learn
from landmark_rl.agents.beyond import _Memory
from landmark_rl.domains import load_domain
from landmark_rl.errors import LandmarkRLError
from landmark_rl.paper import DOMAIN_NAMES
from test_agents_qlambda import SHORT, _compare


@pytest.mark.parametrize("domain", DOMAIN_NAMES)
def test_kernel_equals_reference_on_paper_domains(domain):
    model = load_domain(domain)
    mask = np.asarray(model.designer_landmark_mask, dtype=bool)
    _, q = _compare(model, "sarsa_landmark_memory", mask, seed=4, q_start=9)
    assert q.shape == ((mask.sum() + 1) * model.n_observations, model.n_actions)
    assert np.any(q != np.random.default_rng(9).normal(size=q.shape))


def test_without_landmarks_it_is_sarsa_landmark_none():
    """No landmark: one slot, the key is the observation, the rule SarsaLandmark's with λ = 1."""
    model = load_domain("four_rooms")
    params = LearningParams(max_steps=500)
    memory = learn(model, "sarsa_landmark_memory", episodes=60, seed=2, params=params,
                   landmarks=[])  # fmt: skip
    none = learn(model, "sarsa_landmark_none", episodes=60, seed=2, params=params)
    np.testing.assert_array_equal(memory.steps, none.steps)
    assert memory.q.tobytes() == none.q.tobytes()


def test_memory_keys_by_last_landmark():
    """Rows of a landmark's slot are learned only after that landmark was seen: a goal ends the
    episode, so its slot's rows stay at 0; the other landmarks' rows learn."""
    model = load_domain("four_rooms")
    result = learn(model, "sarsa_landmark_memory", episodes=200, seed=1)
    n_o = model.n_observations
    slots = result.landmark_slots
    assert slots[0] == -1 and sorted(slots[1:]) == sorted(np.flatnonzero(
        model.designer_landmark_mask))  # fmt: skip
    q = result.q.reshape(len(slots), n_o, model.n_actions)
    goals = set(np.asarray(model.goal_observations).tolist())
    for slot, o in enumerate(slots[1:], start=1):
        if int(o) in goals:
            assert np.all(q[slot] == 0.0)
        else:
            assert np.any(q[slot] != 0.0)


def test_split_copies_the_unsplit_rows():
    model = load_domain("four_rooms")
    mask = np.zeros(model.n_observations, dtype=bool)
    for split in ("copy", "zero"):
        memory = _Memory("m", model, LearningParams(memory_split=split), True)
        memory.q[:] = np.arange(memory.q.size, dtype=np.float64).reshape(memory.q.shape)
        base = memory.q.copy()
        mask[[3, 7]] = True
        memory.add_landmarks(mask)
        assert memory.slot_obs == [-1, 3, 7] and memory.slot_of[3] == 1 and memory.slot_of[7] == 2
        blocks = memory.q.reshape(3, model.n_observations, model.n_actions)
        np.testing.assert_array_equal(blocks[0], base)
        expected = base if split == "copy" else np.zeros_like(base)
        np.testing.assert_array_equal(blocks[1], expected)
        np.testing.assert_array_equal(blocks[2], expected)
        memory.add_landmarks(mask)  # nothing new: nothing changes
        assert memory.q.shape[0] == 3 * model.n_observations
        mask[:] = False


def test_online_identification_splits_keys():
    model = load_domain("virtual_office")
    params = LearningParams(max_steps=2000)
    runs = {
        split: learn(
            model,
            "sarsa_landmark_memory_ddcf_improved",
            episodes=250,
            seed=3,
            params=params.replace(memory_split=split),
        )
        for split in ("copy", "zero")
    }
    copy = runs["copy"]
    assert len(copy.landmarks) > 0 and copy.discovery is not None
    assert copy.q.shape[0] == len(copy.landmark_slots) * model.n_observations
    assert set(copy.landmark_slots[1:]) >= set(copy.landmarks.tolist())
    first = min(copy.landmark_episodes.values())
    # Up to the first identification the two runs are the same run.
    np.testing.assert_array_equal(copy.steps[: first + 1], runs["zero"].steps[: first + 1])
    assert not np.array_equal(copy.steps, runs["zero"].steps)


def test_cap_refuses_in_one_line():
    model = load_domain("four_rooms")
    with pytest.raises(LandmarkRLError, match="memory_cap") as info:
        learn(model, "sarsa_landmark_memory", episodes=2, params=LearningParams(memory_cap=50))
    assert "\n" not in str(info.value)


def test_given_landmarks_refused_for_online_entries():
    with pytest.raises(LandmarkRLError, match="identifies its own"):
        learn("four_rooms", "sarsa_landmark_memory_mdd", episodes=2, landmarks=[1])


def test_greedy_evaluation_uses_the_memory():
    result = learn("four_rooms", "sarsa_landmark_memory", episodes=400, seed=0, params=SHORT)
    greedy = result.evaluate(20, seed=1)
    assert greedy.success_rate > 0.5
    assert result.rows == "landmark_memory"


def test_cli_run_matches_learn(capsys):
    from landmark_rl.cli import main

    argv = ["four_rooms", "--algorithm", "sarsa_landmark_memory", "--episodes", "40"]
    assert main(["run", *argv, "--shaping", "--seed", "4", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    result = learn("four_rooms", "sarsa_landmark_memory", episodes=40, seed=4,
                   params=LearningParams(shaping=True))  # fmt: skip
    assert summary["mean_steps"] == pytest.approx(float(result.steps.mean()), rel=0, abs=0)
    assert summary["params"]["shaping"] is True


def _compare_unsplit(model, mask, seed, episodes=6, params=None):
    """Kernel and reference with ``memory_start = "unsplit"`` from the same seed and Q."""
    from landmark_rl.agents.beyond import BEYOND_ALGORITHMS, _run
    from landmark_rl.agents.beyond_reference import reference_beyond_run

    params = params or LearningParams(max_steps=300, memory_start="unsplit")
    config = BEYOND_ALGORITHMS["sarsa_landmark_memory"]
    memory = _Memory("sarsa_landmark_memory", model, params, True)
    memory.add_landmarks(mask)
    memory.q[:] = np.random.default_rng(seed + 1).normal(size=memory.q.shape)
    q0 = memory.q.copy()
    eps = params.epsilons(episodes)
    phi = np.zeros(memory.n_slots)
    kern = _run(config, params, model, mask, memory, phi, eps, np.random.default_rng(seed),
                params.alpha, False)  # fmt: skip
    used: set[int] = set()
    assert params.memory_start == "unsplit"
    ref = reference_beyond_run(
        model, mask, memory.slot_of, phi, q0, eps, np.random.default_rng(seed), config=config,
        params=params, used=used,
    )  # fmt: skip
    np.testing.assert_array_equal(kern[0], ref[0])
    assert kern[1].tobytes() == ref[1].tobytes()
    assert memory.q.tobytes() == ref[3].tobytes()
    assert set(np.flatnonzero(memory.used)) == used
    return memory, q0


@pytest.mark.parametrize("domain", DOMAIN_NAMES)
def test_unsplit_start_kernel_equals_reference(domain):
    model = load_domain(domain)
    mask = np.asarray(model.designer_landmark_mask, dtype=bool)
    # Exploring only: from random Q a greedy walk can circle away from every landmark.
    params = LearningParams(
        max_steps=3000, memory_start="unsplit", epsilon_start=1.0, epsilon_end=1.0
    )
    memory, _ = _compare_unsplit(model, mask, seed=6, episodes=8, params=params)
    entered = np.flatnonzero(memory.used)
    assert len(entered) > 0 and entered.min() >= model.n_observations  # only split keys


def test_unsplit_start_copies_the_unsplit_key_on_first_entry():
    """From random Q, a split key never entered keeps its values; one entered started from its
    observation's slot-0 key, so runs differ from the default exactly when a split key is met."""
    model = load_domain("four_rooms")
    mask = np.asarray(model.designer_landmark_mask, dtype=bool)
    memory, q0 = _compare_unsplit(model, mask, seed=3, episodes=1)
    n_o = model.n_observations
    untouched = [k for k in range(n_o, memory.q.shape[0]) if not memory.used[k]]
    assert untouched and memory.q[untouched].tobytes() == q0[untouched].tobytes()
    params = LearningParams(max_steps=500)
    table = learn(model, "sarsa_landmark_memory", episodes=40, seed=2, params=params)
    unsplit = learn(model, "sarsa_landmark_memory", episodes=40, seed=2,
                    params=LearningParams(max_steps=500, memory_start="unsplit"))  # fmt: skip
    assert table.q.tobytes() != unsplit.q.tobytes()
    none = learn(model, "sarsa_landmark_memory", episodes=40, seed=2, landmarks=[],
                 params=LearningParams(max_steps=500, memory_start="unsplit"))  # fmt: skip
    base = learn(model, "sarsa_landmark_none", episodes=40, seed=2, params=params)
    assert none.q.tobytes() == base.q.tobytes()  # no landmark: no split key, nothing changes


def test_memory_start_is_checked():
    with pytest.raises(LandmarkRLError, match="memory_start: expected one of table, unsplit"):
        LearningParams(memory_start="mean")
