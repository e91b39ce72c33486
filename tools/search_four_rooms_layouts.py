"""Search four_rooms layouts that fit Table 1 exactly, then rank them by the two baselines.

SPEC §2: match Table 1 exactly (404 states, 4 actions, 40 observations, 4 landmark states by the
place rule, computed from the built model), stay true to the text (Sutton's four rooms: one
vertical wall, a horizontal wall on each side of it, one doorway between each pair of adjacent
rooms, the goal in a doorway, start uniformly in the westernmost rooms), then prefer the layout
whose Sarsa(λ) and SarsaLandmark (84.54 / 71.25 over 2000 episodes) come closest (score
|log(ours/paper)| summed over the two). MDD and DDCF are never run here.

Search space: a 23×23 grid (outer wall included; 21×21 inside, so one vertical and two
horizontal walls with four single-cell doorways leave exactly 404 free cells); the vertical wall
at column ``cv``, the west horizontal wall at row ``rw``, the east one at row ``re``; one doorway
on the vertical wall above both horizontal walls (north rooms), one below or between them, one on
each horizontal wall; the goal is one of the four doorways. Layouts are drawn uniformly at random
(``--samples``); the Table 1 check uses the fast observation codes of
``search_zigzag_layouts.py`` and every match is rebuilt by the project's builder.

Usage::

    PYTHONPATH=src .venv/bin/python tools/search_four_rooms_layouts.py --samples 200000 --seeds 2
"""

from __future__ import annotations

import argparse
import json
import math
import random
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from search_zigzag_layouts import observation_codes

from landmark_rl.domains.mapfile import MapError, build_grid_pomdp, parse_map

TARGET = (404, 40, 4)
PAPER = {"sarsa_lambda": 84.54, "sarsa_landmark": 71.25}
SIZE = 23
HEADER = "name: four_rooms\nrewards: goal=1.0 step=-0.01\nstart: west\ndiscount: 0.9\nmap:\n"


def grid_of(cv: int, rw: int, re: int, doors: list[tuple[int, int]], goal: tuple[int, int]):
    grid = np.full((SIZE, SIZE), ".")
    grid[0, :] = grid[-1, :] = grid[:, 0] = grid[:, -1] = "#"
    grid[1:-1, cv] = "#"
    grid[rw, 1:cv] = "#"
    grid[re, cv + 1 : -1] = "#"
    for cell in doors:
        grid[cell] = "D"
    grid[goal] = "G"
    return grid


def sample(rng: random.Random, columns=None):
    cv = rng.choice(columns) if columns else rng.randrange(3, SIZE - 3)
    rw = rng.randrange(3, SIZE - 3)
    re = rng.randrange(3, SIZE - 3)
    top = min(rw, re)
    north = (rng.randrange(1, top), cv)
    south = (rng.randrange(top + 1, SIZE - 1), cv)
    west = (rw, rng.randrange(1, cv))
    east = (re, rng.randrange(cv + 1, SIZE - 1))
    doors = [north, south, west, east]
    return cv, rw, re, doors, rng.choice(doors)


def fast_check(grid) -> bool:
    wall = grid == "#"
    codes = observation_codes(wall)
    free = ~wall
    if int(free.sum()) != TARGET[0]:
        return False
    inner = free & (grid != "G")
    values, mult = np.unique(codes[inner], return_counts=True)
    return len(values) + 1 == TARGET[1] and int((mult == 1).sum()) + 1 == TARGET[2]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--samples", type=int, default=200_000)
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--episodes", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--evaluate", type=int, default=300, help="matches to run learners on")
    parser.add_argument("--out", default="four_rooms_search.json")
    parser.add_argument(
        "--columns", type=int, nargs="*", help="vertical wall columns to draw from (default all)"
    )
    args = parser.parse_args()
    rng = random.Random(args.seed)
    started = time.perf_counter()
    matches: dict[str, dict] = {}
    for _ in range(args.samples):
        cv, rw, re, doors, goal = sample(rng, args.columns)
        grid = grid_of(cv, rw, re, doors, goal)
        if not fast_check(grid):
            continue
        text = HEADER + "\n".join("".join(row) for row in grid) + "\n"
        if text in matches:
            continue
        try:
            model = build_grid_pomdp(parse_map(text))
        except MapError:
            continue
        got = (model.n_states, model.n_actions, model.n_observations, len(model.landmark_states))
        assert got == (TARGET[0], 4, TARGET[1], TARGET[2]), got
        pos = model.layout.positions
        lm_cells = [tuple(int(x) for x in pos[s]) for s in model.landmark_states]
        on_doors = sum(grid[cell] in "DG" for cell in lm_cells)
        matches[text] = {
            "cv": cv,
            "rw": rw,
            "re": re,
            "doors": doors,
            "goal": goal,
            "landmarks": lm_cells,
            "landmarks_on_doorways": on_doors,
        }
    print(
        f"{args.samples} samples in {time.perf_counter() - started:.0f} s: {len(matches)} exact "
        f"matches; all landmarks on doorways: "
        f"{sum(m['landmarks_on_doorways'] == 4 for m in matches.values())}",
        flush=True,
    )
    from landmark_rl.agents import learn
    from landmark_rl.agents.params import LearningParams

    params = LearningParams(trace_cutoff=0.0)
    rows = []
    for text, info in list(matches.items())[: args.evaluate]:
        model = build_grid_pomdp(parse_map(text))
        row = dict(info, map=text)
        for alg in PAPER:
            row[alg] = float(
                np.mean(
                    [
                        learn(
                            model, alg, episodes=args.episodes, seed=s, params=params
                        ).steps.mean()
                        for s in range(args.seeds)
                    ]
                )
            )
        row["score"] = sum(abs(math.log(row[a] / PAPER[a])) for a in PAPER)
        rows.append(row)
    rows.sort(key=lambda r: r["score"])
    Path(args.out).write_text(json.dumps(rows))
    for r in rows[:15]:
        print(
            f"score {r['score']:.3f} Sarsa(λ) {r['sarsa_lambda']:.1f} SarsaLandmark "
            f"{r['sarsa_landmark']:.1f} cv={r['cv']} rw={r['rw']} re={r['re']} doors={r['doors']} "
            f"goal={r['goal']} landmarks={r['landmarks']}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
