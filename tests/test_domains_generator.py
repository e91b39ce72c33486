"""The generator of landmark POMDPs (issue 13): seeded room layouts with ground truth."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from landmark_rl.domains import generator, load_map, parse_map
from landmark_rl.domains.mapfile import build_grid_pomdp
from landmark_rl.errors import LandmarkRLError


@pytest.mark.parametrize("kind", generator.KINDS)
def test_same_seed_same_map_and_seeds_differ(kind):
    texts = [generator.generate_text(kind, seed) for seed in range(6)]
    assert texts == [generator.generate_text(kind, seed) for seed in range(6)]
    assert len(set(texts)) == 6


@pytest.mark.parametrize("kind", [k for k in generator.KINDS if k != "spread_rooms_grid"])
def test_maps_are_valid_with_landmarks_and_start_in_the_west(kind):
    for seed in range(20):
        generated = generator.generate_map(kind, seed)
        model = generated.model
        grid = parse_map(generated.text)  # the text is a valid map file
        assert grid.name == f"gen_{kind}_{seed}"
        truth = np.setdiff1d(model.landmark_observations, model.goal_observations)
        assert truth.size >= 1
        assert 1 <= model.goal.sum() <= 2
        assert model.n_actions == 4
        # start: the westernmost room(s), free cells beside the west wall among them
        start_cols = {c for _, c in grid.start_cells}
        assert min(start_cols) == 1
        assert all(ch in "#.DG" for row in grid.cells for ch in row)
        assert sum(row.count("D") for row in grid.cells) >= 1


def test_kinds_differ_in_shape():
    rows = [generator.generate_map("rooms_row", s).text for s in range(10)]
    grids = [generator.generate_map("rooms_grid", s).text for s in range(10)]
    # a grid of rooms has a horizontal inner wall with a doorway; a row of rooms never has one
    assert all(t.count("D") <= 3 for t in rows)
    assert any(t.count("D") >= 3 for t in grids)


def test_equal_rooms_row_has_four_equal_square_rooms():
    sides = set()
    for seed in range(10):
        cells = parse_map(generator.generate_text("equal_rooms_row", seed)).cells
        side = len(cells) - 2
        sides.add(side)
        assert 8 <= side <= 10 and len(cells[0]) == 4 * (side + 1) + 1
        walls = [c for c in range(len(cells[0])) if all(row[c] in "#D" for row in cells)]
        assert walls == [k * (side + 1) for k in range(5)]  # equal rooms: walls every side + 1
        assert sum(row.count("D") for row in cells) == 3
    assert len(sides) >= 2


def test_design_and_evaluation_sets_are_disjoint_and_big_enough():
    assert not set(generator.DESIGN_SET) & set(generator.EVALUATION_SET)
    assert len(generator.EVALUATION_SET) >= 30
    assert len(generator.EVALUATION_RUN_SEEDS) >= 3
    # the second sets: the new kind, disjoint from both design sets; the old sets unchanged
    assert set(generator.DESIGN_SET) <= set(generator.DESIGN_SET_2)
    evaluation = set(generator.EVALUATION_SET_2)
    assert not evaluation & (set(generator.DESIGN_SET_2) | set(generator.EVALUATION_SET))
    assert len(evaluation) >= 30 and {k for k, _ in evaluation} == {"equal_rooms_row"}
    assert len(generator.DESIGN_SET) == 24 and len(generator.EVALUATION_SET) == 40


def test_spread_starts_cover_every_free_cell_but_the_goals():
    for seed in range(10):
        generated = generator.generate_map("spread_rooms_grid", seed)
        model = generated.model
        assert parse_map(generated.text).start_cells  # a valid map file
        np.testing.assert_array_equal(model.start > 0, ~model.goal)
        np.testing.assert_allclose(model.start[~model.goal], 1.0 / (~model.goal).sum())
        truth = np.setdiff1d(model.landmark_observations, model.goal_observations)
        assert truth.size >= 1
        # every start room holds starts: landmark cells are start cells too
        assert (model.start[model.landmark_states] > 0).any()


def test_noisy_observations_keep_the_landmarks_of_the_noise_free_layout():
    noisy_rows = []
    for seed in range(10):
        generated = generator.generate_map("noisy_rooms_grid", seed)
        model = generated.model
        clean = build_grid_pomdp(parse_map(generated.text))  # the same layout without noise
        assert model.n_observations == clean.n_observations
        # the place rule on the noisy model gives the noise-free landmarks
        np.testing.assert_array_equal(model.landmark_observations, clean.landmark_observations)
        assert np.setdiff1d(model.landmark_observations, model.goal_observations).size >= 1
        table = model.observations  # (A, S, O)
        np.testing.assert_allclose(table.sum(axis=2), 1.0)
        own = clean.observations.argmax(axis=2)  # the noise-free reading of every state
        own_p = np.take_along_axis(table, own[..., None], axis=2)[..., 0]
        outcomes = (table > 0).sum(axis=2)
        # a noisy reading keeps the true one with 1 - noise; goals and landmarks read truly
        assert np.allclose(own_p[outcomes > 1], 1.0 - generator.OBSERVATION_NOISE)
        assert (outcomes[:, model.goal] == 1).all()
        # a landmark observation is emitted by its one cell only, never by noise
        for o in model.landmark_observations.tolist():
            assert len(model.states_emitting(o)) == 1
        noisy_rows.append(float((outcomes > 1).mean()))
    assert min(noisy_rows) > 0.5  # most rows have more than one outcome


def test_third_sets_are_fixed_disjoint_and_new():
    earlier = (
        set(generator.DESIGN_SET)
        | set(generator.DESIGN_SET_2)
        | set(generator.EVALUATION_SET)
        | set(generator.EVALUATION_SET_2)
    )
    design, evaluation = set(generator.DESIGN_SET_3), set(generator.EVALUATION_SET_3)
    assert len(evaluation) == len(generator.EVALUATION_SET_3) >= 30
    kinds = {k for k, _ in evaluation}
    assert {"noisy_rooms_grid", "spread_rooms_grid"} < kinds and len(kinds) >= 3
    assert not evaluation & (design | earlier)
    earlier_seeds = {s for _, s in earlier | design}
    assert not {s for _, s in evaluation} & earlier_seeds  # seeds never used before
    assert {k for k, _ in design} == {"noisy_rooms_grid", "spread_rooms_grid"}
    assert len(generator.EVALUATION_RUN_SEEDS_3) >= 3
    assert not set(generator.EVALUATION_RUN_SEEDS_3) & set(generator.EVALUATION_RUN_SEEDS)
    for kind, seed in generator.EVALUATION_SET_3[::6]:  # the maps exist
        assert generator.generate(kind, seed).n_states > 0


def test_fourth_evaluation_set_is_fixed_disjoint_and_new():
    earlier = (
        set(generator.DESIGN_SET)
        | set(generator.DESIGN_SET_2)
        | set(generator.DESIGN_SET_3)
        | set(generator.EVALUATION_SET)
        | set(generator.EVALUATION_SET_2)
        | set(generator.EVALUATION_SET_3)
    )
    evaluation = set(generator.EVALUATION_SET_4)
    assert len(evaluation) == len(generator.EVALUATION_SET_4) >= 30
    kinds = {k for k, _ in evaluation}
    assert {"noisy_rooms_grid", "spread_rooms_grid"} < kinds and len(kinds) >= 3
    assert not evaluation & earlier
    earlier_seeds = {s for _, s in earlier}
    assert not {s for _, s in evaluation} & earlier_seeds  # map seeds never used before
    earlier_runs = set(generator.EVALUATION_RUN_SEEDS) | set(generator.EVALUATION_RUN_SEEDS_3)
    assert len(generator.EVALUATION_RUN_SEEDS_4) >= 3
    assert not set(generator.EVALUATION_RUN_SEEDS_4) & earlier_runs  # run seeds never used
    for kind, seed in generator.EVALUATION_SET_4[::6]:  # the maps exist
        assert generator.generate(kind, seed).n_states > 0


def test_fifth_evaluation_set_is_fixed_disjoint_and_new():
    earlier = set(generator.DESIGN_SET_5)
    assert set(generator.EVALUATION_SET_4) | set(generator.DESIGN_SET_3) <= earlier
    evaluation = set(generator.EVALUATION_SET_5)
    assert len(evaluation) == len(generator.EVALUATION_SET_5) >= 30
    kinds = {k for k, _ in evaluation}
    assert {"noisy_rooms_grid", "spread_rooms_grid", "hidden_exit_rooms"} < kinds
    assert not evaluation & earlier
    # map seeds never used before, and above every design seed of hidden_exit_rooms (< 100)
    assert min(s for _, s in evaluation) > max(s for _, s in earlier) >= 100
    earlier_runs = (
        set(generator.EVALUATION_RUN_SEEDS)
        | set(generator.EVALUATION_RUN_SEEDS_3)
        | set(generator.EVALUATION_RUN_SEEDS_4)
    )
    assert len(generator.EVALUATION_RUN_SEEDS_5) >= 10
    assert not set(generator.EVALUATION_RUN_SEEDS_5) & earlier_runs  # run seeds never used
    for kind, seed in generator.EVALUATION_SET_5[::7]:  # the maps exist
        assert generator.generate(kind, seed).n_states > 0


def test_bad_kind_and_seed_raise_one_line():
    with pytest.raises(
        LandmarkRLError,
        match="expected one of rooms_row, rooms_grid, equal_rooms_row, noisy_rooms_grid, "
        "spread_rooms_grid",
    ):
        generator.generate("maze", 0)
    with pytest.raises(LandmarkRLError, match="seed must be an integer"):
        generator.generate("rooms_row", -1)


def test_cli_writes_a_map_that_loads(tmp_path):
    out = tmp_path / "x.map"
    done = subprocess.run(
        [sys.executable, "-m", "landmark_rl", "generate", "--kind", "rooms_grid", "--seed", "3",
         "--out", str(out), "--json"],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    summary = json.loads(done.stdout)
    model = load_map(out)
    assert summary["states"] == model.n_states == generator.generate("rooms_grid", 3).n_states
    assert len(summary["landmark_observations"]) >= 1
    bad = subprocess.run(
        [sys.executable, "-m", "landmark_rl", "generate", "--kind", "maze"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1


def test_hidden_exit_truth_is_the_place_rule_on_the_layout():
    for seed in range(10):
        generated = generator.generate_map("hidden_exit_rooms", seed)
        model, cells = generated.model, parse_map(generated.text).cells
        names = model.observation_names
        goals = [(r, c) for r, row in enumerate(cells) for c, ch in enumerate(row) if ch == "G"]
        assert len(goals) == 2 and model.goal.sum() == 2
        trigger = {tuple(model.layout.positions[s]) for s in model.states_emitting(
            names.index("trigger"))}  # fmt: skip
        assert len(trigger) == 1
        ((tr, tc),) = trigger
        # The same layout read by the map builder, exits as floor and the trigger a goal: every
        # other cell's reading, computed by another code path.
        rows = [list(row.replace("G", ".")) for row in cells]
        rows[tr][tc] = "G"
        text = generated.text.split("map:\n")[0] + "map:\n" + "\n".join(map("".join, rows))
        clean = build_grid_pomdp(parse_map(text + "\n"))
        readings = [clean.observation_names[o] for o in clean.observations[0].argmax(axis=1)
                    [~clean.goal]]  # fmt: skip
        unique = [x for x in set(readings) if readings.count(x) == 1]
        expected = {"trigger", *unique, *(f"{x} hear {d}" for x in unique for d in "NESW")}
        truth = np.setdiff1d(model.landmark_observations, model.goal_observations)
        assert {names[o] for o in truth} == expected
        # before the trigger: the map builder's readings, one per state; after: 4 hearings
        table = model.observations  # (A, S, O)
        np.testing.assert_allclose(table.sum(axis=2), 1.0)
        phase = model.layout.phase
        outcomes = (table[0] > 0).sum(axis=1)
        assert (outcomes[phase == 0] == 1).all()
        heard = (phase == 1) & ~model.goal & (outcomes > 1)
        assert (outcomes[heard] == 4).all() and heard.sum() == (phase == 1).sum() - 4
        np.testing.assert_allclose(np.sort(table[0][heard], axis=1)[:, -4:],
                                   np.tile([0.05, 0.05, 0.05, 0.85], (heard.sum(), 1)))  # fmt: skip
        # starts: before the trigger, both hidden exits equally likely; the switch is irreversible
        assert (phase[model.start > 0] == 0).all()
        hidden = np.array(["exit=1" in n for n in model.state_names])
        assert np.isclose(model.start[hidden].sum(), 0.5)
        t = model.transitions  # (A, S, S)
        assert not t[:, phase == 1][:, :, phase == 0].any()
        assert not t[:, phase == 0][:, :, model.goal].any()  # no exit opens before the trigger
        # the goals are the two exits (each the goal of its own hidden value)
        assert {tuple(model.layout.positions[s]) for s in np.flatnonzero(model.goal)} == set(goals)


def test_hidden_exit_goal_is_reached_only_through_the_trigger():
    model = generator.generate("hidden_exit_rooms", 3)
    phase = model.layout.phase
    reach = model.start > 0
    t = (model.transitions > 0).any(axis=0)
    before = reach & (phase == 0)
    for _ in range(model.n_states):  # closure inside the first phase
        before = before | (t[before].any(axis=0) & (phase == 0))
    assert not (t[before].any(axis=0) & model.goal).any()
    assert (t[before].any(axis=0) & (phase == 1)).sum() == 2  # the trigger, once per exit


def test_cli_generates_the_hidden_exit_kind_with_its_truth():
    done = subprocess.run(
        [sys.executable, "-m", "landmark_rl", "generate", "--kind", "hidden_exit_rooms",
         "--seed", "3", "--json"],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    summary = json.loads(done.stdout)
    model = generator.generate("hidden_exit_rooms", 3)
    assert summary["states"] == model.n_states
    assert "trigger" in summary["landmark_observations"]
    assert len(summary["goal_observations"]) == 2
