"""Pictures of a domain: its map (the paper's Figure 2) and its observation graph (Figure 3).

Everything here works on any :class:`~landmark_rl.model.FinitePOMDP`. Grid worlds (models with a
:class:`~landmark_rl.model.GridLayout`) are drawn as maps; other models get a tile per state.

Marks, shared by the text map, the RGB image and the figures:

* ``G`` a goal state,
* ``L`` a landmark state given to SarsaLandmark by the designer (``model.designer_landmarks``; when
  the model names no designer set, every ground-truth landmark),
* ``L*`` a ground-truth landmark state outside the designer set (in text: ``*``),
* doorways (map character ``D``) and start cells (``start > 0``) are shaded.

matplotlib is imported only by the plotting functions, and only its object-oriented API with the
Agg canvas, so importing this module is cheap and never changes the user's pyplot backend. The
text and RGB helpers need numpy alone (the Gymnasium renderer uses them).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from landmark_rl.errors import LandmarkRLError
from landmark_rl.files import save_figure_atomically
from landmark_rl.model import FinitePOMDP

#: Resolution of every PNG figure (the report's and ``show``'s), dots per inch.
FIGURE_DPI = 150

#: Largest model (in states) the matplotlib figures draw; past it they refuse with one line
#: (a map of 10⁵ cells is unreadable at any figure size, and drawing it takes minutes).
MAX_FIGURE_STATES = 2**16

#: Cell colours (RGB in [0, 1]) of the map image and of the figures.
COLOURS: dict[str, tuple[float, float, float]] = {
    "wall": (0.18, 0.18, 0.20),
    "blocked": (0.55, 0.55, 0.58),  # a non-wall map cell with no state in this phase
    "free": (1.0, 1.0, 1.0),
    "door": (0.93, 0.83, 0.62),
    "start": (0.86, 0.92, 0.99),
    "goal": (0.30, 0.69, 0.29),
    "L": (0.22, 0.49, 0.72),
    "L*": (1.0, 0.60, 0.0),
    "agent": (0.89, 0.10, 0.11),
    "outside": (1.0, 1.0, 1.0),
}

#: Titles of the phases of elevator_escape (GridLayout.phase: 0 dark, 1 lit, 2 button pressed).
ELEVATOR_PHASES = ("lights off", "lights on", "button pressed")


# --------------------------------------------------------------------------- marks
def state_marks(model: FinitePOMDP) -> np.ndarray:
    """The mark of every state: ``"G"``, ``"L"``, ``"L*"`` or ``""`` (object array of shape (S,)).

    Goal beats landmark; a state is a designer landmark (``L``) when it emits an observation of
    the designer set, an extra one (``L*``) when it is a ground-truth landmark state that does not.
    """
    marks = np.full(model.n_states, "", dtype=object)
    designer = np.zeros(model.n_states, dtype=bool)
    designer[model.designer_landmark_states] = True
    landmark = np.zeros(model.n_states, dtype=bool)
    landmark[model.landmark_states] = True
    marks[landmark & ~designer] = "L*"
    marks[designer] = "L"
    marks[model.goal] = "G"
    return marks


def landmark_counts(model: FinitePOMDP) -> dict[str, int]:
    """Landmark states as Table 1 counts them (goals included), split by their map mark.

    Keys ``"L"``, ``"L*"``, ``"G"`` (landmark states drawn with that mark) and ``"total"``
    (``len(model.landmark_states)``, the ``landmarks`` column of ``landmark-rl domains``).
    """
    marks = state_marks(model)
    landmark = np.zeros(model.n_states, dtype=bool)
    landmark[model.landmark_states] = True
    counts = {mark: int((landmark & (marks == mark)).sum()) for mark in ("L", "L*", "G")}
    counts["total"] = int(landmark.sum())
    return counts


def literal_text(text: str) -> str:
    """``text`` as matplotlib draws it literally: every ``$`` escaped, so a name from the user's
    file (a map's ``name: a$\\frac{$``) is not parsed as mathtext, which fails on it."""
    return text.replace("$", r"\$")


def landmark_count_note(model: FinitePOMDP) -> str:
    """One line for figures and text: the landmark states and how the map marks them.

    E.g. ``4 landmark states (Table 1, goals included) = 3 L + 1 G``; the count is the
    ``landmarks`` column of Table 1 (``landmark-rl domains``).
    """
    counts = landmark_counts(model)
    parts = [f"{counts[m]} {m}" for m in ("L", "L*", "G") if counts[m]]
    states = "state" if counts["total"] == 1 else "states"
    return f"{counts['total']} landmark {states} (Table 1, goals included)" + (
        " = " + " + ".join(parts) if parts else ""
    )


#: Stems of a domain's two figures, the same for ``landmark-rl show`` and the report.
FIGURE_KINDS = {"map": "map", "observation graph": "observation_graph"}


def figure_stem(domain: str, kind: str) -> str:
    """The file stem of a figure: ``domain_<domain>_map`` or ``domain_<domain>_observation_graph``.

    Args:
        domain: the domain name (or a map/.POMDP file's stem).
        kind: ``"map"`` or ``"observation graph"`` (keys of :data:`FIGURE_KINDS`).
    """
    return f"domain_{domain}_{FIGURE_KINDS[kind]}"


def observation_marks(model: FinitePOMDP) -> np.ndarray:
    """The mark of every observation: ``"G"`` (emitted by a goal), ``"L"``, ``"L*"`` or ``""``."""
    marks = np.full(model.n_observations, "", dtype=object)
    marks[model.landmark_mask & ~model.designer_landmark_mask] = "L*"
    marks[model.designer_landmark_mask] = "L"
    marks[model.goal_observations] = "G"
    return marks


def phases(model: FinitePOMDP) -> list[int]:
    """The phases of a grid model (``[0]`` when it has a single layer or no layout)."""
    layout = model.layout
    if layout is None or layout.phase is None:
        return [0]
    return sorted({int(p) for p in np.asarray(layout.phase)})


def phase_title(model: FinitePOMDP, phase: int) -> str:
    """A human title for a phase: the elevator_escape names, else ``phase <k>``."""
    if model.name == "elevator_escape" and 0 <= phase < len(ELEVATOR_PHASES):
        return ELEVATOR_PHASES[phase]
    return f"phase {phase}"


@dataclass(frozen=True)
class _Cell:
    """What one grid cell shows in one phase."""

    kind: str  # wall | blocked | free | door | outside
    mark: str  # G | L | L* | ""
    start: bool
    letter: str  # the map's letter for the cell (E, B, S, ...) when it is not a plain cell


def _grid_cells(model: FinitePOMDP, phase: int | None) -> list[list[_Cell]]:
    """The cells of the grid in ``phase`` (``None``: all states), marks merged per position."""
    layout = model.layout
    assert layout is not None
    height, width = layout.shape
    positions = np.asarray(layout.positions, dtype=np.int64)
    in_phase = np.ones(model.n_states, dtype=bool)
    if phase is not None and layout.phase is not None:
        in_phase = np.asarray(layout.phase) == phase
    marks = state_marks(model)
    rank = {"": 0, "L*": 1, "L": 2, "G": 3}
    best: dict[tuple[int, int], str] = {}
    starts: set[tuple[int, int]] = set()
    occupied: set[tuple[int, int]] = set()
    for s in np.flatnonzero(in_phase):
        pos = (int(positions[s, 0]), int(positions[s, 1]))
        occupied.add(pos)
        if rank[marks[s]] > rank[best.get(pos, "")]:
            best[pos] = marks[s]
        if model.start[s] > 0:
            starts.add(pos)
    grid: list[list[_Cell]] = []
    for r in range(height):
        row_text = layout.cells[r] if r < len(layout.cells) else ""
        row: list[_Cell] = []
        for c in range(width):
            char = row_text[c] if c < len(row_text) else " "
            pos = (r, c)
            letter = char if char.isalpha() and char not in "D" else ""
            if pos in occupied:
                kind = "door" if char == "D" else "free"
            elif char == "#":
                kind = "wall"
            elif char == " ":
                kind = "outside"
            else:
                # a map cell no state of this phase stands on (a closed elevator, say)
                kind = "blocked"
            row.append(_Cell(kind, best.get(pos, ""), pos in starts, letter))
        grid.append(row)
    return grid


# --------------------------------------------------------------------------- text
_TEXT_KIND = {"wall": "#", "blocked": "+", "free": ".", "door": "D", "outside": " "}
_TEXT_MARK = {"G": "G", "L": "L", "L*": "*"}


def text_map(
    model: FinitePOMDP, *, phase: int | None = None, agent_state: int | None = None
) -> str:
    """The map as text: ``#`` wall, ``.`` free, ``D`` doorway, ``G``/``L``/``*`` (L*) marks.

    Args:
        model: a grid model (with ``layout``); for other models use :func:`text_summary`.
        phase: the layer of a multi-phase grid to show; ``None`` merges all phases (a cell shows the
            strongest mark of any of its states).
        agent_state: a state to show as ``@``.

    Map letters other than ``D`` (elevators, button, switch) are kept where no mark covers them.
    """
    if model.layout is None:
        raise LandmarkRLError(f"model {model.name!r} has no grid layout to draw as a map")
    grid = _grid_cells(model, phase)
    agent = None
    if agent_state is not None:
        r, c = np.asarray(model.layout.positions)[agent_state]
        agent = (int(r), int(c))
    lines = []
    for r, row in enumerate(grid):
        chars = []
        for c, cell in enumerate(row):
            if (r, c) == agent:
                chars.append("@")
            elif cell.mark:
                chars.append(_TEXT_MARK[cell.mark])
            elif cell.letter:
                chars.append(cell.letter)
            else:
                chars.append(_TEXT_KIND[cell.kind])
        lines.append("".join(chars).rstrip())
    return "\n".join(lines)


def text_summary(
    model: FinitePOMDP, *, state: int | None = None, observation: int | None = None
) -> str:
    """One line naming a state and an observation (the text render of a non-grid model)."""
    parts = [model.name]
    if state is not None:
        parts.append(f"state {model.state_names[state]}")
    if observation is not None:
        mark = observation_marks(model)[observation]
        parts.append(
            f"observation {model.observation_names[observation]}" + (f" [{mark}]" if mark else "")
        )
    return "  ".join(parts)


def describe(model: FinitePOMDP, *, max_names: int = 12) -> str:
    """A text picture of a domain: the map of every phase (grid models) and the marked lists.

    Args:
        model: the domain.
        max_names: how many observation names each list shows before ``… (N more)``.
    """
    blocks: list[str] = []
    if model.layout is not None:
        layers = phases(model)
        for phase in layers:
            title = f"-- {phase_title(model, phase)} --\n" if len(layers) > 1 else ""
            blocks.append(title + text_map(model, phase=phase if len(layers) > 1 else None))
        blocks.append(
            "legend: # wall  . free  D doorway  G goal  L landmark  * extra landmark (L*)"
        )
    blocks.append(landmark_count_note(model))
    obs_marks = observation_marks(model)
    for label, mark in (
        ("goal observations", "G"),
        ("landmark observations", "L"),
        ("extra landmark observations (L*)", "L*"),
    ):
        names = [model.observation_names[o] for o in np.flatnonzero(obs_marks == mark)]
        if names:
            shown = ", ".join(names[:max_names])
            if len(names) > max_names:
                shown += f", … ({len(names) - max_names} more)"
            blocks.append(f"{label} ({len(names)}): {shown}")
    return "\n\n".join(blocks)


# --------------------------------------------------------------------------- rgb
def _cell_colour(cell: _Cell) -> tuple[float, float, float]:
    if cell.mark == "G":
        return COLOURS["goal"]
    if cell.mark:
        return COLOURS[cell.mark]
    if cell.kind in ("free",) and cell.start:
        return COLOURS["start"]
    return COLOURS[cell.kind]


def _tile_shape(count: int) -> tuple[int, int]:
    cols = int(np.ceil(np.sqrt(count)))
    return int(np.ceil(count / cols)), cols


def rgb_map(
    model: FinitePOMDP,
    *,
    phase: int | None = None,
    agent_state: int | None = None,
    cell_pixels: int = 16,
) -> np.ndarray:
    """The map as a uint8 image of shape (H * cell_pixels, W * cell_pixels, 3).

    Grid models draw their cells (colours in :data:`COLOURS`); the agent is a red square inset in
    its cell. Other models draw one tile per state in a near-square block, coloured by the state's
    mark (terminal non-goal states in the wall colour), with the agent's tile red.
    """
    if cell_pixels < 1:
        raise LandmarkRLError(f"cell_pixels must be at least 1, got {cell_pixels}")
    if model.layout is not None:
        grid = _grid_cells(model, phase)
        colours = np.array([[_cell_colour(cell) for cell in row] for row in grid], dtype=np.float64)
        agent = None
        if agent_state is not None:
            r, c = np.asarray(model.layout.positions)[agent_state]
            agent = (int(r), int(c))
    else:
        rows, cols = _tile_shape(model.n_states)
        colours = np.tile(np.array(COLOURS["outside"]), (rows, cols, 1))
        marks = state_marks(model)
        for s in range(model.n_states):
            r, c = divmod(s, cols)
            if marks[s] == "G":
                colours[r, c] = COLOURS["goal"]
            elif marks[s]:
                colours[r, c] = COLOURS[marks[s]]
            elif model.terminal[s]:
                colours[r, c] = COLOURS["wall"]
            else:
                colours[r, c] = COLOURS["start"] if model.start[s] > 0 else COLOURS["blocked"]
        agent = None if agent_state is None else divmod(int(agent_state), cols)
    image = np.repeat(np.repeat(colours, cell_pixels, axis=0), cell_pixels, axis=1)
    if agent is not None:
        inset = cell_pixels // 5
        r0, c0 = agent[0] * cell_pixels, agent[1] * cell_pixels
        image[r0 + inset : r0 + cell_pixels - inset, c0 + inset : c0 + cell_pixels - inset] = (
            COLOURS["agent"]
        )
    return np.round(image * 255).astype(np.uint8)


# --------------------------------------------------------------------------- figures
def check_figure_size(model: FinitePOMDP) -> None:
    """Refuse, with one line, a model past :data:`MAX_FIGURE_STATES`: callers that do other work
    before drawing (``show`` prints the map, runs ``--identify``) call it first."""
    if model.n_states > MAX_FIGURE_STATES:
        raise LandmarkRLError(
            f"{model.name}: {model.n_states} states, more than the figures draw "
            f"(MAX_FIGURE_STATES={MAX_FIGURE_STATES})"
        )


def _new_figure(width: float, height: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(width, height), dpi=FIGURE_DPI, layout="constrained")
    FigureCanvasAgg(figure)
    return figure


def _save(figure, path: str | Path) -> Path:
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".png", ".svg", ".pdf"):
        raise LandmarkRLError(f"figure path {str(path)!r}: expected a .png, .svg or .pdf file name")
    path.parent.mkdir(parents=True, exist_ok=True)
    save_figure_atomically(figure, path, dpi=FIGURE_DPI, bbox_inches="tight")
    return path


