"""Domain figures (maps, observation graphs), their layouts, and the text and RGB maps."""

from __future__ import annotations

import matplotlib.image
import numpy as np
import pytest

from landmark_rl import figures
from landmark_rl.errors import LandmarkRLError
from test_env_models import TWO_ROOMS, grid_model, noisy_chain, two_rooms

PHASED = ("#######", "#S.B.G#", "#.....#", "#######")


def _png_size(path):
    image = matplotlib.image.imread(path)
    assert image.ndim == 3 and image.shape[0] > 50 and image.shape[1] > 50
    return image.shape[1], image.shape[0]


# ------------------------------------------------------------------------- marks
def test_state_marks_split_designer_and_extra_landmarks():
    plain = two_rooms()
    designer_name = "p0:0011"
    model = grid_model(TWO_ROOMS, designer=(designer_name,))
    marks = figures.state_marks(model)
    assert set(np.flatnonzero(marks == "G")) == set(np.flatnonzero(model.goal))
    designer_obs = model.observation_index(designer_name)
    assert set(np.flatnonzero(marks == "L")) == set(np.flatnonzero(model.emission[:, designer_obs]))
    extra = (
        set(model.landmark_states)
        - set(np.flatnonzero(model.goal))
        - set(np.flatnonzero(marks == "L"))
    )
    assert extra and set(np.flatnonzero(marks == "L*")) == extra
    # without a designer set every landmark is a designer landmark
    assert "L*" not in set(figures.state_marks(plain))


def test_observation_marks_follow_the_model():
    model = grid_model(TWO_ROOMS, designer=("p0:0011",))
    marks = figures.observation_marks(model)
    assert set(np.flatnonzero(marks == "G")) == set(model.goal_observations)
    assert set(np.flatnonzero(marks != "")) == set(model.landmark_observations) | set(
        model.goal_observations
    )
    assert list(np.flatnonzero(marks == "L")) == [model.observation_index("p0:0011")]


# -------------------------------------------------------------------------- text
def test_text_map_marks_goals_landmarks_and_the_agent():
    model = two_rooms()
    text = figures.text_map(model, agent_state=0)
    lines = text.split("\n")
    assert len(lines) == len(TWO_ROOMS)
    marks = figures.state_marks(model)
    r0, c0 = model.layout.positions[0]
    assert lines[r0][c0] == "@"
    for s in range(1, model.n_states):
        r, c = model.layout.positions[s]
        if marks[s]:
            assert lines[r][c] == {"G": "G", "L": "L", "L*": "*"}[marks[s]]
    assert all(
        lines[r][c] == "#"
        for r, row in enumerate(TWO_ROOMS)
        for c, ch in enumerate(row)
        if ch == "#"
    )


def test_text_map_without_layout_is_an_error():
    with pytest.raises(LandmarkRLError, match="no grid layout"):
        figures.text_map(noisy_chain())


def test_describe_shows_one_map_per_phase():
    model = grid_model(PHASED, phases=2, name="elevator_escape")
    text = figures.describe(model)
    assert "-- lights off --" in text and "-- lights on --" in text
    assert text.count("#######") == 2 * 2  # top and bottom wall of each phase's map
    assert "goal observations (1)" in text


def test_describe_truncates_long_lists():
    model = grid_model(PHASED, phases=2)
    text = figures.describe(model, max_names=1)
    n_landmarks = int((figures.observation_marks(model) == "L").sum())
    assert f"({n_landmarks - 1} more)" in text


# --------------------------------------------------------------------------- rgb
@pytest.mark.parametrize("pixels", [1, 7])
def test_rgb_map_shapes(pixels):
    model = two_rooms()
    image = figures.rgb_map(model, cell_pixels=pixels)
    height, width = model.layout.shape
    assert image.shape == (height * pixels, width * pixels, 3) and image.dtype == np.uint8
    chain = figures.rgb_map(noisy_chain(), agent_state=2, cell_pixels=pixels)
    assert chain.shape[0] * chain.shape[1] >= noisy_chain().n_states * pixels * pixels
    with pytest.raises(LandmarkRLError, match="cell_pixels"):
        figures.rgb_map(model, cell_pixels=0)


