"""Seeded generator of landmark POMDPs: room layouts built as grid maps (``docs/map-format.md``).

Used to design and test landmark discovery away from the paper's five domains
(docs/semantics.md#improved-preset). Every map follows the semantics of
docs/semantics.md#grid-semantics through the map-file builder: walls ``#``, 1-cell doorways ``D`` in
the 1-cell walls between rooms, goals ``G`` (+1.0 on entering, −0.01 for every other transition, as
four_rooms), episodes start uniformly in the westernmost room(s) (``start: west``; the
``spread_rooms_grid`` kind starts them everywhere). Ground truth is
the model's own place rule (``FinitePOMDP.landmark_observations``); nothing is listed by hand.

Kinds (:data:`KINDS`):

* ``rooms_row`` — 2 to 4 rooms side by side (as zigzag), all of one height (5–9 cells), each
  5–9 cells wide; one doorway in each inner wall, at a random row. Goal(s) in the easternmost
  room.
* ``rooms_grid`` — a 2×2 or 2×3 grid of rooms (column widths 4–7, row heights 4–7); the
  doorways form a random spanning tree of the room adjacency, plus each remaining wall gets a
  doorway with probability 1/3 (so some maps have two routes). Goal(s) in a room of the
  easternmost column.
* ``equal_rooms_row`` — 4 equal square rooms side by side (side 8–10 cells, one side per map), one
  doorway in each inner wall at a random row. Every cell of a room has the observation of the
  same cell of the other rooms unless a doorway is in its row or column of sight, so the aliased
  stretches are long; added after measuring where the ground-truth landmarks pay off against
  ``sarsa_landmark_none`` (the only family of those tried where they do on most maps;
  docs/history.md, session 5, improved). Goal(s) in the easternmost room.

* ``noisy_rooms_grid`` — a ``rooms_grid`` layout (its own draws) with stochastic observations:
  in every non-goal cell the sensor reading is, with probability :data:`OBSERVATION_NOISE`
  (0.2), replaced by the noise-free observation of one of its 4-neighbour cells, drawn
  uniformly among those that are free, not goals, read differently and whose observation is not
  a landmark of the noise-free map (a cell without such a neighbour reads true). So about a
  fifth of the readings are wrong and most observation rows have two or more outcomes (as on
  elevator_escape), yet an observation unique to one place never appears anywhere else.
  Landmarks under noise: still the model's own place rule (an observation emitted with positive
  probability by exactly one place); because the noise only ever emits non-landmark
  observations, the noisy model's landmarks are exactly those of the same layout read without
  noise (tested). The map text is the layout; the noise is added to the model.
* ``spread_rooms_grid`` — a ``rooms_grid`` layout (its own draws) whose episodes start
  uniformly on every free cell that is not a goal (``start: free``), so starts are spread over
  every room, landmark cells included.
* ``hidden_exit_rooms`` — elevator_escape's character on a ``rooms_grid`` layout (its own
  draws): two candidate exits ``G``, one in each room of the east column, of which one is
  drawn per episode (uniformly, hidden); a trigger cell in a room east of the west column. The
  state is (hidden exit, phase, cell). Before the trigger the exits are floor and the readings
  are the map's (deterministic); stepping on the trigger switches, irreversibly, to the second
  phase, where it reads ``trigger`` and every other cell reads its map reading plus a heard
  direction of the open exit (``"N1 E2 Sc Wf hear N"``: the dominant-component direction, as
  elevator_escape's ``hearing="dominant"``, right with :data:`HEARING_ACCURACY` (0.8), else
  uniform over N/E/S/W: 0.85 / 0.05 / 0.05 / 0.05); entering the open exit in that phase is
  the goal. Landmarks: the place rule with places = (phase, cell), merging the hidden exit (as
  elevator_escape): ``trigger``, every reading met at one cell only (the trigger's excepted),
  and that reading's four heard variants. The map text is the layout (both exits as ``G``;
  exits and trigger named in a comment); the hidden exit, phases and hearing are in the model.

Except for ``hidden_exit_rooms``: one goal, or two (probability 1/4) in the same room, never in
a room corner (a corner goal makes the mirror corner of another room unique) nor beside a
doorway. A layout whose ground truth has no landmark other than the goals is redrawn (the draw
is still a function of ``(kind, seed)``).

Typical use::

    model = generate("rooms_grid", 3)                 # a FinitePOMDP
    text = generate_text("rooms_row", 7)              # the .map file's text
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP, GridLayout, ModelNames, Presentation

from .elevator import heard_direction
from .mapfile import (
    ACTION_NAMES,
    DIRECTION_LETTERS,
    MAX_MAP_CELLS,
    MAX_MAP_STATES,
    MOVES,
    build_grid_pomdp,
    category_name,
    distance_categories,
    parse_map,
    wall_distances,
)

#: Layout kinds of :func:`generate`.
KINDS = (
    "rooms_row",
    "rooms_grid",
    "equal_rooms_row",
    "noisy_rooms_grid",
    "spread_rooms_grid",
    "hidden_exit_rooms",
)

#: Probability that a ``noisy_rooms_grid`` cell's reading is replaced by a neighbour's.
OBSERVATION_NOISE = 0.2

#: Probability that the ``hidden_exit_rooms`` hearing reports the true direction of the open exit
#: (otherwise a uniform one of N/E/S/W), elevator_escape's ``hearing_accuracy``.
HEARING_ACCURACY = 0.8

#: Draws tried before a seed is declared unusable (never reached on seeds 0–9999, tested on some).
MAX_DRAWS = 100


@dataclass(frozen=True)
class GeneratedMap:
    """A generated layout: its map text and its model."""

    kind: str
    seed: int
    text: str
    model: FinitePOMDP


def _check(kind: str, seed: object) -> int:
    if kind not in KINDS:
        raise LandmarkRLError(f"generator kind: expected one of {', '.join(KINDS)}, got {kind!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise LandmarkRLError(f"generator seed must be an integer ≥ 0, got {seed!r}")
    return int(seed)


def _rooms_row(rng: np.random.Generator) -> tuple[np.ndarray, list[tuple[int, int, int, int]]]:
    """Grid of chars and the rooms (top, left, bottom, right), inclusive, west to east."""
    n = int(rng.integers(2, 5))
    widths = rng.integers(5, 10, size=n)
    height = int(rng.integers(5, 10))
    grid = np.full((height + 2, int(widths.sum()) + n + 1), "#")
    rooms = []
    left = 1
    for w in widths.tolist():
        grid[1 : height + 1, left : left + w] = "."
        rooms.append((1, left, height, left + w - 1))
        left += w + 1
    for a in rooms[:-1]:
        grid[int(rng.integers(1, height + 1)), a[3] + 1] = "D"
    return grid, rooms


def _equal_rooms_row(
    rng: np.random.Generator,
) -> tuple[np.ndarray, list[tuple[int, int, int, int]]]:
    n, side = 4, int(rng.integers(8, 11))
    grid = np.full((side + 2, n * (side + 1) + 1), "#")
    rooms = []
    for i in range(n):
        left = 1 + i * (side + 1)
        grid[1 : side + 1, left : left + side] = "."
        rooms.append((1, left, side, left + side - 1))
    for a in rooms[:-1]:
        grid[int(rng.integers(1, side + 1)), a[3] + 1] = "D"
    return grid, rooms


def _rooms_grid(rng: np.random.Generator) -> tuple[np.ndarray, list[tuple[int, int, int, int]]]:
    grid, rooms, n_rows, n_cols = _rooms_grid_layout(rng)
    east = [rooms[i, n_cols - 1] for i in range(n_rows)]
    west_to_east = [rooms[i, j] for j in range(n_cols) for i in range(n_rows)]
    return grid, [*west_to_east[: -len(east)], east[int(rng.integers(0, len(east)))]]


def _rooms_grid_layout(
    rng: np.random.Generator,
) -> tuple[np.ndarray, dict[tuple[int, int], tuple[int, int, int, int]], int, int]:
    """Grid of chars, rooms by (row, column) of the room grid, and its shape."""
    shapes = ((2, 2), (2, 3))
    n_rows, n_cols = shapes[int(rng.integers(0, len(shapes)))]
    widths = rng.integers(4, 8, size=n_cols)
    heights = rng.integers(4, 8, size=n_rows)
    grid = np.full((int(heights.sum()) + n_rows + 1, int(widths.sum()) + n_cols + 1), "#")
    tops = 1 + np.concatenate(([0], np.cumsum(heights + 1)[:-1]))
    lefts = 1 + np.concatenate(([0], np.cumsum(widths + 1)[:-1]))
    rooms = {}
    for i in range(n_rows):
        for j in range(n_cols):
            t, l_ = int(tops[i]), int(lefts[j])
            grid[t : t + heights[i], l_ : l_ + widths[j]] = "."
            rooms[i, j] = (t, l_, t + int(heights[i]) - 1, l_ + int(widths[j]) - 1)
    walls = [((i, j), (i, j + 1)) for i in range(n_rows) for j in range(n_cols - 1)]
    walls += [((i, j), (i + 1, j)) for i in range(n_rows - 1) for j in range(n_cols)]
    order = rng.permutation(len(walls))
    parent = {key: key for key in rooms}

    def find(x):
        while parent[x] != x:
            x = parent[x]
        return x

    doors = []
    for w in order.tolist():
        a, b = walls[w]
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[ra] = rb
            doors.append(walls[w])
        elif rng.random() < 1 / 3:
            doors.append(walls[w])
    for a, b in doors:
        ta, la, ba, ra_ = rooms[a]
        if a[0] == b[0]:  # east-west neighbours: a doorway in the vertical wall
            grid[int(rng.integers(ta, ba + 1)), ra_ + 1] = "D"
        else:
            grid[ba + 1, int(rng.integers(la, ra_ + 1))] = "D"
    return grid, rooms, n_rows, n_cols


def _inner_cells(grid: np.ndarray, room) -> list[tuple[int, int]]:
    """Free cells of ``room`` that are neither a room corner nor beside a doorway."""
    top, left, bottom, right = room
    return [
        (r, c)
        for r in range(top, bottom + 1)
        for c in range(left, right + 1)
        if grid[r, c] == "."
        and not (r in (top, bottom) and c in (left, right))
        and "D" not in (grid[r - 1, c], grid[r + 1, c], grid[r, c - 1], grid[r, c + 1])
    ]


def _place_goals(rng: np.random.Generator, grid: np.ndarray, room) -> None:
    cells = _inner_cells(grid, room)
    n_goals = 2 if rng.random() < 0.25 else 1
    for k in rng.choice(len(cells), size=min(n_goals, len(cells)), replace=False).tolist():
        grid[cells[k]] = "G"


def _add_observation_noise(model: FinitePOMDP, noise: float) -> FinitePOMDP:
    """``model`` with each non-goal cell's reading replaced, with probability ``noise``, by a
    neighbour's (see ``noisy_rooms_grid`` in the module docstring); landmarks unchanged."""
    _, s2, o, _ = model.observation_triples()
    reads = np.empty(model.n_states, dtype=np.int64)
    reads[s2] = o  # noise-free: one observation per state, the same under every action
    assert model.layout is not None  # a grid map's model has its layout
    positions = model.layout.positions
    index = {(int(r), int(c)): s for s, (r, c) in enumerate(positions.tolist())}
    landmark = model.landmark_mask
    table = np.zeros((model.n_actions, model.n_states, model.n_observations))
    for s in range(model.n_states):
        r, c = positions[s].tolist()
        others = []
        if not model.goal[s]:
            for dr, dc in ((-1, 0), (0, 1), (1, 0), (0, -1)):
                n = index.get((r + dr, c + dc))
                if n is None or model.goal[n] or landmark[reads[n]] or reads[n] == reads[s]:
                    continue
                others.append(int(reads[n]))
        table[:, s, reads[s]] = 1.0 - noise if others else 1.0
        for x in others:  # two neighbours reading alike give that reading twice the share
            table[:, s, x] += noise / len(others)
    return model.replace(observations=table)


