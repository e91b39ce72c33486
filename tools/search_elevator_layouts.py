"""Search elevator_escape readings that match all of Table 1 by the place rule; rank by baselines.

SPEC §2: a reconstruction must match Table 1 exactly (674 states, 5 actions, 245 observations,
12 landmark states counted by the place rule: observations emitted by exactly one place, places
merging the hidden elevator); among the matches one may prefer the reading whose Sarsa(λ) and
SarsaLandmark come closest to the paper's 963.70 and 412.35 steps per episode. MDD and DDCF are
never run here.

What is searched (each a parameter of ``build_elevator_escape``):

* **layout**: |S| = 674 = 2 × (3·112 + 1) forces two elevators and 112 floor cells in the 11×11
  room, so 9 room cells are not floor. They are walls (pillars, recesses, a shaft) and room
  elevators; an elevator may instead sit in the outer wall (not at a corner), its door the room
  cell beside it. Switch and button are any two floor cells.
* **elevator sensing** (``elevator_sensing``): ``wall`` (a closed or open elevator is a wall for
  the dark sensor and for vision), ``dark_open`` (vision stops at the door, the dark sensor does
  not feel it), ``open`` (neither; the eye meets the cabin's back wall).
* **hearing** (``hearing``): the true direction is the larger displacement component
  (``dominant``) or the first move of a shortest path (``path``). With the paper's noisy hearing
  every direction is heard everywhere, so hearing never changes the counts, only the baselines.
* Not searched, because the text fixes them: pressing the button in the dark (a fourth phase,
  lights off and button pressed; 674 = 2 × (4·84 + 1) would need 84 floor cells, 37 walls, and
  the text says the button must be seen first); the start set (anywhere but the elevators,
  lights off; it never changes the counts).

Counting (fast, numba): with elevators sensed as in the reading, Table 1 holds with exactly the
12 designed landmark states iff over the floor cells other than the switch the dark wall patterns
number 8, each met at two cells at least, and over the floor cells other than the switch and the
button the lit distance tuples number 46, each met twice at least (pressed = 46 × 4; the 7 unique
observations of switch, button and goals make 245). Every candidate that is learned is first built
with the project's builder and its four numbers asserted.

Stages: (1) the solid 3×3 / 1×9 shafts on the north wall of issue 2, exhaustively (every column,
every pair of elevators with a door, every switch and button); (2) simulated annealing over free
layouts (9 non-floor room cells, 2 elevators among them or in the outer wall) minimising the
distance to those counts, then the closure of the exact matches under single moves (one cell or
one elevator moved), all up to the 8 symmetries of the square; (3) a random sample of the exact
matches (layout × switch × button), learned with one seed, the best re-measured with more seeds.
Score: |log(Sarsa(λ)/963.70)| + |log(SarsaLandmark/412.35)|, paper parameters, 10 000 episodes,
no trace cutoff.

Usage::

    .venv/bin/python tools/search_elevator_layouts.py --sensing dark_open [--restarts 10]
        [--iters 300000] [--budget 1200] [--confirm 8] [--seeds 5] [--out results.jsonl]
"""

# numba nopython mode supports only the legacy np.random API (seeded per restart).
# ruff: noqa: NPY002

from __future__ import annotations

import argparse
import json
import math
import random
import time

import numba as nb
import numpy as np

import landmark_rl
from landmark_rl.agents.params import LearningParams
from landmark_rl.domains.elevator import ELEVATOR_SENSING, HEARING_RULES, build_elevator_escape

PAPER = {"sarsa_lambda": 963.70, "sarsa_landmark": 412.35}
TARGET_DARK, TARGET_LIT = 8, 46
N = 11
G = N + 4  # internal grid: outside at 0 and G-1, the outer wall at 1 and G-2, the room 2..G-3
LO, HI = 2, G - 3
DR = np.array([-1, 0, 1, 0])
DC = np.array([0, 1, 0, -1])
SENSING_CODE = {name: i for i, name in enumerate(ELEVATOR_SENSING)}  # wall 0, dark_open 1, open 2


