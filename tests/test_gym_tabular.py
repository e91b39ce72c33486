"""Gymnasium toy_text envs compiled from their tabular ``P`` into a FinitePOMDP."""

from __future__ import annotations

import numpy as np
import pytest

from landmark_rl import learn
from landmark_rl.agents import LearningParams
from landmark_rl.domains import gym_tabular, load_domain
from landmark_rl.errors import LandmarkRLError
from landmark_rl.model import FinitePOMDP, ModelNames, Presentation
from landmark_rl.targets import load_target

FROZEN_LAKE_4X4 = ("SFFF", "FHFH", "FFFH", "HFFG")
TAXI_MAP = (
    "+---------+",
    "|R: | : :G|",
    "| : | : : |",
    "| : : : : |",
    "| | : | : |",
    "|Y| : |B: |",
    "+---------+",
)
TAXI_LOCS = ((0, 0), (0, 4), (4, 0), (4, 3))


def frozen_lake_by_hand(observe: str = "state") -> FinitePOMDP:
    """FrozenLake-v1 4x4, slippery, from its documented rules: the intended move with
    ``success_rate`` 1/3, either perpendicular one with (1 - 1/3) / 2 (gymnasium's arithmetic:
    not exactly 1/3); H and G end the episode; entering G pays 1."""
    n, A = 16, 4
    moves = {0: (0, -1), 1: (1, 0), 2: (0, 1), 3: (-1, 0)}  # LEFT DOWN RIGHT UP
    T = np.zeros((A, n, n))
    R = np.zeros((A, n, n))
    ends = np.array([c in "HG" for c in "".join(FROZEN_LAKE_4X4)])
    for s in range(n):
        for a in range(A):
            if ends[s]:
                T[a, s, s] = 1.0
                continue
            for b in ((a - 1) % 4, a, (a + 1) % 4):
                r, c = divmod(s, 4)
                dr, dc = moves[b]
                s2 = min(max(r + dr, 0), 3) * 4 + min(max(c + dc, 0), 3)
                T[a, s, s2] += 1.0 / 3.0 if b == a else (1.0 - 1.0 / 3.0) / 2.0
                R[a, s, s2] = 1.0 if FROZEN_LAKE_4X4[s2 // 4][s2 % 4] == "G" else 0.0
    obs = np.arange(n) if observe == "state" else np.arange(n) // 4
    names = (
        tuple(f"s{s}" for s in range(n)) if observe == "state" else ("row0", "row1", "row2", "row3")
    )
    O = np.zeros((A, n, len(names)))
    O[:, np.arange(n), obs] = 1.0
    start = np.zeros(n)
    start[0] = 1.0
    goal = np.array([c == "G" for c in "".join(FROZEN_LAKE_4X4)])
    name = "tabular_FrozenLake-v1" + ("" if observe == "state" else f"+observe_{observe}")
    return FinitePOMDP(
        T, O, R, start, ends, goal=goal, discount=1.0,
        names=ModelNames(tuple(f"s{s}" for s in range(n)), tuple(f"a{a}" for a in range(A)), names),
        presentation=Presentation(
            name, card="Compiled from the tabular model P of a Gymnasium env "
            f"({name}); rules: landmark_rl.domains.gym_tabular.\n",
        ),
    )  # fmt: skip


def taxi_by_hand() -> FinitePOMDP:
    """Taxi-v4 from its documented rules (5x5 grid, walls of the map, pick-up and drop-off);
    a drop-off at the destination ends the episode (+20) and enters the terminal copy of its
    state, as that state is also entered without ending (module docstring's rule)."""

    def encode(row: int, col: int, passenger: int, dest: int) -> int:
        return ((row * 5 + col) * 5 + passenger) * 4 + dest

    n, A = 500, 6
    # The states entered both by a drop-off (ending) and otherwise: taxi and passenger at the
    # destination; their terminal copies follow the 500 states, in state order.
    ending = sorted(encode(*TAXI_LOCS[d], d, d) for d in range(4))
    copy_of = {s: n + i for i, s in enumerate(ending)}
    total = n + len(ending)
    T = np.zeros((A, total, total))
    R = np.zeros((A, total, total))
    terminal = np.zeros(total, dtype=bool)
    terminal[n:] = True
    start = np.zeros(total)
    for row in range(5):
        for col in range(5):
            for passenger in range(5):
                for dest in range(4):
                    s = encode(row, col, passenger, dest)
                    if passenger < 4 and passenger != dest:
                        start[s] += 1
                    for a in range(A):
                        r2, c2, p2, reward, done = row, col, passenger, -1.0, False
                        if a == 0:
                            r2 = min(row + 1, 4)
                        elif a == 1:
                            r2 = max(row - 1, 0)
                        elif a == 2 and TAXI_MAP[1 + row][2 * col + 2] == ":":
                            c2 = min(col + 1, 4)
                        elif a == 3 and TAXI_MAP[1 + row][2 * col] == ":":
                            c2 = max(col - 1, 0)
                        elif a == 4:
                            if passenger < 4 and (row, col) == TAXI_LOCS[passenger]:
                                p2 = 4
                            else:
                                reward = -10.0
                        elif a == 5:
                            if (row, col) == TAXI_LOCS[dest] and passenger == 4:
                                p2, reward, done = dest, 20.0, True
                            elif (row, col) in TAXI_LOCS and passenger == 4:
                                p2 = TAXI_LOCS.index((row, col))
                            else:
                                reward = -10.0
                        s2 = encode(r2, c2, p2, dest)
                        if done:
                            s2 = copy_of[s2]
                        T[a, s, s2] = 1.0
                        R[a, s, s2] = reward
    for s in range(n, total):
        T[:, s, s] = 1.0
    start /= start.sum()
    emits = np.concatenate([np.arange(n), ending])
    O = np.zeros((A, total, n))
    O[:, np.arange(total), emits] = 1.0
    return FinitePOMDP(
        T, O, R, start, terminal, goal=terminal.copy(), discount=1.0,
        names=ModelNames(
            states=tuple(f"s{s}" for s in range(n)) + tuple(f"s{s}_end" for s in ending),
            actions=tuple(f"a{a}" for a in range(A)),
            observations=tuple(f"s{s}" for s in range(n)),
        ),
        presentation=Presentation(
            "tabular_Taxi-v4", card="Compiled from the tabular model P of a Gymnasium env "
            "(tabular_Taxi-v4); rules: landmark_rl.domains.gym_tabular.\n",
        ),
    )  # fmt: skip


@pytest.mark.parametrize(
    ("target", "by_hand"),
    [
        ("gym:FrozenLake-v1", frozen_lake_by_hand),
        ("gym:Taxi-v4", taxi_by_hand),
        ("gym:FrozenLake-v1?observe=row", lambda: frozen_lake_by_hand("row")),
    ],
)
def test_compiled_model_is_the_model_built_by_hand(target, by_hand) -> None:
    compiled, hand = load_target(target), by_hand()
    assert compiled.fingerprint == hand.fingerprint


@pytest.mark.parametrize("algorithm", ["sarsa_landmark_mdd", "sarsa_landmark_ddcf"])
@pytest.mark.parametrize(
    ("target", "by_hand"),
    [("gym:FrozenLake-v1", frozen_lake_by_hand), ("gym:Taxi-v4", taxi_by_hand)],
)
def test_discovery_on_the_compiled_model_is_bit_identical(target, by_hand, algorithm) -> None:
    params = LearningParams(max_steps=200, alpha=0.1)
    runs = [
        learn(model, algorithm, episodes=60, seed=11, params=params)
        for model in (load_target(target), by_hand())
    ]
    a, b = runs
    assert np.array_equal(a.steps, b.steps) and np.array_equal(a.returns, b.returns)
    assert a.q.tobytes() == b.q.tobytes()
    assert np.array_equal(a.landmarks, b.landmarks)
    assert a.discovery is not None and a.steps.sum() > 60  # it ran, and episodes took steps


def test_taxi_goal_and_copies() -> None:
    model = load_domain("tabular_Taxi-v4")
    assert model.n_states == 504 and int(model.goal.sum()) == 4
    # FrozenLake: the holes end episodes as failures, the goal as a success.
    lake = load_target("gym:FrozenLake-v1")
    assert int(lake.terminal.sum()) == 5 and np.flatnonzero(lake.goal).tolist() == [15]


def test_row_observation_hides_the_column() -> None:
    model = load_target("gym:FrozenLake-v1?observe=row")
    assert model.n_observations == 4
    assert model.observation_names == ("row0", "row1", "row2", "row3")
    result = learn(model, "sarsa_lambda", episodes=20, seed=0)
    assert result.q.shape == (4, 4)
    column = load_target("gym:CliffWalking-v1?observe=col")
    assert column.n_observations == 12


@pytest.mark.parametrize(
    ("target", "message"),
    [
        ("gym:FrozenLake-v1?observe=diagonal", "expected one of state, row, col"),
        ("gym:FrozenLake-v1?bins=3", "takes only observe="),
        ("gym:Blackjack-v1", "needs a model target"),
    ],
)
def test_bad_tabular_targets_are_one_line(target, message) -> None:
    with pytest.raises(LandmarkRLError, match=message) as error:
        load_target(target)
    assert "\n" not in str(error.value)


def test_reward_clash_is_refused() -> None:
    import gymnasium

    class Clash(gymnasium.Env):
        observation_space = gymnasium.spaces.Discrete(2)
        action_space = gymnasium.spaces.Discrete(1)

        def __init__(self) -> None:
            # State 0 enters state 1 by two entries that disagree on the reward.
            self.P = {
                0: {0: [(0.5, 1, 0.0, False), (0.5, 1, 1.0, False)]},
                1: {0: [(1.0, 1, 0.0, True)]},
            }
            self.initial_state_distrib = np.array([1.0, 0.0])

    with pytest.raises(LandmarkRLError, match="one reward per"):
        gym_tabular.compile_env(Clash(), "clash")
