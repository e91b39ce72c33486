"""elevator_escape: the readings of docs/semantics.md#elevator-escape built into the model."""

from __future__ import annotations

import numpy as np
import pytest

from landmark_rl.domains import PAPER_TABLE1, TABLE1_NOTES, load_domain
from landmark_rl.domains.elevator import (
    DEFAULT_BUTTON,
    DEFAULT_ELEVATORS,
    DEFAULT_SWITCH,
    DEFAULT_WALLS,
    ELEVATOR_MAP,
    SHAFT_LAYOUT,
    build_elevator_escape,
    elevator_map,
    heard_direction,
    path_directions,
)
from landmark_rl.errors import LandmarkRLError

N, E, S, W, INTERACT = range(5)
# Most tests below pin the semantics on the solid-shaft layout of issues 2-10 with the
# "wall" sensing (cells are easy to reason about there); the default reading has its own tests.
SWITCH, BUTTON = SHAFT_LAYOUT["switch"], SHAFT_LAYOUT["button"]
WEST_LIFT, EAST_LIFT = SHAFT_LAYOUT["elevators"]
DEFAULT_SHAFT = SHAFT_LAYOUT["shaft"]
#: The layout before the search of issue 2 (both doors facing south).
PREVIOUS_LAYOUT = {"button": (4, 6), "elevators": ((3, 5), (3, 7)), "shaft": DEFAULT_SHAFT,
                   "switch": (11, 1)}  # fmt: skip


@pytest.fixture(scope="module")
def model():
    return build_elevator_escape(**SHAFT_LAYOUT, elevator_sensing="wall")


@pytest.fixture(scope="module")
def default():
    return load_domain("elevator_escape")


def sid(model, cell, phase, side):
    return model.state_index(f"({cell[0]},{cell[1]}) {phase} open={side}")


def step(model, s, a):
    (s2,) = np.flatnonzero(model.transitions[a, s])
    return s2, model.rewards[a, s, s2]


def emitted(model, s):
    row = model.observations[0, s]
    return {model.observation_names[o]: row[o] for o in np.flatnonzero(row)}


@pytest.mark.parametrize("which", ["model", "default"])
def test_counts_by_phase(which, request):
    model = request.getfixturevalue(which)
    floor = sum(row.count(".") + row.count("L") + row.count("B") for row in model.layout.cells)
    assert floor == 112
    phase = model.layout.phase
    assert np.bincount(phase).tolist() == [2 * floor, 2 * floor, 2 * (floor + 1)]
    kinds = [name.split()[0] for name in model.observation_names]
    assert kinds.count("dark") == 8
    assert kinds.count("lit") == 46
    assert kinds.count("pressed") == 46 * 4
    assert len(kinds) - kinds.count("dark") - kinds.count("lit") - kinds.count("pressed") == 7
    assert model.action_names == ("N", "E", "S", "W", "interact")


def test_start_is_dark_everywhere_but_elevators(model):
    starts = np.flatnonzero(model.start)
    assert len(starts) == 224
    assert np.allclose(model.start[starts], 1 / 224)
    assert (model.layout.phase[starts] == 0).all()
    positions = {tuple(p) for p in model.layout.positions[starts]}
    assert WEST_LIFT not in positions and EAST_LIFT not in positions
    assert SWITCH in positions and BUTTON in positions


def test_switch_turns_lights_on_irreversibly(model):
    for side in ("west", "east"):
        dark = sid(model, SWITCH, "dark", side)
        lit, reward = step(model, dark, INTERACT)
        assert lit == sid(model, SWITCH, "lit", side) and reward == -1.0
        assert step(model, lit, INTERACT)[0] == lit
        # Moving never changes the phase back.
        above, _ = step(model, lit, N)
        assert model.layout.phase[above] == 1


