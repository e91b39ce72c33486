"""MiniGrid layouts compiled into FinitePOMDPs (issue 18): model ≡ env replay, targets, CLI."""

from __future__ import annotations

import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("minigrid")

from landmark_rl.cli import main
from landmark_rl.domains import load_domain
from landmark_rl.domains import minigrid as mg
from landmark_rl.errors import LandmarkRLError
from landmark_rl.experiments.spec import parse_spec
from landmark_rl.targets import load_target

SPEC = Path(__file__).resolve().parents[1] / "experiments" / "minigrid.toml"
SPEC_TARGETS = tomllib.loads(SPEC.read_text(encoding="utf-8"))["domains"]
REPLAY_STEPS = 10_000


def goal_distances(successor: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Steps from each state to the nearest goal under the model (backward BFS; inf if none)."""
    dist = np.full(successor.shape[1], np.inf)
    dist[goal] = 0.0
    for _ in range(successor.shape[1]):
        better = np.minimum(dist, dist[successor].min(axis=0) + 1.0)
        if (better == dist).all():
            break
        dist = better
    return dist


def replay(layout: mg.MiniGridLayout, steps: int, seed: int) -> dict[str, int]:
    """Random actions in the real env and in the model, compared step by step.

    In each episode a share of the actions, drawn uniformly in [0.3, 1], is uniform over the
    actions; the others head for the goal along the model's shortest path, so that goal and lava
    terminations are compared too (a uniform walk hardly ever reaches DoorKey's or MultiRoom's
    goal before MiniGrid truncates). Views are
    compared through their ids (two views share an id exactly when their bytes are equal); the
    env's goal reward is the model's times MiniGrid's time factor.
    """
    model = layout.model
    successor = model.transitions.argmax(axis=2)  # (A, S): every row has one successor
    dist = goal_distances(successor, model.goal)
    emits = model.observations[0].argmax(axis=1)
    rng = np.random.default_rng(seed)
    env = mg.make_env(layout.target.env_id)
    counts = {"episodes": 0, "goals": 0, "terminated": 0}
    visited: set[int] = set()
    try:
        obs, _ = env.reset(seed=layout.target.seed)
        random_share = rng.uniform(0.3, 1.0)
        s = int(np.flatnonzero(model.start)[0])
        t = 0
        assert layout.view_ids[mg.view_key(obs, layout.target.direction)] == emits[s]
        for _ in range(steps):
            if rng.random() < random_share:
                a = int(rng.integers(model.n_actions))
            else:
                a = int(np.argmin(dist[successor[:, s]]))
            obs, reward, terminated, truncated, _ = env.step(layout.env_actions[a])
            t += 1
            s2 = int(successor[a, s])
            assert model.transitions[a, s, s2] == 1.0
            key = mg.view_key(obs, layout.target.direction)
            assert layout.view_ids.get(key) == emits[s2], (model.state_names[s], a, t)
            expected = model.rewards[a, s, s2] * (1.0 - 0.9 * t / layout.max_steps)
            assert reward == pytest.approx(expected, abs=1e-12), (model.state_names[s], a)
            assert bool(terminated) == bool(model.terminal[s2])
            assert bool(model.goal[s2]) == (terminated and reward > 0)
            s = s2
            visited.add(s)
            if terminated or truncated:
                counts["terminated"] += int(terminated)
                counts["goals"] += int(model.goal[s2])
                counts["episodes"] += 1
                obs, _ = env.reset(seed=layout.target.seed)
                random_share = rng.uniform(0.3, 1.0)
                s, t = int(np.flatnonzero(model.start)[0]), 0
    finally:
        env.close()
    counts["states_visited"] = len(visited)
    return counts


@pytest.mark.parametrize("target", SPEC_TARGETS)
def test_model_replays_the_real_env(target: str) -> None:
    layout = mg.load_layout(target)
    counts = replay(layout, REPLAY_STEPS, seed=7)
    # The comparison must have covered goals, or termination was never checked.
    assert counts["goals"] > 0


#: Envs whose step() tests objects it holds (``self.door.is_open``, ``carrying is obj``, BabyAI's
#: verifier): a compiler that rebuilds the grid from its encoding gets them wrong (probe F1).
OBJECT_REFERENCE_TARGETS = [
    "minigrid:MiniGrid-Unlock-v0",
    "minigrid:BabyAI-OneRoomS8-v0",
    "minigrid:MiniGrid-KeyCorridorS3R1-v0",
    "minigrid:MiniGrid-RedBlueDoors-6x6-v0",
    "minigrid:BabyAI-OpenDoorsOrderN2-v0",  # seed 0: one instruction, "open the red door"
]


@pytest.mark.parametrize("target", OBJECT_REFERENCE_TARGETS)
def test_envs_with_object_references_replay_the_real_env(target: str) -> None:
    layout = mg.load_layout(target)
    counts = replay(layout, 4000, seed=3)
    assert counts["goals"] > 0


def test_spec_layouts_compile_to_the_committed_models() -> None:
    """The committed report (docs/results/minigrid/) was run on these models: fingerprints
    computed with the compiler before object snapshots (main at bbbc4e0)."""
    expected = {
        "minigrid:MiniGrid-FourRooms-v0?seed=0": "2423da9962d0129d",
        "minigrid:MiniGrid-MultiRoom-N4-S5-v1?seed=0": "f9e70d0a6fadbb87",
        "minigrid:MiniGrid-DoorKey-6x6-v0?seed=0": "ddb5e5a1cbf4cf5e",
        "minigrid:MiniGrid-LavaCrossingS9N1-v0?seed=0": "7928b6863ddf0815",
    }
    assert sorted(expected) == sorted(SPEC_TARGETS)
    assert {t: load_target(t).fingerprint for t in SPEC_TARGETS} == expected


def test_replay_catches_a_wrong_model() -> None:
    """The replay can fail: one transition redirected elsewhere is caught."""
    import dataclasses

    layout = mg.load_layout("minigrid:MiniGrid-Empty-5x5-v0")
    model = layout.model
    transitions = model.transitions.copy()
    s = int(np.flatnonzero(model.start)[0])
    forward = layout.env_actions.index(2)
    s2 = int(transitions[forward, s].argmax())
    wrong = (s2 + 1) % model.n_states
    transitions[forward, s] = 0.0
    transitions[forward, s, wrong] = 1.0
    broken = dataclasses.replace(layout, model=model.replace(transitions=transitions))
    with pytest.raises(AssertionError):
        replay(broken, 2000, seed=0)


def test_sizes_match_the_feasibility_probe() -> None:
    """The issue's probe counted these with minigrid 3.2.0, seed 0."""
    four_rooms = load_target("minigrid:MiniGrid-FourRooms-v0?seed=0")
    assert (four_rooms.n_states, four_rooms.n_observations) == (1040, 452)
    assert len(four_rooms.landmark_observations) == 355
    empty = load_target("minigrid:MiniGrid-Empty-8x8-v0")
    assert (empty.n_states, empty.n_observations) == (142, 86)
    multiroom = load_target("minigrid:MiniGrid-MultiRoom-N4-S5-v1")
    assert (multiroom.n_states, multiroom.n_observations) == (1096, 279)
    assert len(multiroom.landmark_observations) == 0


def test_action_subsets() -> None:
    assert load_target("minigrid:MiniGrid-Empty-5x5-v0").action_names == (
        "left", "right", "forward",
    )  # fmt: skip
    assert load_target("minigrid:MiniGrid-MultiRoom-N4-S5-v1").action_names[-1] == "toggle"
    door_key = load_target("minigrid:MiniGrid-DoorKey-6x6-v0")
    assert door_key.action_names == ("left", "right", "forward", "pickup", "drop", "toggle")
    every = mg.load_layout("minigrid:MiniGrid-Empty-5x5-v0?actions=all")
    assert every.env_actions == tuple(range(7))
    # pickup, drop, toggle and done change nothing in an empty room: self-loops.
    T = every.model.transitions
    assert all((T[a].argmax(axis=1) == np.arange(T.shape[1])).all() for a in (3, 4, 5, 6))


def test_direction_option_splits_views() -> None:
    plain = load_target("minigrid:MiniGrid-Empty-8x8-v0")
    with_dir = mg.load_layout("minigrid:MiniGrid-Empty-8x8-v0?direction=1")
    assert with_dir.model.n_states == plain.n_states
    assert with_dir.model.n_observations >= plain.n_observations
    assert replay(with_dir, 2000, seed=1)["episodes"] > 0


def test_goal_reward_is_constant_and_terminals_absorb() -> None:
    model = load_target("minigrid:MiniGrid-LavaCrossingS9N1-v0")
    assert set(np.unique(model.rewards)) == {0.0, 1.0}
    into_goal = model.rewards > 0
    assert model.goal[np.nonzero(into_goal)[2]].all()
    lava = model.terminal & ~model.goal
    assert lava.any()  # lava ends episodes without success
    for s in np.flatnonzero(model.terminal):
        assert (model.transitions[:, s, s] == 1.0).all()


def test_names_and_targets_agree() -> None:
    target = mg.parse_target("minigrid:MiniGrid-FourRooms-v0?seed=3&direction=1")
    assert target.name == "minigrid_MiniGrid-FourRooms-v0_seed3_dir"
    assert mg.parse_target(target.name) == target
    assert mg.parse_target(target.target) == target
    assert load_domain("minigrid_MiniGrid-Empty-5x5-v0_seed0") is load_target(
        "minigrid:MiniGrid-Empty-5x5-v0?seed=0"
    )


@pytest.mark.parametrize(
    ("target", "message"),
    [
        ("minigrid:MiniGrid-NoSuchEnv-v0", "MiniGrid-NoSuchEnv"),
        ("minigrid:CartPole-v1", "not a MiniGrid environment"),
        ("minigrid:MiniGrid-Empty-5x5-v0?seed=-1", "seed must be an integer"),
        ("minigrid:MiniGrid-Empty-5x5-v0?seed=abc", "seed must be an integer"),
        ("minigrid:MiniGrid-Empty-5x5-v0?colour=red", "unknown option 'colour'"),
        ("minigrid:MiniGrid-Empty-5x5-v0?seed=1&seed=2", "given twice"),
        ("minigrid:MiniGrid-Empty-5x5-v0?direction=yes", "direction must be 0 or 1"),
        ("minigrid:MiniGrid-FourRooms-v0?max_states=100", "more than max_states=100"),
        ("minigrid:some/Env-v0", "expected a MiniGrid id"),
        ("minigrid_MiniGrid-Empty-5x5-v0", "expected minigrid_<env-id>_seed<N>"),
        ("minigrid:MiniGrid-Dynamic-Obstacles-5x5-v0", "not deterministic"),
        # seed 3 draws "open the purple door, then open the grey door": progress outside the grid
        ("minigrid:BabyAI-OpenDoorsOrderN2-v0?seed=3", "sub-goals"),
        # success needs `done`: the message names the target that has it (probe F7)
        (
            "minigrid:MiniGrid-GoToDoor-5x5-v0",
            r"try minigrid:MiniGrid-GoToDoor-5x5-v0\?seed=0&actions=all$",
        ),
    ],
)
def test_bad_targets_give_one_line(target: str, message: str) -> None:
    with pytest.raises(LandmarkRLError, match=message) as info:
        load_target(target)
    assert "\n" not in str(info.value)


def test_max_states_is_the_cap_of_the_search() -> None:
    """A cap at the layout's size builds it; one state fewer stops the search."""
    size = load_target("minigrid:MiniGrid-Empty-5x5-v0").n_states
    assert load_target(f"minigrid:MiniGrid-Empty-5x5-v0?max_states={size}").n_states == size
    with pytest.raises(LandmarkRLError, match=f"more than max_states={size - 1} "):
        load_target(f"minigrid:MiniGrid-Empty-5x5-v0?max_states={size - 1}")


def test_compiled_layout_is_sparse_one_successor_per_pair() -> None:
    """The model is built from triples: one stored successor and one view per (s, a)."""
    model = load_target("minigrid:MiniGrid-Empty-8x8-v0")
    pairs = model.n_states * model.n_actions
    assert model.sparse_transitions.shape == (pairs, model.n_states)
    assert model.sparse_transitions.nnz == pairs
    assert model.sparse_observations.nnz == pairs


def test_missing_package_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    import sys

    monkeypatch.setitem(sys.modules, "minigrid", None)  # import minigrid → ImportError
    with pytest.raises(LandmarkRLError, match=r"landmark-rl\[minigrid\]"):
        mg.make_env("MiniGrid-Empty-5x5-v0")


def test_cli_landmarks_json(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["landmarks", "minigrid:MiniGrid-LavaCrossingS9N1-v0", "--json"]) == 0
    listing = json.loads(capsys.readouterr().out)
    model = load_target("minigrid:MiniGrid-LavaCrossingS9N1-v0")
    assert listing["name"] == model.name
    assert listing["states"] == model.n_states
    assert len(listing["landmarks"]) == len(model.landmark_observations)


def test_cli_show_writes_the_map(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    target = "minigrid:MiniGrid-DoorKey-5x5-v0"
    assert main(["show", target, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    name = load_target(target).name
    assert (tmp_path / f"domain_{name}_map.png").stat().st_size > 0
    assert (tmp_path / f"domain_{name}_observation_graph.png").stat().st_size > 0
    assert "G" in out and "#" in out


def test_cli_bad_target_is_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["landmarks", "minigrid:MiniGrid-NoSuchEnv-v0"]) == 2
    err = capsys.readouterr().err.strip()
    assert "MiniGrid-NoSuchEnv" in err and "\n" not in err and "Traceback" not in err


def test_spec_accepts_minigrid_targets_and_names() -> None:
    spec = parse_spec(SPEC.read_text(encoding="utf-8"), str(SPEC))
    assert all(d.startswith("minigrid_") for d in spec.domains)
    assert len(spec.domains) >= 4
    assert parse_spec(spec.to_toml()).normalised() == spec.normalised()
    with pytest.raises(LandmarkRLError, match="seed must be an integer"):
        parse_spec(
            'root_seed = 1\nruns = 1\nalgorithms = ["sarsa_lambda"]\n'
            'domains = ["minigrid:MiniGrid-Empty-5x5-v0?seed=x"]\n'
        )
    with pytest.raises(LandmarkRLError, match="needs a count"):
        parse_spec(
            'root_seed = 1\nruns = 1\nalgorithms = ["sarsa_lambda"]\n'
            'domains = ["minigrid_MiniGrid-Empty-5x5-v0_seed0"]\n'
        )


def test_learning_on_a_layout_reaches_the_goal() -> None:
    """Sarsa(λ) on the compiled model learns (fixed seed, margin: 5 × the shortest path)."""
    from landmark_rl.agents import learn

    model = load_target("minigrid:MiniGrid-Empty-5x5-v0")
    result = learn(model, "sarsa_lambda", episodes=300, seed=0)
    assert result.success[-50:].all()
    assert result.steps[-50:].mean() < 5 * 6  # 6 steps is the shortest path from the start


def test_learn_takes_the_target_string() -> None:
    from landmark_rl.agents import learn

    result = learn("minigrid:MiniGrid-Empty-5x5-v0?seed=0", "sarsa_landmark_ddcf", episodes=50)
    assert result.domain == "minigrid_MiniGrid-Empty-5x5-v0_seed0"
    assert result.discovery is not None


def test_discrete_env_matches_the_model() -> None:
    env = mg.discrete_env("minigrid:MiniGrid-Empty-5x5-v0")
    model = load_target("minigrid:MiniGrid-Empty-5x5-v0")
    obs, _ = env.reset()
    assert obs == model.observations[0, int(np.flatnonzero(model.start)[0])].argmax()
    assert env.action_space.n == model.n_actions
    env.close()


def test_cli_show_identify_draws_identified_landmarks(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    target = "minigrid:MiniGrid-LavaCrossingS9N1-v0"
    args = ["show", target, "--identify", "ddcf", "--episodes", "300", "--out", str(tmp_path)]
    assert main(args) == 0
    out = capsys.readouterr().out
    line = next(
        x for x in out.splitlines() if x.startswith("DDCF (paper preset, seed 0, 300 episodes)")
    )
    identified = int(line.split(": ", 1)[1].split()[0])
    assert identified > 0
    name = load_target(target).name
    assert (tmp_path / f"domain_{name}_map_identified_ddcf.png").stat().st_size > 0


def _spec(domain: str, episodes_key: str | None = None, count: int = 3) -> str:
    key = domain if episodes_key is None else episodes_key
    return (
        'root_seed = 1\nruns = 1\nalgorithms = ["sarsa_lambda"]\n'
        f'domains = ["{domain}"]\n[episodes]\n"{key}" = {count}\n'
    )


def test_spec_keeps_and_applies_max_states() -> None:
    """A spec's cap reaches the compiler (probe F13): too small a cap is refused, naming the
    spec; the [episodes] key may leave the cap out."""
    target = "minigrid:MiniGrid-Empty-5x5-v0?max_states=2"
    spec = parse_spec(_spec(target), "ms.toml")
    assert spec.domains == ("minigrid_MiniGrid-Empty-5x5-v0_seed0_max2",)
    with pytest.raises(LandmarkRLError, match=r"^ms\.toml: .*more than max_states=2 ") as info:
        _ = spec.spec_hash
    assert "\n" not in str(info.value)
    # The workers rebuild the layout from the domain name: it carries the cap.
    with pytest.raises(LandmarkRLError, match="more than max_states=2 "):
        load_domain(spec.domains[0])
    size = load_target("minigrid:MiniGrid-Empty-5x5-v0").n_states
    roomy = parse_spec(_spec(f"minigrid:MiniGrid-Empty-5x5-v0?max_states={size}",
                             "minigrid:MiniGrid-Empty-5x5-v0"), "ms.toml")  # fmt: skip
    assert load_domain(roomy.domains[0]).n_states == size
    assert roomy.episodes[roomy.domains[0]] == 3


def test_spec_hash_of_the_committed_minigrid_report_is_kept() -> None:
    """The committed MiniGrid report is of the spec as it is now (a spec change needs a rerun)."""
    import json

    from landmark_rl.experiments.spec import load_spec

    committed = SPEC.parents[1] / "docs" / "results" / "minigrid" / "report.json"
    report = json.loads(committed.read_text(encoding="utf-8"))
    assert load_spec(SPEC).spec_hash == report["spec_hash"]


def test_max_states_has_an_upper_bound() -> None:
    with pytest.raises(LandmarkRLError, match=f"more than the cap {mg.MAX_STATES_CAP}"):
        mg.parse_target(f"minigrid:MiniGrid-Empty-5x5-v0?max_states={mg.MAX_STATES_CAP + 1}")
    with pytest.raises(LandmarkRLError, match="more than the cap"):
        mg.parse_target(f"minigrid_MiniGrid-Empty-5x5-v0_seed0_max{mg.MAX_STATES_CAP + 1}")
    top = mg.parse_target(f"minigrid:MiniGrid-Empty-5x5-v0?max_states={mg.MAX_STATES_CAP}")
    assert mg.parse_target(top.name) == top


def test_spec_errors_quote_what_the_user_wrote() -> None:
    """Probe F8: keys and domains as written, and the spec file named."""
    written = "minigrid:MiniGrid-Empty-5x5-v0"
    with pytest.raises(
        LandmarkRLError, match=f"ms.toml:\\d+:1: \\[episodes\\] '{written}' must be"
    ):
        parse_spec(_spec(written, count=0), "ms.toml")
    with pytest.raises(LandmarkRLError, match="unknown key 'minigrid:MiniGrid-Nope-v0'") as info:
        parse_spec(_spec(written, "minigrid:MiniGrid-Nope-v0"), "ms.toml")
    assert f"allowed: {written}" in str(info.value)
    spec = parse_spec(_spec("minigrid:MiniGrid-Nope-v0"), "ms.toml")
    with pytest.raises(LandmarkRLError, match=r"^ms\.toml: .*MiniGrid-Nope"):
        _ = spec.spec_hash


def test_long_compiles_print_progress(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Probe F4: a compile that takes long says so on stderr (interval 0 here: every check)."""
    monkeypatch.setattr(mg, "PROGRESS_SECONDS", 0.0)
    mg.compile_layout("minigrid:MiniGrid-Empty-5x5-v0?seed=1")
    err = capsys.readouterr().err
    assert "compiling minigrid:MiniGrid-Empty-5x5-v0?seed=1: " in err
    assert "states so far (cap max_states=20000)" in err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["landmarks", "gym:Blackjack-v1"], "TARGET gym:Blackjack-v1: this needs a model target"),
        (["show", "gym:Blackjack-v1"], "TARGET gym:Blackjack-v1: this needs a model target"),
        (["run", "gym:MiniGrid-Empty-5x5-v0"], "use the TARGET minigrid:MiniGrid-Empty-5x5-v0"),
    ],
)
def test_cli_errors_point_to_the_fix(
    args: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """Probe F7: one line that says what to write instead."""
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err


def test_learn_on_a_raw_minigrid_env_points_to_the_target() -> None:
    import gymnasium

    from landmark_rl.agents import learn

    env = gymnasium.make("MiniGrid-Empty-5x5-v0")
    with pytest.raises(LandmarkRLError, match="use the TARGET minigrid:MiniGrid-Empty-5x5-v0 "):
        learn(env, "sarsa_lambda", episodes=2)
    env.close()


def test_gym_target_of_an_unregistered_minigrid_id_points_to_minigrid(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Without ``import minigrid`` gymnasium does not know the MiniGrid ids (the CLI's case)."""
    import gymnasium

    from landmark_rl.agents.api import make_gym_env

    def unknown(env_id: str, **kwargs: object) -> None:
        raise gymnasium.error.NameNotFound("Environment `MiniGrid-Empty-5x5` doesn't exist.")

    monkeypatch.setattr(gymnasium, "make", unknown)
    with pytest.raises(
        LandmarkRLError, match="doesn't exist; for a MiniGrid layout use the TARGET"
    ):
        make_gym_env("gym:MiniGrid-Empty-5x5-v0")


def test_cli_show_card_prints_values_not_roles(capsys: pytest.CaptureFixture[str]) -> None:
    """Probe F11: the card is text; the cap reads 20 000, not a raw Sphinx role."""
    assert main(["show", "minigrid:MiniGrid-Empty-5x5-v0", "--card"]) == 0
    out = capsys.readouterr().out
    assert "default 20 000" in out
    assert ":data:" not in out and ":attr:" not in out


def test_cli_show_episodes_needs_identify(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["show", "minigrid:MiniGrid-Empty-5x5-v0", "--episodes", "50"]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert err == "error: --episodes is an option of --identify mdd|ddcf; give both or neither"
    assert captured.out == ""  # refused before any work


def test_cli_show_says_nothing_identified(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Probe F11: no landmark identified gives words, not ``precision nan``."""
    import types

    import landmark_rl.agents

    def learn_nothing(
        model: object, algorithm: str, episodes: int | None, seed: int, **_: object
    ) -> object:
        return types.SimpleNamespace(landmarks=np.array([], dtype=np.int64), episodes=1)

    monkeypatch.setattr(landmark_rl.agents, "learn", learn_nothing)
    target = "minigrid:MiniGrid-LavaCrossingS9N1-v0"
    assert main(["show", target, "--identify", "ddcf", "--episodes", "1"]) == 0
    out = capsys.readouterr().out
    model = load_target(target)  # goals left out, as run and the report count recall
    truth = len(np.setdiff1d(model.landmark_observations, model.goal_observations))
    assert (
        f"DDCF (paper preset, seed 0, 1 episode): nothing identified "
        f"({truth} ground-truth landmarks" in out
    )
    assert "nan" not in out


def test_cli_counts_use_singulars(capsys: pytest.CaptureFixture[str]) -> None:
    """Probe F11: "1 goal state", never "1 goal states"."""
    import re

    from landmark_rl.cli.options import plural

    assert (plural(1, "run"), plural(0, "run"), plural(2, "run")) == ("1 run", "0 runs", "2 runs")
    assert main(["show", "four_rooms"]) == 0  # one goal state
    header = capsys.readouterr().out.splitlines()[0]
    assert "1 goal state" in header
    assert re.search(r"(?<![0-9])1 [a-z ]+s\b", header) is None, header
