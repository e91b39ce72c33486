"""Landmark derivation (docs/semantics.md#landmarks) and model validation on small hand-made
POMDPs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP, GridLayout, ModelError, ModelNames, Presentation
from small_models import corridor


def chain(emission: np.ndarray, *, places=None, terminal_last: bool = True, **extra) -> FinitePOMDP:
    """A 1-action chain s0 → s1 → ... → s_{S-1} (absorbing) with the given (S, O) emission rows."""
    emission = np.asarray(emission, dtype=float)
    n_states = emission.shape[0]
    transitions = np.zeros((1, n_states, n_states))
    for s in range(n_states - 1):
        transitions[0, s, s + 1] = 1.0
    transitions[0, -1, -1] = 1.0
    terminal = np.zeros(n_states, dtype=bool)
    terminal[-1] = terminal_last
    start = np.zeros(n_states)
    start[0] = 1.0
    return FinitePOMDP(
        transitions=transitions,
        observations=emission[None],
        rewards=np.zeros((1, n_states, n_states)),
        start=start,
        terminal=terminal,
        places=places,
        **extra,
    )


# ----------------------------------------------------------------------------- derivation
def test_deterministic_unique_observation_is_landmark():
    model = chain(np.eye(3)[[0, 1, 0, 2]])  # s0,s2 share o0; s1 → o1; s3 → o2
    assert model.landmark_observations.tolist() == [1, 2]
    assert model.landmark_states.tolist() == [1, 3]
    assert model.goal_observations.tolist() == [2]


def test_stochastic_observation_counts_every_possible_emission():
    # s0 emits o0 or o1 (0.5 each); s1 emits o1 only; s2 emits o2 (goal).
    emission = np.array([[0.5, 0.5, 0], [0, 1, 0], [0, 0, 1]])
    model = chain(emission)
    assert model.landmark_observations.tolist() == [0, 2]  # o1 comes from two states
    assert model.landmark_states.tolist() == [0, 2]


def test_tiny_probability_still_counts():
    emission = np.array([[1 - 1e-9, 1e-9, 0], [0, 1, 0], [0, 0, 1]])
    assert chain(emission).landmark_observations.tolist() == [0, 2]


def test_action_dependent_observation():
    # Two actions; in s1 action 0 gives o1 and action 1 gives o0 — so s1 emits both.
    transitions = np.zeros((2, 3, 3))
    transitions[:, 0, 1] = 1.0
    transitions[:, 1, 2] = 1.0
    transitions[:, 2, 2] = 1.0
    observations = np.zeros((2, 3, 3))
    observations[:, 0, 0] = 1.0
    observations[0, 1, 1] = 1.0
    observations[1, 1, 0] = 1.0
    observations[:, 2, 2] = 1.0
    model = FinitePOMDP(
        transitions=transitions,
        observations=observations,
        rewards=np.zeros((2, 3, 3)),
        start=[1, 0, 0],
        terminal=[False, False, True],
    )
    assert model.landmark_observations.tolist() == [1, 2]
    assert model.landmark_states.tolist() == [1, 2]


def test_places_merge_hidden_twins():
    # s0, s1 are twins (same place 0) both emitting o0; s2, s3 share o1 in different places.
    emission = np.eye(3)[[0, 0, 1, 1, 2]]
    strict = chain(emission)
    assert strict.landmark_observations.tolist() == [2]
    merged = chain(emission, places=[0, 0, 1, 2, 3])
    assert merged.landmark_observations.tolist() == [0, 2]
    assert merged.landmark_states.tolist() == [0, 1, 4]  # both twins are landmark states


def test_places_with_stochastic_twins():
    # Twins that emit different noisy mixtures still form one place: the union of their emissions.
    emission = np.array([[0.8, 0.2, 0, 0], [0.2, 0.8, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    merged = chain(emission, places=[0, 0, 1, 2])
    assert merged.landmark_observations.tolist() == [0, 1, 2, 3]
    assert merged.landmark_states.tolist() == [0, 1, 2, 3]
    # Now o1 is also emitted by s2, another place: only o0 remains unique among the noisy ones.
    emission[2] = [0, 0.5, 0.5, 0]
    merged = chain(emission, places=[0, 0, 1, 2])
    assert merged.landmark_observations.tolist() == [0, 2, 3]
    assert merged.landmark_states.tolist() == [0, 1, 2, 3]


def test_designer_landmarks_default_to_ground_truth():
    model = chain(np.eye(3)[[0, 1, 0, 2]])
    assert model.designer_landmark_mask.tolist() == model.landmark_mask.tolist()
    given_set = chain(np.eye(3)[[0, 1, 0, 2]], designer_landmarks=[0])
    assert given_set.designer_landmark_mask.tolist() == [True, False, False]


def test_observation_graph_ignores_terminal_states():
    model = chain(np.eye(3)[[0, 1, 2]])
    assert model.observation_graph.astype(int).tolist() == [[0, 1, 0], [0, 0, 1], [0, 0, 0]]
    assert model.observation_distances[0, 2] == 2
    assert np.isinf(model.observation_distances[2, 0])


@settings(max_examples=40, deadline=None)
@given(st.data())
def test_landmark_rule_matches_brute_force(data):
    n_states = data.draw(st.integers(2, 7))
    n_obs = data.draw(st.integers(1, 5))
    support = data.draw(
        st.lists(st.lists(st.booleans(), min_size=n_obs, max_size=n_obs), min_size=n_states,
                 max_size=n_states)
    )  # fmt: skip
    emission = np.array(support, dtype=float)
    for row in emission:
        if not row.any():
            row[0] = 1.0
    emission /= emission.sum(axis=1, keepdims=True)
    places = data.draw(st.lists(st.integers(0, n_states - 1), min_size=n_states, max_size=n_states))
    model = chain(emission, places=places)
    for o in range(n_obs):
        emitting_places = {places[s] for s in range(n_states) if emission[s, o] > 0}
        assert model.landmark_mask[o] == (len(emitting_places) == 1)
    for s in range(n_states):
        assert (s in model.landmark_states) == bool((emission[s] > 0)[model.landmark_mask].any())


# ----------------------------------------------------------------------------- validation
def valid_arrays():
    return {
        "transitions": np.array([[[0.0, 1.0], [0.0, 1.0]]]),
        "observations": np.array([[[1.0, 0.0], [0.0, 1.0]]]),
        "rewards": np.zeros((1, 2, 2)),
        "start": np.array([1.0, 0.0]),
        "terminal": np.array([False, True]),
    }


@pytest.mark.parametrize(
    ("change", "pattern"),
    [
        ({"transitions": np.ones((1, 2, 3))}, "transitions must have shape"),
        (
            {"transitions": np.array([[[0.5, 0.4], [0.0, 1.0]]])},
            r"\(action 0, state 0\) sums to 0.9",
        ),
        (
            {"transitions": np.array([[[1.5, -0.5], [0.0, 1.0]]])},
            r"transitions\[0, 0, 1\].*negative",
        ),
        ({"observations": np.ones((1, 3, 2))}, "observations must have shape"),
        ({"observations": np.array([[[0.5, 0.0], [0.0, 1.0]]])}, "observation row .* sums to 0.5"),
        ({"observations": np.array([[[np.nan, 1.0], [0.0, 1.0]]])}, "non-finite"),
        ({"rewards": np.zeros((1, 2))}, "rewards must have shape"),
        ({"start": np.zeros(2)}, "no start state"),
        ({"start": np.array([0.5, 0.2])}, "sums to 0.7"),
        ({"start": np.array([1.0])}, r"start must have shape \(2,\)"),
        ({"start": np.array([0.0, 1.0])}, "every start state is terminal"),
        ({"terminal": np.array([False, False]), "goal": np.array([False, True])}, "not terminal"),
        ({"places": np.array([0, -1])}, "places must be"),
        ({"discount": 1.5}, "discount must lie in"),
        ({"designer_landmarks": (5,)}, "designer landmark 5"),
        ({"names": ModelNames(states=("a", "a"))}, "used twice"),
        ({"names": ModelNames(actions=("a", "b"))}, "2 names given for 1"),
        (
            {"presentation": Presentation(layout=GridLayout(("#",), np.zeros((3, 2))))},
            "layout positions",
        ),
        ({"names": ("a", "b")}, r"names must be a ModelNames\(states=.* found tuple"),
        ({"presentation": "two states"}, r"presentation must be a Presentation\(name=.* found str"),
    ],
)
def test_model_validation_errors(change, pattern):
    arrays = valid_arrays() | change
    with pytest.raises(ModelError, match=pattern) as info:
        FinitePOMDP(**arrays)
    assert isinstance(info.value, LandmarkRLError)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("names", "repeated"), [(("a", "b", "b", "a"), "b"), (("a", "b", "c", "a"), "a")]
)
def test_duplicate_name_error_names_the_first_repeat(names, repeated):
    with pytest.raises(ModelError, match=f"state_names: name '{repeated}' is used twice"):
        corridor(4).replace(state_names=names)


def test_valid_model_is_frozen():
    model = FinitePOMDP(**valid_arrays())
    with pytest.raises(ValueError):
        model.transitions[0, 0, 0] = 1.0
    assert model.landmark_states.tolist() == [0, 1]
