"""Grid-map text format (``*.map``) and the builder map → :class:`~landmark_rl.model.FinitePOMDP`.

A map file is an optional header followed by the grid::

    ; four_rooms: comments start with ';' (only in the header)
    name: four_rooms
    rewards: goal=1.0 step=-0.01
    start: west
    discount: 0.9
    map:
    #########
    #...#..G#
    #...D...#
    #########

Header. Lines before the grid are blank, ``;`` comments or ``key: value`` pairs. Keys:

* ``name`` — the domain's name (default: the file name without ``.map``).
* ``rewards`` — ``goal=<float> step=<float>``: reward for a transition into a goal, and for every
  other transition (default ``goal=1.0 step=-0.01``, the paper's grid worlds).
* ``start`` — where episodes start, uniformly over the chosen cells:
  ``west`` (the westernmost room(s): every room whose westernmost column is the smallest of all
  rooms), ``marked`` (the ``S`` cells), ``landmarks`` (the ``L`` cells) or ``free`` (every free
  cell that is not a goal). Default: ``marked`` when the grid has an ``S``, else ``west``.
* ``discount`` — the model's discount factor (default 0.9, the paper's γ).
* ``map:`` (no value) — ends the header. Optional: without it the grid begins at the first line
  that is not blank, a comment or a ``key: value`` line.

Grid. Every row has the same length (spaces count: a space is a free cell). Trailing blank lines
are ignored. Characters:

* ``#`` wall; ``.`` or space: free cell;
* ``D`` doorway — a free cell that marks a doorway (the sensor sees through it);
* ``G`` goal — a free, terminal, absorbing cell that emits its own observation;
* ``S`` start cell (for ``start: marked``); ``L`` designer landmark — a free cell whose observation
  SarsaLandmark is given (when a map has ``L`` cells, only their observations form the designer
  landmark set; otherwise SarsaLandmark gets every ground-truth landmark).

Definitions the checks use. A *room* is a 4-connected component of the free cells that are neither
``D`` nor ``G``. A *doorway* is a 4-connected group of ``D`` cells; it must touch (4-adjacency) at
least two different rooms, otherwise it joins nothing and the map is rejected. The border must be
wall (a ray must end on a wall); every goal, and every other free cell, must be reachable from a
start cell without passing through a goal.

Errors raise :class:`MapError` with ``file:line:column: what was expected`` (1-based, counted in
the file, header included).

Semantics of the built model (docs/semantics.md#grid-semantics). States are the free cells (goals
included), named ``"(r,c)"`` with 0-based row and column of the grid. Actions ``N, E, S, W`` are
deterministic; a move into a wall stays. For each direction d, k_d is the number of steps to the
nearest wall cell (adjacent wall → 1); doorways, goals and marks are free, so rays pass through
them. The category of d is ``1`` if k_d = 1, ``2`` if k_d = 2, else ``c`` (closer) if k_d <
k_opposite, ``f`` (further) if k_d > k_opposite and ``e`` (equal) otherwise; the observation is
named like ``"N1 E2 Sc Wf"``. Each goal emits its own observation ``"goal@(r,c)"``. Observations are
numbered in order of first appearance, row by row.
"""

from __future__ import annotations

import re
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP, GridLayout

WALL = "#"
FREE = "."
DOORWAY = "D"
GOAL = "G"
START = "S"
LANDMARK = "L"
#: Every character a grid row may contain (space is a free cell, like ``.``).
GRID_CHARACTERS = frozenset("#. DGSL")
START_MODES = ("west", "marked", "landmarks", "free")
#: (row step, column step) of the actions N, E, S, W, in action-index order.
MOVES = ((-1, 0), (0, 1), (1, 0), (0, -1))
ACTION_NAMES = ("N", "E", "S", "W")
DIRECTION_LETTERS = "NESW"

_HEADER_LINE = re.compile(r"^\s*([A-Za-z_]\w*)\s*:(.*)$")