def _hidden_exit_layout(
    rng: np.random.Generator,
) -> tuple[np.ndarray, tuple[tuple[int, int], ...], tuple[int, int]]:
    """A ``rooms_grid`` layout, one exit ``G`` in each room of its east column, and a trigger
    cell in a room east of the west column (not an exit nor beside one)."""
    grid, rooms, n_rows, n_cols = _rooms_grid_layout(rng)
    exits = []
    for i in range(n_rows):
        cells = _inner_cells(grid, rooms[i, n_cols - 1])
        exits.append(cells[int(rng.integers(0, len(cells)))])
    for cell in exits:
        grid[cell] = "G"
    room = rooms[int(rng.integers(0, n_rows)), int(rng.integers(1, n_cols))]
    near = {(r + dr, c + dc) for r, c in exits for dr, dc in ((0, 0), *MOVES)}
    cells = [cell for cell in _inner_cells(grid, room) if cell not in near]
    trigger = cells[int(rng.integers(0, len(cells)))]
    return grid, tuple(exits), trigger


def _hidden_exit_model(
    text: str, exits: tuple[tuple[int, int], ...], trigger: tuple[int, int]
) -> FinitePOMDP:
    """The ``hidden_exit_rooms`` model of a layout (see the module docstring)."""
    grid_map = parse_map(text, source="<hidden_exit_rooms>")
    cells = grid_map.cells

    def wall(r: int, c: int) -> bool:
        return cells[r][c] == "#"

    free = [(r, c) for r, row in enumerate(cells) for c, ch in enumerate(row) if ch != "#"]
    # State (hidden exit h, phase, cell): phase 0 before the trigger (never on the trigger: stepping
    # on it is the switch), phase 1 after; the open exit in phase 1 is the goal.
    states = [
        (h, phase, cell)
        for h in range(len(exits))
        for phase in (0, 1)
        for cell in free
        if phase == 1 or cell != trigger
    ]
    index = {state: i for i, state in enumerate(states)}
    goal = np.array([phase == 1 and cell == exits[h] for h, phase, cell in states])
    obs_index: dict[str, int] = {}  # observation name → index, in the order first emitted

    def obs_id(label: str) -> int:
        return obs_index.setdefault(label, len(obs_index))

    t_s, t_a, t_s2, t_r = [], [], [], []
    o_s, o_o, o_p = [], [], []
    for s, (h, phase, (r, c)) in enumerate(states):
        reading = category_name(distance_categories(wall_distances(wall, r, c)))
        if goal[s]:
            emitted = {obs_id(f"goal@({r},{c})"): 1.0}
        elif phase == 0:
            emitted = {obs_id(reading): 1.0}
        elif (r, c) == trigger:
            emitted = {obs_id("trigger"): 1.0}
        else:
            # elevator_escape's hearing: the true direction with HEARING_ACCURACY, else uniform
            true = heard_direction((r, c), exits[h])
            emitted = {
                obs_id(f"{reading} hear {letter}"): (1.0 - HEARING_ACCURACY) / 4
                + (HEARING_ACCURACY if d == true else 0.0)
                for d, letter in enumerate(DIRECTION_LETTERS)
            }
        for o, p in emitted.items():
            o_s.append(s)
            o_o.append(o)
            o_p.append(p)
        for a, (dr, dc) in enumerate(MOVES):
            if goal[s]:
                s2, reward = s, 0.0  # absorbing
            else:
                target = (r + dr, c + dc)
                if wall(*target):
                    target = (r, c)
                s2 = index[(h, 1 if target == trigger else phase, target)]
                reward = grid_map.goal_reward if goal[s2] else grid_map.step_reward
            t_s.append(s)
            t_a.append(a)
            t_s2.append(s2)
            t_r.append(reward)
    n_states, n_actions = len(states), len(MOVES)
    start_cells = set(grid_map.start_cells) - {trigger}
    start = np.array([phase == 0 and cell in start_cells for _, phase, cell in states], float)
    start /= start.sum()
    place_index: dict[tuple[int, tuple[int, int]], int] = {}
    places = np.array(
        [place_index.setdefault((ph, cell), len(place_index)) for _, ph, cell in states]
    )
    a_obs = np.repeat(np.arange(n_actions), len(o_s))  # readings do not depend on the action
    return FinitePOMDP.from_triples(
        n_states,
        n_actions,
        len(obs_index),
        transitions=(np.array(t_a), np.array(t_s), np.array(t_s2), np.ones(len(t_s))),
        observations=(
            a_obs,
            np.tile(o_s, n_actions),
            np.tile(o_o, n_actions),
            np.tile(o_p, n_actions),
        ),
        rewards=(np.array(t_a), np.array(t_s), np.array(t_s2), np.array(t_r)),
        start=start,
        terminal=goal,
        goal=goal,
        discount=grid_map.discount,
        names=ModelNames(
            states=tuple(
                f"({r},{c}) {('before', 'after')[ph]} exit={h}" for h, ph, (r, c) in states
            ),
            actions=ACTION_NAMES,
            observations=tuple(obs_index),
        ),
        places=places,
        presentation=Presentation(
            name=grid_map.name,
            layout=GridLayout(
                cells=cells,
                positions=np.array([cell for _, _, cell in states], dtype=np.int64),
                phase=np.array([ph for _, ph, _ in states], dtype=np.int64),
            ),
        ),
    )


