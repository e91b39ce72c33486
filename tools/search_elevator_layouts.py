"""Search elevator_escape layouts that fit Table 1 exactly and rank them by the two baselines.

SPEC §2: choose a layout that matches Table 1 (674 states, 5 actions, 245 observations) and is
true to the text; among those one may prefer the layout whose Sarsa(λ) and SarsaLandmark columns
of Table 2 come close to the paper (963.70 and 412.35 steps per episode). MDD and DDCF are never
run here. The 12 landmark states are not a filter: the place rule cannot give 12 on any of these
layouts (docs/decisions.md), the designer set always has 12.

Search space (the semantics are those of ``landmark_rl.domains.elevator``, unchanged):

* the room is 11×11 inside the outer wall; |S| = 674 = 2 × (3·112 + 1) forces two elevators and
  112 floor cells, so the elevators and the solid shaft take exactly 9 cells;
* the shaft is a rectangle of 9 cells on the north wall: 3×3 at any column (corners included),
  or 1×9 (the elevators recessed into the wall). The other walls are the same up to a rotation
  of the square (actions and compass letters relabelled; the hearing tie rule "towards the
  shaft's wall" rotates with it), and east-west mirror images are counted once;
* the two elevators are any two shaft cells beside a floor cell (each has a door);
* the button is a floor cell beside a wall (it is mounted on one), at Manhattan distance ≤ 2 from
  an elevator ("near the elevators");
* the light switch is any other floor cell (the counts force it onto a wall in practice).

Observation counts depend only on the shaft, the switch and the button (elevators see as walls):
dark wall patterns over floor minus the switch must be 8, lit distance tuples over floor minus
switch and button must be 46 (then pressed = 4 × 46 and 7 unique: 245). Every layout that is
evaluated is built with the project's builder and its counts are asserted.

Usage::

    .venv/bin/python tools/search_elevator_layouts.py [--budget 900] [--seeds 3] [--top 15]
"""

from __future__ import annotations

import argparse
import itertools
import math
import random
import time

import landmark_rl
from landmark_rl.domains.elevator import (
    DEFAULT_BUTTON,
    DEFAULT_ELEVATORS,
    DEFAULT_SHAFT,
    DEFAULT_SWITCH,
    ROOM_SIZE,
    build_elevator_escape,
    elevator_map,
)
from landmark_rl.domains.mapfile import MOVES, distance_categories, wall_distances

TARGET = (674, 5, 245)
PAPER = {"sarsa_lambda": 963.70, "sarsa_landmark": 412.35}
Cell = tuple[int, int]
Layout = tuple[tuple[Cell, Cell], tuple[Cell, Cell], Cell, Cell]  # shaft, elevators, button, switch


def shafts(partitions: bool = False) -> list[tuple[Cell, Cell]]:
    """Rectangles of 9 cells on the north wall: 3×3 and 1×9 at every column (and 9×1)."""
    found = []
    for height, width in ((3, 3), (1, 9), *(((9, 1),) if partitions else ())):
        for left in range(1, ROOM_SIZE - width + 2):
            found.append(((1, left), (height, left + width - 1)))
    return found


def mirror_cell(cell: Cell) -> Cell:
    return (cell[0], ROOM_SIZE + 1 - cell[1])


def canonical(layout: Layout) -> Layout:
    """The smaller of a layout and its east-west mirror image."""
    (top_left, bottom_right), elevators, button, switch = layout
    shaft = (
        mirror_cell((top_left[0], bottom_right[1])),
        mirror_cell((bottom_right[0], top_left[1])),
    )
    mirrored = (
        shaft,
        tuple(sorted(mirror_cell(e) for e in elevators)),
        mirror_cell(button),
        mirror_cell(switch),
    )
    ordered = (layout[0], tuple(sorted(elevators)), button, switch)
    return min(ordered, mirrored)


def exact_layouts(
    partitions: bool = False, button_anywhere: bool = False
) -> tuple[list[Layout], int]:
    """All canonical layouts of the search space with Table 1's counts, and the space's size.

    Args:
        partitions: also 9×1 "shafts" (a partition hanging from the north wall).
        button_anywhere: the button may be any floor cell near an elevator, not only beside a wall.
    """
    exact: set[Layout] = set()
    size: set[Layout] = set()
    for shaft in shafts(partitions):
        (top, left), (bottom, right) = shaft
        in_shaft = {(r, c) for r in range(top, bottom + 1) for c in range(left, right + 1)}

        def wall(r: int, c: int, in_shaft=in_shaft) -> bool:
            return not (1 <= r <= ROOM_SIZE and 1 <= c <= ROOM_SIZE) or (r, c) in in_shaft

        floor = [
            (r, c)
            for r in range(1, ROOM_SIZE + 1)
            for c in range(1, ROOM_SIZE + 1)
            if (r, c) not in in_shaft
        ]
        dark = {cell: tuple(wall(cell[0] + dr, cell[1] + dc) for dr, dc in MOVES) for cell in floor}
        lit = {cell: distance_categories(wall_distances(wall, *cell)) for cell in floor}
        doors = [
            e for e in sorted(in_shaft) if any(not wall(e[0] + dr, e[1] + dc) for dr, dc in MOVES)
        ]
        for elevators in itertools.combinations(doors, 2):
            buttons = [
                b
                for b in floor
                if (button_anywhere or any(wall(b[0] + dr, b[1] + dc) for dr, dc in MOVES))
                and min(abs(b[0] - e[0]) + abs(b[1] - e[1]) for e in elevators) <= 2
            ]
            for button in buttons:
                for switch in floor:
                    if switch == button:
                        continue
                    layout = canonical((shaft, elevators, button, switch))
                    size.add(layout)
                    n_dark = len({dark[c] for c in floor if c != switch})
                    n_lit = len({lit[c] for c in floor if c not in (switch, button)})
                    if n_dark == 8 and n_lit == 46:
                        exact.add(layout)
    return sorted(exact), len(size)