# ----------------------------------------------------------------------- layouts
def test_grid_graph_layout_puts_unique_observations_on_their_cell():
    model = two_rooms()
    pos = figures.grid_graph_layout(model)
    assert pos.shape == (model.n_observations, 2) and np.isfinite(pos).all()
    distances = np.sqrt(((pos[:, None] - pos[None]) ** 2).sum(axis=2))
    np.fill_diagonal(distances, np.inf)
    assert distances.min() >= 0.55  # no two nodes on top of each other
    for o in model.landmark_observations:
        (s,) = np.flatnonzero(model.emission[:, o])
        r, c = model.layout.positions[s]
        assert np.hypot(pos[o, 0] - c, pos[o, 1] + r) < 0.5


def test_spectral_layout_places_neighbours_closer_than_strangers():
    n = 16
    ring = np.zeros((n, n), dtype=bool)
    ring[np.arange(n), (np.arange(n) + 1) % n] = True
    pos = figures.spectral_layout(ring, seed=3)
    assert pos.shape == (n, 2) and np.isfinite(pos).all()
    np.testing.assert_array_equal(pos, figures.spectral_layout(ring, seed=3))
    distances = np.sqrt(((pos[:, None] - pos[None]) ** 2).sum(axis=2))
    sym = ring | ring.T
    off = ~sym & ~np.eye(n, dtype=bool)
    assert distances[sym].mean() < 0.6 * distances[off].mean()
    assert figures.spectral_layout(np.zeros((0, 0), dtype=bool)).shape == (0, 2)


# ----------------------------------------------------------------------- figures
@pytest.mark.parametrize("make_model", [two_rooms, noisy_chain])
def test_plot_domain_and_graph_write_pngs(make_model, tmp_path):
    model = make_model()
    written = figures.plot_domain(model, tmp_path / "map.png")
    assert written == tmp_path / "map.png"
    _png_size(written)
    _png_size(figures.plot_observation_graph(model, tmp_path / "graph.png"))


def test_plot_writes_svg_and_rejects_unknown_formats(tmp_path):
    model = two_rooms()
    path = figures.plot_domain(model, tmp_path / "sub" / "map.svg")
    assert path.read_text().lstrip().startswith("<?xml") and "<svg" in path.read_text()
    figures.plot_observation_graph(model, tmp_path / "graph.svg")
    with pytest.raises(LandmarkRLError, match="png"):
        figures.plot_domain(model, tmp_path / "map.jpeg")


def test_phases_are_drawn_side_by_side(tmp_path):
    def panels(model):
        return [ax for ax in figures.domain_figure(model).axes if ax.get_images()]

    assert len(panels(grid_model(PHASED))) == 1
    phased = panels(grid_model(PHASED, phases=2, name="elevator_escape"))
    assert [ax.get_title() for ax in phased] == ["lights off", "lights on"]
    left, right = (ax.get_position() for ax in phased)
    assert right.x0 >= left.x1 - 1e-6 and abs(right.y0 - left.y0) < 1e-6


def _domains():
    from landmark_rl import domains

    return domains


def test_real_domains_text_maps_count_their_landmark_states():
    domains = _domains()
    for name in domains.DOMAIN_NAMES:
        model = domains.load_domain(name)
        layers = figures.phases(model)
        marked = 0
        for phase in layers:
            text = figures.text_map(model, phase=phase if len(layers) > 1 else None)
            marked += sum(text.count(ch) for ch in "GL*")
        # a marked cell per distinct (phase, position) of a landmark state
        phase_of = (
            np.zeros(model.n_states, dtype=int)
            if model.layout.phase is None
            else model.layout.phase
        )
        cells = {
            (int(phase_of[s]), *map(int, model.layout.positions[s])) for s in model.landmark_states
        }
        letters = sum(row.count("L") + row.count("G") for row in model.layout.cells) * len(layers)
        assert len(cells) <= marked <= len(cells) + letters, name


def test_elevator_escape_figure_has_three_panels(tmp_path):
    domains = _domains()
    model = domains.load_domain("elevator_escape")
    assert figures.phases(model) == [0, 1, 2]
    figure = figures.domain_figure(model)
    assert sum(1 for ax in figure.axes if ax.get_images()) == 3
    width, height = _png_size(figures.plot_domain(model, tmp_path / "e.png"))
    assert width > 2 * height
    _png_size(figures.plot_observation_graph(model, tmp_path / "g.png"))
