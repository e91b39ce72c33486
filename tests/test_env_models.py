"""Small hand-made models for the environment, figure and CLI tests (helpers, no tests here)."""

from __future__ import annotations

import numpy as np

from landmark_rl.model import FinitePOMDP, GridLayout, ModelNames, Presentation

MOVES = ((-1, 0), (0, 1), (1, 0), (0, -1))  # north, east, south, west


def grid_model(
    cells: tuple[str, ...],
    *,
    phases: int = 1,
    designer: tuple[str, ...] | None = None,
    name: str = "tiny_grid",
) -> FinitePOMDP:
    """A deterministic grid world on ``cells``; observation = which neighbours are walls.

    ``G`` cells are goals (terminal, each with its own observation), ``S`` cells are the start,
    ``#`` walls; every other character is a free cell. With ``phases > 1`` the grid is copied per
    phase (phase p observes ``p`` in its observation name) and the agent moves to the next phase
    when it steps onto a ``B`` cell; goals exist in the last phase only. ``designer`` lists
    observation names to give as the designer landmark set.
    """
    free = [(r, c) for r, row in enumerate(cells) for c, ch in enumerate(row) if ch != "#"]
    states: list[tuple[int, int, int]] = []
    for p in range(phases):
        for r, c in free:
            if cells[r][c] == "G" and p < phases - 1:
                continue
            states.append((p, r, c))
    index = {s: i for i, s in enumerate(states)}
    n = len(states)

    def is_wall(r: int, c: int) -> bool:
        return not (0 <= r < len(cells) and 0 <= c < len(cells[r])) or cells[r][c] == "#"

    obs_names: list[str] = []
    obs_of = []
    for p, r, c in states:
        if cells[r][c] == "G":
            key = f"goal@{r},{c}"
        else:
            key = f"p{p}:" + "".join("1" if is_wall(r + dr, c + dc) else "0" for dr, dc in MOVES)
        if key not in obs_names:
            obs_names.append(key)
        obs_of.append(obs_names.index(key))
    T = np.zeros((4, n, n))
    terminal = np.array([cells[r][c] == "G" for _, r, c in states])
    for i, (p, r, c) in enumerate(states):
        for a, (dr, dc) in enumerate(MOVES):
            if terminal[i]:
                T[a, i, i] = 1.0
                continue
            r2, c2 = (r, c) if is_wall(r + dr, c + dc) else (r + dr, c + dc)
            p2 = min(p + 1, phases - 1) if cells[r2][c2] == "B" else p
            if cells[r2][c2] == "G" and p2 < phases - 1:
                r2, c2 = r, c
            T[a, i, index[(p2, r2, c2)]] = 1.0
    O = np.zeros((4, n, len(obs_names)))
    O[:, np.arange(n), obs_of] = 1.0
    R = np.full((4, n, n), -0.01)
    R[:, :, terminal] = 1.0
    start = np.array([cells[r][c] == "S" and p == 0 for p, r, c in states], dtype=float)
    start /= start.sum()
    layout = GridLayout(
        cells=cells,
        positions=np.array([(r, c) for _, r, c in states]),
        phase=np.array([p for p, _, _ in states]) if phases > 1 else None,
    )
    return FinitePOMDP(
        transitions=T,
        observations=O,
        rewards=R,
        start=start,
        terminal=terminal,
        discount=0.9,
        names=ModelNames(actions=("north", "east", "south", "west"), observations=obs_names),
        presentation=Presentation(name=name, layout=layout),
        designer_landmarks=None
        if designer is None
        else tuple(obs_names.index(d) for d in designer),
    )


#: Two rooms joined by a doorway; the goal in the east room.
TWO_ROOMS = (
    "#######",
    "#SS#..#",
    "#SSD.G#",
    "#######",
)


def two_rooms() -> FinitePOMDP:
    return grid_model(TWO_ROOMS)


def noisy_chain(seed: int = 0) -> FinitePOMDP:
    """A random 6-state, 3-action, 4-observation POMDP without layout; rewards R[a, s, s2, o]."""
    rng = np.random.default_rng(seed)
    n_s, n_a, n_o = 6, 3, 4
    T = rng.random((n_a, n_s, n_s)) * (rng.random((n_a, n_s, n_s)) < 0.6)
    T[:, :, 0] += 1e-3  # every row has an outcome
    T[:, 5, :] = 0.0
    T[:, 5, 5] = 1.0  # state 5: terminal goal
    T /= T.sum(axis=2, keepdims=True)
    O = rng.random((n_a, n_s, n_o)) + 0.1
    O[:, 5, :] = 0.0
    O[:, 5, 3] = 1.0  # the goal emits observation 3 only
    O[:, :5, 3] = 0.0
    O /= O.sum(axis=2, keepdims=True)
    R = rng.normal(size=(n_a, n_s, n_s, n_o))
    start = np.array([0.5, 0.3, 0.2, 0, 0, 0])
    terminal = np.zeros(n_s, dtype=bool)
    terminal[5] = True
    return FinitePOMDP(T, O, R, start, terminal, presentation=Presentation("noisy_chain"))
