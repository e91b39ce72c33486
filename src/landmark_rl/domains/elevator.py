"""elevator_escape — turn on the light, press the button, take the elevator that opens.

## Description

The paper's own domain (Demir, Çilden & Polat 2019, §4.1): escape an 11×11 room by elevator.
Nine room cells are wall: a free-standing partition of five cells down the middle column
(rows 4–8, column 6) and a two-cell stub on the west and on the east wall at row 6. The two
elevators ``E`` sit in the east outer wall at rows 1 and 7 (doors (1, 11) and (7, 11)); the
call button ``B`` is on the north wall at (1, 5) and the light switch ``L`` at (5, 9)::

    #############
    #....B......E
    #...........#
    #...........#
    #.....#.....#
    #.....#..L..#
    ###...#...###
    #.....#.....E
    #.....#.....#
    #...........#
    #...........#
    #...........#
    #############

The state is (position, light on, button pressed, which elevator door opens). The elevator that
will open is drawn uniformly at the start of an episode and stays hidden until the press. The
three phases (dark → lit → pressed) split the problem into three sub-regions joined by the
switch and the button.

The layout and the readings the text leaves open are parameters of :func:`build_elevator_escape`
(``switch=, button=, elevators=, walls=, shaft=, elevator_sensing=, hearing=``; the layout of
issues 2–10 is :data:`SHAFT_LAYOUT` with ``elevator_sensing="wall"``). This reading was chosen by
``tools/search_elevator_layouts.py``: it matches all four numbers of Table 1 with
landmarks counted by the place rule of docs/semantics.md#landmarks, and among the matches the search
measured its Sarsa(λ) and SarsaLandmark come closest to the paper's
(``docs/decisions.md#elevator-layout``).

## Readings

* **Elevator sensing** (``elevator_sensing="dark_open"``): in the dark the agent feels walls;
  an elevator door is not a wall to that sense. With the lights on the eye stops at the door
  (closed, or open onto the cabin) as at a wall. ``"wall"`` (the door is a wall to both senses,
  the reading of issues 2–10) and ``"open"`` (the eye looks into the cabin and meets its back
  wall) are the alternatives. Only ``"dark_open"`` gave Table 1's 12 landmark states in the
  search; the solid-shaft layouts give 12 under none.
* **Hearing** (``hearing="dominant"``): the true direction is the compass direction
  of the larger component of the displacement to the open elevator, a tie going to N/S; the
  sensor reports it with 0.8 and otherwise a uniform one of N/E/S/W. ``"path"`` (the first move
  of a shortest path to the elevator: the sound comes round the walls) is the alternative; both
  were ranked, ``"dominant"`` came closest to the paper's baselines. Because every direction
  stays possible, the observation *set* does not depend on this rule.
* **interact**: at the switch in the dark it turns the lights on; at the button with the lights
  on and the button unpressed it presses it; anywhere else, or again, it does nothing (−1). Both
  are irreversible. Pressing in the dark is not a reading here: the text says the button must be
  seen, and a fourth phase would not give 674 states with 112 floor cells.

## Action Space

``Discrete(5)``: 0 N, 1 E, 2 S, 3 W (deterministic; a move into a wall or a closed elevator stays)
and 4 ``interact``.

## Observation Space

``Discrete(245)``:

* lights off — for each direction whether a wall is adjacent (``elevator_sensing`` decides for
  an elevator door): ``"dark Nw E- S- Ww"`` (8 occur);
* lights on — the wall-distance categories of the grid worlds: ``"lit N1 E2 Sc Wf"`` (46 occur);
* button pressed — the same categories plus a heard direction of the open elevator,
  ``"pressed N1 E2 Sc Wf hear N"``: the true direction with probability 0.8, otherwise a
  uniformly random one of N/E/S/W (so the true one has 0.85, each other 0.05); 46 × 4 = 184;
* unique observations at the switch in each phase (``"switch dark"``, ``"switch lit"``,
  ``"switch pressed"``), at the button in the two lit phases (``"button lit"``,
  ``"button pressed"``), and one per goal (``"goal@(r,c)"``): 7.

8 + 46 + 184 + 7 = 245.

## Rewards

+100 for the move into the open elevator (lights on, button pressed); −1 for every other action.

## Starting State

Uniform over every floor cell (switch and button included; the elevators are not floor) and both
hidden elevators, lights off, button unpressed: 224 start states.

## Episode End

The episode ends (success) when the agent enters the open elevator. The model itself has no step
limit; the learners cap episodes at 5000 steps.

## Landmarks

States are 2 hidden values × (112 dark + 112 lit + 113 pressed, the open elevator included) = 674.
The landmarks are the switch, the button and the elevators (paper: "by definition"): the 7
unique observations above, emitted by 2 × (3 + 2) + 2 = 12 states. The place rule of
docs/semantics.md#landmarks (an observation emitted by exactly one place; places = (position,
phase), merging the hidden elevator) finds exactly these: in this layout every dark wall pattern and
every lit distance tuple is met at two cells at least. SarsaLandmark is given the same 7
observations.

## Version History

* v0: first release (landmark_rl 0.1.0): solid 3×3 shaft, elevators (3, 5) and (3, 7) opening
  south, button (4, 6), switch (11, 1), ``elevator_sensing="wall"``; 86 landmark states by the
  place rule.
* v1: same shaft, elevators (1, 5) and (2, 7), button (4, 7) — :data:`SHAFT_LAYOUT`;
  still 86 landmark states by the place rule.
* v2 (the Table 1 layout search): this layout and reading; 12 landmark states by the place rule.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, cast

import numpy as np

from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP, GridLayout, ModelNames, Presentation

from .mapfile import DIRECTION_LETTERS, MOVES, category_name, distance_categories, wall_distances

CARD = __doc__

#: Side of the square room inside the outer wall (paper: "a 11×11 grid").
ROOM_SIZE = 11
#: The default layout (the Table 1 layout search; see the module docstring and
#: ``docs/decisions.md#elevator-layout``). Rows and columns are 0-based with the outer wall at 0 and
#: 12; an elevator may sit in the outer wall.
DEFAULT_SWITCH = (5, 9)
DEFAULT_BUTTON = (1, 5)
DEFAULT_ELEVATORS = ((1, 12), (7, 12))
DEFAULT_WALLS = ((4, 6), (5, 6), (6, 1), (6, 2), (6, 6), (6, 10), (6, 11), (7, 6), (8, 6))
#: How the sensors treat an elevator door (closed, or open onto the cabin).
ELEVATOR_SENSING = ("wall", "dark_open", "open")
DEFAULT_ELEVATOR_SENSING = "dark_open"
#: Which compass direction the hearing sensor reports as "the direction of the elevator".
HEARING_RULES = ("dominant", "path")
DEFAULT_HEARING = "dominant"
#: The layout of issues 2–10 (a solid 3×3 shaft centred on the north wall), for comparison:
#: ``build_elevator_escape(**SHAFT_LAYOUT, elevator_sensing="wall")``.
SHAFT_LAYOUT = {
    "switch": (11, 1),
    "button": (4, 7),
    "elevators": ((1, 5), (2, 7)),
    "shaft": ((1, 5), (3, 7)),
}

Cell = tuple[int, int]


def _as_cell(value: Sequence[int]) -> Cell:
    """A cell given as any pair (a list from a caller's JSON or TOML) as a hashable tuple."""
    return cast(Cell, tuple(value))


def _corner_free_border(cell: Cell) -> bool:
    r, c = cell
    size = ROOM_SIZE + 2
    on_border = r in (0, size - 1) or c in (0, size - 1)
    corner = r in (0, size - 1) and c in (0, size - 1)
    inside_grid = 0 <= r < size and 0 <= c < size
    return inside_grid and on_border and not corner


def elevator_map(
    switch: Cell = DEFAULT_SWITCH,
    button: Cell = DEFAULT_BUTTON,
    elevators: tuple[Cell, ...] = DEFAULT_ELEVATORS,
    shaft: tuple[Cell, Cell] | None = None,
    walls: tuple[Cell, ...] | None = None,
) -> tuple[str, ...]:
    """Draw an elevator_escape map: an 11×11 room inside the outer wall.

    Args:
        switch: the light switch ``L`` (a floor cell).
        button: the call button ``B`` (a floor cell other than the switch).
        elevators: the elevator cells ``E``: room cells (inside the shaft when one is given) or
            cells of the outer wall other than its corners; each beside a floor cell (its door).
        shaft: a solid rectangle ``((top, left), (bottom, right))`` of wall cells (those that are
            not elevators), the layout of issues 2–10.
        walls: further wall cells inside the room (pillars, recesses).
            With neither ``shaft`` nor ``walls``, the default walls :data:`DEFAULT_WALLS`.

    Returns:
        The map rows, as :func:`build_elevator_escape` takes them.

    Raises:
        LandmarkRLError: a cell outside the room, overlapping marks, or an elevator without a door.
    """
    size = ROOM_SIZE + 2

    def inside(cell: Cell) -> bool:
        return 1 <= cell[0] <= ROOM_SIZE and 1 <= cell[1] <= ROOM_SIZE

    if shaft is None and walls is None:
        walls = DEFAULT_WALLS
    solid: set[Cell] = set()
    in_shaft: set[Cell] = set()
    if shaft is not None:
        (top, left), (bottom, right) = shaft
        if not (
            inside((top, left)) and inside((bottom, right)) and top <= bottom and left <= right
        ):
            raise LandmarkRLError(
                f"elevator shaft {shaft}: expected ((top, left), (bottom, right)) inside rows and "
                f"columns 1..{ROOM_SIZE}"
            )
        in_shaft = {(r, c) for r in range(top, bottom + 1) for c in range(left, right + 1)}
        solid |= in_shaft
    for wall in walls or ():
        cell = _as_cell(wall)
        if not inside(cell):
            raise LandmarkRLError(
                f"wall {cell}: expected a room cell (rows and columns 1..{ROOM_SIZE})"
            )
        solid.add(cell)
    elevators = tuple(_as_cell(e) for e in elevators)
    allowed = (
        (lambda e: e in in_shaft)
        if shaft is not None
        else (lambda e: (inside(e) and e not in solid) or _corner_free_border(e))
    )
    if not elevators or len(set(elevators)) != len(elevators) or not all(map(allowed, elevators)):
        where = (
            f"cells of the shaft {shaft}"
            if shaft is not None
            else (
                "distinct room cells that are not walls, or outer-wall cells other than its corners"
            )
        )
        raise LandmarkRLError(f"elevators {elevators}: expected {where}")
    for name, cell in (("switch", switch), ("button", button)):
        if not inside(cell) or tuple(cell) in solid or tuple(cell) in elevators:
            raise LandmarkRLError(
                f"{name} {cell}: expected a floor cell (rows and columns 1..{ROOM_SIZE}, "
                "not a wall or an elevator)"
            )
    if tuple(switch) == tuple(button):
        raise LandmarkRLError(f"switch and button: expected different cells, both are {switch}")
    grid = [["#"] * size for _ in range(size)]
    for r in range(1, ROOM_SIZE + 1):
        for c in range(1, ROOM_SIZE + 1):
            grid[r][c] = "#" if (r, c) in solid else "."
    for r, c in elevators:
        grid[r][c] = "E"
    for r, c in elevators:
        doors = [
            (r + dr, c + dc)
            for dr, dc in MOVES
            if 0 <= r + dr < size and 0 <= c + dc < size and grid[r + dr][c + dc] == "."
        ]
        if not doors:
            raise LandmarkRLError(f"elevator {(r, c)}: expected a floor cell beside it (its door)")
    grid[switch[0]][switch[1]] = "L"
    grid[button[0]][button[1]] = "B"
    return tuple("".join(row) for row in grid)


#: The default map: ``E`` elevators, ``B`` button, ``L`` light switch, ``#`` walls.
ELEVATOR_MAP = elevator_map()
ACTION_NAMES = ("N", "E", "S", "W", "interact")
PHASE_NAMES = ("dark", "lit", "pressed")
DARK, LIT, PRESSED = 0, 1, 2
#: Observation kinds that are landmarks by design (with the goals): the paper's E, B and L.
DESIGNED_KINDS = ("switch", "button")


def heard_direction(position: Cell, elevator: Cell) -> int:
    """Index (N, E, S, W) of the true direction of ``elevator`` as heard from ``position``.

    The ``"dominant"`` hearing rule: the direction of the larger displacement component; a tie
    goes to the vertical (N/S) one. Directly below the elevator the answer is N.
    """
    dr, dc = elevator[0] - position[0], elevator[1] - position[1]
    if abs(dr) >= abs(dc) and dr != 0:
        return 0 if dr < 0 else 2
    return 1 if dc > 0 else 3


def path_directions(cells: tuple[str, ...], elevator: Cell) -> dict[Cell, int]:
    """The ``"path"`` hearing rule: from each floor cell, the first move (N, E, S, W) of a
    shortest path to ``elevator`` through floor cells (the sound comes round the walls); among
    equally short paths the first direction in the order N, E, S, W.
    """
    height, width = len(cells), len(cells[0])
    dist = {tuple(elevator): 0}
    queue = [tuple(elevator)]
    for r, c in queue:
        for dr, dc in MOVES:
            cell = (r + dr, c + dc)
            if (0 <= cell[0] < height and 0 <= cell[1] < width and cell not in dist
                    and cells[cell[0]][cell[1]] in ".LB"):  # fmt: skip
                dist[cell] = dist[(r, c)] + 1
                queue.append(cell)
    out = {}
    for (r, c), k in dist.items():
        if k == 0:
            continue
        out[(r, c)] = next(
            d for d, (dr, dc) in enumerate(MOVES) if dist.get((r + dr, c + dc), -1) == k - 1
        )
    return out


def build_elevator_escape(
    cells: tuple[str, ...] | None = None,
    hearing_accuracy: float = 0.8,
    goal_reward: float = 100.0,
    step_reward: float = -1.0,
    discount: float = 0.9,
    *,
    switch: Cell | None = None,
    button: Cell | None = None,
    elevators: tuple[Cell, ...] | None = None,
    shaft: tuple[Cell, Cell] | None = None,
    walls: tuple[Cell, ...] | None = None,
    elevator_sensing: str = DEFAULT_ELEVATOR_SENSING,
    hearing: str = DEFAULT_HEARING,
) -> FinitePOMDP:
    """Build elevator_escape (see the module docstring for the semantics and its readings).

    The layout is either a whole map (``cells``) or drawn by :func:`elevator_map` from ``switch``,
    ``button``, ``elevators``, ``shaft`` and ``walls`` (each defaulting to the default layout's;
    giving ``shaft`` or ``walls`` replaces the default walls); with neither, the default map.

    Args:
        cells: the map; must contain exactly one ``L``, one ``B`` and one or more ``E`` cells and
            be enclosed by ``#`` (an ``E`` may replace an outer-wall cell other than a corner).
            Not together with the layout keywords.
        hearing_accuracy: probability that the heard direction is drawn as the true one; otherwise
            it is uniform over N/E/S/W (paper: 0.8).
        goal_reward: reward for entering the open elevator (paper: +100).
        step_reward: reward of every other action (paper: −1).
        discount: the model's discount factor.
        switch: the light switch cell (see :func:`elevator_map`).
        button: the call button cell.
        elevators: the elevator cells.
        shaft: a solid rectangular elevator shaft ``((top, left), (bottom, right))``.
        walls: wall cells inside the room.
        elevator_sensing: how the sensors treat an elevator door: ``"wall"`` (a wall for both
            the dark sensor and vision), ``"dark_open"`` (vision stops at the door, the dark
            sensor does not feel it as a wall; the default), ``"open"`` (neither: the eye looks
            into the cabin and meets its back wall one cell further).
        hearing: the true direction of the open elevator: ``"dominant"`` (the larger displacement
            component, a tie going to N/S; the default) or ``"path"`` (the first move of a
            shortest path, :func:`path_directions`).

    Raises:
        LandmarkRLError: a malformed map or a parameter out of range.
    """
    layout = {"switch": switch, "button": button, "elevators": elevators, "shaft": shaft,
              "walls": walls}  # fmt: skip
    given: dict[str, Any] = {key: value for key, value in layout.items() if value is not None}
    if cells is not None and given:
        raise LandmarkRLError(
            f"build_elevator_escape: give either cells or {'/'.join(given)}, not both"
        )
    if elevator_sensing not in ELEVATOR_SENSING:
        raise LandmarkRLError(
            f"elevator_sensing: expected one of {', '.join(ELEVATOR_SENSING)}, "
            f"got {elevator_sensing!r}"
        )
    if hearing not in HEARING_RULES:
        raise LandmarkRLError(
            f"hearing: expected one of {', '.join(HEARING_RULES)}, got {hearing!r}"
        )
    if cells is None:
        cells = elevator_map(**given) if given else ELEVATOR_MAP
    if not 0.0 <= hearing_accuracy <= 1.0:
        raise LandmarkRLError(f"hearing_accuracy must lie in [0, 1], got {hearing_accuracy}")
    cells = tuple(cells)
    if len({len(row) for row in cells}) != 1:
        raise LandmarkRLError("elevator map: every row must have the same length")
    marks = {ch: [(r, c) for r, row in enumerate(cells) for c, x in enumerate(row) if x == ch]
             for ch in "LBE"}  # fmt: skip
    if len(marks["L"]) != 1 or len(marks["B"]) != 1 or not marks["E"]:
        raise LandmarkRLError(
            "elevator map: expected exactly one 'L', one 'B' and at least one 'E'"
        )
    height, width = len(cells), len(cells[0])
    for r, row in enumerate(cells):
        for c, ch in enumerate(row):
            if ch not in "#.LBE":
                raise LandmarkRLError(f"elevator map: row {r} column {c}: unknown character {ch!r}")
            border = r in (0, height - 1) or c in (0, width - 1)
            corner = r in (0, height - 1) and c in (0, width - 1)
            if border and not (ch == "#" or (ch == "E" and not corner)):
                raise LandmarkRLError(
                    f"elevator map: row {r} column {c}: the border must be '#' (or an 'E' that "
                    "is not a corner)"
                )
    switch, button, elevators = marks["L"][0], marks["B"][0], tuple(marks["E"])
    floor = [(r, c) for r, row in enumerate(cells) for c, ch in enumerate(row) if ch in ".LB"]
    for e in elevators:
        if not any((e[0] + dr, e[1] + dc) in set(floor) for dr, dc in MOVES):
            raise LandmarkRLError(f"elevator map: elevator {e} has no floor cell beside it")

    # State enumeration: hidden elevator h, then phase, then position; in the pressed phase the open
    # elevator h is a state too (the goal).
    states: list[tuple[int, int, Cell]] = []
    for h in range(len(elevators)):
        for phase in (DARK, LIT, PRESSED):
            positions = [*floor, elevators[h]] if phase == PRESSED else floor
            states.extend((h, phase, pos) for pos in positions)
    index = {state: i for i, state in enumerate(states)}
    n_states, n_actions = len(states), len(ACTION_NAMES)

    def cell_at(r: int, c: int) -> str:
        return cells[r][c] if 0 <= r < height and 0 <= c < width else "#"

    def blocked(h: int, phase: int, r: int, c: int) -> bool:
        """Wall for moving: walls, and every elevator but the open one after the press."""
        ch = cell_at(r, c)
        if ch == "#":
            return True
        if ch == "E":
            return not (phase == PRESSED and (r, c) == elevators[h])
        return False

    def dark_wall(r: int, c: int) -> bool:
        ch = cell_at(r, c)
        return ch == "#" or (ch == "E" and elevator_sensing == "wall")

    def sight_wall(r: int, c: int) -> bool:
        # Vision stops at an elevator door (closed, or open onto the cabin) unless
        # elevator_sensing == "open"; outside the map is the cabin's back wall.
        ch = cell_at(r, c)
        return ch == "#" or (ch == "E" and elevator_sensing != "open")

    if hearing == "path":
        true_directions = [path_directions(cells, e) for e in elevators]
    else:
        true_directions = [{p: heard_direction(p, e) for p in floor} for e in elevators]

    obs_index: dict[str, int] = {}  # observation name → index, in the order first emitted

    def obs_id(label: str) -> int:
        return obs_index.setdefault(label, len(obs_index))

    emission: list[dict[int, float]] = []
    for h, phase, (r, c) in states:
        if (r, c) in elevators:
            emission.append({obs_id(f"goal@({r},{c})"): 1.0})
        elif (r, c) == switch:
            emission.append({obs_id(f"switch {PHASE_NAMES[phase]}"): 1.0})
        elif (r, c) == button and phase != DARK:
            emission.append({obs_id(f"button {PHASE_NAMES[phase]}"): 1.0})
        elif phase == DARK:
            adjacent = [dark_wall(r + dr, c + dc) for dr, dc in MOVES]
            label = " ".join(
                f"{d}{'w' if wall else '-'}"
                for d, wall in zip(DIRECTION_LETTERS, adjacent, strict=True)
            )
            emission.append({obs_id(f"dark {label}"): 1.0})
        else:
            vision = category_name(distance_categories(wall_distances(sight_wall, r, c)))
            if phase == LIT:
                emission.append({obs_id(f"lit {vision}"): 1.0})
            else:
                true_dir = true_directions[h][(r, c)]
                heard: dict[int, float] = {}
                for d, letter in enumerate(DIRECTION_LETTERS):
                    p = (1.0 - hearing_accuracy) / 4 + (hearing_accuracy if d == true_dir else 0.0)
                    if p > 0:
                        heard[obs_id(f"pressed {vision} hear {letter}")] = p
                emission.append(heard)

    goal = np.array([(r, c) in elevators for _, _, (r, c) in states])
    transitions = np.zeros((n_actions, n_states, n_states))
    rewards = np.zeros((n_actions, n_states, n_states))
    for s, (h, phase, (r, c)) in enumerate(states):
        if goal[s]:
            transitions[:, s, s] = 1.0  # absorbing
            continue
        for a in range(n_actions):
            if a < 4:
                dr, dc = MOVES[a]
                target = (r + dr, c + dc)
                s2 = s if blocked(h, phase, *target) else index[(h, phase, target)]
            elif (r, c) == switch and phase == DARK:
                s2 = index[(h, LIT, (r, c))]
            elif (r, c) == button and phase == LIT:
                s2 = index[(h, PRESSED, (r, c))]
            else:
                s2 = s
            transitions[a, s, s2] = 1.0
            rewards[a, s, s2] = goal_reward if goal[s2] else step_reward

    observations = np.zeros((n_actions, n_states, len(obs_index)))
    for s, emitted in enumerate(emission):
        for o, p in emitted.items():
            observations[:, s, o] = p

    start = np.array([phase == DARK for _, phase, _ in states], dtype=np.float64)
    start /= start.sum()
    # A place merges the hidden elevator: (position, phase) — docs/semantics.md#landmarks.
    place_index: dict[tuple[int, tuple[int, int]], int] = {}
    places = np.array(
        [place_index.setdefault((phase, pos), len(place_index)) for _, phase, pos in states]
    )
    designer = tuple(
        sorted(i for label, i in obs_index.items() if label.split()[0] in DESIGNED_KINDS
               or label.startswith("goal@"))
    )  # fmt: skip
    side: dict[Cell, str] = {}
    if len(elevators) == 2:
        one, other = elevators
        if one[1] != other[1]:
            side = {min(one, other, key=lambda e: e[1]): "west",
                    max(one, other, key=lambda e: e[1]): "east"}  # fmt: skip
        else:
            side = {min(one, other): "north", max(one, other): "south"}
    state_names = tuple(
        f"({r},{c}) {PHASE_NAMES[phase]} open={side.get(elevators[h], h)}"
        for h, phase, (r, c) in states
    )
    return FinitePOMDP(
        transitions=transitions,
        observations=observations,
        rewards=rewards,
        start=start,
        terminal=goal,
        goal=goal,
        discount=discount,
        names=ModelNames(state_names, ACTION_NAMES, tuple(obs_index)),
        places=places,
        designer_landmarks=designer,
        presentation=Presentation(
            name="elevator_escape",
            layout=GridLayout(
                cells=cells,
                positions=np.array([pos for _, _, pos in states], dtype=np.int64),
                phase=np.array([phase for _, phase, _ in states], dtype=np.int64),
            ),
            card=CARD,
        ),
    )