def _legend_handles(kinds: list[str]):
    from matplotlib.patches import Patch

    labels = {
        "wall": "wall",
        "door": "doorway",
        "start": "start",
        "goal": "goal (G)",
        "L": "landmark (L)",
        "L*": "extra landmark (L*)",
        "blocked": "closed / unreachable",
    }
    return [Patch(facecolor=COLOURS[k], edgecolor="0.4", label=labels[k]) for k in kinds]


def _tile_figure(model: FinitePOMDP, title: str):
    """One tile per state (row-major), coloured by mark, labelled with state names when few."""
    image = rgb_map(model, cell_pixels=1)
    rows, cols = image.shape[:2]
    figure = _new_figure(max(4.0, min(9.0, 0.45 * cols + 1)), max(3.0, min(9.0, 0.45 * rows + 1.5)))
    ax = figure.add_subplot()
    ax.imshow(image, interpolation="nearest")
    ax.set_xticks(np.arange(-0.5, cols, 1.0), minor=True)
    ax.set_yticks(np.arange(-0.5, rows, 1.0), minor=True)
    ax.grid(which="minor", color="white", linewidth=1.5)
    ax.tick_params(which="both", length=0, labelbottom=False, labelleft=False)
    for spine in ax.spines.values():
        spine.set_visible(False)
    marks = state_marks(model)
    if model.n_states <= 100:
        for s in range(model.n_states):
            r, c = divmod(s, cols)
            label = model.state_names[s] + (f"\n{marks[s]}" if marks[s] else "")
            ax.text(c, r, label, ha="center", va="center", fontsize=6,
                    color="white" if marks[s] in ("G", "L") else "black")  # fmt: skip
    kinds = [k for k in ("goal", "L", "L*") if (marks == ("G" if k == "goal" else k)).any()]
    kinds += [
        k for k, present in (("start", (model.start > 0).any()), ("blocked", True)) if present
    ]
    handles = _legend_handles(kinds)
    handles[-1].set_label("other state")
    if (model.terminal & ~model.goal).any():
        handles += _legend_handles(["wall"])
        handles[-1].set_label("terminal, not a goal")
    figure.legend(handles=handles, loc="outside lower center", ncol=3, fontsize=8, frameon=False)
    figure.suptitle(
        f"{literal_text(title)}\n{landmark_count_note(model)} (one tile per state)", fontsize=9
    )
    return figure


