"""Pools of layouts that match Table 1 exactly, for the robustness sweep over layouts.

The paper's maps are lost, so each grid domain is one reconstruction chosen among many layouts
that match its Table 1 row (|S|, |A|, |Ω| and the landmark states by the place rule). A verdict
on one map says little about the next, so a sweep may also run a sample of the other matches.
A domain's **pool** is the deterministic list of every exact match its documented search
produces, the committed map left out; member ``i`` is the domain name
``<domain>_layout_<i:03d>`` (:func:`layout_name`), a ``FinitePOMDP`` built by the project's own
map builder (:func:`landmark_rl.domains.mapfile.build_grid_pomdp`; elevator_escape: its own
builder) and loaded like any other domain through :func:`landmark_rl.domains.load_domain`.

The searches (their search spaces are those of ``docs/decisions.md#grid-maps``):

* ``four_rooms``: 23×23, the vertical wall at column 11, a west and an east horizontal wall, one
  doorway between each pair of adjacent rooms, the goal one of the doorways; 200 000 layouts drawn
  with ``random.Random(1)`` (``tools/search_four_rooms_layouts.py --columns 11 --seed 1``), every
  distinct exact match kept in the order found. Shipped as data (the draw takes ~35 s).
* ``zigzag``: four 10×10 rooms in a row, one doorway in each inner wall at depth 1–3 from the top
  or the bottom (every combination: no alternating one matches), the goal any cell of the last room
  not beside a doorway, every doorway a landmark. Enumerated here (< 1 s).
* ``virtual_office``: the committed room arrangement (rooms A, B, C), one doorway between A and
  B, one between A and C, two goals in B, every doorway a landmark. Enumerated here.
* ``large_landmark_grid``: the "brick" layouts kept by the simulated annealing of
  ``tools/search_large_grid_layouts.py anneal --iterations 30000 --gap 100 --seed 1`` that the
  builder accepts with Table 1's counts; ``L`` (the designer landmarks and starts) = 4 of the
  layout's landmark doorways (all when there are 4, else ``random.Random(index).sample``).
  Shipped as data.
* ``elevator_escape``: the reading of the committed map (``elevator_sensing="dark_open"``,
  ``hearing="dominant"``); every exact (layout, switch, button) of
  ``tools/search_elevator_layouts.py --sensing dark_open`` (annealing restarts 0–9 × 300 000
  steps, then the closure of the exact layouts under single moves, up to the square's symmetries:
  11 layouts, 5169 placements), built by
  :func:`~landmark_rl.domains.elevator.build_elevator_escape`. Shipped as data (~3 minutes).

The shipped pools are written, and checked, by ``tools/make_layout_pools.py``.

Pools never look at learning results: membership is Table 1 and the search space only.
:func:`sample_layouts` draws a sweep's layouts: the first ``n`` of one fixed permutation of the
pool (seed :data:`SAMPLE_SEED`), so a smaller sample is a prefix of a larger one.
"""

from __future__ import annotations

import itertools
import json
import random
import re
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from functools import cache, partial
from pathlib import Path
from typing import Any

import numpy as np

from landmark_rl import paper
from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP

from . import elevator
from .mapfile import _category_codes, build_grid_pomdp, parse_map, wall_distance_grid

#: Domains with a pool, in the paper's order.
POOL_DOMAINS: tuple[str, ...] = (
    "four_rooms",
    "zigzag",
    "virtual_office",
    "large_landmark_grid",
    "elevator_escape",
)
#: Seed of the permutation :func:`sample_layouts` takes its prefixes from.
SAMPLE_SEED = 20190101
MAPS = Path(__file__).with_name("maps")
POOL_DATA = MAPS / "pools"
_NAME = re.compile(r"^(?P<domain>[a-z_]+?)_layout_(?P<index>[0-9]{3,})$")


