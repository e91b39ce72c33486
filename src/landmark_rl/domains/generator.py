"""Seeded generator of landmark POMDPs: room layouts built as grid maps (``docs/map-format.md``).

Used to design and test landmark discovery away from the paper's five domains
(docs/semantics.md#improved-preset). Every map follows the semantics of
docs/semantics.md#grid-semantics through the map-file builder: walls ``#``, 1-cell doorways ``D`` in
the 1-cell walls between rooms, goals ``G`` (+1.0 on entering, −0.01 for every other transition, as
four_rooms), episodes start uniformly in the westernmost room(s) (``start: west``). Ground truth is
the model's own place rule (``FinitePOMDP.landmark_observations``); nothing is listed by hand.

Kinds (:data:`KINDS`):

* ``rooms_row`` — 2 to 4 rooms side by side (as zigzag), all of one height (5–9 cells), each
  5–9 cells wide; one doorway in each inner wall, at a random row. Goal(s) in the easternmost
  room.
* ``rooms_grid`` — a 2×2 or 2×3 grid of rooms (column widths 4–7, row heights 4–7); the
  doorways form a random spanning tree of the room adjacency, plus each remaining wall gets a
  doorway with probability 1/3 (so some maps have two routes). Goal(s) in a room of the
  easternmost column.

One goal, or two (probability 1/4) in the same room, never in a room corner (a corner goal makes
the mirror corner of another room unique) nor beside a doorway. A layout whose ground truth has
no landmark other than the goals is redrawn (the draw is still a function of ``(kind, seed)``).

Typical use::

    model = generate("rooms_grid", 3)                 # a FinitePOMDP
    text = generate_text("rooms_row", 7)              # the .map file's text
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP

from .mapfile import build_grid_pomdp, parse_map

#: Layout kinds of :func:`generate`.
KINDS = ("rooms_row", "rooms_grid")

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


def _rooms_grid(rng: np.random.Generator) -> tuple[np.ndarray, list[tuple[int, int, int, int]]]:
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
    east = [rooms[i, n_cols - 1] for i in range(n_rows)]
    west_to_east = [rooms[i, j] for j in range(n_cols) for i in range(n_rows)]
    return grid, [*west_to_east[: -len(east)], east[int(rng.integers(0, len(east)))]]


def _place_goals(rng: np.random.Generator, grid: np.ndarray, room) -> None:
    top, left, bottom, right = room
    cells = [
        (r, c)
        for r in range(top, bottom + 1)
        for c in range(left, right + 1)
        if grid[r, c] == "."
        and not (r in (top, bottom) and c in (left, right))
        and "D" not in (grid[r - 1, c], grid[r + 1, c], grid[r, c - 1], grid[r, c + 1])
    ]
    n_goals = 2 if rng.random() < 0.25 else 1
    for k in rng.choice(len(cells), size=min(n_goals, len(cells)), replace=False).tolist():
        grid[cells[k]] = "G"


def generate_text(kind: str, seed: int) -> str:
    """The ``.map`` text of layout ``(kind, seed)`` (see the module docstring)."""
    return generate_map(kind, seed).text


def generate(kind: str, seed: int) -> FinitePOMDP:
    """The model of layout ``(kind, seed)``, named ``gen_<kind>_<seed>``."""
    return generate_map(kind, seed).model


def generate_map(kind: str, seed: int) -> GeneratedMap:
    """Layout ``(kind, seed)``: map text and model; the same arguments give the same map.

    Raises:
        LandmarkRLError: unknown kind or a negative seed.
    """
    seed = _check(kind, seed)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(KINDS.index(kind),)))
    build = _rooms_row if kind == "rooms_row" else _rooms_grid
    for _ in range(MAX_DRAWS):
        grid, rooms = build(rng)
        _place_goals(rng, grid, rooms[-1])
        name = f"gen_{kind}_{seed}"
        text = (
            f"; generated by landmark_rl.domains.generator: kind {kind}, seed {seed}\n"
            f"name: {name}\nrewards: goal=1.0 step=-0.01\nstart: west\nmap:\n"
            + "\n".join("".join(row) for row in grid)
            + "\n"
        )
        model = build_grid_pomdp(parse_map(text, source=f"<{name}>"))
        if np.setdiff1d(model.landmark_observations, model.goal_observations).size:
            return GeneratedMap(kind, seed, text, model)
    raise LandmarkRLError(f"generator: no layout with a landmark for {kind} seed {seed}")


#: Layouts the ``improved`` discovery preset was designed on (docs/decisions.md#generator).
DESIGN_SET = tuple((kind, seed) for seed in range(12) for kind in KINDS)

#: Layouts it is evaluated on, disjoint from :data:`DESIGN_SET`, never used while designing:
#: 40 maps, each run with :data:`EVALUATION_RUN_SEEDS`.
EVALUATION_SET = tuple((kind, seed) for seed in range(1000, 1020) for kind in KINDS)
EVALUATION_RUN_SEEDS = (0, 1, 2)
