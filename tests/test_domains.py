"""The paper's five domains: Table 1, observation semantics, dynamics, registry."""

from __future__ import annotations

import numpy as np
import pytest

from landmark_rl.domains import (
    DEFAULT_EPISODES,
    DOMAIN_NAMES,
    GYM_IDS,
    PAPER_TABLE1,
    TABLE1_NOTES,
    load_domain,
)
from landmark_rl.errors import LandmarkRLError

GRID_DOMAINS = ("four_rooms", "zigzag", "virtual_office", "large_landmark_grid")
CARD_SECTIONS = (
    "## Description",
    "## Action Space",
    "## Observation Space",
    "## Rewards",
    "## Starting State",
    "## Episode End",
    "## Landmarks",
    "## Version History",
)


def state_of(model, r: int, c: int) -> int:
    return model.state_index(f"({r},{c})")


def obs_name(model, r: int, c: int) -> str:
    s = state_of(model, r, c)
    (o,) = np.flatnonzero(model.observations[0, s])
    return model.observation_names[o]


# ----------------------------------------------------------------------------- Table 1
@pytest.mark.parametrize("name", DOMAIN_NAMES)
def test_sizes_match_table1(name):
    model = load_domain(name)
    row = PAPER_TABLE1[name]
    assert model.n_states == row["states"]
    assert model.n_actions == row["actions"]
    assert model.n_observations == row["observations"]


@pytest.mark.parametrize("name", GRID_DOMAINS)
def test_grid_landmark_states_match_table1(name):
    model = load_domain(name)
    assert len(model.landmark_states) == PAPER_TABLE1[name]["landmarks"]
    assert name not in TABLE1_NOTES


def test_elevator_landmarks_match_table1_and_are_the_designed_ones():
    model = load_domain("elevator_escape")
    designer_states = np.flatnonzero(model.emission[:, model.designer_landmark_mask].any(axis=1))
    assert len(designer_states) == PAPER_TABLE1["elevator_escape"]["landmarks"]
    # The place rule finds exactly the designed landmarks (switch, button, goals): Table 1's 12.
    assert set(designer_states) == set(model.landmark_states)
    assert "elevator_escape" not in TABLE1_NOTES


@pytest.mark.parametrize("name", DOMAIN_NAMES)
def test_goals_emit_their_own_landmark_observation(name):
    model = load_domain(name)
    goals = np.flatnonzero(model.goal)
    goal_obs = [set(np.flatnonzero(model.emission[g])) for g in goals]
    assert all(len(obs) == 1 for obs in goal_obs)
    flat = [next(iter(obs)) for obs in goal_obs]
    assert len(set(flat)) == len(goals)
    assert model.landmark_mask[flat].all()
    for g, o in zip(goals, flat, strict=True):
        r, c = model.layout.positions[g]
        assert model.observation_names[o] == f"goal@({r},{c})"


# ----------------------------------------------------------------------------- semantics
def expected_observation(cells: tuple[str, ...], r: int, c: int) -> str:
    """An independent statement of the categories of docs/semantics.md#grid-semantics, scanning the
    map's characters."""
    if cells[r][c] == "G":
        return f"goal@({r},{c})"
    k = []
    for dr, dc in ((-1, 0), (0, 1), (1, 0), (0, -1)):
        steps, y, x = 0, r, c
        while True:
            y, x, steps = y + dr, x + dc, steps + 1
            if cells[y][x] == "#":
                break
        k.append(steps)
    parts = []
    for d, letter in enumerate("NESW"):
        mine, other = k[d], k[(d + 2) % 4]
        cat = "1" if mine == 1 else "2" if mine == 2 else "c" if mine < other else "f"
        if mine > 2 and mine == other:
            cat = "e"
        parts.append(letter + cat)
    return " ".join(parts)


@pytest.mark.parametrize("name", GRID_DOMAINS)
def test_every_cell_observes_wall_distance_categories(name):
    model = load_domain(name)
    cells = model.layout.cells
    for s, (r, c) in enumerate(model.layout.positions):
        assert model.state_names[s] == f"({r},{c})"
        assert obs_name(model, int(r), int(c)) == expected_observation(cells, int(r), int(c))