# ----------------------------------------------------------------------------- fast counts
@nb.njit(cache=True)
def features(blocked, elev, mode):
    """Dark pattern (4 bits) and lit tuple (base 5) of every floor cell, row-major."""
    n = 0
    for r in range(LO, HI + 1):
        for c in range(LO, HI + 1):
            if not blocked[r, c]:
                n += 1
    rows = np.empty(n, np.int64)
    cols = np.empty(n, np.int64)
    dark = np.empty(n, np.int64)
    lit = np.empty(n, np.int64)
    k = np.empty(4, np.int64)
    i = 0
    for r in range(LO, HI + 1):
        for c in range(LO, HI + 1):
            if blocked[r, c]:
                continue
            rows[i] = r
            cols[i] = c
            pattern = 0
            for d in range(4):
                r2 = r + DR[d]
                c2 = c + DC[d]
                if blocked[r2, c2] and not (mode >= 1 and elev[r2, c2]):
                    pattern |= 1 << d
                kk = 1
                while True:
                    r2 = r + kk * DR[d]
                    c2 = c + kk * DC[d]
                    if blocked[r2, c2] and not (mode == 2 and elev[r2, c2]):
                        break
                    kk += 1
                k[d] = kk
            code = 0
            for d in range(4):
                kd = k[d]
                ko = k[(d + 2) % 4]
                if kd == 1:
                    cat = 0
                elif kd == 2:
                    cat = 1
                elif kd < ko:
                    cat = 2
                elif kd > ko:
                    cat = 3
                else:
                    cat = 4
                code = code * 5 + cat
            dark[i] = pattern
            lit[i] = code
            i += 1
    return rows, cols, dark, lit


@nb.njit(cache=True)
def connected(blocked):
    seen = np.zeros((G, G), np.uint8)
    stack = np.empty((G * G, 2), np.int64)
    total = 0
    sr = -1
    sc = -1
    for r in range(LO, HI + 1):
        for c in range(LO, HI + 1):
            if not blocked[r, c]:
                total += 1
                if sr < 0:
                    sr = r
                    sc = c
    stack[0, 0] = sr
    stack[0, 1] = sc
    top = 1
    seen[sr, sc] = 1
    count = 0
    while top > 0:
        top -= 1
        r = stack[top, 0]
        c = stack[top, 1]
        count += 1
        for d in range(4):
            r2 = r + DR[d]
            c2 = c + DC[d]
            if not blocked[r2, c2] and not seen[r2, c2]:
                seen[r2, c2] = 1
                stack[top, 0] = r2
                stack[top, 1] = c2
                top += 1
    return count == total


@nb.njit(cache=True)
def _after_removal(counts, distinct, unique, x):
    cx = counts[x]
    if cx == 1:
        return distinct - 1, unique - 1
    if cx == 2:
        return distinct, unique + 1
    return distinct, unique


@nb.njit(cache=True)
def best_penalty(dark, lit):
    """min over (switch, button) of |dark − 8| + dark singletons + |lit − 46| + lit singletons."""
    dc = np.zeros(16, np.int64)
    lc = np.zeros(625, np.int64)
    for x in dark:
        dc[x] += 1
    for x in lit:
        lc[x] += 1
    dnd = 0
    dnu = 0
    for x in dc:
        dnd += x > 0
        dnu += x == 1
    lnd = 0
    lnu = 0
    for x in lc:
        lnd += x > 0
        lnu += x == 1
    n = dark.shape[0]
    best = 1 << 30
    for s in range(n):
        nd, nu = _after_removal(dc, dnd, dnu, dark[s])
        pd = abs(nd - TARGET_DARK) + nu
        if pd >= best:
            continue
        xs = lit[s]
        lnd1, lnu1 = _after_removal(lc, lnd, lnu, xs)
        lc[xs] -= 1
        for b in range(n):
            if b != s:
                nd2, nu2 = _after_removal(lc, lnd1, lnu1, lit[b])
                best = min(best, pd + abs(nd2 - TARGET_LIT) + nu2)
        lc[xs] += 1
    return best


@nb.njit(cache=True)
def exact_pairs(dark, lit):
    """Every (switch, button) index pair with Table 1's counts and no extra landmark."""
    dc = np.zeros(16, np.int64)
    lc = np.zeros(625, np.int64)
    for x in dark:
        dc[x] += 1
    for x in lit:
        lc[x] += 1
    n = dark.shape[0]
    out = []
    for s in range(n):
        dc[dark[s]] -= 1
        nd = 0
        nu = 0
        for x in dc:
            nd += x > 0
            nu += x == 1
        dc[dark[s]] += 1
        if nd != TARGET_DARK or nu != 0:
            continue
        lc[lit[s]] -= 1
        for b in range(n):
            if b == s:
                continue
            lc[lit[b]] -= 1
            nd = 0
            nu = 0
            for x in lc:
                nd += x > 0
                nu += x == 1
            if nd == TARGET_LIT and nu == 0:
                out.append((s, b))
            lc[lit[b]] += 1
        lc[lit[s]] += 1
    return out


