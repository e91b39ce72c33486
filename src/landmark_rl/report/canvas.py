"""What every figure of the report shares: the algorithm styles, formats, the Agg canvas, saving.

The object API only (``matplotlib.figure.Figure`` with a ``FigureCanvasAgg``): no pyplot and no
``matplotlib.use``, so building a report never changes the user's backend
(docs/decisions.md#figures-object-api). matplotlib is imported when a figure is made.

Every figure that draws algorithms takes their colour and line style from :func:`style`, one fixed
mapping, so an algorithm looks the same in every figure and no two algorithms look alike; legends
go beside the data (:func:`legend_outside`), and
:func:`save` writes a PNG at :data:`~landmark_rl.figures.FIGURE_DPI` and an SVG beside it.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from landmark_rl.errors import LandmarkRLError
from landmark_rl.figures import FIGURE_DPI
from landmark_rl.files import check_inside, save_figure_atomically
from landmark_rl.paper import ALGORITHM_NAMES

__all__ = [
    "COLOURS",
    "FIGURE_DPI",
    "FORMATS",
    "STYLES",
    "AlgorithmStyle",
    "legend_below",
    "legend_outside",
    "legend_under",
    "save",
    "style",
    "subplots",
]

FORMATS = ("png", "svg")

#: The colours of the algorithms (tab10 with grey first, so Sarsa(λ), the reference, is grey).
PALETTE = (
    "#7f7f7f",
    "#1f77b4",
    "#ff7f0e",
    "#2ca02c",
    "#9467bd",
    "#d62728",
    "#8c564b",
    "#e377c2",
    "#bcbd22",
    "#17becf",
)
#: Line styles of the built-in algorithms: three, coprime with the ten colours, so the first 30
#: algorithms all differ in the pair (colour, style) and neighbours in both.
LINE_STYLES: tuple[Any, ...] = ("-", "--", "-.")
#: Line styles no built-in algorithm uses: an algorithm of a plug-in takes one of these.
PLUGIN_LINE_STYLES: tuple[Any, ...] = ((0, (1, 1)), (0, (5, 1, 1, 1, 1, 1)))


@dataclass(frozen=True)
class AlgorithmStyle:
    """How an algorithm is drawn: ``color`` and ``linestyle`` as matplotlib takes them."""

    color: str
    linestyle: Any

    def kwargs(self) -> dict[str, Any]:
        """``color=`` and ``linestyle=`` for ``Axes.plot``."""
        return {"color": self.color, "linestyle": self.linestyle}


#: The fixed style of every algorithm entry, in the registry's order (a new entry at the end of
#: the registry takes the next pair and moves nobody else's).
STYLES: dict[str, AlgorithmStyle] = {
    name: AlgorithmStyle(PALETTE[i % len(PALETTE)], LINE_STYLES[i % len(LINE_STYLES)])
    for i, name in enumerate(ALGORITHM_NAMES)
}
if len(STYLES) > len(PALETTE) * len(LINE_STYLES):  # pragma: no cover - a registry this big
    raise LandmarkRLError("more built-in algorithms than distinct (colour, line style) pairs")

#: Colour of each built-in algorithm (bars and markers, where no line style shows).
COLOURS = {name: s.color for name, s in STYLES.items()}


def style(algorithm: str) -> AlgorithmStyle:
    """The colour and line style of ``algorithm`` in every figure.

    Built-in entries have a fixed pair (:data:`STYLES`); ``<name>_improved`` and sweep entries
    of the same name keep theirs; any other name (a plug-in) gets a pair no built-in uses, chosen
    by a CRC of the name, so it is the same in every figure and every process.
    """
    if algorithm in STYLES:
        return STYLES[algorithm]
    spare = [(c, s) for s in PLUGIN_LINE_STYLES for c in PALETTE]
    colour, linestyle = spare[zlib.crc32(algorithm.encode("utf-8")) % len(spare)]
    return AlgorithmStyle(colour, linestyle)


def legend_outside(ax: Any, **kwargs: Any) -> Any:
    """The legend of ``ax`` to the right of its data area (never over a curve or a bar);
    :func:`save` crops the figure to include it."""
    kwargs.setdefault("fontsize", 8)
    return ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0, **kwargs)


def legend_under(ax: Any, **kwargs: Any) -> Any:
    """The legend of ``ax`` below its x axis label (a panel with a neighbour on its right)."""
    kwargs.setdefault("fontsize", 8)
    kwargs.setdefault("ncols", 2)
    return ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.22), **kwargs)


def legend_below(figure: Any, ax: Any, **kwargs: Any) -> Any:
    """One legend for the whole ``figure`` below its axes (figures of several panels)."""
    handles, labels = ax.get_legend_handles_labels()
    kwargs.setdefault("fontsize", 8)
    kwargs.setdefault("ncols", min(4, max(1, len(labels))))
    return figure.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.0), **kwargs)


#: Use a log axis when the largest bar is this many times the smallest.
LOG_RATIO = 20.0


def subplots(nrows: int = 1, ncols: int = 1, *, figsize: tuple[float, float], **kwargs: Any):
    """``(figure, axes)`` as ``pyplot.subplots`` returns them, on an Agg canvas of its own."""
    # matplotlib (~0.3 s to import) only when a figure is drawn, as in landmark_rl.figures:
    # reading stored runs and building the tables need not load it.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=figsize, dpi=FIGURE_DPI)
    FigureCanvasAgg(figure)
    return figure, figure.subplots(nrows, ncols, **kwargs)


def save(figure: Any, directory: Path, stem: str) -> list[str]:
    """Write ``figure`` as ``<stem>.png`` (at :data:`~landmark_rl.figures.FIGURE_DPI`) and
    ``<stem>.svg``; the report-relative file names."""
    directory.mkdir(parents=True, exist_ok=True)
    files = []
    for fmt in FORMATS:
        path = check_inside(directory / f"{stem}.{fmt}", directory, "figure")
        if path.parent != directory or "/" in stem or stem.startswith("."):
            raise LandmarkRLError(f"figure name {stem!r} is not a plain file name; not written")
        save_figure_atomically(
            figure,
            path,
            dpi=FIGURE_DPI,
            bbox_inches="tight",
            metadata={"Date": None} if fmt == "svg" else None,
        )
        files.append(f"{directory.name}/{path.name}")
    return files