class MapError(LandmarkRLError):
    """A map file is malformed; the message is ``file:line:column: what was expected``."""


@dataclass(frozen=True)
class GridMap:
    """A parsed, validated grid map (see the module docstring for the format).

    Attributes:
        name: the domain name.
        cells: the grid, one string per row, spaces normalised to ``.``.
        start_cells: (row, column) of every start cell, row-major order.
        goal_reward: reward of a transition into a goal.
        step_reward: reward of every other transition.
        discount: the model's discount factor.
        source: the file name (or ``<string>``) errors refer to.
    """

    name: str
    cells: tuple[str, ...]
    start_cells: tuple[tuple[int, int], ...]
    goal_reward: float
    step_reward: float
    discount: float
    source: str

    @property
    def shape(self) -> tuple[int, int]:
        return len(self.cells), len(self.cells[0])

    def is_wall(self, r: int, c: int) -> bool:
        return self.cells[r][c] == WALL

    def free_cells(self) -> list[tuple[int, int]]:
        """Every non-wall cell, row-major."""
        return [
            (r, c) for r, row in enumerate(self.cells) for c, ch in enumerate(row) if ch != WALL
        ]

    def cells_marked(self, mark: str) -> list[tuple[int, int]]:
        return [
            (r, c) for r, row in enumerate(self.cells) for c, ch in enumerate(row) if ch == mark
        ]


