"""Regressions for probe 12b (the Python API as a hostile user): bad inputs to the model, the
``.POMDP`` reader and writer, the domain registry, the spec and sweep entry points and
``learn()`` get one LandmarkRLError line saying what was expected, where they were taken
silently (a complex array, a place 0.5, designer landmarks ``"12"``, an index outside the model,
landmarks for Sarsa(λ)) or failed deep inside (a TypeError, an AttributeError); a LearningResult
pickles; every packaged domain survives a ``.POMDP`` round trip and Gymnasium's ``check_env``."""

from __future__ import annotations

import copy
import pickle
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import landmark_rl as lrl
from landmark_rl import domains
from landmark_rl.discovery import DiscoveryParams
from landmark_rl.domains import DOMAIN_NAMES, GYM_IDS, MapError, load_domain, parse_map
from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments import RunStore, load_packaged_spec, parse_spec, run_sweep
from landmark_rl.io import PomdpFileError, format_pomdp, parse_pomdp, write_pomdp
from landmark_rl.model import FinitePOMDP, ModelError, ModelNames


def _fields(**changes):
    """A 3-state, 2-action, 2-observation chain whose last state is the goal."""
    transitions = np.zeros((2, 3, 3))
    transitions[0] = np.eye(3)[[0, 0, 1]]
    transitions[1] = np.eye(3)[[1, 2, 2]]
    observations = np.zeros((2, 3, 2))
    observations[:, :2, 0] = 1.0
    observations[:, 2, 1] = 1.0
    rewards = np.zeros((2, 3, 3))
    rewards[:, :, 2] = 1.0
    fields = {
        "transitions": transitions,
        "observations": observations,
        "rewards": rewards,
        "start": np.array([1.0, 0.0, 0.0]),
        "terminal": np.array([False, False, True]),
    }
    fields.update(changes)
    return fields


def _chain(**changes) -> FinitePOMDP:
    return FinitePOMDP(**_fields(**changes))


# ------------------------------------------------------------------------- FinitePOMDP inputs
def test_complex_transitions_are_refused_not_cut_to_their_real_part():
    transitions = _fields()["transitions"].astype(complex)
    transitions[0, 0, 0] += 0.5j
    with pytest.raises(ModelError, match=r"transitions: .*dtype complex128; expected real"):
        _chain(transitions=transitions)


def test_string_rewards_are_refused_not_parsed():
    rewards = _fields()["rewards"].astype(str)
    with pytest.raises(ModelError, match=r"rewards: .*expected real numbers"):
        _chain(rewards=rewards)


def test_a_fractional_place_is_refused_not_truncated():
    with pytest.raises(ModelError, match=r"places must be \(3,\) non-negative integers, got 0\.5"):
        _chain(places=np.array([0.5, 0.0, 1.0]))
    assert _chain(places=np.array([0.0, 0.0, 1.0])).places.tolist() == [0, 0, 1]


@pytest.mark.parametrize(
    ("given", "expected"),
    [("12", "expected a sequence of observation indices"), ([0.5], "designer landmark 0.5")],
)
def test_designer_landmarks_that_are_no_indices_are_refused(given, expected):
    with pytest.raises(ModelError, match=expected):
        _chain(designer_landmarks=given)
    assert _chain(designer_landmarks=[1.0]).designer_landmarks == (1,)


@pytest.mark.parametrize("discount", ["0.9", True, None, [0.9]])
def test_a_discount_that_is_no_number_is_one_model_error(discount):
    with pytest.raises(ModelError, match="discount must be a number in"):
        _chain(discount=discount)


def test_an_empty_name_is_refused_before_it_makes_an_unreadable_file():
    with pytest.raises(ModelError, match="state_names: name 0 is empty"):
        _chain(names=ModelNames(states=("", "b", "c")))