@dataclass(frozen=True)
class PoolLayout:
    """One member of a pool: its domain, its index and how to draw it (on demand)."""

    domain: str
    index: int
    #: The rows of a grid layout, or the builder keywords of an elevator_escape one.
    draw: Callable[[], Any] = field(repr=False, compare=False)
    #: What tells it apart from the other layouts of its search (walls, doorways, goals).
    marks: tuple = field(default=(), repr=False, compare=False)

    @property
    def name(self) -> str:
        return layout_name(self.domain, self.index)

    @property
    def rows(self) -> tuple[str, ...]:
        """The layout's map rows."""
        if self.domain == "elevator_escape":
            return elevator.elevator_map(**self.draw())
        return self.draw()

    @property
    def text(self) -> str:
        """The map file text of a grid layout (the committed map's keys, its name, its rows)."""
        header = _header(self.domain).replace(f"name: {self.domain}", f"name: {self.name}")
        return header + "\n".join(self.rows) + "\n"

    def build(self) -> FinitePOMDP:
        """The layout's model, built by the domain's own builder (the map builder, or
        :func:`~landmark_rl.domains.elevator.build_elevator_escape` with its default reading)."""
        if self.domain == "elevator_escape":
            return elevator.build_elevator_escape(**self.draw())
        return build_grid_pomdp(parse_map(self.text, source=self.name))


def layout_name(domain: str, index: int) -> str:
    """The domain name of pool member ``index`` of ``domain``, e.g. ``four_rooms_layout_017``."""
    return f"{domain}_layout_{index:03d}"


def parse_layout_name(name: object) -> tuple[str, int] | None:
    """(domain, index) of a layout name, or ``None`` when ``name`` is not one."""
    if not isinstance(name, str):
        return None
    match = _NAME.match(name)
    if match is None or match["domain"] not in POOL_DOMAINS:
        return None
    domain, index = match["domain"], int(match["index"])
    # One name per layout (``_017``, not ``_0017``): the name is its store directory and seed.
    return (domain, index) if layout_name(domain, index) == name else None


def is_layout_name(name: object) -> bool:
    """Whether ``name`` names a pool member (``<domain>_layout_<index>``)."""
    return parse_layout_name(name) is not None


def base_domain(name: str) -> str:
    """The paper domain a layout name belongs to; any other name unchanged."""
    parsed = parse_layout_name(name)
    return name if parsed is None else parsed[0]


def load_layout(name: str) -> FinitePOMDP:
    """The model of a layout name (:func:`landmark_rl.domains.load_domain` caches it).

    Raises:
        LandmarkRLError: not a layout name, or an index beyond its pool.
    """
    parsed = parse_layout_name(name)
    if parsed is None:
        raise LandmarkRLError(f"{name!r} is not a layout name (<domain>_layout_<index>)")
    domain, index = parsed
    members = pool(domain)
    if index >= len(members):
        raise LandmarkRLError(
            f"layout {name!r}: the {domain} pool has {len(members)} layouts (0-{len(members) - 1})"
        )
    return members[index].build()


def pool_size(domain: str) -> int:
    """Number of layouts in ``domain``'s pool (0 for a domain without one)."""
    return len(pool(domain)) if domain in POOL_DOMAINS else 0


def sample_layouts(domain: str, n: int, seed: int = SAMPLE_SEED) -> tuple[str, ...]:
    """Names of ``n`` layouts of ``domain``'s pool: the first ``n`` of a fixed permutation.

    Raises:
        LandmarkRLError: no pool for ``domain``, or ``n`` larger than it.
    """
    if domain not in POOL_DOMAINS:
        raise LandmarkRLError(f"no layout pool for {domain!r}; pools: {', '.join(POOL_DOMAINS)}")
    size = pool_size(domain)
    if not 0 <= n <= size:
        raise LandmarkRLError(f"{domain}: {n} layouts asked for, the pool has {size}")
    order = np.random.default_rng([seed, paper.DOMAIN_NAMES.index(domain)]).permutation(size)
    return tuple(layout_name(domain, int(i)) for i in order[:n])


