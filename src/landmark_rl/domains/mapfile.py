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

Grid. Every row has the same length (spaces count: a space is a free cell). Empty lines right
after ``map:`` and trailing blank lines are ignored, and so is a byte-order mark at the start of
the file. Characters:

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
import unicodedata
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from landmark_rl.errors import LINE_BREAKING_CATEGORIES, LandmarkRLError
from landmark_rl.files import read_input_text
from landmark_rl.model import FinitePOMDP, GridLayout, ModelNames, Presentation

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

#: Size caps (docs/map-format.md, "Size caps"), checked before the model's arrays are allocated:
#: the grid's cells (rows × columns, 2048 × 2048) and its free cells (the states). The model is
#: sparse (4·S transitions, S observations), so a map at the caps builds in well under 4 GiB.
MAX_MAP_CELLS = 2**22
MAX_MAP_STATES = 2**21
#: Largest map file read, in bytes (a 2048 × 2048 grid with its newlines and a header).
MAX_MAP_BYTES = 2**23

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
        text = read_input_text(path, MAX_MAP_BYTES, "a map file", "MAX_MAP_BYTES")
    except LandmarkRLError as error:
        raise MapError(str(error)) from None
    except OSError as error:
        raise MapError(f"{path}: cannot read map file ({error.strerror or error})") from None
    except UnicodeDecodeError:
        raise MapError(f"{path}: not a UTF-8 text file") from None
    return parse_map(text, source=str(path), default_name=path.stem)


def _check_printable(value: str, line: int, column: int, source: str) -> None:
    """A name is shown in tables, titles and terminals: a control character (an ESC starting a
    terminal sequence, a stray tab) would reach them as such, so it is refused where written."""
    for offset, char in enumerate(value):
        if unicodedata.category(char) in LINE_BREAKING_CATEGORIES:
            raise MapError(
                f"{source}:{line}:{column + offset}: 'name:' holds the control character "
                f"U+{ord(char):04X}; expected printable text"
            )