@pytest.mark.parametrize(
    ("call", "expected"),
    [
        (lambda m: m.reward(5, 0, 0), "action index 5 is out of range 0..1"),
        (lambda m: m.reward(0, -1, 0), "state index -1 is out of range 0..2"),
        (lambda m: m.reward(0, 0, 1.5), "state index must be an integer"),
        (lambda m: m.transition_matrix(-1), "action index -1 is out of range"),
        (lambda m: m.observation_matrix(2), "action index 2 is out of range"),
        (lambda m: m.states_emitting(9), "observation index 9 is out of range 0..1"),
    ],
)
def test_an_index_outside_the_model_is_refused_not_read_as_zero(call, expected):
    model = _chain()
    with pytest.raises(ModelError, match=expected):
        call(model)
    assert model.reward(1, 1, 2) == 1.0
    assert model.states_emitting(np.int64(1)).tolist() == [2]
    assert model.transition_matrix(1).toarray().tolist() == _fields()["transitions"][1].tolist()


# ----------------------------------------------------------------------------- domain registry
def test_load_domain_of_an_unhashable_name_is_one_error():
    with pytest.raises(LandmarkRLError, match=r"unknown domain \['four_rooms'\]"):
        load_domain(["four_rooms"])


@pytest.mark.parametrize(
    ("name", "builder", "expected"),
    [
        ("four_rooms", _chain, "one of the paper's domains"),
        ("", _chain, "name must be a non-empty string"),
        (3, _chain, "name must be a non-empty string"),
        ("mine", 5, "builder must be a function"),
    ],
)
def test_register_domain_refuses_what_it_cannot_load(name, builder, expected, monkeypatch):
    monkeypatch.setattr(domains, "_REGISTERED", dict(domains._REGISTERED))  # nothing leaks out
    with pytest.raises(LandmarkRLError, match=expected):
        domains.register_domain(name, builder)
    assert load_domain("four_rooms").name == "four_rooms"


def test_a_registered_builder_that_returns_no_model_is_named(monkeypatch):
    monkeypatch.setitem(domains._REGISTERED, "map_nothing", lambda: None)
    with pytest.raises(LandmarkRLError, match="'map_nothing': its registered builder returned"):
        load_domain("map_nothing")


# ------------------------------------------------------------------------ readers and writers
@pytest.mark.parametrize("text", [b"discount: 0.9\n", None])
def test_parse_pomdp_of_no_text_is_one_error(text):
    with pytest.raises(PomdpFileError, match=r"expected the text of a \.POMDP file as a str"):
        parse_pomdp(text)


@pytest.mark.parametrize("reward", ["x", float("nan"), float("inf"), True])
def test_a_success_reward_that_is_no_finite_number_is_named(reward):
    text = format_pomdp(_chain())
    with pytest.raises(PomdpFileError, match=r"--success-reward .*: expected a finite number"):
        parse_pomdp(text, success_reward=reward)


