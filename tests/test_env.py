"""The Gymnasium environment over FinitePOMDP: API conformance, sampling, steps, renders."""

from __future__ import annotations

import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st

import landmark_rl
from landmark_rl.env import MAX_EPISODE_STEPS, FinitePOMDPEnv, register_domains
from landmark_rl.errors import LandmarkRLError
from test_env_models import TWO_ROOMS, noisy_chain, two_rooms

NORTH, EAST, SOUTH, WEST = range(4)


def _domains():
    from landmark_rl import domains

    return domains


def _reference_draw(rng: np.random.Generator, probabilities: np.ndarray) -> int:
    """The sampling protocol, written against the dense row (not the kernel arrays)."""
    support = np.flatnonzero(probabilities > 0)
    if len(support) == 1:
        return int(support[0])
    u = rng.random()
    cumulative = np.cumsum(probabilities[support])
    cumulative /= cumulative[-1]
    for index, c in zip(support[:-1], cumulative[:-1], strict=True):
        if u < c:
            return int(index)
    return int(support[-1])


# ------------------------------------------------------------------ conformance
@pytest.mark.parametrize("make_model", [two_rooms, noisy_chain])
def test_check_env_passes_on_hand_made_models(make_model):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "no spec: cannot test other render modes"
        check_env(FinitePOMDPEnv(make_model(), render_mode="ansi"))


def test_every_registered_domain_passes_check_env():
    domains = _domains()
    for name in domains.DOMAIN_NAMES:
        env = gymnasium.make(domains.GYM_IDS[name])
        assert env.spec.max_episode_steps == MAX_EPISODE_STEPS
        check_env(env.unwrapped, skip_render_check=name != "four_rooms")
        assert env.observation_space.n == env.unwrapped.model.n_observations
        assert env.action_space.n == env.unwrapped.model.n_actions
        env.close()


def test_import_registers_ids_with_entry_point_strings_only(monkeypatch):
    domains = _domains()
    assert landmark_rl is not None
    registry = gymnasium.envs.registration.registry
    for name, env_id in domains.GYM_IDS.items():
        spec = registry[env_id]
        assert spec.entry_point == "landmark_rl.env:FinitePOMDPEnv"
        assert spec.kwargs == {"domain": name}
        assert spec.max_episode_steps == MAX_EPISODE_STEPS
    assert register_domains() == []  # idempotent: nothing new the second time

    def refuse(name):
        raise AssertionError(f"registration built {name}")

    monkeypatch.setattr(domains, "load_domain", refuse)
    saved = {env_id: registry.pop(env_id) for env_id in domains.GYM_IDS.values()}
    try:
        assert sorted(register_domains()) == sorted(domains.GYM_IDS.values())
    finally:
        registry.update(saved)


def test_constructor_rejects_bad_arguments():
    with pytest.raises(LandmarkRLError, match="exactly one"):
        FinitePOMDPEnv()
    with pytest.raises(LandmarkRLError, match="exactly one"):
        FinitePOMDPEnv(two_rooms(), domain="four_rooms")
    with pytest.raises(LandmarkRLError, match="render_mode"):
        FinitePOMDPEnv(two_rooms(), render_mode="human")
    with pytest.raises(LandmarkRLError, match="FinitePOMDP"):
        FinitePOMDPEnv(model="four_rooms")


# --------------------------------------------------------------------- sampling
def test_seeded_reset_is_deterministic_and_follows_the_protocol():
    model = noisy_chain()
    env = FinitePOMDPEnv(model)
    actions = [0, 2, 1, 1, 0, 2, 2, 1, 0, 0, 1, 2] * 4
    runs = []
    for _ in range(2):
        obs, info = env.reset(seed=7)
        trace = [(obs, info["state"])]
        for a in actions:
            obs, reward, terminated, _, info = env.step(a)
            trace.append((obs, info["state"], reward))
            if terminated:
                break
        runs.append(trace)
    assert runs[0] == runs[1]

    rng = np.random.default_rng(7)  # Gymnasium seeds np_random with the same PCG64 seed sequence
    s = _reference_draw(rng, model.start)
    o = _reference_draw(rng, model.observations[0, s])
    expected = [(o, s)]
    for a in actions:
        s2 = _reference_draw(rng, model.transitions[a, s])
        o = _reference_draw(rng, model.observations[a, s2])
        expected.append((o, s2, float(model.rewards[a, s, s2, o])))
        s = s2
        if model.terminal[s]:
            break
    assert runs[0] == expected


def test_different_seeds_give_different_episodes():
    env = FinitePOMDPEnv(noisy_chain())
    starts = {env.reset(seed=seed)[1]["state"] for seed in range(40)}
    assert starts == {0, 1, 2}  # the three start states of noisy_chain


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), actions=st.lists(st.integers(0, 2), min_size=1, max_size=30))
def test_every_step_is_possible_under_the_model(seed, actions):
    model = noisy_chain()
    env = FinitePOMDPEnv(model)
    obs, info = env.reset(seed=seed)
    s = info["state"]
    assert model.start[s] > 0 and model.observations[0, s, obs] > 0
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        s2 = info["state"]
        assert env.observation_space.contains(obs)
        assert model.transitions[a, s, s2] > 0 and model.observations[a, s2, obs] > 0
        assert reward == model.rewards[a, s, s2, obs]
        assert terminated == bool(model.terminal[s2]) and not truncated
        assert info["success"] == bool(model.goal[s2])
        s = s2
        if terminated:
            break