def parse_map(text: str, source: str = "<string>", default_name: str = "grid") -> GridMap:
    """Parse and validate the text of a map (see the module docstring).

    Args:
        text: the file's contents.
        source: the name used in error messages.
        default_name: the name when the header has no ``name:``.

    Raises:
        MapError: with file, line and column of the first problem.
    """
    if not isinstance(text, str):
        raise MapError(
            f"{source}: expected the text of a map as a str, got {type(text).__name__} "
            "(a file: load_map(path))"
        )
    # Lines end at "\n" (or "\r\n") only: str.splitlines would also split at a form feed,
    # U+2028 and others, which would shift every line number and could start a grid row.
    # Editors on Windows may open the file with a byte-order mark: not a grid or header character.
    text = text.removeprefix("\ufeff")
    if text.count("\r") > 1 and "\n" not in text:
        raise MapError(
            f"{source}:1:1: the lines end in '\\r' only (classic Mac OS); expected '\\n' or "
            "'\\r\\n' line ends"
        )
    lines = [line.removesuffix("\r") for line in text.split("\n")]
    if lines and lines[-1] == "":  # the final newline ends the last line, it starts none
        lines.pop()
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
            while first_grid_line < len(lines) and lines[first_grid_line] == "":
                first_grid_line += 1  # empty lines between 'map:' and the grid are no rows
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
    if len(grid_lines) * width > MAX_MAP_CELLS:
        raise MapError(
            f"{where(0, 0)}: the grid has {len(grid_lines)}x{width} cells, more than the cap "
            f"MAX_MAP_CELLS={MAX_MAP_CELLS}"
        )
    for r, row in enumerate(grid_lines):
        if len(row) != width:
            col = min(len(row), width)
            if row.strip() == "" or row.lstrip().startswith(";"):
                what = "an empty line" if row.strip() == "" else "a ';' comment"
                raise MapError(
                    f"{where(r, 0)}: {what} inside the grid; expected a row of {width} "
                    "characters like the first (comments and blank lines belong in the header)"
                )
            last_cut = r == len(grid_lines) - 1 and len(row) < width and not text.endswith("\n")
            raise MapError(
                f"{where(r, col)}: row has {len(row)} characters, expected {width} like the first "
                "row (every row must have the same length; spaces count)"
                + ("; the file ends without a newline: cut short?" if last_cut else "")
            )
        if not GRID_CHARACTERS.issuperset(row):
            c, ch = next((c, ch) for c, ch in enumerate(row) if ch not in GRID_CHARACTERS)
            raise MapError(
                f"{where(r, c)}: unknown character {ch!r}; expected one of "
                "'#' wall, '.' or ' ' free, 'D' doorway, 'G' goal, 'S' start, 'L' landmark"
            )
    cells = tuple(row.replace(" ", FREE) for row in grid_lines)
    height = len(cells)
    grid = _char_array(cells)
    border = np.zeros((height, width), dtype=bool)
    border[[0, -1], :] = True
    border[:, [0, -1]] = True
    open_border = border & (grid != ord(WALL))
    if open_border.any():
        r, c = (int(v) for v in np.unravel_index(int(np.argmax(open_border)), grid.shape))
        trailing = grid_lines[r][c:].strip() == "" and c > 0  # an editor's trailing spaces
        raise MapError(
            f"{where(r, c)}: free cell on the map's border; expected '#' (the map must be "
            "enclosed by walls" + ("; a trailing space is a free cell)" if trailing else ")")
        )

    n_free = int(np.count_nonzero(grid != ord(WALL)))
    if n_free > MAX_MAP_STATES:
        raise MapError(
            f"{where(0, 0)}: the grid has {n_free} free cells (states), more than the cap "
            f"MAX_MAP_STATES={MAX_MAP_STATES}"
        )

    name = header["name"][0] if "name" in header else default_name
    if not name:
        value, ln, col = header["name"]
        raise MapError(f"{source}:{ln}:{col}: 'name:' needs a value")
    if "name" in header:
        _check_printable(*header["name"], source)
    goal_reward, step_reward = _parse_rewards(header.get("rewards"), source)
    discount = _parse_discount(header.get("discount"), source)

    if not (grid == ord(GOAL)).any():
        raise MapError(f"{where(0, 0)}: the grid has no goal cell; expected at least one 'G'")

    rooms = _rooms(grid)
    _check_doorways(grid, rooms, where)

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
    start_cells = _start_cells(grid, rooms, mode)
    if not start_cells:
        wanted = {
            "west": "a room (free cells that are not doorways or goals)",
            "marked": "an 'S' cell",
            "landmarks": "an 'L' cell",
            "free": "a free cell that is not a goal",
        }[mode]
        raise MapError(f"{mode_where}: no start cell for 'start: {mode}'; expected {wanted}")

    _check_reachable(grid, start_cells, where)
    _warn_regions_without_goal(grid, start_cells, where)
    return GridMap(name, cells, tuple(start_cells), goal_reward, step_reward, discount, source)