def _draw_grid(ax, model: FinitePOMDP, phase: int | None) -> set[str]:
    """Draw one layer of the map on ``ax``; return the colour kinds it used (for the legend)."""
    grid = _grid_cells(model, phase)
    colours = np.array([[_cell_colour(cell) for cell in row] for row in grid], dtype=np.float64)
    ax.imshow(colours, interpolation="nearest")
    used: set[str] = set()
    height, width = colours.shape[:2]
    font = max(4.0, min(9.0, 260.0 / max(height, width)))
    for r, row in enumerate(grid):
        for c, cell in enumerate(row):
            if cell.mark:
                used.add("goal" if cell.mark == "G" else cell.mark)
            elif cell.kind == "free" and cell.start:
                used.add("start")
            else:
                used.add(cell.kind)
            text = cell.mark or cell.letter
            if cell.mark == "G" and cell.letter and cell.letter != "G":
                text = f"{cell.letter}\nG"
            if text:
                on_dark = cell.mark in ("G", "L") or cell.kind in ("wall", "blocked")
                size = font * (0.8 if "\n" in text else 1.0)
                colour = "white" if on_dark else "black"
                ax.text(c, r, text, ha="center", va="center", fontsize=size, color=colour,
                        fontweight="bold")  # fmt: skip
    ax.set_xticks(np.arange(-0.5, width, 1.0), minor=True)
    ax.set_yticks(np.arange(-0.5, height, 1.0), minor=True)
    ax.grid(which="minor", color="0.85", linewidth=0.3)
    ax.tick_params(which="both", length=0, labelbottom=False, labelleft=False)
    return used & {"wall", "door", "start", "goal", "L", "L*", "blocked"}


