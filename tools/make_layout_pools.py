"""Regenerate the layout pools shipped as data, or check the shipped ones (``--check``).

The pools of ``landmark_rl.domains.layout_pools`` that take more than a moment to search are
shipped as ``src/landmark_rl/domains/maps/pools/<domain>.json``; this tool reruns their documented
searches and writes (or, with ``--check``, compares) them:

* four_rooms: ``search_four_rooms_layouts.sample`` with ``random.Random(1)``, 200 000 draws, the
  vertical wall at column 11; every distinct exact match the builder accepts, in the order found.
* elevator_escape (about 3 minutes): ``search_elevator_layouts.py --sensing dark_open``'s
  annealing and closure; every exact (layout, switch, button), grouped by layout.
* large_landmark_grid: ``search_large_grid_layouts.py anneal --iterations 30000 --gap 100
  --seed 1`` (no cap on the pool); every kept layout the builder accepts with Table 1's counts
  once ``L`` is placed (``layout_pools.large_grid_rows``).

Usage::

    PYTHONPATH=src .venv/bin/python tools/make_layout_pools.py [--check] [four_rooms ...]
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import types
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import search_four_rooms_layouts as four_rooms_search
import search_large_grid_layouts as large_grid_search

from landmark_rl import paper
from landmark_rl.domains import layout_pools
from landmark_rl.domains.mapfile import MapError, build_grid_pomdp, parse_map


def _exact(domain: str, rows) -> bool:
    row = paper.PAPER_TABLE1[domain]
    try:
        model = build_grid_pomdp(parse_map("\n".join(rows) + "\n"))
    except MapError:
        return False
    got = (model.n_states, model.n_actions, model.n_observations, len(model.landmark_states))
    return got == (row["states"], row["actions"], row["observations"], row["landmarks"])


def four_rooms(samples: int = 200_000, seed: int = 1) -> dict:
    rng = random.Random(seed)
    seen: set[tuple] = set()
    layouts = []
    for _ in range(samples):
        cv, rw, re_, doors, goal = four_rooms_search.sample(rng, [11])
        grid = four_rooms_search.grid_of(cv, rw, re_, doors, goal)
        if not four_rooms_search.fast_check(grid):
            continue
        entry = (rw, re_, doors[0][0], doors[1][0], doors[2][1], doors[3][1], doors.index(goal))
        if entry in seen:
            continue
        seen.add(entry)
        if _exact("four_rooms", layout_pools.four_rooms_rows(*entry)):
            layouts.append(list(entry))
    return {
        "search": f"tools/search_four_rooms_layouts.py sample, random.Random({seed}), "
        f"{samples} draws, --columns 11",
        "fields": ["rw", "re", "north", "south", "west", "east", "goal"],
        "layouts": layouts,
    }


def large_landmark_grid(iterations: int = 30_000, gap: int = 100, seed: int = 1) -> dict:
    out = Path(layout_pools.POOL_DATA / ".large_grid_anneal.tmp.json")
    args = types.SimpleNamespace(
        iterations=iterations, gap=gap, seed=seed, pool=10**9, temperature=0.3, patience=150,
        out=str(out),
    )  # fmt: skip
    large_grid_search.anneal(args)
    kept = json.loads(out.read_text())
    out.unlink()
    layouts = []
    for entry in kept:
        data = dict(entry["layout"], landmark_doors=[list(d) for d in entry["landmark_doors"]])
        # large_grid_rows seeds its choice of L by the index in this list.
        if _exact("large_landmark_grid", layout_pools.large_grid_rows(data, len(layouts))):
            layouts.append(data)
    return {
        "search": f"tools/search_large_grid_layouts.py anneal --iterations {iterations} "
        f"--gap {gap} --seed {seed}",
        "layouts": layouts,
    }


def elevator_escape(restarts: int = 10, iters: int = 300_000, closure_budget: float = 600.0,
                    anneal: bool = True) -> dict:  # fmt: skip
    """The exact (layout, switch, button) matches of ``search_elevator_layouts.py --sensing
    dark_open`` (its annealing restarts 0..restarts−1, then the closure under single moves),
    grouped by layout; the committed layout seeds the closure first, so its class keeps the
    committed orientation and the committed placement can be left out by equality."""
    import numpy as np
    import search_elevator_layouts as search

    from landmark_rl.domains import elevator

    mode = search.SENSING_CODE["dark_open"]
    # The tool's grid has the outside at 0: map cell (r, c) is its (r + 1, c + 1).
    inside = [(r + 1, c + 1) for r, c in elevator.DEFAULT_WALLS]
    seeds = [(inside, [(r + 1, c + 1) for r, c in elevator.DEFAULT_ELEVATORS])]
    found = np.zeros((100_000, 22), np.int64)
    for restart in range(restarts if anneal else 0):
        n, _ = search.anneal(restart, iters, mode, 0.5, 2.0, 0.05, found)
        seeds += [
            ([tuple(r[2 * j : 2 * j + 2]) for j in range(9)], [tuple(r[18:20]), tuple(r[20:22])])
            for r in found[:n]
        ]
    layouts, complete = search.closure(seeds, mode, closure_budget)
    out = []
    for xs, es in layouts:
        placements = search.candidates([(xs, es)], mode)
        if not placements:
            continue
        out.append(
            {
                "walls": [list(map(int, c)) for c in placements[0]["walls"]],
                "elevators": [list(map(int, c)) for c in placements[0]["elevators"]],
                "placements": [[int(x) for x in (*p["switch"], *p["button"])] for p in placements],
            }
        )
    return {
        "search": f"tools/search_elevator_layouts.py --sensing dark_open, annealing restarts "
        f"0..{restarts - 1} x {iters} steps, closure under single moves "
        f"({'complete' if complete else 'cut by its budget'}), the committed layout first",
        "sensing": "dark_open",
        "layouts": out,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "domains", nargs="*", default=["four_rooms", "large_landmark_grid", "elevator_escape"]
    )
    parser.add_argument("--check", action="store_true", help="compare with the shipped data")
    args = parser.parse_args()
    status = 0
    for domain in args.domains:
        data = {
            "four_rooms": four_rooms,
            "large_landmark_grid": large_landmark_grid,
            "elevator_escape": elevator_escape,
        }[domain]()
        path = layout_pools.POOL_DATA / f"{domain}.json"
        text = json.dumps(data, separators=(",", ":")) + "\n"
        if args.check:
            same = path.read_text() == text
            print(
                f"{domain}: {len(data['layouts'])} layouts, shipped data "
                + ("agrees" if same else "DIFFERS")
            )
            status |= not same
        else:
            path.write_text(text)
            print(f"{domain}: {len(data['layouts'])} layouts written to {path}")
    return status


if __name__ == "__main__":
    raise SystemExit(main())