def generate_text(kind: str, seed: int) -> str:
    """The ``.map`` text of layout ``(kind, seed)`` (see the module docstring)."""
    return generate_map(kind, seed).text


def generate(kind: str, seed: int) -> FinitePOMDP:
    """The model of layout ``(kind, seed)``, named ``gen_<kind>_<seed>``."""
    return generate_map(kind, seed).model


#: The room layout of each kind but ``hidden_exit_rooms`` (:func:`_hidden_exit_layout`).
_ROOM_LAYOUTS = {
    "rooms_row": _rooms_row,
    "rooms_grid": _rooms_grid,
    "equal_rooms_row": _equal_rooms_row,
    "noisy_rooms_grid": _rooms_grid,
    "spread_rooms_grid": _rooms_grid,
}


def generate_map(kind: str, seed: int) -> GeneratedMap:
    """Layout ``(kind, seed)``: map text and model; the same arguments give the same map.

    Raises:
        LandmarkRLError: unknown kind or a negative seed.
    """
    seed = _check(kind, seed)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(KINDS.index(kind),)))
    start = "free" if kind == "spread_rooms_grid" else "west"
    note = {
        "noisy_rooms_grid": f"; observation noise {OBSERVATION_NOISE} (added to the model)\n",
    }.get(kind, "")
    for _ in range(MAX_DRAWS):
        if kind == "hidden_exit_rooms":
            grid, exits, trigger = _hidden_exit_layout(rng)
            note = (
                f"; hidden exit: one of the G cells {' '.join(f'({r},{c})' for r, c in exits)} "
                f"drawn per episode, opened by stepping on the trigger ({trigger[0]},{trigger[1]});"
                f" then the exit's direction heard right w.p. {HEARING_ACCURACY} (in the model)\n"
            )
        else:
            grid, rooms = _ROOM_LAYOUTS[kind](rng)
            _place_goals(rng, grid, rooms[-1])
        name = f"gen_{kind}_{seed}"
        text = (
            f"; generated by landmark_rl.domains.generator: kind {kind}, seed {seed}\n"
            + note
            + f"name: {name}\nrewards: goal=1.0 step=-0.01\nstart: {start}\nmap:\n"
            + "\n".join("".join(row) for row in grid)
            + "\n"
        )
        if kind == "hidden_exit_rooms":
            model = _hidden_exit_model(text, exits, trigger)
        else:
            model = build_grid_pomdp(parse_map(text, source=f"<{name}>"))
        if kind == "noisy_rooms_grid":
            model = _add_observation_noise(model, OBSERVATION_NOISE)
        if np.setdiff1d(model.landmark_observations, model.goal_observations).size:
            return GeneratedMap(kind, seed, text, model)
    raise LandmarkRLError(f"generator: no layout with a landmark for {kind} seed {seed}")


