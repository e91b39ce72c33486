"""Search zigzag layouts whose doorways alternate top/bottom and that fit Table 1 exactly.

The paper's zigzag (Table 1: 403 states, 40 observations, 4 landmark states = 3 doorways + goal)
is "four rooms in a row visited in order"; its name suggests doorways alternating between the top
and the bottom of the inner walls. The reference map has all three doorways near the top because
no layout of four *equal* 10×10 rooms with alternating doorways fits Table 1. This script searches
wider: rooms of equal height H but unequal widths, doorways at depth 1..3 from the top or the bottom
(alternating), the goal anywhere in the last room. It scores layouts only by Table 1 (never by
learning results, and never by MDD/DDCF), and prints every exact match.

Semantics are those of ``landmark_rl.domains.mapfile`` (SPEC §2); a match found here is verified
by building it with the project's own builder.

With ``--baselines K`` the first K verified matches (in a seeded random order) are also run
with Sarsa(λ) and SarsaLandmark (``trace_cutoff=0``, the exact learner; ``--seeds`` seeds of
``--episodes`` episodes) and ranked by |log(ours/paper)| summed over the two (paper: 3006.68 /
335.79), SPEC §2's preference among exact matches; MDD and DDCF are never run.

Usage::

    .venv/bin/python tools/search_zigzag_layouts.py [--height 10] [--min-width 6] [--max-width 14]
    .venv/bin/python tools/search_zigzag_layouts.py --no-alternate --height 10 --min-width 8 \
        --max-width 12 --baselines 20 --seeds 1
    .venv/bin/python tools/search_zigzag_layouts.py --no-alternate --height 10 --min-width 10 \
        --max-width 10 --baselines 3 --seeds 3 --pick 1-1-2/9-39 1-1-2/6-38 1-1-2/5-40
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import random
import time

import numpy as np

from landmark_rl.domains.layout_pools import observation_code_grid
from landmark_rl.domains.mapfile import MapError, build_grid_pomdp, parse_map

TARGET_STATES, TARGET_OBS, TARGET_LANDMARKS = 403, 40, 4
PAPER = {"sarsa_lambda": 3006.68, "sarsa_landmark": 335.79}
HEADER = "name: zigzag\nrewards: goal=1.0 step=-0.01\nstart: west\ndiscount: 0.9\nmap:\n"


def observation_codes(wall: np.ndarray) -> np.ndarray:
    """(H, W) integer code of each cell's category tuple; -1 on walls (the map builder's own
    rule, through :func:`landmark_rl.domains.layout_pools.observation_code_grid`)."""
    return observation_code_grid(wall)


def zigzag_grid(height: int, widths: tuple[int, ...], door_rows: tuple[int, ...]) -> list[str]:
    """Rooms of ``widths`` side by side, inner walls with one doorway each at ``door_rows``."""
    total = sum(widths) + len(widths) + 1
    rows = [["#"] * total for _ in range(height + 2)]
    col = 1
    wall_cols = []
    for i, w in enumerate(widths):
        for r in range(1, height + 1):
            for c in range(col, col + w):
                rows[r][c] = "."
        col += w
        if i < len(widths) - 1:
            wall_cols.append(col)
            col += 1
    for wc, dr in zip(wall_cols, door_rows, strict=True):
        rows[dr][wc] = "D"
    return ["".join(r) for r in rows]


def matches(height: int, widths: tuple[int, ...], door_rows: tuple[int, ...]):
    """Goal cells in the last room for which the layout fits Table 1 with doorway landmarks."""
    grid = zigzag_grid(height, widths, door_rows)
    wall = np.array([[ch == "#" for ch in row] for row in grid])
    codes = observation_codes(wall)
    free = codes >= 0
    if int(free.sum()) != TARGET_STATES:
        return []
    values, counts = np.unique(codes[free], return_counts=True)
    mult = dict(zip(values.tolist(), counts.tolist(), strict=True))
    doors = [(r, c) for r, row in enumerate(grid) for c, ch in enumerate(row) if ch == "D"]
    door_codes = {int(codes[r, c]) for r, c in doors}
    if any(mult[code] != 1 for code in door_codes) or len(door_codes) != len(doors):
        return []
    uniques = {v for v, m in mult.items() if m == 1}
    distinct = len(mult)
    first_col = sum(widths[:-1]) + len(widths)
    found = []
    for r in range(1, height + 1):
        for c in range(first_col, first_col + widths[-1]):
            if any(abs(r - dr) + abs(c - dc) == 1 for dr, dc in doors):
                continue  # the last room would be reachable only through the goal
            m = mult[int(codes[r, c])]
            # The goal cell's tuple loses one emitter; the goal adds its own observation.
            n_obs = distinct - (m == 1) + 1
            after = uniques - {int(codes[r, c])} if m == 1 else uniques
            if m == 2:
                after = uniques | {int(codes[r, c])}
            if n_obs == TARGET_OBS and after == door_codes:
                found.append((r, c))
    return found


def doorway_rows(height: int, depths: int, alternate: bool):
    """Rows of the three inner doorways: depth 1..depths from the top or the bottom."""
    near_top = range(1, depths + 1)
    near_bottom = range(height, height - depths, -1)
    if not alternate:
        yield from itertools.product([*near_top, *near_bottom], repeat=3)
        return
    yield from itertools.product(near_top, near_bottom, near_top)
    yield from itertools.product(near_bottom, near_top, near_bottom)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--height", type=int, nargs="*", default=[10, 8, 16, 5, 20])
    parser.add_argument("--min-width", type=int, default=4)
    parser.add_argument("--max-width", type=int, default=20)
    parser.add_argument("--depths", type=int, default=3, help="doorway rows from top/bottom")
    parser.add_argument(
        "--no-alternate",
        action="store_true",
        help="also allow doorways on the same side (a check: finds the reference map)",
    )
    parser.add_argument("--baselines", type=int, default=0, help="matches to run learners on")
    parser.add_argument("--seeds", type=int, default=1)
    parser.add_argument("--episodes", type=int, default=10_000)
    parser.add_argument("--out", default=None, help="JSON file for the ranked matches")
    parser.add_argument(
        "--pick",
        nargs="*",
        default=[],
        help="with --baselines: evaluate only these matches, as ROWS/GOAL, e.g. 1-1-2/9-39",
    )
    args = parser.parse_args()
    started = time.perf_counter()
    evaluated = 0
    results = []
    for height in args.height:
        if 400 % height:
            continue
        total_width = 400 // height
        span = range(args.min_width, args.max_width + 1)
        for widths in itertools.product(span, repeat=4):
            if sum(widths) != total_width:
                continue
            for door_rows in doorway_rows(height, args.depths, not args.no_alternate):
                evaluated += 1
                for goal in matches(height, widths, door_rows):
                    results.append((height, widths, door_rows, goal))
    print(f"evaluated {evaluated} layouts in {time.perf_counter() - started:.1f} s; "
          f"{len(results)} exact (layout, goal) matches")  # fmt: skip
    for height, widths, door_rows, goal in results[:50]:
        print(f"H={height} widths={widths} doors={door_rows} goal={goal} "
              f"verified={verify(height, widths, door_rows, goal) is not None}")  # fmt: skip
    if args.baselines:
        rank_by_baselines(results, args)
    return 0


def verify(height, widths, door_rows, goal):
    """The match's grid rows if the project's builder confirms Table 1, else None."""
    grid = zigzag_grid(height, widths, door_rows)
    grid[goal[0]] = grid[goal[0]][: goal[1]] + "G" + grid[goal[0]][goal[1] + 1 :]
    try:
        model = build_grid_pomdp(parse_map("\n".join(grid)))
    except MapError:
        return None
    check = (model.n_states, model.n_observations, len(model.landmark_states))
    return grid if check == (TARGET_STATES, TARGET_OBS, TARGET_LANDMARKS) else None


def rank_by_baselines(results, args) -> None:
    """Run both baselines on up to ``args.baselines`` verified matches, print them ranked."""
    import numpy as np

    from landmark_rl.agents import learn
    from landmark_rl.agents.params import LearningParams

    params = LearningParams(trace_cutoff=0.0)
    if args.pick:
        wanted = []
        for spec in args.pick:
            rows, goal = spec.split("/")
            wanted.append((tuple(map(int, rows.split("-"))), tuple(map(int, goal.split("-")))))
        chosen = [m for key in wanted for m in results if (m[2], m[3]) == key]
    else:
        chosen = random.Random(0).sample(results, len(results))
    rows = []
    for height, widths, door_rows, goal in chosen:
        if len(rows) == args.baselines:
            break
        grid = verify(height, widths, door_rows, goal)
        if grid is None:
            continue
        model = build_grid_pomdp(parse_map(HEADER + "\n".join(grid) + "\n"))
        row = {"height": height, "widths": widths, "doors": door_rows, "goal": goal}
        for alg in PAPER:
            runs = [learn(model, alg, episodes=args.episodes, seed=s, params=params).steps.mean()
                    for s in range(args.seeds)]  # fmt: skip
            row[alg] = float(np.mean(runs))
        row["score"] = sum(abs(math.log(row[a] / PAPER[a])) for a in PAPER)
        rows.append(row)
        print(json.dumps(row), flush=True)
    rows.sort(key=lambda r: r["score"])
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(rows, fh)
    print("ranked:")
    for row in rows:
        print(json.dumps(row))


if __name__ == "__main__":
    raise SystemExit(main())