@nb.njit(cache=True)
def _has_door(blocked, r, c):
    for d in range(4):
        r2 = r + DR[d]
        c2 = c + DC[d]
        if LO <= r2 <= HI and LO <= c2 <= HI and not blocked[r2, c2]:
            return True
    return False


@nb.njit(cache=True)
def energy(blocked, elev, ecells, mode):
    if not connected(blocked):
        return 1000
    penalty = 0
    for j in range(2):
        if not _has_door(blocked, ecells[j, 0], ecells[j, 1]):
            penalty += 50
    _, _, dark, lit = features(blocked, elev, mode)
    return penalty + best_penalty(dark, lit)


@nb.njit(cache=True)
def _random_elevator(xs, other_r, other_c, ring_fraction):
    while True:
        if np.random.random() < ring_fraction:
            side = np.random.randint(4)
            t = np.random.randint(LO, HI + 1)
            if side == 0:
                r, c = 1, t
            elif side == 1:
                r, c = t, G - 2
            elif side == 2:
                r, c = G - 2, t
            else:
                r, c = t, 1
        else:
            j = np.random.randint(xs.shape[0])
            r = xs[j, 0]
            c = xs[j, 1]
        if not (r == other_r and c == other_c):
            return r, c


@nb.njit(cache=True)
def anneal(seed, iters, mode, ring_fraction, t0, t1, found):
    """Simulated annealing; returns (number of exact states recorded in ``found``, best energy)."""
    np.random.seed(seed)
    nx = 9
    blocked = np.zeros((G, G), np.uint8)
    elev = np.zeros((G, G), np.uint8)
    for r in range(G):
        for c in range(G):
            if r < LO or r > HI or c < LO or c > HI:
                blocked[r, c] = 1
    xs = np.empty((nx, 2), np.int64)
    i = 0
    while i < nx:
        r = np.random.randint(LO, HI + 1)
        c = np.random.randint(LO, HI + 1)
        if not blocked[r, c]:
            blocked[r, c] = 1
            xs[i, 0] = r
            xs[i, 1] = c
            i += 1
    ecells = np.empty((2, 2), np.int64)
    ecells[0, 0], ecells[0, 1] = _random_elevator(xs, -1, -1, ring_fraction)
    ecells[1, 0], ecells[1, 1] = _random_elevator(xs, ecells[0, 0], ecells[0, 1], ring_fraction)
    for j in range(2):
        elev[ecells[j, 0], ecells[j, 1]] = 1
    e = energy(blocked, elev, ecells, mode)
    best = e
    n_found = 0
    for it in range(iters):
        temperature = t0 * (t1 / t0) ** (it / iters)
        old_x = xs.copy()
        old_e = ecells.copy()
        if np.random.random() < 0.8:
            j = np.random.randint(nx)
            r = np.random.randint(LO, HI + 1)
            c = np.random.randint(LO, HI + 1)
            if blocked[r, c]:
                continue
            blocked[xs[j, 0], xs[j, 1]] = 0
            blocked[r, c] = 1
            for q in range(2):
                if ecells[q, 0] == xs[j, 0] and ecells[q, 1] == xs[j, 1]:
                    ecells[q, 0] = r
                    ecells[q, 1] = c
            xs[j, 0] = r
            xs[j, 1] = c
        else:
            q = np.random.randint(2)
            ecells[q, 0], ecells[q, 1] = _random_elevator(
                xs, ecells[1 - q, 0], ecells[1 - q, 1], ring_fraction
            )
        for q in range(2):
            elev[old_e[q, 0], old_e[q, 1]] = 0
        for q in range(2):
            elev[ecells[q, 0], ecells[q, 1]] = 1
        e2 = energy(blocked, elev, ecells, mode)
        if e2 <= e or np.random.random() < np.exp((e - e2) / temperature):
            e = e2
            best = min(best, e)
            if e == 0 and n_found < found.shape[0]:
                for jj in range(nx):
                    found[n_found, 2 * jj] = xs[jj, 0]
                    found[n_found, 2 * jj + 1] = xs[jj, 1]
                found[n_found, 18:22] = ecells.ravel()
                n_found += 1
        else:
            for q in range(2):
                elev[ecells[q, 0], ecells[q, 1]] = 0
            for jj in range(nx):
                blocked[xs[jj, 0], xs[jj, 1]] = 0
            xs[:, :] = old_x
            ecells[:, :] = old_e
            for jj in range(nx):
                blocked[xs[jj, 0], xs[jj, 1]] = 1
            for q in range(2):
                elev[ecells[q, 0], ecells[q, 1]] = 1
    return n_found, best