def plot_domain(model: FinitePOMDP, path: str | Path, *, title: str | None = None) -> Path:
    """Draw the domain's map in the style of the paper's Figure 2 and save it.

    Walls, doorways, start cells, goals (``G``), designer landmarks (``L``) and the extra landmarks
    that the observation semantics create (``L*``) are shown. A multi-phase grid (elevator_escape)
    gets one panel per phase side by side, with the map's letters (switch, button, elevators) kept.
    A model without a grid layout is drawn as one tile per state.

    Args:
        model: the domain.
        path: the output file; its suffix (``.png``, ``.svg`` or ``.pdf``) picks the format.
        title: the figure title (default: the model's name and sizes).

    Returns:
        The path written.
    """
    return _save(domain_figure(model, title=title), path)


def domain_figure(model: FinitePOMDP, *, title: str | None = None):
    """The map figure of :func:`plot_domain` as a ``matplotlib.figure.Figure`` (not saved)."""
    check_figure_size(model)
    title = title or f"{model.name}: {model.n_states} states, {model.n_observations} observations"
    if model.layout is None:
        return _tile_figure(model, title)
    layers = phases(model)
    height, width = model.layout.shape
    scale = min(0.32, 9.0 / max(width * len(layers), height))
    figure = _new_figure(
        max(5.0, width * len(layers) * scale + 0.5), max(3.0, height * scale + 1.0)
    )
    axes = figure.subplots(1, len(layers), squeeze=False)[0]
    used: set[str] = set()
    for ax, phase in zip(axes, layers, strict=True):
        used |= _draw_grid(ax, model, phase if len(layers) > 1 else None)
        if len(layers) > 1:
            ax.set_title(phase_title(model, phase), fontsize=9)
    order = ["wall", "door", "start", "goal", "L", "L*", "blocked"]
    handles = _legend_handles([k for k in order if k in used])
    marks = state_marks(model)
    for handle, kind in zip(handles, [k for k in order if k in used], strict=True):
        mark = {"goal": "G", "L": "L", "L*": "L*"}.get(kind)
        if mark is not None:  # state counts, as Table 1 counts landmark states
            n = int((marks == mark).sum())
            handle.set_label(f"{handle.get_label()}: {n} state{'' if n == 1 else 's'}")
    figure.legend(
        handles=handles, loc="outside lower center",
        ncol=min(4, len(used)), fontsize=8, frameon=False,
    )  # fmt: skip
    figure.suptitle(f"{literal_text(title)}\n{landmark_count_note(model)}", fontsize=10)
    return figure