def build(layout: Layout):
    shaft, elevators, button, switch = layout
    return build_elevator_escape(switch=switch, button=button, elevators=elevators, shaft=shaft)


def evaluate(layout: Layout, seeds: int, episodes: int) -> dict[str, float]:
    """Mean steps per episode of both baselines over ``seeds`` seeds (0, 1, …)."""
    model = build(layout)
    counts = (model.n_states, model.n_actions, model.n_observations)
    assert counts == TARGET, f"{layout}: built model has {counts}, the fast count said {TARGET}"
    result = {}
    for algorithm in PAPER:
        steps = [
            landmark_rl.learn(model, algorithm, episodes=episodes, seed=s).summary()["mean_steps"]
            for s in range(seeds)
        ]
        result[algorithm] = sum(steps) / len(steps)
    result["score"] = sum(abs(math.log(result[a] / PAPER[a])) for a in PAPER)
    return result


def describe(layout: Layout) -> str:
    shaft, elevators, button, switch = layout
    (top, left), (bottom, right) = shaft
    kind = f"{bottom - top + 1}x{right - left + 1}@c{left}"
    return f"shaft {kind} E {elevators[0]} {elevators[1]} B {button} L {switch}"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--budget", type=float, default=900.0, help="seconds of learning")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--episodes", type=int, default=10_000)
    parser.add_argument("--top", type=int, default=15)
    parser.add_argument(
        "--partitions", action="store_true", help="also 9x1 partitions from the north wall"
    )
    parser.add_argument(
        "--button-anywhere", action="store_true", help="button need not be beside a wall"
    )
    parser.add_argument("--sample-seed", type=int, default=0, help="order of sampled layouts")
    args = parser.parse_args()

    started = time.perf_counter()
    exact, size = exact_layouts(args.partitions, args.button_anywhere)
    default = canonical((DEFAULT_SHAFT, DEFAULT_ELEVATORS, DEFAULT_BUTTON, DEFAULT_SWITCH))
    assert default in exact, "the default layout must be an exact match"
    print(f"search space: {size} layouts (mirror images once); exact Table 1 matches: {len(exact)}")
    by_shaft: dict[tuple[Cell, Cell], int] = {}
    for layout in exact:
        by_shaft[layout[0]] = by_shaft.get(layout[0], 0) + 1
    for shaft, n in sorted(by_shaft.items()):
        print(f"  shaft {shaft}: {n}")
    switches = sorted({layout[3] for layout in exact})
    print(f"  switch cells among the matches: {switches}")
    print(f"enumeration took {time.perf_counter() - started:.1f} s")

    order = [layout for layout in exact if layout != default]
    random.Random(args.sample_seed).shuffle(order)
    order.insert(0, default)
    results: list[tuple[Layout, dict[str, float]]] = []
    learn_start = time.perf_counter()
    for layout in order:
        if time.perf_counter() - learn_start > args.budget:
            break
        results.append((layout, evaluate(layout, args.seeds, args.episodes)))
    elapsed = time.perf_counter() - learn_start
    print(
        f"evaluated {len(results)} of {len(exact)} exact matches in {elapsed:.0f} s "
        f"({args.seeds} seeds × {args.episodes} episodes, paper parameters)"
    )
    results.sort(key=lambda item: item[1]["score"])
    print(f"{'rank':>4} {'Sarsa(λ)':>9} {'SarsaLM':>8} {'score':>6}  layout")
    print(f"{'paper':>4} {PAPER['sarsa_lambda']:9.1f} {PAPER['sarsa_landmark']:8.1f}")
    for rank, (layout, r) in enumerate(results, 1):
        if rank > args.top and layout != default:
            continue
        mark = "  (default)" if layout == default else ""
        print(
            f"{rank:4d} {r['sarsa_lambda']:9.1f} {r['sarsa_landmark']:8.1f} {r['score']:6.3f}  "
            f"{describe(layout)}{mark}"
        )
    best = results[0][0]
    print("best layout:")
    print("\n".join(elevator_map(switch=best[3], button=best[2], elevators=best[1], shaft=best[0])))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