def test_button_needs_the_lights(model):
    dark = sid(model, BUTTON, "dark", "west")
    assert step(model, dark, INTERACT) == (dark, -1.0)
    lit = sid(model, BUTTON, "lit", "west")
    pressed, reward = step(model, lit, INTERACT)
    assert pressed == sid(model, BUTTON, "pressed", "west") and reward == -1.0
    assert step(model, pressed, INTERACT)[0] == pressed


def test_interact_elsewhere_does_nothing(model):
    s = sid(model, (7, 7), "lit", "east")
    assert step(model, s, INTERACT) == (s, -1.0)


def test_closed_elevator_is_a_wall_open_one_is_the_goal(model):
    west_door = (WEST_LIFT[0], WEST_LIFT[1] - 1)  # the west elevator opens to the west
    assert model.layout.cells[west_door[0]][west_door[1]] == "."
    for phase in ("dark", "lit"):
        s = sid(model, west_door, phase, "west")
        assert step(model, s, E) == (s, -1.0)
    s = sid(model, west_door, "pressed", "east")
    assert step(model, s, E) == (s, -1.0)  # the west door stays closed
    s = sid(model, west_door, "pressed", "west")
    goal, reward = step(model, s, E)
    assert model.goal[goal] and reward == 100.0
    assert tuple(model.layout.positions[goal]) == WEST_LIFT
    assert emitted(model, goal) == {f"goal@({WEST_LIFT[0]},{WEST_LIFT[1]})": 1.0}
    assert all(model.transitions[a, goal, goal] == 1.0 for a in range(5))
    # The shaft's solid cells are walls even after the press: below the west elevator.
    assert model.layout.cells[WEST_LIFT[0] + 1][WEST_LIFT[1]] == "#"
    below_shaft = sid(model, (4, 5), "pressed", "west")
    assert step(model, below_shaft, N) == (below_shaft, -1.0)
    # The east elevator opens to the east: from its door, west enters it when it is open.
    east_door = (EAST_LIFT[0], EAST_LIFT[1] + 1)
    goal, reward = step(model, sid(model, east_door, "pressed", "east"), W)
    assert model.goal[goal] and reward == 100.0
    assert tuple(model.layout.positions[goal]) == EAST_LIFT
    s = sid(model, east_door, "pressed", "west")
    assert step(model, s, W) == (s, -1.0)


def test_dark_observation_is_adjacent_walls(model):
    # (11, 11): south-east corner; (4, 5): the shaft is north; (3, 4): the shaft is east;
    # (1, 4): the north wall and the closed west elevator; (2, 8): the closed east elevator west.
    assert emitted(model, sid(model, (11, 11), "dark", "west")) == {"dark N- Ew Sw W-": 1.0}
    assert emitted(model, sid(model, (4, 5), "dark", "east")) == {"dark Nw E- S- W-": 1.0}
    assert emitted(model, sid(model, (3, 4), "dark", "east")) == {"dark N- Ew S- W-": 1.0}
    assert emitted(model, sid(model, (1, 4), "dark", "east")) == {"dark Nw Ew S- W-": 1.0}
    assert emitted(model, sid(model, (2, 8), "dark", "west")) == {"dark N- E- S- Ww": 1.0}
    assert emitted(model, sid(model, BUTTON, "dark", "east")) == {"dark Nw E- S- W-": 1.0}


def test_lit_observation_is_wall_distance(model):
    # (4, 5): shaft north (1); 8 to the south wall, 7 east (through B), 5 west.
    assert emitted(model, sid(model, (4, 5), "lit", "west")) == {"lit N1 Ef Sf Wc": 1.0}
    # (6, 6): 3 north to the shaft wall (3, 6), 6 south; 6 east and west: equal.
    assert emitted(model, sid(model, (6, 6), "lit", "east")) == {"lit Nc Ee Sf We": 1.0}
    assert emitted(model, sid(model, BUTTON, "lit", "east")) == {"button lit": 1.0}
    assert emitted(model, sid(model, SWITCH, "lit", "east")) == {"switch lit": 1.0}
    # (2, 8): the closed east elevator stops the eye at 1 west; 2 north to the outer wall.
    assert emitted(model, sid(model, (2, 8), "lit", "west")) == {"lit N2 Ef Sf W1": 1.0}