@pytest.mark.parametrize(
    ("name", "cell", "expected"),
    [
        # NW corner of four_rooms: walls N and W adjacent; east the ray crosses the goal doorway
        # to column 22 (21 steps), south it stops at the wall of row 11 (10 steps).
        ("four_rooms", (1, 1), "N1 Ef Sf W1"),
        # Doorway (11, 18) in the east horizontal wall: walls E and W, 11 steps north and south.
        ("four_rooms", (11, 18), "Ne E1 Se W1"),
        # Room cell (11, 10): wall (11, 11) to the east, 10 steps west to (11, 0); 11 steps north
        # to row 0 and 11 south to row 22 (through the doorway (13, 10)): equal.
        ("four_rooms", (11, 10), "Ne E1 Se Wf"),
        # zigzag first doorway: N and S walls; east through the second doorway to column 33 (22),
        # west to column 0 (11).
        ("zigzag", (1, 11), "N1 Ef S1 Wc"),
        # Centre-ish of room 1: 4 steps to N wall, 7 to S wall, 5 to W wall, 6 to E wall.
        ("zigzag", (4, 5), "Nc Ef Sf Wc"),
        # virtual_office doorway A-B: walls N and S, 11 steps either way east-west.
        ("virtual_office", (3, 11), "N1 Ee S1 We"),
        # The L at (13, 13): walls N and S, 13 steps east and west.
        ("large_landmark_grid", (13, 13), "N1 Ee S1 We"),
    ],
)
def test_hand_checked_cells(name, cell, expected):
    assert obs_name(load_domain(name), *cell) == expected


@pytest.mark.parametrize("name", GRID_DOMAINS)
def test_moves_are_deterministic_and_walls_block(name):
    model = load_domain(name)
    cells = model.layout.cells
    for s, (r, c) in enumerate(model.layout.positions):
        for a, (dr, dc) in enumerate(((-1, 0), (0, 1), (1, 0), (0, -1))):
            (s2,) = np.flatnonzero(model.transitions[a, s])
            if model.goal[s]:
                assert s2 == s
            elif cells[r + dr][c + dc] == "#":
                assert s2 == s
            else:
                assert tuple(model.layout.positions[s2]) == (r + dr, c + dc)


@pytest.mark.parametrize(
    ("name", "goal_reward", "step_reward"),
    [
        ("four_rooms", 1.0, -0.01),
        ("zigzag", 1.0, -0.01),
        ("virtual_office", 1.0, -0.01),
        ("large_landmark_grid", 20.0, 0.0),
        ("elevator_escape", 100.0, -1.0),
    ],
)
def test_rewards(name, goal_reward, step_reward):
    model = load_domain(name)
    acting = ~model.terminal
    possible = model.transitions > 0
    into_goal = possible & model.goal[None, None, :] & acting[None, :, None]
    other = possible & ~model.goal[None, None, :] & acting[None, :, None]
    assert into_goal.any()
    assert np.all(model.rewards[into_goal] == goal_reward)
    assert np.all(model.rewards[other] == step_reward)


@pytest.mark.parametrize("name", DOMAIN_NAMES)
def test_goals_are_terminal_and_absorbing(name):
    model = load_domain(name)
    assert model.goal.any()
    assert np.array_equal(model.goal, model.terminal)
    for g in np.flatnonzero(model.goal):
        assert np.all(model.transitions[:, g, g] == 1.0)


@pytest.mark.parametrize(
    ("name", "n_start", "max_column"),
    [("four_rooms", 200, 10), ("zigzag", 100, 10), ("virtual_office", 200, 10)],
)
def test_start_uniform_in_westernmost_rooms(name, n_start, max_column):
    model = load_domain(name)
    starts = np.flatnonzero(model.start)
    assert len(starts) == n_start
    assert np.allclose(model.start[starts], 1.0 / n_start)
    cells = model.layout.cells
    for s in starts:
        r, c = model.layout.positions[s]
        assert c <= max_column
        assert cells[r][c] not in "DG"