#: Layouts the ``improved`` discovery preset was designed on (docs/decisions.md#generator).
DESIGN_SET = tuple((kind, seed) for seed in range(12) for kind in ("rooms_row", "rooms_grid"))

#: Layouts it is evaluated on, disjoint from :data:`DESIGN_SET`, never used while designing:
#: 40 maps, each run with :data:`EVALUATION_RUN_SEEDS`.
EVALUATION_SET = tuple(
    (kind, seed) for seed in range(1000, 1020) for kind in ("rooms_row", "rooms_grid")
)
EVALUATION_RUN_SEEDS = (0, 1, 2)

#: The second design set (``equal_rooms_row``, where the ground-truth landmarks pay off against
#: ``sarsa_landmark_none``; docs/history.md, session 5, improved): the old design set plus 16
#: maps of the new kind. The improved preset's second design was measured on these maps (never
#: on the evaluation sets nor on the paper's domains).
DESIGN_SET_2 = DESIGN_SET + tuple(("equal_rooms_row", seed) for seed in range(16))

#: The second evaluation set, disjoint from both design sets, never used while designing: 30
#: ``equal_rooms_row`` maps, each run with :data:`EVALUATION_RUN_SEEDS`. :data:`EVALUATION_SET`
#: stays the evaluation of the first two kinds.
EVALUATION_SET_2 = tuple(("equal_rooms_row", seed) for seed in range(1000, 1030))

