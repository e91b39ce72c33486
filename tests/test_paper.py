"""landmark_rl.paper: one registry of the paper's domains and algorithms, and the old names are
aliases of it (so no second table can drift)."""

from __future__ import annotations

from landmark_rl import paper
from landmark_rl.agents import params
from landmark_rl.domains import DEFAULT_EPISODES, DOMAIN_NAMES, GYM_IDS, PAPER_TABLE1, load_domain
from landmark_rl.experiments import spec
from landmark_rl.report import paper as report_paper


def test_seeding_order_is_the_published_one():
    # Positions seed runs (docs/decisions.md#seeding): this order may only grow at the end.
    assert paper.DOMAIN_NAMES == (
        "four_rooms",
        "zigzag",
        "virtual_office",
        "large_landmark_grid",
        "elevator_escape",
    )
    assert paper.ALGORITHM_NAMES == (
        "sarsa_lambda",
        "sarsa_landmark",
        "sarsa_landmark_mdd",
        "sarsa_landmark_ddcf",
        "sarsa_landmark_none",
        "sarsa_landmark_mdd_improved",
        "sarsa_landmark_ddcf_improved",
        "sarsa_state",
        "sarsa_window",
        "sarsa_window_3",
        "qmdp",
        "q_lambda",
        "q_landmark",
        "q_landmark_mdd",
        "q_landmark_ddcf",
        "q_landmark_mdd_improved",
        "q_landmark_ddcf_improved",
        "sarsa_landmark_memory",
        "sarsa_landmark_memory_mdd",
        "sarsa_landmark_memory_ddcf",
        "sarsa_landmark_memory_mdd_improved",
        "sarsa_landmark_memory_ddcf_improved",
        "sarsa_landmark_shaped",
        "sarsa_landmark_memory_shaped",
    )


def test_published_numbers():
    assert paper.PAPER_TABLE1["elevator_escape"] == {
        "states": 674,
        "actions": 5,
        "observations": 245,
        "landmarks": 12,
    }
    assert paper.PAPER_EPISODES == {
        "four_rooms": 2000,
        "zigzag": 10_000,
        "virtual_office": 2000,
        "large_landmark_grid": 10_000,
        "elevator_escape": 10_000,
    }
    assert paper.PAPER_RUNS == 50
    assert paper.PAPER_TABLE2["zigzag"]["sarsa_landmark_ddcf"] == (455.25, 10.45)
    assert [paper.PAPER_TABLE3[d]["ddcf"] for d in paper.DOMAIN_NAMES] == [15, 11, 11, 53, 31]
    assert set(paper.PAPER_TABLE2) == set(paper.DOMAIN_NAMES)
    assert all(
        set(row) == {a.name for a in paper.ALGORITHMS if a.in_paper}
        for row in paper.PAPER_TABLE2.values()
    )


def test_old_names_are_aliases_of_the_registry():
    assert DOMAIN_NAMES is paper.DOMAIN_NAMES
    assert PAPER_TABLE1 is paper.PAPER_TABLE1 is report_paper.PAPER_TABLE1
    assert DEFAULT_EPISODES is paper.PAPER_EPISODES is report_paper.PAPER_EPISODES
    assert GYM_IDS is paper.GYM_IDS
    assert spec.DOMAIN_TABLE is paper.DOMAIN_NAMES
    assert spec.ALGORITHM_TABLE is paper.ALGORITHM_NAMES
    assert spec.DISCOVERY_ALGORITHMS is paper.DISCOVERY_ENTRIES
    assert spec.PRESET_ALGORITHMS is paper.PRESET_ENTRIES
    assert params.ALGORITHMS == paper.LEARN_ALGORITHMS
    assert params.DISCOVERY_ALGORITHMS == {
        "sarsa_landmark_mdd": "mdd",
        "sarsa_landmark_ddcf": "ddcf",
    }
    assert report_paper.ALGORITHM_LABELS is paper.ALGORITHM_LABELS


def test_every_entry_is_consistent():
    for entry in paper.ALGORITHMS:
        assert entry.learner in paper.LEARN_ALGORITHMS
        assert (entry.identifier is None) == (entry.preset is None)
        if entry.preset not in (None, "paper"):
            assert entry.name == f"{entry.learner}_{entry.preset}"
            assert entry.preset in paper.DISCOVERY_PRESETS


def test_registry_row_matches_the_built_model():
    entry = paper.DOMAINS[0]
    model = load_domain(entry.name)
    assert (model.n_states, model.n_actions, model.n_observations) == (
        entry.states,
        entry.actions,
        entry.observations,
    )
    assert len(model.landmark_states) == entry.landmarks