def test_large_landmark_grid_starts_on_designer_landmarks():
    model = load_domain("large_landmark_grid")
    cells = model.layout.cells
    marked = {(r, c) for r, row in enumerate(cells) for c, ch in enumerate(row) if ch == "L"}
    assert len(marked) == 4
    starts = {tuple(int(v) for v in model.layout.positions[s]) for s in np.flatnonzero(model.start)}
    assert starts == marked
    designer = {int(o) for o in model.designer_landmarks}
    marked_obs = {model.observation_index(obs_name(model, r, c)) for r, c in marked}
    assert designer == marked_obs
    assert model.landmark_mask[sorted(designer)].all()  # each L is a true landmark
    extra = len(model.landmark_states) - len(marked) - 1  # the L* of the paper
    assert extra > 0


@pytest.mark.parametrize("name", ("four_rooms", "zigzag", "virtual_office"))
def test_designer_set_is_ground_truth_elsewhere(name):
    model = load_domain(name)
    assert model.designer_landmarks is None
    assert np.array_equal(model.designer_landmark_mask, model.landmark_mask)


def test_four_rooms_landmarks_are_three_doorways_and_one_room_cell():
    model = load_domain("four_rooms")
    cells = model.layout.cells
    kinds = sorted(cells[r][c] for r, c in model.layout.positions[model.landmark_states])
    assert kinds == [".", "D", "D", "G"]


@pytest.mark.parametrize("name", ("zigzag", "virtual_office"))
def test_landmarks_are_doorways_and_goals(name):
    model = load_domain(name)
    cells = model.layout.cells
    assert all(cells[r][c] in "DG" for r, c in model.layout.positions[model.landmark_states])


# ----------------------------------------------------------------------------- registry
def test_registry_tables_cover_every_domain():
    for table in (PAPER_TABLE1, DEFAULT_EPISODES, GYM_IDS):
        assert tuple(table) == DOMAIN_NAMES
    assert DEFAULT_EPISODES["four_rooms"] == DEFAULT_EPISODES["virtual_office"] == 2000
    assert {DEFAULT_EPISODES[n] for n in ("zigzag", "large_landmark_grid", "elevator_escape")} == {
        10_000
    }
    assert all(
        gym_id.startswith("landmark_rl/") and gym_id.endswith("-v0") for gym_id in GYM_IDS.values()
    )


def test_load_domain_is_cached_and_named():
    for name in DOMAIN_NAMES:
        assert load_domain(name) is load_domain(name)
        assert load_domain(name).name == name


def test_unknown_domain_lists_known_names():
    with pytest.raises(LandmarkRLError) as info:
        load_domain("five_rooms")
    message = str(info.value)
    assert "five_rooms" in message and "\n" not in message
    assert all(name in message for name in DOMAIN_NAMES)


@pytest.mark.parametrize("name", DOMAIN_NAMES)
def test_model_card(name):
    model = load_domain(name)
    positions = [model.card.find(section) for section in CARD_SECTIONS]
    assert all(p >= 0 for p in positions) and positions == sorted(positions)
    row = PAPER_TABLE1[name]
    assert f"Discrete({model.n_actions})" in model.card
    assert f"Discrete({model.n_observations})" in model.card
    assert str(row["states"]) in model.card
    assert model.layout is not None and model.layout.positions.shape == (model.n_states, 2)


@pytest.mark.parametrize(
    ("name", "on_doorways"),
    # four_rooms: the goal doorway and two doorways, plus one room cell (no Sutton-like layout
    # with all four on doorways fits Table 1, docs/decisions.md#grid-departures); zigzag: 3 doorways
    # + goal.
    [("four_rooms", 3), ("zigzag", 4)],
)
def test_grid_landmarks_lie_on_doorways_and_goal(name, on_doorways):
    model = load_domain(name)
    cells = model.layout.cells
    marks = [cells[r][c] for r, c in (model.layout.positions[s] for s in model.landmark_states)]
    assert sum(ch in "DG" for ch in marks) == on_doorways
    (goal,) = np.flatnonzero(model.goal)
    r, c = model.layout.positions[goal]
    if name == "four_rooms":  # "the goal state resides in a doorway": walls on two opposite sides
        assert (cells[r - 1][c] == cells[r + 1][c] == "#") or (
            cells[r][c - 1] == cells[r][c + 1] == "#"
        )