#: The third design set: 16 maps of each of the kinds with stochastic observations and with
#: starts spread over the map. With it, :data:`EVALUATION_SET` and :data:`EVALUATION_SET_2`
#: (spent) are design sets of the third design.
DESIGN_SET_3 = tuple(
    (kind, seed) for seed in range(16) for kind in ("noisy_rooms_grid", "spread_rooms_grid")
)

#: The third evaluation set, fixed before the third design began and run once at its end: 12
#: ``noisy_rooms_grid``, 12 ``spread_rooms_grid`` and 10 ``equal_rooms_row`` maps (34), seeds
#: 3000 onwards, used nowhere else; each run with :data:`EVALUATION_RUN_SEEDS_3`.
EVALUATION_SET_3 = (
    tuple(("noisy_rooms_grid", seed) for seed in range(3000, 3012))
    + tuple(("spread_rooms_grid", seed) for seed in range(3000, 3012))
    + tuple(("equal_rooms_row", seed) for seed in range(3000, 3010))
)
EVALUATION_RUN_SEEDS_3 = (3000, 3001, 3002)

#: The fourth evaluation set, fixed before the fourth design began and run once at its end: 12
#: ``noisy_rooms_grid``, 12 ``spread_rooms_grid`` and 10 ``equal_rooms_row`` maps (34), seeds
#: 4000 onwards, used nowhere else; each run with :data:`EVALUATION_RUN_SEEDS_4`. With it,
#: :data:`EVALUATION_SET_3` (spent) is a design set.
EVALUATION_SET_4 = (
    tuple(("noisy_rooms_grid", seed) for seed in range(4000, 4012))
    + tuple(("spread_rooms_grid", seed) for seed in range(4000, 4012))
    + tuple(("equal_rooms_row", seed) for seed in range(4000, 4010))
)
EVALUATION_RUN_SEEDS_4 = (4000, 4001, 4002)