# --------------------------------------------------------------------------- parsing
def read_map(path: str | Path) -> GridMap:
    """Parse and validate a map file.

    Raises:
        MapError: the file cannot be read or is malformed.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise MapError(f"{path}: cannot read map file ({error.strerror or error})") from None
    except UnicodeDecodeError:
        raise MapError(f"{path}: not a UTF-8 text file") from None
    return parse_map(text, source=str(path), default_name=path.stem)


def parse_map(text: str, source: str = "<string>", default_name: str = "grid") -> GridMap:
    """Parse and validate the text of a map (see the module docstring).

    Args:
        text: the file's contents.
        source: the name used in error messages.
        default_name: the name when the header has no ``name:``.

    Raises:
        MapError: with file, line and column of the first problem.
    """
    lines = [line.rstrip("\r\n") for line in text.splitlines()]
    header: dict[str, tuple[str, int, int]] = {}
    first_grid_line = len(lines)
    for i, line in enumerate(lines):
        stripped = line.strip()
        if stripped == "" or stripped.startswith(";"):
            continue
        match = _HEADER_LINE.match(line)
        if match is None:
            first_grid_line = i
            break
        key, value = match.group(1).lower(), match.group(2).strip()
        value_column = match.start(2) + 1 + len(match.group(2)) - len(match.group(2).lstrip())
        if key == "map":
            if value:
                raise MapError(f"{source}:{i + 1}:{value_column}: 'map:' takes no value")
            first_grid_line = i + 1
            break
        if key not in ("name", "rewards", "start", "discount"):
            raise MapError(
                f"{source}:{i + 1}:{match.start(1) + 1}: unknown header key {key!r}; "
                "expected name, rewards, start, discount or map"
            )
        if key in header:
            raise MapError(f"{source}:{i + 1}:{match.start(1) + 1}: header key {key!r} given twice")
        header[key] = (value, i + 1, value_column)

    grid_lines = lines[first_grid_line:]
    while grid_lines and grid_lines[-1].strip() == "":
        grid_lines.pop()
    if not grid_lines:
        raise MapError(f"{source}:{len(lines) + 1}:1: expected the grid rows after the header")
    line0 = first_grid_line + 1  # 1-based file line of grid row 0

    def where(r: int, c: int) -> str:
        return f"{source}:{line0 + r}:{c + 1}"

    width = len(grid_lines[0])
    for r, row in enumerate(grid_lines):
        if len(row) != width:
            col = min(len(row), width)
            raise MapError(
                f"{where(r, col)}: row has {len(row)} characters, expected {width} like the first "
                "row (every row must have the same length; spaces count)"
            )
        for c, ch in enumerate(row):
            if ch not in GRID_CHARACTERS:
                raise MapError(
                    f"{where(r, c)}: unknown character {ch!r}; expected one of "
                    "'#' wall, '.' or ' ' free, 'D' doorway, 'G' goal, 'S' start, 'L' landmark"
                )
    cells = tuple(row.replace(" ", FREE) for row in grid_lines)
    height = len(cells)
    for r in range(height):
        for c in range(width):
            on_border = r in (0, height - 1) or c in (0, width - 1)
            if on_border and cells[r][c] != WALL:
                raise MapError(
                    f"{where(r, c)}: free cell on the map's border; expected '#' (the map must be "
                    "enclosed by walls)"
                )

    name = header["name"][0] if "name" in header else default_name
    if not name:
        value, ln, col = header["name"]
        raise MapError(f"{source}:{ln}:{col}: 'name:' needs a value")
    goal_reward, step_reward = _parse_rewards(header.get("rewards"), source)
    discount = _parse_discount(header.get("discount"), source)

    goals = [(r, c) for r in range(height) for c in range(width) if cells[r][c] == GOAL]
    if not goals:
        raise MapError(f"{where(0, 0)}: the grid has no goal cell; expected at least one 'G'")

    rooms = _rooms(cells)
    _check_doorways(cells, rooms, where)

    if "start" in header:
        mode, ln, col = header["start"]
        if mode not in START_MODES:
            raise MapError(
                f"{source}:{ln}:{col}: unknown start mode {mode!r}; expected one of "
                + ", ".join(START_MODES)
            )
        mode_where = f"{source}:{ln}:{col}"
    else:
        has_s = any(START in row for row in cells)
        mode = "marked" if has_s else "west"
        mode_where = where(0, 0)
    start_cells = _start_cells(cells, rooms, mode)
    if not start_cells:
        wanted = {
            "west": "a room (free cells that are not doorways or goals)",
            "marked": "an 'S' cell",
            "landmarks": "an 'L' cell",
            "free": "a free cell that is not a goal",
        }[mode]
        raise MapError(f"{mode_where}: no start cell for 'start: {mode}'; expected {wanted}")

    _check_reachable(cells, start_cells, where)
    return GridMap(name, cells, tuple(start_cells), goal_reward, step_reward, discount, source)


def _parse_rewards(entry: tuple[str, int, int] | None, source: str) -> tuple[float, float]:
    values = {"goal": 1.0, "step": -0.01}
    if entry is None:
        return values["goal"], values["step"]
    text, ln, col = entry
    for token in text.replace(",", " ").split():
        key, sep, number = token.partition("=")
        try:
            if not sep or key not in values:
                raise ValueError
            values[key] = float(number)
            if not np.isfinite(values[key]):
                raise ValueError
        except ValueError:
            raise MapError(
                f"{source}:{ln}:{col}: bad rewards entry {token!r}; expected 'goal=<number> "
                "step=<number>'"
            ) from None
    return values["goal"], values["step"]


def _parse_discount(entry: tuple[str, int, int] | None, source: str) -> float:
    if entry is None:
        return 0.9
    text, ln, col = entry
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 0.0 <= value <= 1.0:
        raise MapError(f"{source}:{ln}:{col}: discount {text!r}; expected a number in [0, 1]")
    return value


def _neighbours(r: int, c: int, height: int, width: int):
    for dr, dc in MOVES:
        rr, cc = r + dr, c + dc
        if 0 <= rr < height and 0 <= cc < width:
            yield rr, cc


def _components(cells: tuple[str, ...], member) -> np.ndarray:
    """Label 4-connected components of the cells where ``member(ch)``; -1 elsewhere."""
    height, width = len(cells), len(cells[0])
    label = np.full((height, width), -1, dtype=np.int64)
    count = 0
    for r in range(height):
        for c in range(width):
            if label[r, c] >= 0 or not member(cells[r][c]):
                continue
            label[r, c] = count
            queue = deque([(r, c)])
            while queue:
                y, x = queue.popleft()
                for yy, xx in _neighbours(y, x, height, width):
                    if label[yy, xx] < 0 and member(cells[yy][xx]):
                        label[yy, xx] = count
                        queue.append((yy, xx))
            count += 1
    return label


def _rooms(cells: tuple[str, ...]) -> np.ndarray:
    """Room label per cell: components of free cells that are neither doorways nor goals."""
    return _components(cells, lambda ch: ch not in (WALL, DOORWAY, GOAL))


def _check_doorways(cells: tuple[str, ...], rooms: np.ndarray, where) -> None:
    height, width = len(cells), len(cells[0])
    groups = _components(cells, lambda ch: ch == DOORWAY)
    for g in range(int(groups.max()) + 1):
        members = list(zip(*np.nonzero(groups == g), strict=True))
        touched = {
            int(rooms[yy, xx])
            for y, x in members
            for yy, xx in _neighbours(int(y), int(x), height, width)
            if rooms[yy, xx] >= 0
        }
        if len(touched) < 2:
            r, c = (int(v) for v in members[0])
            raise MapError(
                f"{where(r, c)}: doorway joins {len(touched)} room(s); expected a 'D' (or a group "
                "of touching 'D's) between two different rooms"
            )


def _start_cells(cells: tuple[str, ...], rooms: np.ndarray, mode: str) -> list[tuple[int, int]]:
    height, width = len(cells), len(cells[0])
    everywhere = [(r, c) for r in range(height) for c in range(width)]
    if mode == "marked":
        return [(r, c) for r, c in everywhere if cells[r][c] == START]
    if mode == "landmarks":
        return [(r, c) for r, c in everywhere if cells[r][c] == LANDMARK]
    if mode == "free":
        return [(r, c) for r, c in everywhere if cells[r][c] not in (WALL, GOAL)]
    n_rooms = int(rooms.max()) + 1
    if n_rooms == 0:
        return []
    west_col = [min(c for r, c in everywhere if rooms[r, c] == k) for k in range(n_rooms)]
    chosen = {k for k in range(n_rooms) if west_col[k] == min(west_col)}
    return [(r, c) for r, c in everywhere if rooms[r, c] in chosen]


def _check_reachable(cells: tuple[str, ...], start_cells, where) -> None:
    height, width = len(cells), len(cells[0])
    seen = np.zeros((height, width), dtype=bool)
    queue = deque(start_cells)
    for r, c in start_cells:
        seen[r, c] = True
    while queue:
        r, c = queue.popleft()
        if cells[r][c] == GOAL:
            continue  # goals are absorbing: nothing lies beyond them
        for rr, cc in _neighbours(r, c, height, width):
            if not seen[rr, cc] and cells[rr][cc] != WALL:
                seen[rr, cc] = True
                queue.append((rr, cc))
    for r in range(height):
        for c in range(width):
            if cells[r][c] == GOAL and not seen[r, c]:
                raise MapError(f"{where(r, c)}: goal cannot be reached from any start cell")
    for r in range(height):
        for c in range(width):
            if cells[r][c] != WALL and not seen[r, c]:
                raise MapError(
                    f"{where(r, c)}: free cell cannot be reached from any start cell; expected "
                    "every free cell to be reachable (wall it in with '#' or connect it)"
                )


# --------------------------------------------------------------------------- observations
def wall_distances(is_wall, r: int, c: int) -> tuple[int, int, int, int]:
    """Steps (N, E, S, W) from (r, c) to the nearest wall cell; an adjacent wall is 1.

    Args:
        is_wall: ``is_wall(r, c) -> bool``; the grid must be enclosed so every ray ends.
    """
    out = []
    for dr, dc in MOVES:
        k = 1
        while not is_wall(r + k * dr, c + k * dc):
            k += 1
        out.append(k)
    return out[0], out[1], out[2], out[3]


def distance_categories(k: tuple[int, int, int, int]) -> tuple[str, str, str, str]:
    """Per-direction categories (docs/semantics.md#grid-semantics): ``1``, ``2``, else
    ``c``/``f``/``e`` vs the opposite."""
    cats = []
    for d in range(4):
        kd, ko = k[d], k[(d + 2) % 4]
        if kd == 1:
            cats.append("1")
        elif kd == 2:
            cats.append("2")
        elif kd < ko:
            cats.append("c")
        elif kd > ko:
            cats.append("f")
        else:
            cats.append("e")
    return cats[0], cats[1], cats[2], cats[3]


def category_name(cats: tuple[str, str, str, str]) -> str:
    """``("1", "2", "c", "f")`` → ``"N1 E2 Sc Wf"``."""
    return " ".join(f"{d}{x}" for d, x in zip(DIRECTION_LETTERS, cats, strict=True))


def goal_observation_name(r: int, c: int) -> str:
    return f"goal@({r},{c})"


# --------------------------------------------------------------------------- builder
def build_grid_pomdp(grid: GridMap, card: str = "") -> FinitePOMDP:
    """Build the POMDP of a grid map with the wall-distance semantics of
    docs/semantics.md#grid-semantics.

    Args:
        grid: a parsed map (see :func:`parse_map`).
        card: the model card (markdown) stored on the model.
    """
    states = grid.free_cells()
    index = {cell: i for i, cell in enumerate(states)}
    n_states, n_actions = len(states), len(MOVES)
    goal = np.array([grid.cells[r][c] == GOAL for r, c in states])

    obs_names: list[str] = []
    obs_index: dict[str, int] = {}
    emits = np.empty(n_states, dtype=np.int64)
    for s, (r, c) in enumerate(states):
        if goal[s]:
            label = goal_observation_name(r, c)
        else:
            label = category_name(distance_categories(wall_distances(grid.is_wall, r, c)))
        if label not in obs_index:
            obs_index[label] = len(obs_names)
            obs_names.append(label)
        emits[s] = obs_index[label]

    transitions = np.zeros((n_actions, n_states, n_states))
    rewards = np.zeros((n_actions, n_states, n_states))
    for s, (r, c) in enumerate(states):
        for a, (dr, dc) in enumerate(MOVES):
            if goal[s]:
                transitions[a, s, s] = 1.0  # absorbing; the agent never acts here
                continue
            target = (r + dr, c + dc)
            s2 = s if grid.is_wall(*target) else index[target]
            transitions[a, s, s2] = 1.0
            rewards[a, s, s2] = grid.goal_reward if goal[s2] else grid.step_reward
    observations = np.zeros((n_actions, n_states, len(obs_names)))
    observations[:, np.arange(n_states), emits] = 1.0

    start = np.zeros(n_states)
    for cell in grid.start_cells:
        start[index[cell]] = 1.0
    start /= start.sum()

    marked = grid.cells_marked(LANDMARK)
    designer = tuple(sorted({int(emits[index[cell]]) for cell in marked})) if marked else None
    return FinitePOMDP(
        transitions=transitions,
        observations=observations,
        rewards=rewards,
        start=start,
        terminal=goal,
        goal=goal,
        discount=grid.discount,
        state_names=tuple(f"({r},{c})" for r, c in states),
        action_names=ACTION_NAMES,
        observation_names=tuple(obs_names),
        name=grid.name,
        layout=GridLayout(cells=grid.cells, positions=np.array(states, dtype=np.int64)),
        designer_landmarks=designer,
        card=card,
    )


def load_map(path: str | Path, card: str = "") -> FinitePOMDP:
    """Read a map file and build its POMDP (the format is in this module's docstring).

    Raises:
        MapError: the file is missing or malformed (message names file, line and column).
    """
    return build_grid_pomdp(read_map(path), card=card)