# ----------------------------------------------------------------- graph layout
def _spread_duplicates(pos: np.ndarray, radius: float) -> np.ndarray:
    """Put nodes that share a position on a small circle around it (deterministic)."""
    pos = pos.copy()
    keys: dict[tuple[float, float], list[int]] = {}
    for i, (x, y) in enumerate(np.round(pos, 6)):
        keys.setdefault((float(x), float(y)), []).append(i)
    for (x, y), members in keys.items():
        if len(members) > 1:
            angles = 2 * np.pi * np.arange(len(members)) / len(members) + np.pi / 4
            pos[members, 0] = x + radius * np.cos(angles)
            pos[members, 1] = y + radius * np.sin(angles)
    return pos


def _separate(pos: np.ndarray, min_distance: float, iterations: int = 60) -> np.ndarray:
    """Push apart nodes closer than ``min_distance`` (a few rounds of pairwise repulsion)."""
    pos = pos.astype(np.float64).copy()
    n = len(pos)
    if n < 2:
        return pos
    for _ in range(iterations):
        delta = pos[:, None, :] - pos[None, :, :]
        dist = np.sqrt((delta**2).sum(axis=2))
        np.fill_diagonal(dist, np.inf)
        overlap = np.clip(min_distance - dist, 0.0, None)
        if not overlap.any():
            break
        dist = np.where(np.isfinite(dist) & (dist > 1e-9), dist, 1e-9)
        push = (delta / dist[:, :, None]) * (overlap[:, :, None] / 2)
        pos += push.sum(axis=1)
    return pos