#: The fifth design set: every earlier set (all spent) plus 12 ``hidden_exit_rooms`` maps of the
#: design seeds (< 100; the elevator-like family's diagnosis was made on them).
DESIGN_SET_5 = (
    DESIGN_SET_2
    + DESIGN_SET_3
    + EVALUATION_SET
    + EVALUATION_SET_2
    + EVALUATION_SET_3
    + EVALUATION_SET_4
    + tuple(("hidden_exit_rooms", seed) for seed in range(12))
)

#: The fifth evaluation set, fixed before the fifth design began, run once (spent at 8b51ad7): 10
#: maps each of ``noisy_rooms_grid`` (stochastic readings), ``spread_rooms_grid`` (starts spread
#: over the map), ``equal_rooms_row`` (where the true landmarks pay off) and
#: ``hidden_exit_rooms`` (elevator-like: a hidden exit heard through noise), map seeds 5000
#: onwards, used nowhere else; each map run with the ten :data:`EVALUATION_RUN_SEEDS_5`, so that
#: a map's "no slower than none" verdict rests on ten paired runs, not three. The true landmarks'
#: own rows are printed beside every method's: on three of these families they were slower than
#: none on the design maps (docs/decisions.md#fifth-evaluation-set).
EVALUATION_SET_5 = tuple(
    (kind, seed)
    for kind in ("noisy_rooms_grid", "spread_rooms_grid", "equal_rooms_row", "hidden_exit_rooms")
    for seed in range(5000, 5010)
)
EVALUATION_RUN_SEEDS_5 = tuple(range(5000, 5010))


#: Largest ``rooms`` per side of :func:`room_lattice_text` (with 9-cell rooms: 2041 × 2041 cells, at
#: the map caps of :mod:`landmark_rl.domains.mapfile`).
MAX_ROOM_LATTICE = 204


def room_lattice_states(rooms: int, room_size: int) -> int:
    """States of :func:`room_lattice_text`'s map: the rooms' cells and a doorway per inner wall."""
    return rooms * rooms * room_size * room_size + 2 * rooms * (rooms - 1)


