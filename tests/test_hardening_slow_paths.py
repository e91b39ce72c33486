"""Slow paths inside the caps: the landmark listing in one pass, ``show --out`` refused up front."""

from __future__ import annotations

import time

import numpy as np
import pytest

from landmark_rl.cli import main
from landmark_rl.cli import show as show_module
from landmark_rl.cli.landmarks import landmark_listing
from landmark_rl.domains import load_domain, parse_map
from landmark_rl.domains.mapfile import build_grid_pomdp
from landmark_rl.model import FinitePOMDP


def _many_goals(n: int = 60):
    rows = ["#" * n]
    for i in range(1, n - 1):
        inner = (
            "".join("G" if j % 2 == 0 else "." for j in range(n - 2)) if i % 2 else "." * (n - 2)
        )
        rows.append("#" + inner + "#")
    rows.append("#" * n)
    return build_grid_pomdp(parse_map("start: free\nmap:\n" + "\n".join(rows) + "\n"))


@pytest.mark.parametrize("name", ["four_rooms", "virtual_office", "elevator_escape"])
def test_landmark_emitters_match_states_emitting(name):
    model = load_domain(name)
    emitters = model.landmark_emitters()
    assert list(emitters) == model.landmark_observations.tolist()
    for o, states in emitters.items():
        assert states.tolist() == model.states_emitting(o).tolist()


def test_the_landmark_listing_scans_the_emissions_once(monkeypatch):
    model = _many_goals()
    expected = {
        model.observation_names[o]: [model.state_names[s] for s in model.states_emitting(o)]
        for o in model.landmark_observations
    }
    assert len(expected) > 800

    def refuse(self, observation):
        raise AssertionError("states_emitting called once per landmark")

    monkeypatch.setattr(FinitePOMDP, "states_emitting", refuse)
    assert landmark_listing(model)["landmark_emitters"] == expected


def _uniform_pomdp(path, n: int) -> None:
    path.write_text(
        f"discount: 0.9\nvalues: reward\nstates: {n}\nactions: 1\nobservations: {n}\n"
        "T: 0\nuniform\nO: 0\nuniform\n"
    )


def test_show_out_on_a_dense_model_is_refused_up_front(tmp_path, capsys):
    _uniform_pomdp(tmp_path / "u.POMDP", 2048)
    start = time.monotonic()
    status = main(["show", str(tmp_path / "u.POMDP"), "--out", str(tmp_path / "figs")])
    seconds = time.monotonic() - start
    captured = capsys.readouterr()
    assert status == 2 and "MAX_GRAPH" in captured.err and captured.out == ""
    assert not (tmp_path / "figs").exists() and seconds < 30


def test_the_graph_cost_bounds_the_actual_edges():
    for model in (load_domain("four_rooms"), _many_goals(20)):
        work, edges = show_module.observation_graph_cost(model)
        graph = model.observation_graph_matrix
        assert edges >= np.count_nonzero(np.triu((graph + graph.T).toarray(), k=1)) / 1
        assert work <= show_module.MAX_GRAPH_WORK