def test_hearing_is_noisy_towards_the_open_elevator(model):
    s = sid(model, (10, 5), "pressed", "west")  # straight below the west elevator (1, 5)
    probabilities = emitted(model, s)
    assert len(probabilities) == 4
    assert len({name[: -len("hear N")] for name in probabilities}) == 1  # one vision, 4 sounds
    by_direction = {name[-1]: p for name, p in probabilities.items()}
    assert by_direction == pytest.approx({"N": 0.85, "E": 0.05, "S": 0.05, "W": 0.05})
    east = emitted(model, sid(model, (10, 5), "pressed", "east"))
    assert set(east) == set(probabilities)  # same vision: doors stop the eye in every phase
    assert {name[-1]: p for name, p in east.items()}["N"] == pytest.approx(0.85)  # (-8, +2)
    s = sid(model, (3, 10), "pressed", "east")  # (-1, -3) to (2, 7)
    assert {name[-1]: p for name, p in emitted(model, s).items()}["W"] == pytest.approx(0.85)
    assert emitted(model, sid(model, SWITCH, "pressed", "east")) == {"switch pressed": 1.0}
    assert emitted(model, sid(model, BUTTON, "pressed", "west")) == {"button pressed": 1.0}


def test_heard_direction():
    assert heard_direction((10, 5), (3, 5)) == 0  # N
    assert heard_direction((3, 1), (3, 5)) == 1  # E
    assert heard_direction((3, 10), (3, 7)) == 3  # W
    assert heard_direction((7, 1), (3, 5)) == 0  # tie → vertical
    assert heard_direction((4, 9), (3, 5)) == 3


def test_places_merge_only_the_hidden_elevator(model):
    west = sid(model, (6, 6), "lit", "west")
    east = sid(model, (6, 6), "lit", "east")
    assert model.places[west] == model.places[east]
    assert model.places[west] != model.places[sid(model, (6, 6), "pressed", "west")]
    assert len(np.unique(model.places)) == 112 * 3 + 2  # two goals at different cells


def test_designed_landmarks(model):
    names = sorted(model.observation_names[o] for o in model.designer_landmarks)
    assert names == sorted(
        ["switch dark", "switch lit", "switch pressed", "button lit", "button pressed",
         "goal@(1,5)", "goal@(2,7)"]
    )  # fmt: skip
    assert model.landmark_mask[list(model.designer_landmarks)].all()
    # Without places every pre-press observation has a twin: only the goals stay unique.
    strict = model.replace(places=None)
    assert sorted(strict.observation_names[o] for o in strict.landmark_observations) == [
        "goal@(1,5)",
        "goal@(2,7)",
    ]


def test_hearing_accuracy_parameter():
    exact = build_elevator_escape(hearing_accuracy=1.0)
    s = exact.state_index("(10,5) pressed open=north")
    assert exact.observations[0, s].max() == 1.0
    assert exact.n_observations < 245  # without noise some (vision, sound) pairs never occur
    assert build_elevator_escape(hearing_accuracy=0.0).n_observations == 245
    with pytest.raises(LandmarkRLError, match="hearing_accuracy"):
        build_elevator_escape(hearing_accuracy=1.2)
    with pytest.raises(LandmarkRLError, match="exactly one 'L'"):
        build_elevator_escape(cells=tuple(row.replace("L", ".") for row in ELEVATOR_MAP))