# ----------------------------------------------------------------------------- layouts
Cell = tuple[int, int]
RING = (
    [(1, t) for t in range(LO, HI + 1)]
    + [(G - 2, t) for t in range(LO, HI + 1)]
    + [(t, 1) for t in range(LO, HI + 1)]
    + [(t, G - 2) for t in range(LO, HI + 1)]
)
ROOM = [(r, c) for r in range(LO, HI + 1) for c in range(LO, HI + 1)]
_M = G - 1
SYMMETRIES = (
    lambda r, c: (r, c),
    lambda r, c: (r, _M - c),
    lambda r, c: (_M - r, c),
    lambda r, c: (_M - r, _M - c),
    lambda r, c: (c, r),
    lambda r, c: (c, _M - r),
    lambda r, c: (_M - c, r),
    lambda r, c: (_M - c, _M - r),
)


def canonical(xs, es) -> tuple:
    """The smallest image of (non-floor room cells, elevators) under the square's symmetries."""
    return min(
        (tuple(sorted(f(*x) for x in xs)), tuple(sorted(f(*e) for e in es))) for f in SYMMETRIES
    )


def arrays(xs, es):
    blocked = np.zeros((G, G), np.uint8)
    elev = np.zeros((G, G), np.uint8)
    blocked[:LO, :] = 1
    blocked[HI + 1 :, :] = 1
    blocked[:, :LO] = 1
    blocked[:, HI + 1 :] = 1
    for x in xs:
        blocked[x] = 1
    for e in es:
        elev[e] = 1
    return blocked, elev, np.array(es, dtype=np.int64)


def is_exact(xs, es, mode) -> bool:
    return energy(*arrays(xs, es), mode) == 0


def neighbours(xs, es):
    xs, es = list(xs), list(es)
    for j, x in enumerate(xs):
        for cell in ROOM:
            if cell not in xs:
                yield [*xs[:j], cell, *xs[j + 1 :]], [cell if e == x else e for e in es]
    for q in range(2):
        for cell in RING + xs:
            if cell not in es:
                moved = list(es)
                moved[q] = cell
                yield xs, moved


def closure(seeds, mode, budget):
    """All exact matches reachable from ``seeds`` by single moves (up to symmetry)."""
    exact = {}
    for xs, es in seeds:
        exact.setdefault(canonical(xs, es), (list(xs), list(es)))
    seen = set(exact)
    frontier = list(exact.values())
    started = time.perf_counter()
    while frontier and time.perf_counter() - started < budget:
        xs, es = frontier.pop()
        for nx, ne in neighbours(xs, es):
            key = canonical(nx, ne)
            if key not in seen:
                seen.add(key)
                if is_exact(nx, ne, mode):
                    exact[key] = (nx, ne)
                    frontier.append((nx, ne))
    return list(exact.values()), not frontier


def shaft_layouts():
    """The solid 9-cell shafts on the north wall of issue 2 with every pair of elevators."""
    for height, width in ((3, 3), (1, 9)):
        for left in range(LO, HI - width + 2):
            cells = [(r, c) for r in range(LO, LO + height) for c in range(left, left + width)]
            blocked, _, _ = arrays(cells, [])
            doors = [e for e in cells if _has_door(blocked, *e)]
            for pair in [(a, b) for i, a in enumerate(doors) for b in doors[i + 1 :]]:
                yield cells, list(pair)


def to_map(cell: Cell) -> Cell:
    return (int(cell[0]) - 1, int(cell[1]) - 1)


def candidates(layouts, mode):
    """(builder keywords) for every exact (layout, switch, button)."""
    out = []
    for xs, es in layouts:
        rows, cols, dark, lit = features(*arrays(xs, es)[:2], mode)
        for s, b in exact_pairs(dark, lit):
            out.append(
                {
                    "walls": tuple(sorted(to_map(x) for x in xs if x not in es)),
                    "elevators": tuple(sorted(to_map(e) for e in es)),
                    "switch": to_map((rows[s], cols[s])),
                    "button": to_map((rows[b], cols[b])),
                }
            )
    return out