@cache
def pool(domain: str) -> tuple[PoolLayout, ...]:
    """Every layout of ``domain``'s pool, in pool order (see the module docstring)."""
    if domain not in POOL_DOMAINS:
        raise LandmarkRLError(f"no layout pool for {domain!r}; pools: {', '.join(POOL_DOMAINS)}")
    committed = committed_marks(domain)
    generate = _GENERATED.get(domain, lambda: _shipped(domain))
    kept = [(marks, draw) for marks, draw in generate() if marks != committed]
    return tuple(PoolLayout(domain, i, draw, marks) for i, (marks, draw) in enumerate(kept))


# ----------------------------------------------------------------------------- shared pieces


@cache  # the committed map is read once per process, not once per layout built
def _map_file(domain: str) -> str:
    return (MAPS / f"{domain}.map").read_text(encoding="utf-8")


def _header(domain: str) -> str:
    """The committed map's keys (name, rewards, start, discount) up to ``map:``."""
    text = _map_file(domain)
    head = text.split("map:\n", 1)[0]
    return (
        "".join(ln + "\n" for ln in head.splitlines() if ln and not ln.startswith(";")) + "map:\n"
    )


def committed_marks(domain: str) -> tuple:
    """The marks (:func:`_marks`) of the committed map of ``domain``."""
    if domain == "elevator_escape":
        return _elevator_marks(
            elevator.DEFAULT_WALLS,
            elevator.DEFAULT_ELEVATORS,
            elevator.DEFAULT_SWITCH,
            elevator.DEFAULT_BUTTON,
        )
    return _marks(committed_grid(domain))


def committed_grid(domain: str) -> tuple[str, ...]:
    """The rows of the committed map of ``domain``."""
    return tuple(ln for ln in _map_file(domain).split("map:\n", 1)[1].splitlines() if ln)


def _marks(rows: tuple[str, ...]) -> tuple[tuple[str, ...], tuple, tuple]:
    """What tells layouts of one search apart: walls, doorways and goals (``L`` is a doorway:
    a layout is the same whatever designer landmarks it is given)."""
    grid = np.array([list(r) for r in rows])
    wall = tuple("".join("#" if ch == "#" else "." for ch in r) for r in rows)
    doors = tuple(sorted(zip(*np.nonzero(np.isin(grid, ["D", "L"])), strict=True)))
    goals = tuple(sorted(zip(*np.nonzero(grid == "G"), strict=True)))
    return (
        wall,
        tuple((int(r), int(c)) for r, c in doors),
        tuple((int(r), int(c)) for r, c in goals),
    )


#: (the layout's marks, a function drawing its rows or builder keywords).
Marked = tuple[tuple, Callable[[], Any]]


def observation_code_grid(wall: np.ndarray) -> np.ndarray:
    """(H, W) code of each cell's distance-category tuple, by the map builder's own rule; −1 on
    walls (the fast count of the searches; every pool member is then built by the builder)."""
    k = wall_distance_grid(wall)
    codes = np.full(wall.shape, -1, dtype=np.int64)
    free = ~wall
    codes[free] = _category_codes(k[:, free].T)
    return codes


def _target(domain: str) -> tuple[int, int, int]:
    row = paper.PAPER_TABLE1[domain]
    return row["states"], row["observations"], row["landmarks"]


# ----------------------------------------------------------------------------- zigzag


def _zigzag_rows(
    door_rows: tuple[int, ...], goals: tuple[tuple[int, int], ...] = ()
) -> tuple[str, ...]:
    height, width = 10, 10
    grid = np.full((height + 2, 4 * width + 5), "#")
    for room in range(4):
        left = 1 + room * (width + 1)
        grid[1 : height + 1, left : left + width] = "."
    for wall_index, row in enumerate(door_rows):
        grid[row, (wall_index + 1) * (width + 1)] = "D"
    for goal in goals:
        grid[goal] = "G"
    return tuple("".join(r) for r in grid)