def test_layout_parameters_draw_the_map():
    assert elevator_map() == ELEVATOR_MAP
    assert len(ELEVATOR_MAP) == 13 and {len(row) for row in ELEVATOR_MAP} == {13}
    drawn = {(r, c): ch for r, row in enumerate(ELEVATOR_MAP) for c, ch in enumerate(row)}
    assert {cell for cell, ch in drawn.items() if ch == "E"} == set(DEFAULT_ELEVATORS)
    inner = {(r, c) for r in range(1, 12) for c in range(1, 12)}
    assert {cell for cell, ch in drawn.items() if ch == "#" and cell in inner} == set(DEFAULT_WALLS)
    assert drawn[DEFAULT_SWITCH] == "L" and drawn[DEFAULT_BUTTON] == "B"
    shaft_map = elevator_map(**SHAFT_LAYOUT)
    (top, left), (bottom, right) = DEFAULT_SHAFT
    shaft = {(r, c) for r in range(top, bottom + 1) for c in range(left, right + 1)}
    drawn = {(r, c): ch for r, row in enumerate(shaft_map) for c, ch in enumerate(row)}
    assert {cell for cell, ch in drawn.items() if ch == "#" and cell in shaft} == shaft - set(
        SHAFT_LAYOUT["elevators"]
    )
    moved = build_elevator_escape(**{**SHAFT_LAYOUT, "switch": (11, 11)})
    assert moved.layout.cells[11][11] == "L" and moved.layout.cells[11][1] == "."


def test_previous_layout_still_fits_table1():
    previous = build_elevator_escape(**PREVIOUS_LAYOUT)
    assert (previous.n_states, previous.n_actions, previous.n_observations) == (674, 5, 245)
    assert previous.layout.cells[3][5] == "E" and previous.layout.cells[1][5] == "#"
    assert previous.layout.cells != ELEVATOR_MAP


@pytest.mark.parametrize(
    ("layout", "message"),
    [
        ({"switch": (0, 1)}, "switch"),
        ({"button": (2, 6)}, "button"),  # inside the shaft
        ({"button": SWITCH}, "different cells"),
        ({"elevators": ((5, 5), (3, 7))}, "cells of the shaft"),
        ({"elevators": ((2, 6), (3, 7))}, "floor cell beside it"),  # no door
        ({"shaft": ((0, 5), (3, 7))}, "shaft"),
    ],
)
def test_bad_layout_parameters(layout, message):
    with pytest.raises(LandmarkRLError, match=message):
        build_elevator_escape(**{**SHAFT_LAYOUT, **layout})


@pytest.mark.parametrize(
    ("layout", "message"),
    [
        ({"elevators": ((0, 0), (7, 12))}, "outer-wall cells other than its corners"),
        ({"elevators": (DEFAULT_WALLS[0], (7, 12))}, "not walls"),
        ({"walls": ((0, 3),)}, "wall"),
        ({"switch": DEFAULT_WALLS[1]}, "switch"),
    ],
)
def test_bad_free_layout_parameters(layout, message):
    with pytest.raises(LandmarkRLError, match=message):
        build_elevator_escape(**layout)


def test_bad_readings():
    with pytest.raises(LandmarkRLError, match="elevator_sensing"):
        build_elevator_escape(elevator_sensing="glass")
    with pytest.raises(LandmarkRLError, match="hearing"):
        build_elevator_escape(hearing="smell")
    with pytest.raises(LandmarkRLError, match="border"):
        build_elevator_escape(cells=("E" + ELEVATOR_MAP[0][1:], *ELEVATOR_MAP[1:]))


def test_cells_and_layout_parameters_exclude_each_other():
    with pytest.raises(LandmarkRLError, match="not both"):
        build_elevator_escape(ELEVATOR_MAP, switch=(11, 11))


# ----------------------------------------------------------------------------- the default reading
def test_default_matches_table1_by_the_place_rule(default):
    row = PAPER_TABLE1["elevator_escape"]
    assert (default.n_states, default.n_actions, default.n_observations) == (
        row["states"], row["actions"], row["observations"]
    )  # fmt: skip
    assert len(default.landmark_states) == row["landmarks"] == 12
    # The place-rule landmarks are exactly the designed ones (switch x3, button x2, goals).
    assert set(default.landmark_observations) == set(default.designer_landmarks)
    assert len(default.designer_landmarks) == 7
    assert "elevator_escape" not in TABLE1_NOTES