def grid_graph_layout(model: FinitePOMDP) -> np.ndarray:
    """(O, 2) node positions (x, y) = mean grid position of the states that emit each observation.

    Phases of a multi-phase grid are placed side by side (x shifted by the phase times the grid
    width plus a gap), with the phase of an observation the mean phase of its emitters. Nodes that
    would coincide are spread on a small circle and then pushed at least 0.6 cells apart.
    """
    layout = model.layout
    assert layout is not None
    width = layout.shape[1]
    positions = np.asarray(layout.positions, dtype=np.float64)
    phase = (
        np.zeros(model.n_states)
        if layout.phase is None
        else np.asarray(layout.phase, dtype=np.float64)
    )
    emission = model.emission_matrix.astype(np.float64)  # sparse (S, O)
    counts = np.asarray(emission.sum(axis=0), dtype=np.float64).reshape(-1)
    counts[counts == 0] = 1.0
    rows = emission.T @ positions[:, 0] / counts
    cols = emission.T @ positions[:, 1] / counts
    phase_of = np.round(emission.T @ phase / counts)
    x = cols + phase_of * (width + 2)
    y = -rows
    pos = np.column_stack([x, y])
    pos = _spread_duplicates(pos, 0.45)
    return _separate(pos, 0.6)


def spectral_layout(adjacency: np.ndarray, *, seed: int = 0, iterations: int = 200) -> np.ndarray:
    """(N, 2) positions for a graph: spectral start, refined by Fruchterman–Reingold (numpy only).

    The graph is treated as undirected. Deterministic for a seed; coordinates lie in [-1, 1].
    """
    n = adjacency.shape[0]
    if n == 0:
        return np.zeros((0, 2))
    if n == 1:
        return np.zeros((1, 2))
    sym = (np.asarray(adjacency, dtype=bool) | np.asarray(adjacency, dtype=bool).T).astype(
        np.float64
    )
    np.fill_diagonal(sym, 0.0)
    degree = sym.sum(axis=1)
    laplacian = np.diag(degree) - sym
    rng = np.random.default_rng(seed)
    try:
        _, vectors = np.linalg.eigh(laplacian)
        pos = vectors[:, 1:3] if n > 2 else np.column_stack([vectors[:, 1], np.zeros(n)])
    except np.linalg.LinAlgError:  # pragma: no cover - eigh on a symmetric matrix converges
        pos = rng.random((n, 2))
    # components collapse to points in the spectral embedding: jitter before the force pass
    pos = pos + 0.05 * rng.random((n, 2))
    k = 1.0 / np.sqrt(n)
    temperature = 0.1
    for _ in range(iterations):
        delta = pos[:, None, :] - pos[None, :, :]
        dist = np.sqrt((delta**2).sum(axis=2))
        np.fill_diagonal(dist, 1.0)
        dist = np.maximum(dist, 1e-4)
        force = (k * k / dist**2 - sym * dist / k)[:, :, None] * delta
        np.einsum("iij->ij", force)[:] = 0.0
        move = force.sum(axis=1)
        length = np.maximum(np.sqrt((move**2).sum(axis=1)), 1e-9)
        pos += move / length[:, None] * np.minimum(length, temperature)[:, None]
        temperature *= 0.98
    pos -= pos.mean(axis=0)
    span = np.abs(pos).max()
    return pos / span if span > 0 else pos


