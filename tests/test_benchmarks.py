"""The benchmarks' own machinery: the roofline's counting twin, the floors, where they write.

The numbers of ``make bench`` rest on these: the counting twin must count exactly the
reference's Q additions (and those that change a value), the floors must simulate the kernels'
episodes, and no benchmark may write into the checkout unless told to.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

BENCHMARKS = Path(__file__).resolve().parent.parent / "benchmarks"
sys.path.insert(0, str(BENCHMARKS))

import kernel_floor  # noqa: E402
import reproduce  # noqa: E402
import roofline  # noqa: E402
import size_sweep  # noqa: E402

from landmark_rl.agents import LearningParams  # noqa: E402
from landmark_rl.agents.kernels import run_with_params  # noqa: E402
from landmark_rl.agents.params import RULE_SARSA_LAMBDA, RULE_SARSA_LANDMARK  # noqa: E402
from landmark_rl.agents.reference import reference_run  # noqa: E402
from landmark_rl.domains import load_domain  # noqa: E402
from landmark_rl.experiments import load_packaged_spec  # noqa: E402
from landmark_rl.model import FinitePOMDP, Presentation  # noqa: E402

RULES = (RULE_SARSA_LAMBDA, RULE_SARSA_LANDMARK)


def small_pomdp(seed: int) -> FinitePOMDP:
    """Stochastic transitions and observations, a rare goal: long episodes, revisited pairs."""
    rs = np.random.default_rng(seed)
    A, S, O = 3, 6, 4
    T = rs.random((A, S, S)) + 0.05
    T[:, :, S - 1] = 0.01
    T[:, S - 1, :] = 0.0
    T[:, S - 1, S - 1] = 1.0
    T /= T.sum(axis=2, keepdims=True)
    Ob = rs.random((A, S, O)) + 1e-3
    Ob /= Ob.sum(axis=2, keepdims=True)
    R = np.zeros((A, S, S))  # 0 off the goal: δ = 0 until Q moves, additions that change nothing
    R[:, :, S - 1] = 1.0
    terminal = np.zeros(S, dtype=bool)
    terminal[S - 1] = True
    start = np.r_[np.ones(S - 1), 0.0] / (S - 1)
    return FinitePOMDP(T, Ob, R, start, terminal, presentation=Presentation(f"small{seed}"))


@pytest.fixture(scope="module")
def four_rooms():
    return load_domain("four_rooms")


@pytest.mark.parametrize("rule", RULES)
@pytest.mark.parametrize("cutoff", [0.0, 1e-6])
def test_counting_twin_counts_exactly_the_references_additions(four_rooms, rule, cutoff):
    params = LearningParams(max_steps=400, trace_cutoff=cutoff)
    epsilons = params.epsilons(2000)[:3]
    mask = four_rooms.designer_landmark_mask
    counts: dict[str, int] = {}
    steps, _, _, q_ref = reference_run(
        four_rooms, rule, params, mask, epsilons, np.random.default_rng(5), counts=counts
    )
    twin_steps, additions, changed, q = roofline.counting_run(
        four_rooms, rule, params, mask, epsilons, 5
    )
    np.testing.assert_array_equal(twin_steps, steps)
    np.testing.assert_array_equal(q.view(np.int64), q_ref.view(np.int64))
    assert (additions, changed) == (counts["additions"], counts["changed_additions"])
    assert 0 < changed <= additions


@pytest.mark.parametrize("seed", range(4))
def test_counting_twin_on_random_pomdps_and_unchanged_additions_exist(seed):
    # Reward 0 off the goal: until the goal's value spreads, δ = 0 and the additions change
    # nothing, so the "changed" count is strictly below the additions performed.
    model = small_pomdp(seed)
    params = LearningParams(alpha=0.5, gamma=0.95, lam=0.9, max_steps=300)
    epsilons = params.epsilons(40)
    landmark = np.array([True, False, False, False])
    for rule in RULES:
        counts: dict[str, int] = {}
        _, _, _, q_ref = reference_run(
            model, rule, params, landmark, epsilons, np.random.default_rng(seed), counts=counts
        )
        _, additions, changed, q = roofline.counting_run(
            model, rule, params, landmark, epsilons, seed
        )
        np.testing.assert_array_equal(q.view(np.int64), q_ref.view(np.int64))
        assert (additions, changed) == (counts["additions"], counts["changed_additions"])
        assert changed < additions


def test_floor_runs_the_kernels_episodes_on_a_fixed_q(four_rooms):
    # On a Q that learning cannot move (|Q| ≥ 0.1 and α = 1e-300: every addition rounds to
    # nothing) a kernel's episodes are the floor's; the rounding makes ties.
    params = LearningParams(alpha=1e-300, max_steps=300)
    rs = np.random.default_rng(0)
    q = -0.1 - np.round(rs.random((four_rooms.n_observations, four_rooms.n_actions)), 1)
    epsilons = params.epsilons(200)[:20]
    mask = four_rooms.designer_landmark_mask
    empty = np.empty(0, dtype=np.int64)
    for rule in RULES:
        learned = q.copy()
        batch = run_with_params(
            four_rooms, rule, params, learned, mask, epsilons, np.random.default_rng(3)
        )
        floor_steps = kernel_floor.floor_kernel(
            np.random.default_rng(3), four_rooms.kernel_arrays, mask, q.reshape(-1), epsilons,
            rule, params.alpha, params.gamma, params.lam, params.max_steps, 0.0, empty, empty,
        )[0]  # fmt: skip
        np.testing.assert_array_equal(floor_steps, batch.steps)
        np.testing.assert_array_equal(learned, q)


def test_roofline_adds_the_additions_to_the_floor():
    # 100 M steps/s is 10 ns a step; 20 additions at 0.5 ns add 10 ns: 50 M steps/s.
    assert roofline.roofline_steps_per_second(100e6, 20.0, 0.5) == pytest.approx(50e6)
    assert roofline.addition_cost_ns(n=16, repeats=1000, trials=1) > 0.0


def test_size_sweep_writes_its_plot_only_into_a_temporary_directory(tmp_path, monkeypatch):
    lengths = []

    def fake_measure(rooms, episodes, max_steps=size_sweep.MAX_STEPS):
        lengths.append(max_steps)
        states = 404 if rooms == 0 else size_sweep.states_of(rooms)
        return {
            "name": "four_rooms" if rooms == 0 else f"{rooms}x{rooms} rooms", "rooms": rooms,
            "states": states, "observations": 40, "load_seconds": 0.1, "base_mib": 1.0,
            "load_peak_mib": 1.0, "peak_mib": 1.0, "episodes": episodes,
            "steps": episodes * max_steps, "mean_episode_steps": float(max_steps),
            "steps_per_second": 1e6, "identification_seconds_per_episode": 1e-3,
            "learn_wall_seconds": 1.0,
        }  # fmt: skip

    before = sorted(p for p in BENCHMARKS.rglob("*") if "__pycache__" not in p.parts)
    monkeypatch.setattr(size_sweep, "measure", fake_measure)
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    assert size_sweep.main(["--max-states", "20000", "--episodes", "2"]) == 0
    after = sorted(p for p in BENCHMARKS.rglob("*") if "__pycache__" not in p.parts)
    assert after == before, "the size sweep wrote into the checkout"
    (made,) = tmp_path.glob("size-sweep-*")
    assert sorted(p.name for p in made.iterdir()) == ["size_sweep.png", "size_sweep.svg"]
    # Every map, four_rooms included, at the same episode length.
    assert set(lengths) == {size_sweep.MAX_STEPS} and len(lengths) == 4


def test_size_sweep_learns_every_map_at_the_same_episode_length():
    row = size_sweep.measure(0, 2, max_steps=30)
    assert row["steps"] == 2 * 30  # ε = 1 on four_rooms: both episodes truncated at 30 steps
    assert row["mean_episode_steps"] == 30.0


def test_reproduce_estimate_counts_every_entrys_runs_and_its_oracle_runs():
    spec = load_packaged_spec("paper")
    rows = []
    for domain in spec.domains:
        for algorithm in spec.algorithms:
            with_oracles = algorithm in reproduce.oracle_entries(spec)
            rows.append(
                {
                    "domain": domain, "algorithm": algorithm, "cpu_seconds": 3.0 if
                    with_oracles else 1.0, "oracle_cpu_seconds": 2.0 if with_oracles else 0.0,
                    "has_oracles": with_oracles,
                }
            )  # fmt: skip
    n_oracle = sum(
        reproduce.has_oracles(spec, run)
        for a in reproduce.oracle_entries(spec)
        for run in range(spec.runs_of(a))
    ) * len(spec.domains)
    expected = sum(spec.runs_of(a) for a in spec.algorithms) * len(spec.domains) + 2 * n_oracle
    assert reproduce.estimate_cpu(rows, spec) == pytest.approx(expected)
    assert reproduce.sample_runs(50, 1) == [0]
    assert reproduce.sample_runs(50, 3) == [0, 24, 49]
    assert reproduce.sample_runs(20, 50) == list(range(20))