# ----------------------------------------------------------------------------- learning
def evaluate(layout: dict, sensing: str, hearing: str, seeds: list[int]) -> dict:
    model = build_elevator_escape(**layout, elevator_sensing=sensing, hearing=hearing)
    counts = (model.n_states, model.n_actions, model.n_observations, len(model.landmark_states))
    assert counts == (674, 5, 245, 12), f"{layout}: built model has {counts}"
    assert set(model.landmark_observations) == set(model.designer_landmarks)
    params = LearningParams(trace_cutoff=0.0)
    result: dict = {"layout": layout, "sensing": sensing, "hearing": hearing, "seeds": seeds}
    for algorithm in PAPER:
        steps = [
            landmark_rl.learn(model, algorithm, episodes=10_000, seed=s, params=params).summary()[
                "mean_steps"
            ]
            for s in seeds
        ]
        result[algorithm] = float(np.mean(steps))
        result[f"{algorithm}_runs"] = steps
    result["score"] = sum(abs(math.log(result[a] / PAPER[a])) for a in PAPER)
    return result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sensing", choices=ELEVATOR_SENSING, default="dark_open")
    parser.add_argument("--hearing", choices=HEARING_RULES, nargs="+", default=["dominant"])
    parser.add_argument("--restarts", type=int, default=10, help="annealing restarts")
    parser.add_argument("--iters", type=int, default=300_000, help="annealing steps per restart")
    parser.add_argument("--closure-budget", type=float, default=600.0, help="seconds")
    parser.add_argument("--budget", type=float, default=1200.0, help="seconds of 1-seed learning")
    parser.add_argument("--confirm", type=int, default=8, help="best candidates to re-measure")
    parser.add_argument("--seeds", type=int, default=5, help="seeds of the re-measurement")
    parser.add_argument("--out", default="elevator_search.jsonl", help="one JSON line per result")
    args = parser.parse_args()
    mode = SENSING_CODE[args.sensing]
    out = open(args.out, "a")

    def record(kind: str, **fields) -> None:
        out.write(json.dumps({"kind": kind, "sensing": args.sensing, **fields}) + "\n")
        out.flush()

    started = time.perf_counter()
    shaft = [(xs, es) for xs, es in shaft_layouts() if is_exact(xs, es, mode)]
    n_shaft = sum(1 for _ in shaft_layouts())
    shaft_candidates = candidates(shaft, mode)
    print(
        f"[{args.sensing}] solid shafts: {n_shaft} shaft × elevator layouts, "
        f"{len(shaft_candidates)} exact (layout, switch, button)"
    )
    record("shafts", layouts=n_shaft, exact=len(shaft_candidates))

    found = np.zeros((100_000, 22), np.int64)
    seeds = []
    for restart in range(args.restarts):
        n, best = anneal(restart, args.iters, mode, 0.5, 2.0, 0.05, found)
        seeds += [
            ([tuple(r[2 * j : 2 * j + 2]) for j in range(9)], [tuple(r[18:20]), tuple(r[20:22])])
            for r in found[:n]
        ]
        print(f"  annealing restart {restart}: best distance {best}, exact states visited {n}")
        record("anneal", restart=restart, best=int(best), exact_states=int(n))
    layouts, complete = closure(seeds, mode, args.closure_budget)
    free_candidates = candidates(layouts, mode)
    print(
        f"  free layouts: {len(layouts)} exact up to symmetry "
        f"({'closed under single moves' if complete else 'closure cut by its budget'}), "
        f"{len(free_candidates)} with switch and button; {time.perf_counter() - started:.0f} s"
    )
    record("free", layouts=len(layouts), exact=len(free_candidates), closed=complete)

    pool = [(c, h) for c in shaft_candidates + free_candidates for h in args.hearing]
    random.Random(0).shuffle(pool)
    screened = []
    learn_start = time.perf_counter()
    for layout, hearing in pool:
        if time.perf_counter() - learn_start > args.budget:
            break
        result = evaluate(layout, args.sensing, hearing, [0])
        screened.append(result)
        record("screen", **result)
    screened.sort(key=lambda r: r["score"])
    print(f"  screened {len(screened)} of {len(pool)} candidates (1 seed)")
    confirmed = []
    for r in screened[: args.confirm]:
        result = evaluate(r["layout"], args.sensing, r["hearing"], list(range(args.seeds)))
        confirmed.append(result)
        record("confirm", **result)
    confirmed.sort(key=lambda r: r["score"])
    print(f"{'Sarsa(λ)':>9} {'SarsaLM':>8} {'score':>6}  reading")
    print(f"{PAPER['sarsa_lambda']:9.1f} {PAPER['sarsa_landmark']:8.1f}  (paper)")
    for r in confirmed:
        print(
            f"{r['sarsa_lambda']:9.1f} {r['sarsa_landmark']:8.1f} {r['score']:6.3f}  "
            f"{r['hearing']} {r['layout']}"
        )
    if confirmed:
        best = confirmed[0]
        model = build_elevator_escape(
            **best["layout"], elevator_sensing=args.sensing, hearing=best["hearing"]
        )
        print("\n".join(model.layout.cells))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
