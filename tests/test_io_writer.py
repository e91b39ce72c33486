"""Tests of the .POMDP writer, episode options and the landmarks/export commands."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from landmark_rl.cli.options import add_pomdp_arguments, pomdp_options
from landmark_rl.io import (
    PomdpFileError,
    format_pomdp,
    parse_pomdp,
    read_pomdp,
    write_pomdp,
)
from landmark_rl.model import FinitePOMDP, ModelNames

CORPUS = Path(__file__).resolve().parents[2] / "shared" / "pomdp-corpus"
FIELDS = ("transitions", "observations", "rewards", "start", "terminal", "goal", "places")


def assert_same(m: FinitePOMDP, m2: FinitePOMDP) -> None:
    for name in FIELDS:
        a, b = getattr(m, name), getattr(m2, name)
        assert a.shape == b.shape and np.array_equal(a, b), name
    assert m.state_names == m2.state_names
    assert m.action_names == m2.action_names
    assert m.observation_names == m2.observation_names
    assert m.discount == m2.discount
    assert m.designer_landmarks == m2.designer_landmarks
    assert m.name == m2.name


def corpus_files() -> list[str]:
    return sorted(p.name for p in CORPUS.glob("*.[Pp][Oo][Mm][Dd][Pp]")) if CORPUS.is_dir() else []


@pytest.mark.parametrize("name", corpus_files())
def test_corpus_round_trip_is_exact(name):
    model = read_pomdp(CORPUS / name)
    assert_same(model, parse_pomdp(format_pomdp(model)))


def _domain(name: str) -> FinitePOMDP:
    from landmark_rl import domains

    return domains.load_domain(name)


@pytest.mark.parametrize(
    "name", ["four_rooms", "zigzag", "virtual_office", "large_landmark_grid", "elevator_escape"]
)
def test_domain_export_and_reimport(name, tmp_path):
    model = _domain(name)
    path = write_pomdp(model, tmp_path / f"{name}.POMDP")
    again = read_pomdp(path)
    assert_same(model, again)
    assert model.card == again.card
    if model.layout is not None:
        assert again.layout.cells == model.layout.cells
        assert np.array_equal(again.layout.positions, model.layout.positions)
    assert np.array_equal(model.landmark_observations, again.landmark_observations)


@st.composite
def models(draw):
    S = draw(st.integers(1, 5))
    A = draw(st.integers(1, 3))
    n_obs = draw(st.integers(1, 4))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))

    def stochastic(shape):
        p = rng.random(shape) * (rng.random(shape) < 0.6)
        p[..., 0] += 1e-3
        return p / p.sum(axis=-1, keepdims=True)

    reward_shape = (A, S, S, n_obs) if draw(st.booleans()) else (A, S, S)
    rewards = rng.choice([0.0, -0.01, 1.0, rng.normal()], size=reward_shape)
    terminal = np.zeros(S, dtype=bool)
    if S > 1 and draw(st.booleans()):
        terminal[-1] = True
    names = draw(st.sampled_from(["default", "odd"]))
    kwargs = {}
    if names == "odd":  # names the format cannot hold inline
        kwargs["names"] = ModelNames(states=[f"({j}, x)" for j in range(S)])
    return FinitePOMDP(
        transitions=stochastic((A, S, S)),
        observations=stochastic((A, S, n_obs)),
        rewards=rewards,
        start=stochastic((S,)) if not terminal.any() else np.eye(S)[0],
        terminal=terminal,
        discount=draw(st.floats(0, 1)),
        **kwargs,
    )


@settings(max_examples=60, deadline=None)
@given(models())
def test_random_models_round_trip(model):
    assert_same(model, parse_pomdp(format_pomdp(model)))


def test_explicit_options_override_comments():
    model = _domain("four_rooms")
    text = format_pomdp(model)
    assert parse_pomdp(text, terminal_states=[]).terminal.sum() == 0
    goal = int(np.flatnonzero(model.goal)[0])
    other = parse_pomdp(text, terminal_states=[0], goal_states=[goal])
    assert other.terminal[[0, goal]].all() and other.goal.sum() == 1


def test_success_reward_adds_absorbing_goal_twins():
    if not CORPUS.is_dir():
        pytest.skip("corpus absent")
    base = read_pomdp(CORPUS / "hallway.POMDP")
    model = read_pomdp(CORPUS / "hallway.POMDP", success_reward=1.0)
    twins = np.flatnonzero(model.goal)
    assert len(twins) >= 1 and (twins >= base.n_states).all()
    assert model.terminal[twins].all()
    for t in twins:
        original = base.state_names.index(model.state_names[t].removesuffix("-goal"))
        assert model.places[t] == original
        assert np.array_equal(model.observations[:, t], base.observations[:, original])
        assert (model.transitions[:, t, t] == 1.0).all()
        # every rewarded transition into the original now ends in the twin
        assert (model.transitions[:, : base.n_states, original] == 0).all()
    assert np.array_equal(model.landmark_observations, base.landmark_observations)
    with pytest.raises(PomdpFileError, match="no transition earns"):
        read_pomdp(CORPUS / "hallway.POMDP", success_reward=2.0)


def test_argparse_options_feed_read_pomdp(tmp_path):
    parser = argparse.ArgumentParser()
    add_pomdp_arguments(parser)
    args = parser.parse_args(["--terminal-states", "s1", "--success-reward", "0.5"])
    options = pomdp_options(args)
    assert options["terminal_states"] == "s1" and options["success_reward"] == 0.5
    text = (
        "discount: 1\nvalues: reward\nstates: s0 s1 s2\nactions: go\nobservations: 3\n"
        "start: s0\nT: go : s0 : s2 1\nT: go : s2 : s1 1\nT: go : s1 identity\n"
        "O: * : * : 0 1\nR: go : s0 : s2 : * 1\n"
    )
    path = tmp_path / "chain.POMDP"
    path.write_text(text.replace("T: go : s1 identity", "T: go : s1 : s1 1"))
    model = read_pomdp(path, **options)
    assert model.n_states == 4 and model.state_names[3] == "s2-goal"
    assert model.terminal.tolist() == [False, True, False, True]
    assert model.goal.tolist() == [False, False, False, True]
    with pytest.raises(PomdpFileError, match="unknown state 'nope'"):
        read_pomdp(path, terminal_states="nope")


def test_sarsa_lambda_identical_on_reimported_four_rooms(tmp_path):
    from landmark_rl import agents

    model = _domain("four_rooms")
    again = read_pomdp(write_pomdp(model, tmp_path / "four_rooms.POMDP"))
    native = agents.learn(model, "sarsa_lambda", episodes=30, seed=7)
    imported = agents.learn(again, "sarsa_lambda", episodes=30, seed=7)
    assert np.array_equal(native.steps, imported.steps)
    assert np.array_equal(native.q, imported.q)


def test_cli_landmarks_json_and_export(tmp_path, capsys):
    if not CORPUS.is_dir():
        pytest.skip("corpus absent")
    from landmark_rl.cli import landmarks

    parser = argparse.ArgumentParser()
    landmarks.register(parser.add_subparsers())
    args = parser.parse_args(["landmarks", str(CORPUS / "4x3.95.POMDP"), "--json"])
    assert args.handler(args) == 0
    listing = json.loads(capsys.readouterr().out)
    model = read_pomdp(CORPUS / "4x3.95.POMDP")
    assert listing["states"] == 11 and listing["actions"] == 4 and listing["observations"] == 6
    assert listing["discount"] == 0.95
    assert listing["landmarks"] == [model.observation_names[o] for o in model.landmark_observations]
    out = tmp_path / "copy.POMDP"
    args = parser.parse_args(["export", str(CORPUS / "4x3.95.POMDP"), str(out)])
    assert args.handler(args) == 0
    assert_same(model.replace(name="copy"), read_pomdp(out).replace(name="copy"))
