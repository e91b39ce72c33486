"""The grid-map format: parsing, errors with file/line/column, and the builder on small maps."""

from __future__ import annotations

from collections import deque

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landmark_rl.domains import MapError, load_map, parse_map
from landmark_rl.domains.mapfile import build_grid_pomdp
from landmark_rl.errors import LandmarkRLError

SMALL = """\
; two rooms and a doorway
name: tiny
rewards: goal=5 step=-1
start: west
discount: 0.5
map:
#########
#...#..G#
#...D...#
#########
"""


def error_of(text: str) -> str:
    with pytest.raises(MapError) as info:
        parse_map(text, source="m.map")
    message = str(info.value)
    assert "\n" not in message
    assert isinstance(info.value, LandmarkRLError)
    return message


# ----------------------------------------------------------------------------- good maps
def test_small_map_header_and_model():
    grid = parse_map(SMALL, source="m.map")
    assert grid.name == "tiny"
    assert (grid.goal_reward, grid.step_reward, grid.discount) == (5.0, -1.0, 0.5)
    # West room: rows 1-2, columns 1-3; the doorway (2, 4) is not a room cell.
    assert grid.start_cells == ((1, 1), (1, 2), (1, 3), (2, 1), (2, 2), (2, 3))
    model = build_grid_pomdp(grid)
    assert model.n_states == 13  # 6 west + doorway + 6 east (goal included)
    assert model.discount == 0.5
    g = model.state_index("(1,7)")
    d = model.state_index("(2,4)")
    assert model.goal[g] and model.terminal[g]
    assert model.observation_names[np.argmax(model.observations[0, g])] == "goal@(1,7)"
    # From (2, 7) moving north enters the goal: reward 5; any other move costs -1.
    s = model.state_index("(2,7)")
    assert model.transitions[0, s, g] == 1.0 and model.rewards[0, s, g] == 5.0
    assert model.rewards[2, s, s] == -1.0  # south is a wall: stays
    # The doorway sees through itself: west ray from (2,5) crosses (2,4) to the wall at (2,0).
    east_cell = model.state_index("(2,5)")
    (o,) = np.flatnonzero(model.observations[0, east_cell])
    assert model.observation_names[o] == "N2 Ec S1 Wf"
    # Doorway (2, 4): walls N and S; 4 steps to the wall both east (2, 8) and west (2, 0).
    assert model.observation_names[np.argmax(model.observations[0, d])] == "N1 Ee S1 We"


def test_headerless_map_with_spaces_and_defaults(tmp_path):
    path = tmp_path / "plain.map"
    path.write_text("#####\n# SG#\n#####\n\n\n")
    model = load_map(path)
    assert model.name == "plain"
    assert model.n_states == 3
    assert model.start[model.state_index("(1,2)")] == 1.0  # 'S' present → start: marked
    assert model.layout.cells == ("#####", "#.SG#", "#####")
    assert model.discount == 0.9
    reward = model.rewards[1, model.state_index("(1,2)"), model.state_index("(1,3)")]
    assert reward == 1.0
    assert model.rewards[3, model.state_index("(1,1)"), model.state_index("(1,1)")] == -0.01


def test_start_modes():
    base = "start: {}\nmap:\n#######\n#S.L.G#\n#######\n"
    for mode, expected in (
        ("marked", ((1, 1),)),
        ("landmarks", ((1, 3),)),
        ("free", ((1, 1), (1, 2), (1, 3), (1, 4))),
        ("west", ((1, 1), (1, 2), (1, 3), (1, 4))),
    ):
        assert parse_map(base.format(mode)).start_cells == expected


def test_designer_landmarks_from_l_cells():
    model = build_grid_pomdp(parse_map("#######\n#L...G#\n#######\n"))
    # The L at (1, 1): walls N, S, W; east 5 steps through the goal to (1, 6).
    assert model.designer_landmarks == (model.observation_index("N1 Ef S1 W1"),)
    plain = build_grid_pomdp(parse_map("#######\n#....G#\n#######\n"))
    assert plain.designer_landmarks is None


def test_touching_doorways_form_one_doorway():
    # Two touching D's (like four_rooms' (13, 10)-(13, 11)): neither alone joins two rooms.
    text = "#######\n#..#..#\n#..DD.#\n#..##.#\n#..#G.#\n#######\n"
    assert parse_map(text).name == "grid"


# ----------------------------------------------------------------------------- errors
def test_ragged_row_names_line_and_column():
    text = "name: r\nmap:\n#####\n#..G#\n#..#\n#####\n"
    assert error_of(text).startswith("m.map:5:5: row has 4 characters, expected 5")
    long = "#####\n#..G#\n#...##\n#####\n"
    assert error_of(long).startswith("m.map:3:6: row has 6 characters")


def test_unknown_character():
    message = error_of("; c\n#####\n#.xG#\n#####\n")
    assert message.startswith("m.map:3:3: unknown character 'x'")
    assert "'#' wall" in message


def test_no_goal():
    assert "no goal cell" in error_of("#####\n#...#\n#####\n")
    assert error_of("#####\n#...#\n#####\n").startswith("m.map:1:1:")


def test_unreachable_goal():
    message = error_of("#######\n#S.#.G#\n#######\n")
    assert message.startswith("m.map:2:6: goal cannot be reached")


def test_unreachable_free_cell():
    message = error_of("#######\n#S.G#.#\n#######\n")
    assert message.startswith("m.map:2:6: free cell cannot be reached")