def room_lattice_excess(rooms: int, room_size: int) -> str | None:
    """Which map cap a ``rooms × rooms`` grid of ``room_size`` rooms passes, or ``None``.

    The generator checks this before it builds anything, so that its message speaks of rooms,
    not of a line of the map text it would have produced.
    """
    side = rooms * (room_size + 1) + 1
    if side * side > MAX_MAP_CELLS:
        return f"{side}x{side} cells, more than the cap MAX_MAP_CELLS={MAX_MAP_CELLS}"
    states = room_lattice_states(rooms, room_size)
    if states > MAX_MAP_STATES:
        return f"{states} states, more than the cap MAX_MAP_STATES={MAX_MAP_STATES}"
    return None


def max_room_lattice_rooms(room_size: int) -> int:
    """The largest ``rooms`` (at most :data:`MAX_ROOM_LATTICE`) whose grid of ``room_size`` rooms
    stays within the map caps (158 for 9-cell rooms)."""
    rooms = MAX_ROOM_LATTICE
    while rooms > 1 and room_lattice_excess(rooms, room_size) is not None:
        rooms -= 1
    return rooms


def room_lattice_text(
    rooms: int, room_size: int = 9, seed: int = 0, name: str | None = None
) -> str:
    """The ``.map`` text of a ``rooms × rooms`` grid of square rooms, for size sweeps.

    Rooms are ``room_size`` cells square behind 1-cell walls (the map is ``rooms * (room_size +
    1) + 1`` cells a side: 100 rooms of 9 give 1001 × 1001 and 829 800 states); every inner wall
    has one doorway at a seeded position, the goal is the centre of the south-eastern room, and
    episodes start in the westernmost column of rooms (``start: west``).

    Args:
        rooms: rooms per side, 1 to :data:`MAX_ROOM_LATTICE` and within the map caps
            (:func:`max_room_lattice_rooms`: 158 for 9-cell rooms).
        room_size: cells per room side, 3 to 15.
        seed: seeds the doorway positions.
        name: the map's name (default ``room_lattice_<rooms>x<room_size>``).

    Raises:
        LandmarkRLError: a size out of range, a grid past the map caps or a negative seed.
    """
    for label, value, lo, hi in (
        ("rooms", rooms, 1, MAX_ROOM_LATTICE),
        ("room_size", room_size, 3, 15),
        ("seed", seed, 0, 2**63 - 1),
    ):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise LandmarkRLError(f"room lattice {label} must be an integer, got {value!r}")
        if not lo <= value <= hi:
            raise LandmarkRLError(f"room lattice {label} must lie in {lo}..{hi}, got {value}")
    if rooms == 1 and room_size < 3:
        raise LandmarkRLError("room lattice needs at least one room of 3 cells")
    excess = room_lattice_excess(rooms, room_size)
    if excess is not None:
        raise LandmarkRLError(
            f"room lattice of {rooms}x{rooms} rooms of size {room_size} has {excess}; at most "
            f"{max_room_lattice_rooms(room_size)} rooms per side fit with room_size {room_size}"
        )
    step = room_size + 1
    side = rooms * step + 1
    grid = np.full((side, side), ord("#"), dtype=np.uint8)
    for i in range(rooms):
        for j in range(rooms):
            grid[1 + i * step : (i + 1) * step, 1 + j * step : (j + 1) * step] = ord(".")
    rng = np.random.default_rng(seed)
    offsets = rng.integers(0, room_size, size=(2, rooms, rooms))
    for i in range(rooms):
        for j in range(rooms - 1):  # doorway east of room (i, j)
            grid[1 + i * step + offsets[0, i, j], (j + 1) * step] = ord("D")
    for i in range(rooms - 1):
        for j in range(rooms):  # doorway south of room (i, j)
            grid[(i + 1) * step, 1 + j * step + offsets[1, i, j]] = ord("D")
    centre = (rooms - 1) * step + 1 + room_size // 2
    grid[centre, centre] = ord("G")
    name = name or f"room_lattice_{rooms}x{room_size}"
    rows = "\n".join(bytes(row).decode("ascii") for row in grid)
    return (
        f"; generated by landmark_rl.domains.generator.room_lattice_text: {rooms}x{rooms} rooms of "
        f"{room_size}x{room_size}, seed {seed}\n"
        f"name: {name}\nrewards: goal=1.0 step=-0.01\nstart: west\nmap:\n{rows}\n"
    )