def test_transition_frequencies_match_the_model():
    model = noisy_chain()
    env = FinitePOMDPEnv(model)
    env.reset(seed=3)
    counts = np.zeros(model.n_states)
    trials = 4000
    for _ in range(trials):
        env.state, env._done = 1, False  # restart from state 1 each time (white-box)
        env.step(2)
        counts[env.state] += 1
    p = model.transitions[2, 1]
    margin = 4 * np.sqrt(p * (1 - p) / trials) + 1e-9
    assert np.all(np.abs(counts / trials - p) <= margin)


# ------------------------------------------------------------------------- steps
def test_step_semantics_on_two_rooms():
    model = two_rooms()
    env = FinitePOMDPEnv(model)
    positions = model.layout.positions

    def at(r, c):
        return int(np.flatnonzero((positions == (r, c)).all(axis=1))[0])

    env.reset(seed=0)
    env.state = at(2, 2)  # the cell west of the doorway
    obs, reward, terminated, truncated, info = env.step(NORTH)
    assert info["state"] == at(1, 2) and reward == pytest.approx(-0.01)
    assert not terminated and not truncated and info["success"] is False
    obs, *_, info = env.step(EAST)  # a wall: stay
    assert info["state"] == at(1, 2)
    assert obs == int(np.argmax(model.observations[EAST, at(1, 2)]))
    env.step(SOUTH)
    for expected in ((2, 3), (2, 4)):
        *_, info = env.step(EAST)
        assert info["state"] == at(*expected)
    obs, reward, terminated, _, info = env.step(EAST)
    assert info["state"] == at(2, 5) and terminated and info["success"] is True
    assert reward == pytest.approx(1.0)
    assert obs in model.goal_observations
    with pytest.raises(LandmarkRLError, match="ended"):
        env.step(WEST)
    env.reset()
    with pytest.raises(LandmarkRLError, match="out of range"):
        env.step(4)
    with pytest.raises(LandmarkRLError, match="integer"):
        env.step(1.5)
    assert env.step(np.int64(EAST))[4]["state"] >= 0  # numpy integers are actions too


def test_step_before_reset_is_an_error():
    with pytest.raises(LandmarkRLError, match="before reset"):
        FinitePOMDPEnv(two_rooms()).step(0)


def test_starts_only_in_start_cells():
    model = two_rooms()
    env = FinitePOMDPEnv(model)
    for seed in range(20):
        _, info = env.reset(seed=seed)
        r, c = model.layout.positions[info["state"]]
        assert TWO_ROOMS[r][c] == "S"


# ---------------------------------------------------------------------- renders
def test_ansi_render_of_a_grid_shows_the_agent_once():
    model = two_rooms()
    env = FinitePOMDPEnv(model, render_mode="ansi")
    _, info = env.reset(seed=1)
    text = env.render()
    lines = text.rstrip("\n").split("\n")
    assert len(lines) == len(TWO_ROOMS)
    assert text.count("@") == 1
    r, c = model.layout.positions[info["state"]]
    assert lines[r][c] == "@"
    assert "G" in text and "#" in text


def test_rgb_render_of_a_grid_has_the_grid_shape_and_a_red_agent():
    model = two_rooms()
    env = FinitePOMDPEnv(model, render_mode="rgb_array")
    _, info = env.reset(seed=1)
    image = env.render()
    height, width = model.layout.shape
    assert image.dtype == np.uint8 and image.shape == (height * 16, width * 16, 3)
    r, c = model.layout.positions[info["state"]]
    centre = image[r * 16 + 8, c * 16 + 8]
    assert centre[0] > 200 and centre[1] < 60 and centre[2] < 60
    env.step(SOUTH)
    assert env.render().shape == image.shape


def test_renders_of_a_model_without_layout():
    model = noisy_chain()
    env = FinitePOMDPEnv(model, render_mode="ansi")
    obs, info = env.reset(seed=2)
    text = env.render()
    assert model.state_names[info["state"]] in text
    assert model.observation_names[obs] in text
    env = FinitePOMDPEnv(model, render_mode="rgb_array")
    env.reset(seed=2)
    image = env.render()
    assert image.dtype == np.uint8 and image.ndim == 3 and image.shape[2] == 3


def test_render_without_mode_returns_none():
    env = FinitePOMDPEnv(two_rooms())
    env.reset(seed=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert env.render() is None


def test_make_by_domain_name_and_time_limit():
    domains = _domains()
    name = domains.DOMAIN_NAMES[0]
    env = gymnasium.make(domains.GYM_IDS[name], render_mode="ansi")
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    assert "@" in env.render() or env.unwrapped.model.layout is None
    assert isinstance(env, gymnasium.wrappers.TimeLimit) or any(
        isinstance(w, gymnasium.wrappers.TimeLimit) for w in _wrappers(env)
    )


def _wrappers(env):
    while isinstance(env, gymnasium.Wrapper):
        yield env
        env = env.env