def _office_rows(
    ab_row: int, ac_col: int, goals: tuple[tuple[int, int], ...] = ()
) -> tuple[str, ...]:
    grid = np.full((23, 23), "#")
    grid[1:11, 1:11] = "."  # room A
    grid[1:7, 12:22] = "."  # room B, east of A
    grid[12:22, 1:11] = "."  # room C, south of A
    grid[ab_row, 11] = "D"
    grid[11, ac_col] = "D"
    for g in goals:
        grid[g] = "G"
    return tuple("".join(r) for r in grid)


def _goal_matches(
    base: tuple[str, ...],
    goal_sets: Sequence[tuple[tuple[int, int], ...]],
    target: tuple[int, int, int],
) -> Iterator[tuple[tuple[int, int], ...]]:
    """The goal sets that, placed on ``base`` (no goal yet), give Table 1's counts with every
    doorway a landmark. A goal takes one emitter from its cell's code and adds its own
    observation; the codes do not change (a goal is a free cell)."""
    grid = np.array([list(r) for r in base])
    wall = grid == "#"
    codes = observation_code_grid(wall)
    values, mult = np.unique(codes[~wall], return_counts=True)
    if int((~wall).sum()) != target[0]:
        return
    doors = [
        int(np.searchsorted(values, codes[d])) for d in zip(*np.nonzero(grid == "D"), strict=True)
    ]
    for goals in goal_sets:
        left = mult.copy()
        for g in goals:
            left[np.searchsorted(values, codes[g])] -= 1
        n_obs = int((left > 0).sum()) + len(goals)
        n_landmarks = int((left == 1).sum()) + len(goals)
        if (n_obs, n_landmarks) == target[1:] and all(left[d] == 1 for d in doors):
            if not _walls_in(grid, goals) and not any(
                grid[g[0] + dr, g[1] + dc] == "D" for g in goals for dr, dc in _STEPS
            ):
                yield goals  # (a goal beside a doorway would be the only way into its room)


_STEPS = ((1, 0), (-1, 0), (0, 1), (0, -1))


def _walls_in(grid: np.ndarray, goals: tuple[tuple[int, int], ...]) -> bool:
    """Whether the goals leave a free cell whose every free neighbour is a goal (the builder
    refuses a cell reached only through a goal)."""
    for r, c in {(r + dr, c + dc) for r, c in goals for dr, dc in _STEPS}:
        if grid[r, c] == "#" or (r, c) in goals:
            continue
        if all(grid[r + dr, c + dc] == "#" or (r + dr, c + dc) in goals for dr, dc in _STEPS):
            return True
    return False


def zigzag_layouts() -> Iterator[Marked]:
    """Every zigzag match: doorway rows (depth 1–3 from the top or bottom, in every combination)
    × a goal cell of the last room."""
    target = _target("zigzag")
    last_room = [((r, c),) for r in range(1, 11) for c in range(34, 44)]
    for door_rows in itertools.product((1, 2, 3, 10, 9, 8), repeat=3):
        base = _zigzag_rows(door_rows)
        wall_doors = _marks(base)
        for goals in _goal_matches(base, last_room, target):
            yield (wall_doors[0], wall_doors[1], goals), partial(_zigzag_rows, door_rows, goals)


def virtual_office_layouts() -> Iterator[Marked]:
    """Every virtual_office match: doorway A–B × doorway A–C × an unordered pair of goals in B."""
    target = _target("virtual_office")
    room_b = [(r, c) for r in range(1, 7) for c in range(12, 22)]
    pairs = list(itertools.combinations(room_b, 2))
    for ab_row in range(1, 7):
        for ac_col in range(1, 11):
            base = _office_rows(ab_row, ac_col)
            wall_doors = _marks(base)
            for goals in _goal_matches(base, pairs, target):
                yield (
                    (wall_doors[0], wall_doors[1], goals),
                    partial(_office_rows, ab_row, ac_col, goals),
                )