#: A reward: a plain decimal number (no ``_`` separators, no ``nan`` or ``inf``).
_NUMBER_RE = re.compile(r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")


def _parse_rewards(entry: tuple[str, int, int] | None, source: str) -> tuple[float, float]:
    values = {"goal": 1.0, "step": -0.01}
    if entry is None:
        return values["goal"], values["step"]
    text, ln, col = entry
    tokens = text.replace(",", " ").split()
    if not tokens:
        # Like 'name:', an empty value is a slip, not a request for the defaults.
        raise MapError(
            f"{source}:{ln}:{col}: 'rewards:' needs a value; expected 'goal=<number> "
            "step=<number>' (or leave the line out for goal=1.0 step=-0.01)"
        )
    given: set[str] = set()
    for token in tokens:
        key, sep, number = token.partition("=")
        if key in given:
            raise MapError(
                f"{source}:{ln}:{col}: rewards entry {key!r} is given twice; expected each of "
                "goal= and step= at most once"
            )
        given.add(key)
        try:
            if not sep or key not in values or not _NUMBER_RE.fullmatch(number):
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


def _char_array(cells: tuple[str, ...]) -> np.ndarray:
    """The grid as an (H, W) uint8 array of its (ASCII) characters."""
    data = "".join(cells).encode("ascii")
    return np.frombuffer(data, dtype=np.uint8).reshape(len(cells), len(cells[0]))


def _components(member: np.ndarray) -> np.ndarray:
    """Label the 4-connected components of ``member`` (H, W bool); -1 elsewhere.

    Components are numbered in row-major order of their first cell, as a scan of the grid finds
    them (so the first failing doorway or room an error names does not depend on the labeller).
    """
    from scipy.ndimage import label

    raw, count = label(member)  # the default structure is the 4-neighbourhood cross
    flat = raw.reshape(-1)
    firsts = np.full(count + 1, flat.size, dtype=np.int64)
    np.minimum.at(firsts, flat, np.arange(flat.size))
    order = np.argsort(firsts[1:], kind="stable")
    renumber = np.empty(count + 1, dtype=np.int64)
    renumber[0] = -1
    renumber[1 + order] = np.arange(count)
    return renumber[raw]


def _rooms(grid: np.ndarray) -> np.ndarray:
    """Room label per cell: components of free cells that are neither doorways nor goals."""
    return _components(~np.isin(grid, [ord(WALL), ord(DOORWAY), ord(GOAL)]))


def _shifted(array: np.ndarray, dr: int, dc: int, fill: int) -> np.ndarray:
    """``out[r, c] = array[r + dr, c + dc]`` (``fill`` outside the grid)."""
    out = np.full_like(array, fill)
    height, width = array.shape
    out[max(-dr, 0) : height - max(dr, 0), max(-dc, 0) : width - max(dc, 0)] = array[
        max(dr, 0) : height - max(-dr, 0), max(dc, 0) : width - max(-dc, 0)
    ]
    return out


def _check_doorways(grid: np.ndarray, rooms: np.ndarray, where) -> None:
    groups = _components(grid == ord(DOORWAY))
    n_groups = int(groups.max()) + 1
    if n_groups == 0:
        return
    pairs = []
    for dr, dc in MOVES:
        room_next = _shifted(rooms, dr, dc, -1)
        touch = (groups >= 0) & (room_next >= 0)
        pairs.append(groups[touch] * (int(rooms.max()) + 1) + room_next[touch])
    touched = np.bincount(
        np.unique(np.concatenate(pairs)) // (int(rooms.max()) + 1), minlength=n_groups
    )
    bad = np.flatnonzero(touched < 2)
    if len(bad):
        g = int(bad[0])
        r, c = (int(v) for v in np.unravel_index(int(np.argmax(groups == g)), grid.shape))
        raise MapError(
            f"{where(r, c)}: doorway joins {int(touched[g])} room(s); expected a 'D' (or a group "
            "of touching 'D's) between two different rooms"
        )


def _start_cells(grid: np.ndarray, rooms: np.ndarray, mode: str) -> list[tuple[int, int]]:
    if mode == "marked":
        chosen = grid == ord(START)
    elif mode == "landmarks":
        chosen = grid == ord(LANDMARK)
    elif mode == "free":
        chosen = ~np.isin(grid, [ord(WALL), ord(GOAL)])
    else:
        n_rooms = int(rooms.max()) + 1
        if n_rooms == 0:
            return []
        columns = np.broadcast_to(np.arange(grid.shape[1]), grid.shape)
        west_col = np.full(n_rooms, grid.shape[1], dtype=np.int64)
        inside = rooms >= 0
        np.minimum.at(west_col, rooms[inside], columns[inside])
        chosen = inside & (west_col[np.maximum(rooms, 0)] == west_col.min())
    rows, cols = np.nonzero(chosen)
    return list(zip(rows.tolist(), cols.tolist(), strict=True))


def _check_reachable(grid: np.ndarray, start_cells, where) -> None:
    # Goals are absorbing: nothing lies beyond them, so walk the non-goal free cells from the
    # starts (their components) and reach a goal from a reached neighbour.
    walkable = ~np.isin(grid, [ord(WALL), ord(GOAL)])
    components = _components(walkable)
    reached_label = np.zeros(int(components.max()) + 2, dtype=bool)
    for r, c in start_cells:
        reached_label[components[r, c] + 1] = True
    seen = reached_label[components + 1] & walkable
    for r, c in start_cells:
        seen[r, c] = True
    goal = grid == ord(GOAL)
    near = np.zeros_like(seen)
    for dr, dc in MOVES:
        near |= _shifted(seen.view(np.uint8), dr, dc, 0).astype(bool)
    seen |= goal & near
    unreached_goal = goal & ~seen
    if unreached_goal.any():
        r, c = (int(v) for v in np.unravel_index(int(np.argmax(unreached_goal)), grid.shape))
        raise MapError(f"{where(r, c)}: goal cannot be reached from any start cell")
    unreached = (grid != ord(WALL)) & ~seen
    if unreached.any():
        r, c = (int(v) for v in np.unravel_index(int(np.argmax(unreached)), grid.shape))
        raise MapError(
            f"{where(r, c)}: free cell cannot be reached from any start cell; expected "
            "every free cell to be reachable (wall it in with '#' or connect it)"
        )


def _warn_regions_without_goal(grid: np.ndarray, start_cells, where) -> None:
    """Warn (once per map) about a region holding start cells from which no goal is reachable:
    an episode started there can never succeed (``start: free`` starts in every region)."""
    walkable = ~np.isin(grid, [ord(WALL), ord(GOAL)])
    components = _components(walkable)
    goal = grid == ord(GOAL)
    touches = np.zeros(int(components.max()) + 2, dtype=bool)
    for dr, dc in MOVES:
        near_goal = _shifted(goal.view(np.uint8), dr, dc, 0).astype(bool)
        touches[components[near_goal & walkable] + 1] = True
    for r, c in start_cells:  # row-major: the first such cell is named
        if walkable[r, c] and not touches[components[r, c] + 1]:
            warnings.warn(
                f"{where(r, c)}: no goal can be reached from the region of this start cell; "
                "episodes starting there never succeed (connect it, wall it in, or choose "
                "another 'start:')",
                UserWarning,
                stacklevel=4,
            )
            return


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
def wall_distance_grid(wall: np.ndarray) -> np.ndarray:
    """(4, H, W) int64: for every cell, the steps (N, E, S, W) to the nearest wall cell.

    The array form of :func:`wall_distances` (equal on every non-wall cell of an enclosed grid):
    a cell next to a wall in direction d is 1, otherwise one more than its neighbour in d.

    Args:
        wall: (H, W) bool, the wall cells; the border must be wall.
    """
    height, width = wall.shape
    k = np.ones((4, height, width), dtype=np.int64)
    for r in range(1, height):  # N: from the row above
        k[0, r] = np.where(wall[r - 1], 1, k[0, r - 1] + 1)
    for r in range(height - 2, -1, -1):  # S: from the row below
        k[2, r] = np.where(wall[r + 1], 1, k[2, r + 1] + 1)
    for c in range(1, width):  # W: from the column to the left
        k[3, :, c] = np.where(wall[:, c - 1], 1, k[3, :, c - 1] + 1)
    for c in range(width - 2, -1, -1):  # E: from the column to the right
        k[1, :, c] = np.where(wall[:, c + 1], 1, k[1, :, c + 1] + 1)
    return k


#: Category letters of :func:`distance_categories`, by code 0..4.
_CATEGORY_LETTERS = ("1", "2", "c", "f", "e")


def _category_codes(k: np.ndarray) -> np.ndarray:
    """(n,) int code of the four categories of rows of ``k`` (n, 4): base-5 digits N, E, S, W."""
    code = np.zeros(len(k), dtype=np.int64)
    for d in range(4):
        kd, ko = k[:, d], k[:, (d + 2) % 4]
        digit = np.select([kd == 1, kd == 2, kd < ko, kd > ko], [0, 1, 2, 3], default=4).astype(
            np.int64
        )
        code = code * 5 + digit
    return code


def _category_label(code: int) -> str:
    digits = []
    for _ in range(4):
        digits.append(_CATEGORY_LETTERS[code % 5])
        code //= 5
    cats = tuple(reversed(digits))
    return category_name((cats[0], cats[1], cats[2], cats[3]))


def build_grid_pomdp(grid: GridMap, card: str = "") -> FinitePOMDP:
    """Build the POMDP of a grid map with the wall-distance semantics of
    docs/semantics.md#grid-semantics.

    The model is built from coordinate triples (:meth:`FinitePOMDP.from_triples`) with array
    operations over the whole grid: no dense (A, S, S) array and no per-cell Python loop beyond
    the state names, so a 1001 × 1001 map of ~820 000 states builds in seconds.

    Args:
        grid: a parsed map (see :func:`parse_map`).
        card: the model card (markdown) stored on the model.
    """
    chars = _char_array(grid.cells)
    height, width = chars.shape
    wall = chars == ord(WALL)
    rows, cols = np.nonzero(~wall)  # the states, row-major
    n_states, n_actions = len(rows), len(MOVES)
    index = np.full((height, width), -1, dtype=np.int64)
    index[rows, cols] = np.arange(n_states)
    goal = chars[rows, cols] == ord(GOAL)

    # Observation of every state: its category code, or its own goal observation; observations
    # are numbered in order of first appearance, row by row.
    k = wall_distance_grid(wall)[:, rows, cols].T  # (S, 4)
    code = _category_codes(k)
    code[goal] = 5**4 + np.arange(int(goal.sum()))
    unique, first, emits = np.unique(code, return_index=True, return_inverse=True)
    appearance = np.argsort(first, kind="stable")
    rank = np.empty(len(unique), dtype=np.int64)
    rank[appearance] = np.arange(len(unique))
    emits = rank[emits.reshape(-1)]
    obs_names = []
    for u in appearance:
        s = int(first[u])
        c = int(unique[u])
        if c >= 5**4:
            obs_names.append(goal_observation_name(int(rows[s]), int(cols[s])))
        else:
            obs_names.append(_category_label(c))

    states = np.arange(n_states)
    t_a, t_s, t_s2, r_val = [], [], [], []
    for a, (dr, dc) in enumerate(MOVES):
        target = index[rows + dr, cols + dc]  # the border is wall, so no index leaves the grid
        s2 = np.where((target < 0) | goal, states, target)  # a wall stays; goals absorb
        t_a.append(np.full(n_states, a))
        t_s.append(states)
        t_s2.append(s2)
        r_val.append(np.where(goal, 0.0, np.where(goal[s2], grid.goal_reward, grid.step_reward)))
    t_a_all, t_s_all, t_s2_all = np.concatenate(t_a), np.concatenate(t_s), np.concatenate(t_s2)
    ones = np.ones(n_states * n_actions)

    start = np.zeros(n_states)
    start_rows, start_cols = np.array(grid.start_cells, dtype=np.int64).reshape(-1, 2).T
    start[index[start_rows, start_cols]] = 1.0
    start /= start.sum()

    marked = chars[rows, cols] == ord(LANDMARK)
    designer = tuple(sorted({int(o) for o in emits[marked]})) if marked.any() else None
    return FinitePOMDP.from_triples(
        n_states,
        n_actions,
        len(obs_names),
        transitions=(t_a_all, t_s_all, t_s2_all, ones),
        observations=(t_a_all, t_s_all, np.tile(emits, n_actions), ones),
        rewards=(t_a_all, t_s_all, t_s2_all, np.concatenate(r_val)),
        start=start,
        terminal=goal,
        goal=goal,
        discount=grid.discount,
        names=ModelNames(
            states=[f"({r},{c})" for r, c in zip(rows.tolist(), cols.tolist(), strict=True)],
            actions=ACTION_NAMES,
            observations=tuple(obs_names),
        ),
        designer_landmarks=designer,
        presentation=Presentation(
            name=grid.name,
            layout=GridLayout(cells=grid.cells, positions=np.column_stack([rows, cols])),
            card=card,
        ),
    )


def load_map(path: str | Path, card: str = "") -> FinitePOMDP:
    """Read a map file and build its POMDP (the format is in this module's docstring).

    Raises:
        MapError: the file is missing or malformed (message names file, line and column).
    """
    return build_grid_pomdp(read_map(path), card=card)
