"""The constructor's bundles (:class:`ModelNames`, :class:`Presentation`): every model keeps the
fingerprint it had when the constructor took each part as its own keyword, a model rebuilt from
its parts is the same model, and a wrong bundle is refused in one line."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from landmark_rl.baselines import fully_observable
from landmark_rl.discovery.identify import _warm_up_model
from landmark_rl.domains import load_domain, load_map
from landmark_rl.errors import LandmarkRLError
from landmark_rl.io import read_pomdp
from landmark_rl.io.reader import parse_pomdp
from landmark_rl.io.writer import format_pomdp
from landmark_rl.model import FinitePOMDP, GridLayout, ModelError, ModelNames, Presentation
from small_models import corridor

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

TIGER = """discount: 0.95
values: reward
states: tiger-left tiger-right
actions: listen open-left open-right
observations: tiger-left tiger-right
start: uniform
T: listen
identity
T: open-left
uniform
T: open-right
uniform
O: listen
0.85 0.15
0.15 0.85
O: open-left
uniform
O: open-right
uniform
R: listen : * : * : * -1
R: open-left : tiger-left : * : * -100
R: open-left : tiger-right : * : * 10
R: open-right : tiger-left : * : * 10
R: open-right : tiger-right : * : * -100
"""

#: Each model as built by its own builder.
BUILDERS = {
    "four_rooms": lambda: load_domain("four_rooms"),
    "zigzag": lambda: load_domain("zigzag"),
    "virtual_office": lambda: load_domain("virtual_office"),
    "large_landmark_grid": lambda: load_domain("large_landmark_grid"),
    "elevator_escape": lambda: load_domain("elevator_escape"),
    "gen_rooms_row_0": lambda: load_domain("gen_rooms_row_0"),
    "gen_noisy_rooms_grid_3": lambda: load_domain("gen_noisy_rooms_grid_3"),
    "two_rooms.POMDP": lambda: read_pomdp(EXAMPLES / "two_rooms.POMDP"),
    "two_rooms.map": lambda: load_map(EXAMPLES / "two_rooms.map"),
    "tiger.POMDP": lambda: parse_pomdp(TIGER, source="tiger.POMDP"),
    "two_rooms.POMDP, --success-reward 1": lambda: parse_pomdp(
        _without_pragmas(EXAMPLES / "two_rooms.POMDP"), source="plain.POMDP", success_reward=1.0
    ),
    "four_rooms fully observable": lambda: fully_observable(load_domain("four_rooms")),
    "tabular_FrozenLake-v1+observe_row": lambda: load_domain("tabular_FrozenLake-v1+observe_row"),
    "warm-up": lambda: _warm_up_model(6),
}

#: The fingerprints main's code (commit bc82874, whose constructor took the names, name, layout
#: and card as keywords of their own) computed for the models above. The committed results store
#: refuses a run whose domain's fingerprint moved; the paper's five domains are also checked
#: through the committed spec hash (test_committed_report).
MAIN_FINGERPRINTS = {
    "four_rooms": "07e77dd4f8897446",
    "zigzag": "5ab636901c5e0c03",
    "virtual_office": "380ea1b7ff423a9d",
    "large_landmark_grid": "ce7b229cab47c7b8",
    "elevator_escape": "d9f2c67e7bd4a88f",
    "gen_rooms_row_0": "47eb6f1a1886aece",
    "gen_noisy_rooms_grid_3": "f41fddc10cfbb57d",
    "two_rooms.POMDP": "e98734f12cb2681a",
    "two_rooms.map": "e98734f12cb2681a",
    "tiger.POMDP": "c3278bd4f7655c9b",
    "two_rooms.POMDP, --success-reward 1": "e256e5820f2e0b44",
    "four_rooms fully observable": "14bfd9960fad5339",
    "tabular_FrozenLake-v1+observe_row": "edc50f4e202645cd",
    "warm-up": "e64b0d7a9d828bd9",
}


def _without_pragmas(path: Path) -> str:
    lines = path.read_text(encoding="utf-8").splitlines()
    return "\n".join(line for line in lines if not line.startswith("# landmark-rl"))


def _rebuilt(model: FinitePOMDP) -> FinitePOMDP:
    """``model`` built again from its public parts through the constructor."""
    n = (model.n_states, model.n_actions, model.n_observations)
    return FinitePOMDP.from_triples(
        *n,
        transitions=model.transition_triples(),
        observations=model.observation_triples(),
        rewards=model.reward_triples(),
        reward_depends_on_observation=model.reward_depends_on_observation,
        start=model.start,
        terminal=model.terminal,
        goal=model.goal,
        discount=model.discount,
        names=model.names,
        places=model.places,
        designer_landmarks=model.designer_landmarks,
        presentation=model.presentation,
    )


def _same_model(a: FinitePOMDP, b: FinitePOMDP) -> None:
    assert a.fingerprint == b.fingerprint
    assert (a.name, a.card, a.state_names, a.action_names, a.observation_names) == (
        b.name,
        b.card,
        b.state_names,
        b.action_names,
        b.observation_names,
    )
    for x, y in zip(a._stored_arrays(), b._stored_arrays(), strict=True):
        assert x.dtype == y.dtype
        np.testing.assert_array_equal(x, y)
    assert (a.layout is None) == (b.layout is None)
    if a.layout is not None and b.layout is not None:
        assert a.layout.cells == b.layout.cells
        np.testing.assert_array_equal(a.layout.positions, b.layout.positions)


@pytest.mark.parametrize("key", sorted(BUILDERS))
def test_every_model_keeps_the_fingerprint_main_computed(key):
    model = BUILDERS[key]()
    assert model.fingerprint == MAIN_FINGERPRINTS[key]
    _same_model(model, _rebuilt(model))
    _same_model(model, model.replace())


def test_a_map_and_the_pomdp_file_written_from_it_are_one_model():
    from_map = BUILDERS["two_rooms.map"]()
    _same_model(from_map, BUILDERS["two_rooms.POMDP"]())
    elevator = load_domain("elevator_escape")
    _same_model(elevator, parse_pomdp(format_pomdp(elevator), source="elevator_escape.POMDP"))


def test_a_minigrid_layout_keeps_its_fingerprint_when_rebuilt():
    pytest.importorskip("minigrid")
    model = load_domain("minigrid_MiniGrid-Empty-5x5-v0_seed0")
    assert isinstance(model.layout, GridLayout) and model.card
    _same_model(model, _rebuilt(model))


# ------------------------------------------------------------------------------ the bundles


def test_the_fingerprint_leaves_out_the_presentation_and_nothing_else():
    model = corridor(3)
    shown = model.replace(
        presentation=Presentation("other", GridLayout(("...",), np.array([[0, 0], [0, 1], [0, 2]])))
    )
    assert (shown.name, shown.layout.shape) == ("other", (1, 3))
    assert shown.fingerprint == model.fingerprint
    assert model.replace(card="# a card").fingerprint == model.fingerprint
    renamed = model.replace(names=ModelNames(actions=("east", "west")))
    assert renamed.action_names == ("east", "west") and renamed.state_names == model.state_names
    assert renamed.fingerprint != model.fingerprint
    assert model.replace(state_names=("x", "y", "z")).fingerprint != model.fingerprint


def test_the_bundles_come_back_from_the_model():
    model = load_domain("elevator_escape")
    assert model.names == ModelNames(model.state_names, model.action_names, model.observation_names)
    assert model.presentation == Presentation(model.name, model.layout, model.card)
    assert model.presentation.name == "elevator_escape"


def test_defaults_name_everything():
    model = corridor(2).replace(names=None, presentation=None)
    assert (model.state_names, model.action_names, model.observation_names) == (
        ("s0", "s1"),
        ("a0", "a1"),
        ("o0", "o1"),
    )
    assert (model.name, model.layout, model.card) == ("pomdp", None, "")


def test_replace_changes_one_part_of_a_bundle_and_keeps_the_rest():
    model = corridor(3).replace(names=ModelNames(actions=("east", "west")))
    renamed = model.replace(observation_names=("a", "b", "c"), name="renamed")
    assert renamed.action_names == ("east", "west")
    assert renamed.observation_names == ("a", "b", "c")
    assert (renamed.name, renamed.card) == ("renamed", model.card)


def _refused(call, pattern: str) -> str:
    with pytest.raises(ModelError, match=pattern) as info:
        call()
    assert isinstance(info.value, LandmarkRLError)
    text = str(info.value)
    assert "\n" not in text
    return text


def test_a_wrong_bundle_or_part_is_refused_in_one_line():
    model = corridor(2)
    _refused(
        lambda: model.replace(names={"states": ("a", "b")}),
        r"^names must be a ModelNames\(states=, actions=, observations=\) or None, found dict$",
    )
    _refused(
        lambda: model.replace(presentation="corridor"),
        r"^presentation must be a Presentation\(name=, layout=, card=\) or None, found str$",
    )
    _refused(lambda: ModelNames(states="ab"), r"^ModelNames\.states: expected a sequence .* str$")
    _refused(lambda: ModelNames(actions=3), r"^ModelNames\.actions: .* found int$")
    _refused(lambda: Presentation(name=3), r"^Presentation\.name: expected a string, found int$")
    _refused(lambda: Presentation(layout=np.zeros((2, 2))), r"^Presentation\.layout: .* ndarray$")
    _refused(lambda: Presentation(card=None), r"^Presentation\.card: .* NoneType$")


def test_replace_refuses_an_unknown_field_and_a_bundle_given_with_one_of_its_parts():
    model = corridor(2)
    _refused(lambda: model.replace(state_name=("a", "b")), r"^replace: unknown field 'state_name'")
    _refused(
        lambda: model.replace(names=ModelNames(), state_names=("a", "b")),
        r"^replace: names= and state_names together; give one$",
    )


def test_after_the_arrays_every_argument_is_a_keyword():
    model = corridor(2)
    arrays = (model.transitions, model.observations, model.rewards, model.start, model.terminal)
    with pytest.raises(TypeError):
        FinitePOMDP(*arrays, model.goal)  # type: ignore[misc]


def test_an_array_argument_that_is_no_array_is_one_model_error_line():
    model = corridor(2)
    arrays = {
        "observations": model.observations,
        "rewards": model.rewards,
        "start": model.start,
        "terminal": model.terminal,
    }
    _refused(
        lambda: FinitePOMDP(transitions="x", **arrays),
        r"^transitions: expected an array of probabilities or rewards .* got str: ",
    )
