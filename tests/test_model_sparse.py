"""The sparse FinitePOMDP (issue 17): the same model from dense, per-action sparse and triple
input; kernel arrays byte-identical to the former dense construction; dense arrays refused past
the cap with one line; a 50 000-state map loads and learns without anything of size S × S."""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import numpy as np
import pytest
from scipy.sparse import csr_matrix

from landmark_rl import figures
from landmark_rl.domains import DOMAIN_NAMES, load_domain
from landmark_rl.domains.generator import room_lattice_text
from landmark_rl.domains.mapfile import (
    MOVES,
    load_map,
    parse_map,
    wall_distance_grid,
    wall_distances,
)
from landmark_rl.errors import LandmarkRLError
from landmark_rl.io.reader import read_pomdp
from landmark_rl.model import (
    MAX_DENSE_ENTRIES,
    FinitePOMDP,
    ModelError,
    observation_adjacency,
)
from small_models import corridor

REPO = Path(__file__).resolve().parents[1]
CORPUS = Path(__file__).resolve().parents[2] / "shared" / "pomdp-corpus"
EXAMPLES = REPO / "examples"


def _corpus() -> list[str]:
    return sorted(p.name for p in CORPUS.glob("*.[Pp][Oo][Mm][Dd][Pp]")) if CORPUS.is_dir() else []