def test_domains_json_row_matches_table1(capsys):
    import json

    from landmark_rl.cli import main

    assert main(["domains", "--json"]) == 0
    (row,) = [r for r in json.loads(capsys.readouterr().out) if r["name"] == "elevator_escape"]
    assert row["matches"] and row["mismatched"] == [] and row["note"] == ""
    assert row["landmarks"] == row["designer_landmark_states"] == 12


def test_shaft_layout_still_has_the_extra_rule_landmarks(model):
    # The old reading: 86 landmark states by the place rule (why the default changed).
    assert (model.n_states, model.n_observations) == (674, 245)
    assert len(model.landmark_states) == 86


def _door(model, elevator):
    cells = model.layout.cells
    r, c = elevator
    for a, (dr, dc) in enumerate(((-1, 0), (0, 1), (1, 0), (0, -1))):
        door = (r + dr, c + dc)
        if (
            0 <= door[0] < len(cells)
            and 0 <= door[1] < len(cells[0])
            and cells[door[0]][door[1]] != "#"
        ):
            return door, (a + 2) % 4  # the move from the door into the elevator
    raise AssertionError(elevator)


def _sides(model):
    """Elevator cell -> the name of the hidden value that opens it (from the goal states)."""
    out = {}
    for g in np.flatnonzero(model.goal):
        out[tuple(int(x) for x in model.layout.positions[g])] = model.state_names[g].split("=")[1]
    return out


def test_default_elevators_in_the_outer_wall_open_and_end_the_episode(default):
    sides = _sides(default)
    assert set(sides) == set(DEFAULT_ELEVATORS) and len(set(sides.values())) == 2
    for elevator in DEFAULT_ELEVATORS:
        door, into = _door(default, elevator)
        other = next(side for e, side in sides.items() if e != elevator)
        for phase, side in (
            ("dark", sides[elevator]),
            ("lit", sides[elevator]),
            ("pressed", other),
        ):
            s = sid(default, door, phase, side)
            assert step(default, s, into) == (s, -1.0)  # closed: a wall for moving
        goal, reward = step(default, sid(default, door, "pressed", sides[elevator]), into)
        assert default.goal[goal] and reward == 100.0
        assert tuple(default.layout.positions[goal]) == elevator


def test_dark_sensor_reading_at_an_elevator_door(default):
    door, into = _door(default, DEFAULT_ELEVATORS[1])
    side = _sides(default)[DEFAULT_ELEVATORS[0]]
    letter = "NESW"[into]
    dark = next(iter(emitted(default, sid(default, door, "dark", side))))
    assert f"{letter}-" in dark  # "dark_open": the door is not felt as a wall
    walled = build_elevator_escape(elevator_sensing="wall")
    name = next(iter(emitted(walled, sid(walled, door, "dark", side))))
    assert f"{letter}w" in name
    lit = next(iter(emitted(default, sid(default, door, "lit", side))))
    assert f"{letter}1" in lit  # vision stops at the door
    seeing = build_elevator_escape(elevator_sensing="open")
    lit = next(iter(emitted(seeing, sid(seeing, door, "lit", side))))
    assert f"{letter}2" in lit  # the eye meets the cabin's back wall
    # Under the other two sensings the default layout does not match Table 1.
    for other in (walled, seeing):
        assert (other.n_observations, len(other.landmark_states)) != (245, 12)


def test_path_hearing_goes_round_walls():
    cells = elevator_map(**SHAFT_LAYOUT)
    directions = path_directions(cells, (1, 5))  # the west elevator opens to the west
    assert directions[(1, 4)] == 1  # E, straight in
    assert directions[(4, 6)] == 3  # below the shaft: W first, round its corner
    assert directions[(4, 5)] == 3
    model = build_elevator_escape(**SHAFT_LAYOUT, elevator_sensing="wall", hearing="path")
    s = model.state_index("(4,6) pressed open=west")
    assert {name[-1]: p for name, p in emitted(model, s).items()}["W"] == pytest.approx(0.85)
    assert model.n_observations == 245