# ----------------------------------------------------------------------------- shipped pools


def _elevator_marks(walls, elevators, switch, button) -> tuple:
    cells = lambda xs: tuple(sorted(tuple(int(v) for v in x) for x in xs))  # noqa: E731
    # The switch and the button are told apart: swapping them is another layout.
    return cells(walls), cells(elevators), (tuple(map(int, switch)), tuple(map(int, button)))


def _elevator_keywords(walls, elevators, switch, button) -> dict:
    return {"walls": walls, "elevators": elevators, "switch": switch, "button": button}


def _shipped_elevator() -> Iterator[Marked]:
    """Every (layout, switch, button) of the shipped elevator search, layout by layout."""
    data = json.loads((POOL_DATA / "elevator_escape.json").read_text(encoding="utf-8"))
    for entry in data["layouts"]:
        walls = tuple(tuple(c) for c in entry["walls"])
        elevators = tuple(tuple(c) for c in entry["elevators"])
        for sr, sc, br, bc in entry["placements"]:
            marks = _elevator_marks(walls, elevators, (sr, sc), (br, bc))
            yield marks, partial(_elevator_keywords, walls, elevators, (sr, sc), (br, bc))


def _shipped(domain: str) -> Iterator[Marked]:
    """Rows of a pool shipped as data (``maps/pools/<domain>.json``, written by its tool)."""
    data = json.loads((POOL_DATA / f"{domain}.json").read_text(encoding="utf-8"))
    if domain == "four_rooms":
        draws = [partial(four_rooms_rows, *entry) for entry in data["layouts"]]
    else:
        draws = [partial(large_grid_rows, entry, i) for i, entry in enumerate(data["layouts"])]
    for draw in draws:
        yield _marks(draw()), draw


def four_rooms_rows(
    rw: int, re_: int, north: int, south: int, west: int, east: int, goal: int, cv: int = 11
) -> tuple[str, ...]:
    """A four_rooms grid: vertical wall at ``cv``, west wall at row ``rw``, east at ``re_``;
    doorways (north, cv), (south, cv), (rw, west), (re_, east); the goal is doorway ``goal``."""
    size = 23
    grid = np.full((size, size), ".")
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = "#"
    grid[1:-1, cv] = "#"
    grid[rw, 1:cv] = "#"
    grid[re_, cv + 1 : -1] = "#"
    doors = [(north, cv), (south, cv), (rw, west), (re_, east)]
    for cell in doors:
        grid[cell] = "D"
    grid[doors[goal]] = "G"
    return tuple("".join(r) for r in grid)


def large_grid_rows(entry: dict, index: int) -> tuple[str, ...]:
    """A large_landmark_grid brick layout from its JSON entry (bands of rooms, doorways, goal,
    landmark doorways) with ``L`` on 4 of its landmark doorways."""
    height, width = entry["size"]
    grid = np.full((height, width), "#")
    for top, h, walls in entry["bands"]:
        grid[top : top + h, 1 : width - 1] = "."
        for c, doors in walls.items():
            grid[top : top + h, int(c)] = "#"
            for r in doors:
                grid[r, int(c)] = "D"
    for r, cols in entry["hdoors"].items():
        for c in cols:
            grid[int(r), c] = "D"
    grid[tuple(entry["goal"])] = "G"
    doors = sorted(tuple(d) for d in entry["landmark_doors"])
    chosen = doors if len(doors) <= 4 else sorted(random.Random(index).sample(doors, 4))
    for cell in chosen:
        grid[cell] = "L"
    return tuple("".join(r) for r in grid)


_GENERATED = {
    "zigzag": zigzag_layouts,
    "virtual_office": virtual_office_layouts,
    "elevator_escape": _shipped_elevator,
}
