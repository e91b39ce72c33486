"""Search large_landmark_grid layouts that fit Table 1 exactly, then rank them by the baselines.

SPEC §2: a layout must match Table 1 exactly (1148 states, 4 actions, 107 observations, 50
landmark states by the place rule, computed from the built model) and be true to the text
(rooms joined by doorways, the designer landmarks ``L`` are doorways and the start cells, reward
20 at the goal); among such layouts one may prefer the one whose Sarsa(λ) and SarsaLandmark
columns of Table 2 (1543.29 / 621.79) come closest (score |log(ours/paper)| summed over the
two). MDD and DDCF are never run here.

Search space: "brick" grids like the reference map, a 55×29 grid (outer wall included) cut into
horizontal bands by full-width walls; each band is cut into rooms by full-height vertical walls;
every wall segment has one or more single-cell doorways ``D``. ``anneal``: simulated annealing
over the structure (temperature 0.3; after ``--patience`` moves off the exact set the walk
returns to a recent exact layout) minimises
``|S-1148| + |Ω-107| + |landmarks-50| + 2·max(0, 4 - landmark doorways)`` with local moves:
slide a doorway along its wall, move a doorway to another wall, shift a vertical wall by one
column, move a horizontal wall by one row, add or remove a vertical wall, move the goal. Exact
(zero-energy) layouts are kept, at least ``--gap`` moves apart, up to ``--pool`` of them.
``evaluate``: builds each kept layout with the project's builder (a layout it rejects, e.g. a
doorway joining one room, is skipped; the counts are asserted), chooses ``L`` = 4 of its landmark
doorways, and runs Sarsa(λ) and/or SarsaLandmark (``trace_cutoff=0``, the exact learner) for
``--seeds`` seeds of ``--episodes`` episodes.

Usage::

    PYTHONPATH=src .venv/bin/python tools/search_large_grid_layouts.py anneal --out pool.json
    PYTHONPATH=src .venv/bin/python tools/search_large_grid_layouts.py evaluate pool.json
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
from scipy import ndimage

sys.path.insert(0, str(Path(__file__).resolve().parent))
import itertools

from search_zigzag_layouts import observation_codes

from landmark_rl.domains.mapfile import MapError, build_grid_pomdp, parse_map

TARGET = {"states": 1148, "observations": 107, "landmarks": 50}
PAPER = {"sarsa_lambda": 1543.29, "sarsa_landmark": 621.79}
HEADER = (
    "name: large_landmark_grid\nrewards: goal=20 step=0\nstart: landmarks\ndiscount: 0.9\nmap:\n"
)
MAPS = Path(__file__).resolve().parents[1] / "src/landmark_rl/domains/maps"
REFERENCE = MAPS / "large_landmark_grid.map"


class Layout:
    """Bands of rooms. ``bands``: list of [top, height, walls] with ``walls`` a dict column → set of
    doorway rows; ``hdoors``: dict wall row → set of doorway columns; ``goal``: (r, c)."""

    def __init__(self, height: int, width: int, bands, hdoors, goal):
        self.height, self.width = height, width
        self.bands = bands
        self.hdoors = hdoors
        self.goal = goal

    def copy(self) -> Layout:
        bands = [[t, h, {c: set(d) for c, d in w.items()}] for t, h, w in self.bands]
        return Layout(
            self.height, self.width, bands, {r: set(d) for r, d in self.hdoors.items()}, self.goal
        )

    def key(self) -> str:
        return "\n".join(self.rows())

    def rows(self, landmarks=()) -> list[str]:
        grid = np.full((self.height, self.width), "#")
        for top, h, walls in self.bands:
            grid[top : top + h, 1 : self.width - 1] = "."
            for c, doors in walls.items():
                grid[top : top + h, c] = "#"
                for r in doors:
                    grid[r, c] = "D"
        for r, cols in self.hdoors.items():
            for c in cols:
                grid[r, c] = "D"
        grid[self.goal] = "G"
        for cell in landmarks:
            grid[cell] = "L"
        return ["".join(row) for row in grid]

    def to_json(self):
        return {
            "bands": [[t, h, {str(c): sorted(d) for c, d in w.items()}] for t, h, w in self.bands],
            "hdoors": {str(r): sorted(c) for r, c in self.hdoors.items()},
            "goal": list(self.goal),
            "size": [self.height, self.width],
        }

    @classmethod
    def from_json(cls, data) -> Layout:
        bands = [[t, h, {int(c): set(d) for c, d in w.items()}] for t, h, w in data["bands"]]
        hdoors = {int(r): set(c) for r, c in data["hdoors"].items()}
        return cls(*data["size"], bands, hdoors, tuple(data["goal"]))

    @classmethod
    def parse(cls, rows: list[str]) -> Layout:
        """Read a brick map (full-width horizontal walls, full-height vertical walls in bands)."""
        height, width = len(rows), len(rows[0])
        full = [r for r in range(height) if all(ch in "#DL" for ch in rows[r])]
        bands, hdoors = [], {}
        for a, b in itertools.pairwise(full):
            top, h = a + 1, b - a - 1
            walls = {}
            for c in range(1, width - 1):
                col = [rows[r][c] for r in range(top, top + h)]
                if all(ch in "#DL" for ch in col) and "#" in col:
                    walls[c] = {top + i for i, ch in enumerate(col) if ch in "DL"}
            bands.append([top, h, walls])
        for r in full[1:-1]:
            hdoors[r] = {c for c, ch in enumerate(rows[r]) if ch in "DL"}
        goal = next((r, c) for r in range(height) for c in range(width) if rows[r][c] == "G")
        return cls(height, width, bands, hdoors, goal)


def counts(layout: Layout):
    """(states, observations, landmarks, landmark doorway cells, valid) from the fast codes."""
    rows = layout.rows()
    arr = np.array([list(r) for r in rows])
    wall = arr == "#"
    free = ~wall
    goal = layout.goal
    if wall[goal] or arr[goal] != "G":
        return None
    # connectivity of the free cells without the goal
    inner = free.copy()
    inner[goal] = False
    _, n = ndimage.label(inner)
    if n != 1:
        return None
    codes = observation_codes(wall)
    pool = codes[inner]
    values, mult = np.unique(pool, return_counts=True)
    unique = set(values[mult == 1].tolist())
    doors = [(int(r), int(c)) for r, c in zip(*np.nonzero(arr == "D"), strict=True)]
    lm_doors = [d for d in doors if int(codes[d]) in unique]
    return int(free.sum()), len(values) + 1, len(unique) + 1, lm_doors


def energy(result) -> float:
    if result is None:
        return math.inf
    s, o, lm, lmd = result
    return (
        abs(s - TARGET["states"])
        + abs(o - TARGET["observations"])
        + abs(lm - TARGET["landmarks"])
        + 2 * max(0, 4 - len(lmd))
    )


def wall_columns_ok(walls, width) -> bool:
    cols = sorted(walls)
    bounds = [0, *cols, width - 1]
    return all(b - a >= 2 for a, b in itertools.pairwise(bounds))


def propose(layout: Layout, rng: random.Random) -> Layout | None:
    new = layout.copy()
    move = rng.random()
    bands = new.bands
    if move < 0.25:  # slide a vertical doorway
        top, h, walls = rng.choice(bands)
        if not walls:
            return None
        c = rng.choice(list(walls))
        r = rng.choice(sorted(walls[c]))
        r2 = r + rng.choice((-1, 1))
        if not top <= r2 < top + h or r2 in walls[c]:
            return None
        walls[c].discard(r)
        walls[c].add(r2)
    elif move < 0.45:  # slide a horizontal doorway
        r = rng.choice(list(new.hdoors))
        if not new.hdoors[r]:
            return None
        c = rng.choice(sorted(new.hdoors[r]))
        c2 = c + rng.choice((-1, 1))
        if not 1 <= c2 < new.width - 1 or c2 in new.hdoors[r]:
            return None
        new.hdoors[r].discard(c)
        new.hdoors[r].add(c2)
    elif move < 0.6:  # shift a vertical wall by one column
        top, h, walls = rng.choice(bands)
        if not walls:
            return None
        c = rng.choice(list(walls))
        c2 = c + rng.choice((-1, 1))
        if c2 in walls:
            return None
        walls[c2] = walls.pop(c)
        if not wall_columns_ok(walls, new.width):
            return None
    elif move < 0.7:  # move a doorway to another wall (remove one, add one)
        top, h, walls = rng.choice(bands)
        if rng.random() < 0.5 and walls:
            c = rng.choice(list(walls))
            if len(walls[c]) > 1:
                walls[c].discard(rng.choice(sorted(walls[c])))
            else:
                return None
        else:
            r = rng.choice(list(new.hdoors))
            if len(new.hdoors[r]) > 1:
                new.hdoors[r].discard(rng.choice(sorted(new.hdoors[r])))
            else:
                return None
        top, h, walls = rng.choice(bands)
        if rng.random() < 0.5 and walls:
            c = rng.choice(list(walls))
            walls[c].add(rng.randrange(top, top + h))
        else:
            new.hdoors[rng.choice(list(new.hdoors))].add(rng.randrange(1, new.width - 1))
    elif move < 0.78:  # move a horizontal wall by one row
        i = rng.randrange(len(bands) - 1)
        d = rng.choice((-1, 1))
        a, b = bands[i], bands[i + 1]
        if a[1] + d < 1 or b[1] - d < 1:
            return None
        wall_row = a[0] + a[1]
        a[1] += d
        b[0] += d
        b[1] -= d
        new.hdoors[wall_row + d] = new.hdoors.pop(wall_row)
        for band in (a, b):
            t, h, walls = band
            for c in walls:
                walls[c] = {min(max(r, t), t + h - 1) for r in walls[c]}
    elif move < 0.86:  # add or remove a vertical wall
        top, h, walls = rng.choice(bands)
        if walls and rng.random() < 0.5:
            walls.pop(rng.choice(list(walls)))
        else:
            c = rng.randrange(2, new.width - 2)
            if c in walls:
                return None
            walls[c] = {rng.randrange(top, top + h)}
            if not wall_columns_ok(walls, new.width):
                return None
    else:  # move the goal
        top, h, walls = rng.choice(bands)
        c = rng.randrange(1, new.width - 1)
        if c in walls:
            return None
        new.goal = (rng.randrange(top, top + h), c)
    # the goal must stay on a room cell
    r, c = new.goal
    for top, h, walls in bands:
        if top <= r < top + h:
            if c in walls:
                return None
            break
    else:
        return None
    return new


def anneal(args) -> int:
    rng = random.Random(args.seed)
    rows = [ln for ln in REFERENCE.read_text().split("map:\n", 1)[1].splitlines() if ln]
    start = Layout.parse(rows)
    assert start.key().replace("G", "G") == "\n".join(r.replace("L", "D") for r in rows), "parse"
    current, e_cur = start, energy(counts(start))
    pool: dict[str, dict] = {}
    last_kept = -args.gap
    last_exact = 0
    exact = [start]
    t0 = time.perf_counter()
    it = 0
    while it < args.iterations and len(pool) < args.pool:
        it += 1
        cand = propose(current, rng)
        if cand is None:
            continue
        res = counts(cand)
        e = energy(res)
        if e == math.inf:
            continue
        temp = args.temperature
        if e <= e_cur or rng.random() < math.exp(-(e - e_cur) / temp):
            current, e_cur = cand, e
            if e == 0:
                last_exact = it
                exact.append(cand)
                if it - last_kept >= args.gap:
                    key = cand.key()
                    if key not in pool:
                        pool[key] = {
                            "layout": cand.to_json(),
                            "landmark_doors": res[3],
                            "iteration": it,
                        }
                        last_kept = it
        if it - last_exact > args.patience:  # lost: go back to an exact layout met before
            current, e_cur = rng.choice(exact[-1000:]), 0.0
            last_exact = it
        if it % 2000 == 0:
            Path(args.out).write_text(json.dumps(list(pool.values())))
    print(
        f"{it} moves in {time.perf_counter() - t0:.0f} s; kept {len(pool)} exact layouts",
        file=sys.stderr,
    )
    Path(args.out).write_text(json.dumps(list(pool.values())))
    return 0


def build(layout: Layout, landmarks):
    text = HEADER + "\n".join(layout.rows(landmarks)) + "\n"
    model = build_grid_pomdp(parse_map(text))
    got = (model.n_states, model.n_observations, len(model.landmark_states))
    assert got == tuple(TARGET.values()), got
    return model, text


def evaluate(args) -> int:
    from landmark_rl.agents import learn
    from landmark_rl.agents.params import LearningParams

    params = LearningParams(trace_cutoff=0.0)
    entries = json.loads(Path(args.pool).read_text())
    rng = random.Random(args.seed)
    out = []
    seeds = list(range(args.seeds))
    wanted = set(args.indices) if args.indices else set(range(args.limit))
    for i, entry in enumerate(entries):
        if i not in wanted:
            continue
        layout = Layout.from_json(entry["layout"])
        doors = [tuple(d) for d in entry["landmark_doors"]]
        chosen = sorted(rng.sample(doors, 4)) if len(doors) > 4 else sorted(doors)
        try:
            model, text = build(layout, chosen)
        except (MapError, AssertionError) as error:  # the builder's doorway rule, or the counts
            print(f"{i}: rejected: {error}", file=sys.stderr)
            continue
        row = {"index": i, "L": chosen, "n_landmark_doors": len(doors), "map": text}
        for alg in args.algorithms:
            steps = [
                float(learn(model, alg, episodes=args.episodes, seed=s, params=params).steps.mean())
                for s in seeds
            ]
            row[alg] = float(np.mean(steps))
        row["score"] = sum(abs(math.log(row[a] / PAPER[a])) for a in args.algorithms)
        out.append(row)
        print(json.dumps({k: v for k, v in row.items() if k != "map"}), flush=True)
        Path(args.out).write_text(json.dumps(out))
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    a = sub.add_parser("anneal")
    a.add_argument("--iterations", type=int, default=200_000)
    a.add_argument("--pool", type=int, default=200)
    a.add_argument("--gap", type=int, default=300, help="moves between kept layouts")
    a.add_argument("--temperature", type=float, default=0.3)
    a.add_argument("--patience", type=int, default=150, help="moves off the exact set, then back")
    a.add_argument("--seed", type=int, default=0)
    a.add_argument("--out", default="large_grid_pool.json")
    e = sub.add_parser("evaluate")
    e.add_argument("pool")
    e.add_argument("--seeds", type=int, default=1)
    e.add_argument("--episodes", type=int, default=10_000)
    e.add_argument("--limit", type=int, default=1000)
    e.add_argument("--seed", type=int, default=0)
    e.add_argument("--indices", type=int, nargs="*", help="evaluate only these pool entries")
    e.add_argument("--algorithms", nargs="+", default=["sarsa_landmark", "sarsa_lambda"])
    e.add_argument("--out", default="large_grid_eval.json")
    args = parser.parse_args()
    return anneal(args) if args.command == "anneal" else evaluate(args)


if __name__ == "__main__":
    raise SystemExit(main())