def test_cells_behind_a_goal_are_unreachable():
    assert error_of("######\n#S.G.#\n######\n").startswith("m.map:2:5: free cell cannot be reached")


def test_doorway_inside_a_room_joins_one_room():
    text = "#######\n#.....#\n#..D..#\n#....G#\n#######\n"
    message = error_of(text)
    assert message.startswith("m.map:3:4: doorway joins 1 room(s)")


def test_doorway_in_a_dead_end_joins_one_room():
    text = "#######\n#....G#\n#.#####\n#D#####\n#######\n"
    assert error_of(text).startswith("m.map:4:2: doorway joins 1 room(s)")


def test_doorway_between_walls_and_goal_joins_no_room():
    text = "#####\n#.#G#\n#.#D#\n#####\n"
    # The goal is not a room: (2, 3) touches only walls and the goal.
    assert error_of(text).startswith("m.map:3:4: doorway joins 0 room(s)")


def test_open_border():
    assert error_of("#####\n#..G.\n#####\n").startswith("m.map:2:5: free cell on the map's border")


def test_no_start_cell():
    text = "start: landmarks\nmap:\n#####\n#..G#\n#####\n"
    message = error_of(text)
    assert message.startswith("m.map:1:8: no start cell for 'start: landmarks'")
    text = "start: marked\n#####\n#..G#\n#####\n"
    assert error_of(text).startswith("m.map:1:8: no start cell for 'start: marked'")


def test_header_errors():
    grid = "map:\n#####\n#..G#\n#####\n"
    assert error_of("colour: red\n" + grid).startswith("m.map:1:1: unknown header key 'colour'")
    assert error_of("start: east\n" + grid).startswith("m.map:1:8: unknown start mode 'east'")
    assert error_of("rewards: goal=x\n" + grid).startswith("m.map:1:10: bad rewards entry")
    assert error_of("rewards: bonus=1\n" + grid).startswith("m.map:1:10: bad rewards entry")
    assert error_of("discount: 2\n" + grid).startswith("m.map:1:11: discount '2'")
    assert error_of("name: a\nname: b\n" + grid).startswith("m.map:2:1: header key 'name' given")
    assert error_of("map: now\n#####\n").startswith("m.map:1:6: 'map:' takes no value")
    assert error_of("name: a\n\n").startswith("m.map:3:1: expected the grid rows")


def test_missing_file(tmp_path):
    with pytest.raises(MapError, match="cannot read map file"):
        load_map(tmp_path / "absent.map")


# ----------------------------------------------------------------------------- property
def reference_categories(cells, r, c):
    k = []
    for dr, dc in ((-1, 0), (0, 1), (1, 0), (0, -1)):
        n = 1
        while cells[r + n * dr][c + n * dc] != "#":
            n += 1
        k.append(n)
    out = []
    for d in range(4):
        if k[d] <= 2:
            out.append(str(k[d]))
        else:
            o = k[(d + 2) % 4]
            out.append("c" if k[d] < o else "f" if k[d] > o else "e")
    return out


@st.composite
def enclosed_grids(draw):
    height = draw(st.integers(3, 8))
    width = draw(st.integers(3, 9))
    inner = [[draw(st.sampled_from("##....")) for _ in range(width - 2)] for _ in range(height - 2)]
    free = [(r, c) for r in range(height - 2) for c in range(width - 2) if inner[r][c] == "."]
    if not free:
        inner[0][0] = "."
        free = [(0, 0)]
    gr, gc = draw(st.sampled_from(free))
    # Wall in what the goal cannot reach, so the map is valid.
    seen, queue = {(gr, gc)}, deque([(gr, gc)])
    while queue:
        r, c = queue.popleft()
        for rr, cc in ((r - 1, c), (r + 1, c), (r, c - 1), (r, c + 1)):
            ok = 0 <= rr < height - 2 and 0 <= cc < width - 2
            if ok and inner[rr][cc] == "." and (rr, cc) not in seen:
                seen.add((rr, cc))
                queue.append((rr, cc))
    rows = ["#" * width]
    for r in range(height - 2):
        row = "".join(
            "G" if (r, c) == (gr, gc) else "." if (r, c) in seen else "#" for c in range(width - 2)
        )
        rows.append("#" + row + "#")
    rows.append("#" * width)
    return rows, len(seen)


@settings(max_examples=60, deadline=None)
@given(enclosed_grids())
def test_random_maps_build_consistent_models(grid):
    rows, n_free = grid
    text = "start: free\nmap:\n" + "\n".join(rows) + "\n"
    if n_free == 1:
        with pytest.raises(MapError, match="no start cell"):
            parse_map(text)
        return
    model = build_grid_pomdp(parse_map(text))
    assert model.n_states == n_free
    assert model.goal.sum() == 1
    for s, (r, c) in enumerate(model.layout.positions):
        (o,) = np.flatnonzero(model.observations[0, s])
        name = model.observation_names[o]
        if model.goal[s]:
            assert name == f"goal@({r},{c})"
        else:
            cats = reference_categories(rows, int(r), int(c))
            assert name == " ".join(d + x for d, x in zip("NESW", cats, strict=True))
    assert np.allclose(model.transitions.sum(axis=2), 1.0)
    assert np.isclose(model.start.sum(), 1.0) and model.start[model.goal].sum() == 0