def plot_observation_graph(
    model: FinitePOMDP, path: str | Path, *, title: str | None = None
) -> Path:
    """Draw the observation transition graph in the style of the paper's Figure 3 and save it.

    Nodes are observations, edges the pairs of :attr:`FinitePOMDP.observation_graph` (self-loops
    left out, drawn undirected). Goal observations are labelled ``G`` and landmark observations
    ``L`` (``L*`` when outside the designer set). Grid models place each node at the mean grid
    position of the states emitting it (:func:`grid_graph_layout`); other models use
    :func:`spectral_layout`.

    Args:
        model: the domain.
        path: the output file (``.png``, ``.svg`` or ``.pdf``).
        title: the figure title (default: the model's name and graph size).

    Returns:
        The path written.
    """
    return _save(observation_graph_figure(model, title=title), path)


def observation_graph_figure(model: FinitePOMDP, *, title: str | None = None):
    """The figure of :func:`plot_observation_graph` as a matplotlib ``Figure`` (not saved)."""
    check_figure_size(model)
    from matplotlib.collections import LineCollection

    graph = model.observation_graph.copy()
    np.fill_diagonal(graph, False)
    undirected = np.triu(graph | graph.T, k=1)
    edges = np.argwhere(undirected)
    if model.layout is not None:
        pos = grid_graph_layout(model)
        node_size = 22.0
    else:
        pos = spectral_layout(graph)
        node_size = 60.0 if model.n_observations <= 60 else 25.0
    span = np.ptp(pos, axis=0) if len(pos) else np.ones(2)
    if model.layout is None:
        span = span * 12.0  # spectral coordinates lie in [-1, 1]: size them like a 24-cell grid
    width = float(np.clip(0.3 * (span[0] + 2), 5.0, 16.0))
    height = float(np.clip(width * (span[1] + 2) / (span[0] + 2), 2.5, 12.0))
    figure = _new_figure(width, height + 0.8)
    ax = figure.add_subplot()
    if len(edges):
        ax.add_collection(LineCollection(list(pos[edges]), colors="0.65", linewidths=0.5, zorder=1))
    marks = observation_marks(model)
    styles = [
        ("", "0.55", "observation"),
        ("L*", COLOURS["L*"], "landmark observation (L*)"),
        ("L", COLOURS["L"], "landmark observation (L)"),
        ("G", COLOURS["goal"], "goal observation (G)"),
    ]
    for mark, colour, label in styles:
        members = np.flatnonzero(marks == mark)
        if len(members):
            size = node_size * (1.0 if mark == "" else 3.0)
            ax.scatter(pos[members, 0], pos[members, 1], s=size, color=colour, edgecolors="black",
                       linewidths=0.4, zorder=2, label=f"{label} ({len(members)})")  # fmt: skip
            if mark in ("G", "L") or (mark == "L*" and len(members) <= 20):
                for o in members:
                    ax.annotate(mark, pos[o], xytext=(0, 6), textcoords="offset points",
                                ha="center", va="bottom", fontsize=7, fontweight="bold",
                                zorder=3)  # fmt: skip
    if model.layout is not None:
        layers = phases(model)
        if len(layers) > 1:
            layout_width = model.layout.shape[1]
            top = float(pos[:, 1].max()) + 1.0
            for phase in layers:
                centre = phase * (layout_width + 2) + layout_width / 2
                ax.text(centre, top, phase_title(model, phase), ha="center", va="bottom",
                        fontsize=9)  # fmt: skip
    ax.set_aspect("equal", adjustable="box")
    ax.autoscale_view()
    ax.set_axis_off()
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=4, fontsize=8, frameon=False)
    title = (
        title
        or f"{model.name}: observation transition graph, {model.n_observations} observations, "
        f"{len(edges)} edges"
    )
    # Legend counts are observations; the note gives the states Table 1 counts.
    figure.suptitle(f"{literal_text(title)}\n{landmark_count_note(model)}", fontsize=10)
    return figure