@pytest.mark.parametrize("write", [format_pomdp, lambda m: write_pomdp(m, "never.POMDP")])
def test_writing_something_that_is_no_model_is_one_error(write, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(LandmarkRLError, match=r"expected a FinitePOMDP to write \(.*\), got str"):
        write("four_rooms")
    assert not (tmp_path / "never.POMDP").exists()


def test_parse_map_of_no_text_is_one_error():
    with pytest.raises(MapError, match="expected the text of a map as a str"):
        parse_map(None)  # type: ignore[arg-type]


def test_parse_spec_of_no_text_is_one_error():
    with pytest.raises(LandmarkRLError, match="expected the TOML text of a spec as a str"):
        parse_spec(b"name = 'x'")  # type: ignore[arg-type]


def test_run_store_and_run_sweep_refuse_a_spec_name(tmp_path):
    with pytest.raises(LandmarkRLError, match="RunStore: spec must be an ExperimentSpec"):
        RunStore(tmp_path, "quick")  # type: ignore[arg-type]
    with pytest.raises(LandmarkRLError, match="run_sweep: spec must be an ExperimentSpec"):
        run_sweep("quick", tmp_path)  # type: ignore[arg-type]
    with pytest.raises(LandmarkRLError, match=r"--workers must be a positive integer, got 2\.5"):
        run_sweep(load_packaged_spec("quick"), tmp_path, workers=2.5)  # type: ignore[arg-type]
    assert not any(tmp_path.iterdir())


# ------------------------------------------------------------------------------------- learn()
def test_learn_refuses_landmarks_for_a_learner_that_uses_none():
    with pytest.raises(LandmarkRLError, match="landmarks: sarsa_lambda uses no landmarks"):
        lrl.learn(_chain(), "sarsa_lambda", episodes=1, landmarks=[1])


def test_learn_names_an_unknown_discovery_field_and_takes_a_dict_of_known_ones():
    with pytest.raises(LandmarkRLError, match="discovery: unknown field 'nope'; expected fields"):
        lrl.learn(_chain(), "sarsa_landmark_ddcf", episodes=1, discovery={"nope": 1})
    result = lrl.learn(_chain(), "sarsa_landmark_ddcf", episodes=2, discovery={"episodes": 1})
    assert result.discovery is not None
    with pytest.raises(LandmarkRLError, match="discovery: expected DiscoveryParams, a dict"):
        lrl.learn(_chain(), "sarsa_landmark_ddcf", episodes=1, discovery=[("episodes", 1)])


def test_learn_records_episodes_as_a_plain_int():
    result = lrl.learn(_chain(), "sarsa_lambda", episodes=np.int64(2))
    assert type(result.episodes) is int and result.summary()["episodes"] == 2


def test_learn_docstring_names_every_family_of_algorithms():
    doc = lrl.learn.__doc__ or ""
    for name in ("sarsa_state", "sarsa_window", "qmdp", "q_lambda", "sarsa_landmark_memory"):
        assert name in doc


# ---------------------------------------------------------------------------- pickled results
def test_a_pickled_result_evaluates_as_the_original():
    result = lrl.learn(_chain(), "sarsa_landmark", episodes=3, seed=4)
    back = pickle.loads(pickle.dumps(result))
    assert np.array_equal(back.q, result.q) and np.array_equal(back.steps, result.steps)
    assert np.array_equal(back.evaluate(5, seed=1).steps, result.evaluate(5, seed=1).steps)


def test_a_result_with_a_local_evaluator_pickles_and_says_why_it_cannot_evaluate():
    result = lrl.learn(_chain(), "sarsa_window", episodes=2)
    back = pickle.loads(pickle.dumps(result))
    assert np.array_equal(back.q, result.q)
    with pytest.raises(LandmarkRLError, match="does not pickle; call evaluate"):
        back.evaluate(1)
    # copy.deepcopy shares the evaluator, as it shares any function.
    assert copy.deepcopy(result).evaluate(2, seed=0).steps.tolist() == (
        result.evaluate(2, seed=0).steps.tolist()
    )


# ------------------------------------------------------------------- every packaged domain
@pytest.mark.parametrize("name", DOMAIN_NAMES)
def test_a_packaged_domain_reads_back_from_its_pomdp_text_with_its_fingerprint(name):
    model = load_domain(name)
    back = parse_pomdp(format_pomdp(model), source=f"{name}.POMDP")
    assert back.fingerprint == model.fingerprint and back.name == name


@pytest.mark.parametrize("name", DOMAIN_NAMES)
def test_gymnasium_check_env_passes_on_every_registered_domain(name):
    env = gymnasium.make(GYM_IDS[name])
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a checker warning is a failure too
        check_env(env.unwrapped, skip_render_check=True)


def test_an_unhashable_schedule_or_preset_name_is_one_error():
    with pytest.raises(LandmarkRLError, match=r"epsilon_schedule: unknown schedule \['linear'\]"):
        lrl.LearningParams(epsilon_schedule=["linear"])  # type: ignore[arg-type]
    with pytest.raises(LandmarkRLError, match=r"discovery preset: expected one of .*\['paper'\]"):
        DiscoveryParams.preset(["paper"])  # type: ignore[arg-type]
