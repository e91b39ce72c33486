"""One figure style for every figure: a PNG of at least 150 dpi with an SVG beside it, a distinct
(colour, line style) per algorithm that is the same in every figure, legends outside the data."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from matplotlib.colors import to_hex
from PIL import Image

import test_report
from landmark_rl import domains, figures
from landmark_rl.cli import main
from landmark_rl.paper import ALGORITHM_NAMES
from landmark_rl.report import canvas
from landmark_rl.report.build import write_report
from test_report import _fill

MIN_DPI = 150


def _png_dpi(path: Path) -> float:
    with Image.open(path) as image:
        return float(min(image.info["dpi"]))


@pytest.fixture
def captured(monkeypatch):
    """Every figure the report saves, as (stem, figure), beside the files written."""
    seen: list[tuple[str, object]] = []
    save = canvas.save

    def recording(figure, directory, stem):
        seen.append((stem, figure))
        return save(figure, directory, stem)

    for module in (
        "landmark_rl.report.plots",
        "landmark_rl.report.ablation",
        "landmark_rl.report.diagnostics",
        "landmark_rl.report.context",
        "landmark_rl.report.robustness",
        "landmark_rl.report.continuous",
    ):
        monkeypatch.setattr(f"{module}.save", recording)
    return seen


def test_every_figure_of_a_tiny_report_is_a_150_dpi_png_with_an_svg_beside_it(tmp_path, captured):
    store = _fill(tmp_path / "results")
    write_report(store.root)
    content = json.loads((store.root / "report.json").read_text())
    files = [f for group in content["figures"].values() for f in group]
    pngs = [store.root / f for f in files if f.endswith(".png")]
    assert len(pngs) >= 5
    for png in pngs:
        assert png.with_suffix(".svg").stat().st_size > 1000, png.name
        assert _png_dpi(png) >= MIN_DPI, png.name
    assert {p.stem for p in pngs} >= {"learning_four_rooms", "figure5_precision_recall"}
    _assert_legends_outside_data(captured)


def _assert_legends_outside_data(captured):
    checked = 0
    for stem, figure in captured:
        figure.canvas.draw()
        renderer = figure.canvas.get_renderer()
        legends = [ax.get_legend() for ax in figure.axes if ax.get_legend() is not None]
        legends += list(figure.legends)
        boxes = [ax.get_window_extent(renderer) for ax in figure.axes if ax.get_visible()]
        for legend in legends:
            box = legend.get_window_extent(renderer)
            for ax_box in boxes:
                assert not box.overlaps(ax_box), f"{stem}: a legend covers a data area"
            checked += 1
    assert checked >= 3


def test_learning_curves_draw_each_algorithm_in_its_own_colour_and_style(
    tmp_path, captured, monkeypatch
):
    # With the improved preset's entries, which once fell back to matplotlib's first colour:
    # solid blue, as SarsaLandmark.
    presets = 'discovery_presets = ["paper", "improved"]\n[episodes]'
    monkeypatch.setattr(test_report, "SPEC", test_report.SPEC.replace("[episodes]", presets))
    levels = {**test_report.LEVELS, "sarsa_landmark_mdd_improved": 140.0}
    levels["sarsa_landmark_ddcf_improved"] = 110.0
    store = _fill(tmp_path / "results", levels=levels)
    write_report(store.root)
    curves = [fig for stem, fig in captured if stem.startswith("learning_")]
    assert len(curves) == 2
    drawn: dict[str, tuple] = {}
    for figure in curves:
        for line in figure.axes[0].get_lines():
            name = line.get_label().split(" (n=")[0]
            look = (to_hex(line.get_color()), str(line.get_linestyle()))
            assert drawn.setdefault(name, look) == look, f"{name} differs between figures"
    assert len(drawn) == 7
    assert len(set(drawn.values())) == len(drawn), drawn


def test_no_two_algorithms_share_colour_and_line_style():
    looks = [canvas.style(name) for name in ALGORITHM_NAMES]
    assert len({(s.color, str(s.linestyle)) for s in looks}) == len(ALGORITHM_NAMES)
    # The reference and the paper's landmark learners differ in colour, not only in style.
    paper = ["sarsa_lambda", "sarsa_landmark", "sarsa_landmark_mdd", "sarsa_landmark_ddcf"]
    paper += ["sarsa_landmark_none", "sarsa_landmark_mdd_improved", "sarsa_landmark_ddcf_improved"]
    assert len({canvas.style(a).color for a in paper}) == len(paper)


def test_a_plug_in_algorithm_gets_a_style_no_built_in_has_and_keeps_it():
    built_in = {(s.color, str(s.linestyle)) for s in canvas.STYLES.values()}
    for name in ("my_module:my_learner", "plugin_a", "plugin_b"):
        look = canvas.style(name)
        assert (look.color, str(look.linestyle)) not in built_in
        assert canvas.style(name) == look


def test_show_figures_are_at_least_150_dpi(tmp_path, capsys):
    assert main(["show", "zigzag", "--out", str(tmp_path), "--svg"]) == 0
    capsys.readouterr()
    for png in tmp_path.glob("*.png"):
        assert _png_dpi(png) >= MIN_DPI
        assert png.with_suffix(".svg").exists()
    path = figures.plot_domain(domains.load_domain("zigzag"), tmp_path / "map.png")
    assert _png_dpi(path) >= MIN_DPI


def test_curve_out_writes_a_150_dpi_png_and_an_svg_with_the_legend_outside(tmp_path, capsys):
    prefix = tmp_path / "curve"
    assert main(["run", "four_rooms", "--episodes", "30", "--curve-out", str(prefix)]) == 0
    capsys.readouterr()
    png = prefix.with_suffix(".png")
    assert _png_dpi(png) >= MIN_DPI
    assert prefix.with_suffix(".svg").stat().st_size > 1000
    with Image.open(png) as image:  # the 7 × 4 in figure at 150 dpi, wider for the legend
        assert image.size[0] > 7 * MIN_DPI and image.size[1] >= 0.9 * 4 * MIN_DPI
    assert np.isfinite(_png_dpi(png))


def test_the_same_figure_saves_to_the_same_svg_bytes(tmp_path):
    # Domain figures' SVGs carried their render time and random clip-path ids: a committed report
    # re-rendered from the same runs changed every SVG.
    from landmark_rl.domains import load_domain
    from landmark_rl.figures import plot_domain

    first, second = tmp_path / "a.svg", tmp_path / "b.svg"
    plot_domain(load_domain("four_rooms"), first)
    plot_domain(load_domain("four_rooms"), second)
    text = first.read_text(encoding="utf-8")
    assert "<dc:date>" not in text
    assert first.read_bytes() == second.read_bytes()