def _dense_csr_cumulative(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The former construction of the kernels' CSR rows from a dense matrix, row by row."""
    positive = matrix > 0
    ptr = np.zeros(matrix.shape[0] + 1, dtype=np.int64)
    np.cumsum(positive.sum(axis=1), out=ptr[1:])
    rows, cols = np.nonzero(positive)
    probs = matrix[rows, cols]
    cum = np.empty_like(probs)
    for r in range(matrix.shape[0]):
        lo, hi = ptr[r], ptr[r + 1]
        if hi > lo:
            c = np.cumsum(probs[lo:hi])
            cum[lo:hi] = c / c[-1]
            cum[hi - 1] = 1.0
    return ptr, cols.astype(np.int64), cum


def _dense_kernel_arrays(model: FinitePOMDP) -> list[np.ndarray]:
    """The arrays of KernelArrays as the dense model built them before the sparse storage."""
    A, S, n_obs = model.n_actions, model.n_states, model.n_observations
    T_sa = np.transpose(model.transitions, (1, 0, 2)).reshape(S * A, S)
    trans_ptr, trans_next, trans_cum = _dense_csr_cumulative(T_sa)
    rows = np.repeat(np.arange(S * A), np.diff(trans_ptr))
    if model.rewards.ndim == 3:
        trans_reward = model.rewards[rows % A, rows // A, trans_next].astype(np.float64)
        reward_sao = np.zeros((0, 0, 0, 0))
    else:
        trans_reward = np.zeros(len(trans_next))
        reward_sao = np.ascontiguousarray(model.rewards)
    O_sa = np.transpose(model.observations, (1, 0, 2)).reshape(S * A, n_obs)
    obs_ptr, obs_id, obs_cum = _dense_csr_cumulative(O_sa)
    _, start_states, start_cum = _dense_csr_cumulative(model.start[None, :])
    init = _dense_csr_cumulative(model.observations[0])
    return [trans_ptr, trans_next, trans_cum, trans_reward, obs_ptr, obs_id, obs_cum, reward_sao,
            start_states, start_cum, *init, model.terminal, model.goal]  # fmt: skip


def _assert_bytes_equal(arrays, expected) -> None:
    for i, (got, want) in enumerate(zip(arrays, expected, strict=True)):
        want = np.asarray(want)
        assert got.dtype == want.dtype and got.shape == want.shape, f"array {i}"
        assert got.tobytes() == want.tobytes(), f"array {i} differs"


def _models():
    for name in DOMAIN_NAMES:
        yield pytest.param(lambda name=name: load_domain(name), id=name)
    yield pytest.param(lambda: load_map(EXAMPLES / "two_rooms.map"), id="two_rooms.map")
    yield pytest.param(lambda: read_pomdp(EXAMPLES / "two_rooms.POMDP"), id="two_rooms.POMDP")
    for name in _corpus():
        yield pytest.param(lambda name=name: read_pomdp(CORPUS / name), id=name)


@pytest.mark.parametrize("make", list(_models()))
def test_kernel_arrays_are_byte_identical_to_the_dense_construction(make):
    model = make()
    _assert_bytes_equal(model.kernel_arrays[3:], _dense_kernel_arrays(model))


@pytest.mark.parametrize("make", list(_models()))
def test_sparse_ground_truth_equals_the_dense_computation(make):
    model = make()
    emission = (model.observations > 0).any(axis=0)
    n_places = int(model.places.max()) + 1
    place_emits = np.zeros((n_places, model.n_observations), dtype=bool)
    np.logical_or.at(place_emits, model.places, emission)
    landmarks = np.flatnonzero(place_emits.sum(axis=0) == 1)
    np.testing.assert_array_equal(model.emission, emission)
    np.testing.assert_array_equal(model.landmark_observations, landmarks)
    mask = np.zeros(model.n_observations, dtype=bool)
    mask[landmarks] = True
    np.testing.assert_array_equal(model.landmark_states, np.flatnonzero(emission[:, mask].any(1)))
    np.testing.assert_array_equal(
        model.goal_observations, np.flatnonzero(emission[model.goal].any(axis=0))
    )
    emit = emission.astype(np.float64)
    emit[model.terminal] = 0.0
    graph = np.zeros((model.n_observations,) * 2, dtype=bool)
    for a in range(model.n_actions):
        reach = (model.transitions[a] > 0).astype(np.float64)
        follow = (model.observations[a] > 0).astype(np.float64)
        graph |= (emit.T @ reach @ follow) > 0
    np.testing.assert_array_equal(model.observation_graph, graph)
    np.testing.assert_array_equal(observation_adjacency(model).toarray(), graph)


def _random_dense(seed: int, S: int = 9, A: int = 3, O: int = 4, by_obs: bool = False):
    rs = np.random.default_rng(seed)
    T = rs.random((A, S, S)) * (rs.random((A, S, S)) < 0.3)
    T[:, :, 0] += 0.05
    T /= T.sum(axis=2, keepdims=True)
    Ob = rs.random((A, S, O)) * (rs.random((A, S, O)) < 0.5)
    Ob[:, :, 1] += 0.1
    Ob /= Ob.sum(axis=2, keepdims=True)
    shape = (A, S, S, O) if by_obs else (A, S, S)
    R = rs.normal(size=shape) * (rs.random(shape) < 0.4)
    start = np.full(S, 1.0 / (S - 1))
    start[-1] = 0.0
    terminal = np.eye(S, dtype=bool)[-1]
    return T, Ob, R, start, terminal


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("by_obs", [False, True])
def test_dense_sparse_and_triple_input_give_the_same_model(seed, by_obs):
    T, Ob, R, start, terminal = _random_dense(seed, by_obs=by_obs)
    A = T.shape[0]
    dense = FinitePOMDP(T, Ob, R, start, terminal)
    np.testing.assert_array_equal(dense.transitions, T)
    np.testing.assert_array_equal(dense.observations, Ob)
    np.testing.assert_array_equal(dense.rewards, R)
    models = [dense, dense.replace(name="copy")]
    if not by_obs:
        per_action = [[csr_matrix(X[a]) for a in range(A)] for X in (T, Ob, R)]
        models.append(FinitePOMDP(*per_action, start, terminal))
    # Triples with every positive probability split in two halves: duplicates are summed.
    t_idx = np.nonzero(T)
    o_idx = np.nonzero(Ob)
    r_idx = np.nonzero(R)
    split = FinitePOMDP.from_triples(
        T.shape[1], A, Ob.shape[2],
        transitions=(*(np.tile(i, 2) for i in t_idx), np.tile(T[t_idx] / 2, 2)),
        observations=(*o_idx, Ob[o_idx]),
        rewards=(*r_idx, R[r_idx]),
        reward_depends_on_observation=by_obs,
        start=start, terminal=terminal,
    )  # fmt: skip
    for model in models:
        _assert_bytes_equal(model.kernel_arrays[3:], dense.kernel_arrays[3:])
        assert model.fingerprint == dense.fingerprint
        assert model.max_abs_reward == float(np.abs(R).max())
    # Halves summed may differ from the original in the last bit; the model is the same.
    np.testing.assert_allclose(split.transitions, T, rtol=1e-15, atol=0)
    np.testing.assert_array_equal(split.rewards, R)
    a, s, s2 = 1, 2, 0
    expected = R[a, s, s2, 3] if by_obs else R[a, s, s2]
    assert dense.reward(a, s, s2, 3) == expected


def test_triples_out_of_range_or_negative_are_refused_with_one_line():
    ok = dict(start=[1.0, 0.0], terminal=[False, True])
    obs = ([0, 0], [0, 1], [0, 0], [1.0, 1.0])
    with pytest.raises(ModelError, match=r"transitions: index 2 on axis 2") as caught:
        FinitePOMDP.from_triples(
            2, 1, 1, transitions=([0, 0], [0, 1], [2, 1], [1.0, 1.0]), observations=obs, **ok
        )
    assert "\n" not in str(caught.value)
    with pytest.raises(ModelError, match=r"transitions\[0, 0, 0\] = -0.5 is negative"):
        FinitePOMDP.from_triples(
            2, 1, 1, transitions=([0, 0, 0], [0, 0, 1], [0, 1, 1], [-0.5, 1.5, 1.0]),
            observations=obs, **ok,
        )  # fmt: skip
    with pytest.raises(ModelError, match=r"transition row \(action 0, state 0\) sums to 0.5"):
        FinitePOMDP.from_triples(
            2, 1, 1, transitions=([0, 0], [0, 1], [1, 1], [0.5, 1.0]), observations=obs, **ok
        )


def test_dense_arrays_are_refused_past_the_cap_with_one_line():
    n = 3000  # 2 · 3000² = 18 M entries > 2²⁴
    assert 2 * n * n > MAX_DENSE_ENTRIES
    model = corridor(n)
    for attribute in ("transitions", "rewards"):
        with pytest.raises(ModelError, match="MAX_DENSE_ENTRIES") as caught:
            getattr(model, attribute)
        assert "\n" not in str(caught.value) and "sparse" in str(caught.value)
    # Everything the learners and ground truth need still works, from the sparse form.
    assert model.kernel_arrays.trans_next[0] == 1
    assert len(model.landmark_observations) == n
    # from the n - 1 acting states: n - 1 steps east, n - 2 west and the wall bump at state 0
    assert model.observation_graph_matrix.nnz == 2 * n - 2
    assert model.transition_matrix(1)[5, 4] == 1.0
    assert model.fingerprint != corridor(n - 1).fingerprint


def test_figures_refuse_a_model_past_their_size_with_one_line(monkeypatch):
    model = load_domain("zigzag")
    monkeypatch.setattr(figures, "MAX_FIGURE_STATES", model.n_states - 1)
    for draw in (figures.domain_figure, figures.observation_graph_figure):
        with pytest.raises(LandmarkRLError, match="MAX_FIGURE_STATES") as caught:
            draw(model)
        assert "\n" not in str(caught.value)


@pytest.mark.parametrize("name", ["four_rooms", "zigzag", "virtual_office", "large_landmark_grid"])
def test_wall_distance_grid_equals_the_ray_walk(name):
    model = load_domain(name)
    assert model.layout is not None
    wall = np.array([[ch == "#" for ch in row] for row in model.layout.cells])
    grid = wall_distance_grid(wall)
    for r, c in model.layout.positions[::7]:
        expected = wall_distances(lambda y, x: bool(wall[y, x]), int(r), int(c))
        assert tuple(grid[:, r, c]) == expected


def test_room_lattice_has_the_documented_size():
    text = room_lattice_text(100)
    grid_rows = text.split("map:\n")[1].splitlines()
    assert len(grid_rows) == 1001 and {len(row) for row in grid_rows} == {1001}
    model = load_map_text(room_lattice_text(3, seed=5))
    assert model.n_states == 9 * 81 + 2 * 3 * 2
    assert model.n_actions == len(MOVES)
    with pytest.raises(LandmarkRLError, match="rooms must lie in"):
        room_lattice_text(0)


def load_map_text(text: str) -> FinitePOMDP:
    from landmark_rl.domains.mapfile import build_grid_pomdp

    return build_grid_pomdp(parse_map(text))


def test_a_50k_state_map_loads_and_learns_without_s_squared_memory(tmp_path):
    from landmark_rl.agents import LearningParams, learn

    path = tmp_path / "grid.map"
    path.write_text(room_lattice_text(25), encoding="utf-8")
    learn(load_domain("four_rooms"), "sarsa_landmark_ddcf", episodes=1, seed=0)  # compile first
    tracemalloc.start()
    try:
        model = load_map(path)
        result = learn(
            model, "sarsa_landmark_ddcf", episodes=3, seed=0, params=LearningParams(max_steps=2000)
        )
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    S = model.n_states
    assert S > 50_000
    assert result.steps.sum() > 0 and len(result.steps) == 3
    # One dense (S, S) float64 array would be 21 GB; the whole load and learning stays far below
    # even one S × S bit matrix (336 MB).
    assert peak < S * S / 8, f"peak {peak / 2**20:.0f} MiB"


def test_a_model_past_the_dense_cap_is_written_from_its_sparse_form(monkeypatch):
    from landmark_rl.io import writer
    from landmark_rl.io.reader import parse_pomdp

    model = load_domain("zigzag")
    dense_text = writer.format_pomdp(model)
    monkeypatch.setattr(writer, "MAX_DENSE_ENTRIES", 1000)  # the sparse path, on a small model
    sparse_text = writer.format_pomdp(model)
    assert sparse_text != dense_text
    again = parse_pomdp(sparse_text)
    _assert_bytes_equal(again.kernel_arrays[3:], model.kernel_arrays[3:])
    np.testing.assert_array_equal(again.rewards, model.rewards)
    assert again.fingerprint == model.fingerprint


def test_discovery_refuses_more_observations_than_its_dense_tables_hold_with_one_line():
    from landmark_rl.discovery.identify import make_identifier

    model = corridor(5000)  # observation = state: (O, O) tables of 25 M entries
    for kind in ("mdd", "ddcf"):
        with pytest.raises(LandmarkRLError, match="MAX_DENSE_ENTRIES") as caught:
            make_identifier(kind, model)
        assert "\n" not in str(caught.value)
