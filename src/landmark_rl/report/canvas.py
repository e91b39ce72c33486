"""What every figure of the report shares: colours, formats, a figure on the Agg canvas, saving.

The object API only (``matplotlib.figure.Figure`` with a ``FigureCanvasAgg``): no pyplot and no
``matplotlib.use``, so building a report never changes the user's backend
(docs/decisions.md#figures-object-api). matplotlib is imported when a figure is made.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from landmark_rl.errors import LandmarkRLError
from landmark_rl.files import check_inside, save_figure_atomically

FORMATS = ("png", "svg")
COLOURS = {
    "sarsa_lambda": "#7f7f7f",
    "sarsa_landmark": "#1f77b4",
    "sarsa_landmark_mdd": "#ff7f0e",
    "sarsa_landmark_ddcf": "#2ca02c",
    "sarsa_landmark_none": "#9467bd",
}
#: Use a log axis when the largest bar is this many times the smallest.
LOG_RATIO = 20.0


def subplots(nrows: int = 1, ncols: int = 1, *, figsize: tuple[float, float], **kwargs: Any):
    """``(figure, axes)`` as ``pyplot.subplots`` returns them, on an Agg canvas of its own."""
    # matplotlib (~0.3 s to import) only when a figure is drawn, as in landmark_rl.figures:
    # reading stored runs and building the tables need not load it.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=figsize)
    FigureCanvasAgg(figure)
    return figure, figure.subplots(nrows, ncols, **kwargs)


def save(figure: Any, directory: Path, stem: str) -> list[str]:
    """Write ``figure`` as ``<stem>.png`` and ``<stem>.svg``; the report-relative file names."""
    directory.mkdir(parents=True, exist_ok=True)
    files = []
    for fmt in FORMATS:
        path = check_inside(directory / f"{stem}.{fmt}", directory, "figure")
        if path.parent != directory or "/" in stem or stem.startswith("."):
            raise LandmarkRLError(f"figure name {stem!r} is not a plain file name; not written")
        save_figure_atomically(
            figure,
            path,
            dpi=120,
            bbox_inches="tight",
            metadata={"Date": None} if fmt == "svg" else None,
        )
        files.append(f"{directory.name}/{path.name}")
    return files
