"""Prototype filters on top of the ``history`` preset, on ``hidden_exit_rooms`` design maps.

Not a preset and not in ``landmark_rl.discovery``: each filter is applied once, after the
identification episodes, to the set the ``history`` preset identified (DDCF), using the
recorded identification episodes. Filters:

* ``power k``: keep an observation only if some action's history table has at least ``k``
  steps per cell seen (``max_a N(o, a) / (rows seen · columns seen) ≥ k``): a G-test that did
  not reject on a table with fewer counts than cells had no power to reject.
* ``rejectable``: keep an observation only if some action's table with df > 0 could have
  rejected independence at all — 2·N·min(H(rows), H(columns)) (the largest G a table with
  these margins can reach: G = 2N·I(h; x)) above the critical value — or no table has df > 0
  (its next observation is one per action and history: the purity filter judges it).
* ``lower q``: an observation whose single-action successors vary (the ``noisy_purity`` branch)
  is kept only if min over its sampled 1..8-action sequences of s − 1.5/√n ≥ q (a lower
  confidence bound of the end's share, where the preset takes the upper one, s + 1.5/√n ≥ 0.8).
* ``lower q (n≥10)``: the same bound over the sequences sampled at least 10 times only (a
  concept in that branch without such a sequence fails: no evidence, no pass).
* ``reading channel`` (a diagnostic, it uses the observation's structure): a heard
  observation is kept only if purity 1.0 holds over 1..8-action sequences when the ends are
  read without their heard direction (the deterministic branch's rule on the reading channel).
* ``sibling classes`` (generic): observations that follow o under an action whose most
  frequent outcome from o is o itself (a stationary move, resampling the reading) are merged
  into classes (connected components); a concept of the noisy branch is kept only if purity 1.0
  holds with the ends read as classes.
* ``sibling classes, 0.8 + margin``: the same classes with the preset's noisy rule
  (min s + 1.5/√n ≥ 0.8 with the ends read as classes) instead of purity 1.0.
* ``action context``: drop an observation the G-test with the previous action as history
  (``history_reference(..., action_context=True)``, A + 1 rows) finds dependent.

Steps: SarsaLandmark given the filtered set from the first episode (``learn(..., landmarks=)``)
beside the same for the unfiltered set — an approximation of a filter inside the identifier
(there the mask also changes the identification episodes).

Usage::

    .venv/bin/python docs/design/hidden_exit/candidate_filters.py --maps 12 --seeds 3
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
from scipy.stats import chi2, norm

sys.path.insert(0, str(Path(__file__).parent))
import hidden_exit_design as design

from landmark_rl.agents import learn
from landmark_rl.discovery import DiscoveryParams
from landmark_rl.discovery.history_test import history_reference
from landmark_rl.discovery.purity_test import purity_reference
from landmark_rl.domains import generator

POWERS = (0.5, 1.0, 2.0, 4.0)
LOWERS = (0.3, 0.5)
#: ``lower q (n≥10)``: the same bound over the sequences sampled ≥ 10 times only (none: fails).
SAMPLED_LOWERS = (0.2, 0.35)


def _entropy(counts) -> float:
    n = np.array(list(counts), dtype=float)
    q = n / n.sum()
    return float(-(q * np.log(q)).sum())


def evidence(episodes, n_obs, n_act, z, min_visits, alpha, action_context=False):
    """Per observation: the largest steps per table cell over its actions; whether some table
    with df > 0 could have rejected (2·N·min(H(rows), H(columns)) > the critical value: the
    largest G a table with these margins can have); whether some table has df > 0; and the
    test's dependent mask."""
    cells, _, _, dependent = history_reference(
        episodes, n_obs, n_act, z, min_visits, action_context=action_context
    )
    rows: dict = {}
    cols: dict = {}
    for (o, a, h, x), n in cells.items():
        rows.setdefault((o, a), {}).setdefault(h, 0)
        rows[o, a][h] += n
        cols.setdefault((o, a), {}).setdefault(x, 0)
        cols[o, a][x] += n
    per_cell = np.zeros(n_obs)
    rejectable = np.zeros(n_obs, dtype=bool)
    varied = np.zeros(n_obs, dtype=bool)
    for (o, a), row in rows.items():
        col = cols[o, a]
        n = sum(row.values())
        per_cell[o] = max(per_cell[o], n / (len(row) * len(col)))
        df = (len(row) - 1) * (len(col) - 1)
        if df > 0:
            varied[o] = True
            g_max = 2 * n * min(_entropy(row.values()), _entropy(col.values()))
            rejectable[o] |= g_max > chi2.isf(alpha / n_act, df)
    return per_cell, rejectable, varied, dependent


def _reading_purity(on_reading, episodes, n_act, params, o, margin=None) -> float:
    """purity_reference with the ends read on the reading channel (heard direction dropped) and
    the concept still the whole observation ``o``."""
    mixed = []
    for (reading, actions), (observations, _) in zip(on_reading, episodes, strict=True):
        marked = np.where(observations == o, -1, reading)  # the concept keeps its own id
        mixed.append((marked, actions))
    if margin is None:
        return purity_reference(mixed, n_act, params.purity_depth, params.purity_samples, 0.0, -1)[
            0
        ]
    return purity_reference(mixed, n_act, params.purity_depth, params.purity_samples, margin, -1)[2]


def _sibling_classes(episodes, n_obs, min_stay=3):
    """Observation classes: o and x are siblings when x followed o under an action whose most
    frequent outcome from o (≥ ``min_stay`` times) is o itself (a move that kept the state and
    resampled the reading); classes are the connected components of sibling pairs."""
    counts: dict = {}
    for observations, actions in episodes:
        for t in range(len(actions)):
            key = (int(observations[t]), int(actions[t]))
            row = counts.setdefault(key, {})
            x = int(observations[t + 1])
            row[x] = row.get(x, 0) + 1
    parent = list(range(n_obs))

    def find(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for (o, _), row in counts.items():
        if row.get(o, 0) >= min_stay and row[o] == max(row.values()):
            for x in row:
                parent[find(x)] = find(o)
    return np.array([find(i) for i in range(n_obs)])


def score(found, truth):
    found, truth = set(found), set(truth)
    p = len(found & truth) / len(found) if found else math.nan
    r = len(found & truth) / len(truth) if truth else math.nan
    return p, r


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maps", type=int, default=12, help="map seeds 0..N-1 (N ≤ 100)")
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--episodes", type=int, default=2000)
    parser.add_argument("--kind", default=design.KIND)
    args = parser.parse_args(argv)
    if not 1 <= args.maps <= 100:
        parser.error("--maps: design map seeds are 0..99")
    design.api.make_identifier = design._recording_make_identifier
    params = DiscoveryParams.preset("history")
    keys = [
        "history", *(f"power {k}" for k in POWERS), "rejectable",
        *(f"lower {q}" for q in LOWERS), "power 4.0 + lower 0.3",
        *(f"lower {q} (n≥10)" for q in SAMPLED_LOWERS), "action context", "both",
        "reading channel", "sibling classes", "sibling classes, 0.8 + margin",
    ]  # fmt: skip
    acc = {k: {"p": [], "r": [], "r_plain": [], "n": [], "ratio": []} for k in keys}
    t0 = time.perf_counter()
    for map_seed in range(args.maps):
        model = generator.generate(args.kind, map_seed)
        truth = np.setdiff1d(model.landmark_observations, model.goal_observations).tolist()
        goals = model.goal_observations.tolist()
        plain = [o for o in truth if " hear " not in model.observation_names[o]]
        n_obs, n_act = model.n_observations, model.n_actions
        z = float(norm.isf(params.history_alpha / n_act))
        none = np.mean([
            learn(model, "sarsa_landmark_none", episodes=args.episodes, seed=s).steps.mean()
            for s in range(args.seeds)
        ])  # fmt: skip
        steps = {k: [] for k in keys}
        for s in range(args.seeds):
            design._recorded.clear()
            run = learn(model, "sarsa_landmark_ddcf", episodes=args.episodes, seed=s,
                        discovery=params)  # fmt: skip
            episodes = list(design._recorded)
            found = sorted(set(run.discovery.landmarks) - set(goals))
            alpha = params.history_alpha
            per_cell, rejectable, varied, _ = evidence(
                episodes, n_obs, n_act, z, params.history_min_visits, alpha
            )
            dep_action = evidence(
                episodes, n_obs, n_act, z, params.history_min_visits, alpha, True
            )[3]
            sets = {"history": found, "action context": [o for o in found if not dep_action[o]]}
            sets["rejectable"] = [o for o in found if rejectable[o] or not varied[o]]
            for k in POWERS:
                sets[f"power {k}"] = [o for o in found if per_cell[o] >= k]
            sets["both"] = [o for o in sets["power 1.0"] if not dep_action[o]]
            lower = {}
            for o in found:
                _, single, low = purity_reference(
                    episodes, n_act, params.purity_depth, params.purity_samples, -1.5, o
                )
                lower[o] = low if single < 1.0 else math.inf  # deterministic: judged as before
            for q in LOWERS:
                sets[f"lower {q}"] = [o for o in found if lower[o] >= q]
            sets["power 4.0 + lower 0.3"] = [o for o in sets["power 4.0"] if lower[o] >= 0.3]
            sampled = {}
            for o in found:
                _, single, low = purity_reference(episodes, n_act, params.purity_depth, 10, -1.5, o)
                # single is over sequences sampled ≥ 10 times here; the branch is the preset's
                sampled[o] = low if lower[o] != math.inf else math.inf
            for q in SAMPLED_LOWERS:
                sets[f"lower {q} (n≥10)"] = [o for o in found if sampled[o] >= q]
            names = model.observation_names
            reading_id = {}
            channel = np.array([reading_id.setdefault(n.split(" hear ")[0], len(reading_id))
                                for n in names])  # fmt: skip
            on_reading = [(channel[obs], act) for obs, act in episodes]
            sets["reading channel"] = [
                o
                for o in found
                if " hear " not in names[o]
                or _reading_purity(on_reading, episodes, n_act, params, o) >= 1.0
            ]
            cls = _sibling_classes(episodes, n_obs)
            on_class = [(cls[obs], act) for obs, act in episodes]
            sets["sibling classes"] = [
                o
                for o in found
                if lower[o] == math.inf
                or _reading_purity(on_class, episodes, n_act, params, o) >= 1.0
            ]
            sets["sibling classes, 0.8 + margin"] = [
                o
                for o in found
                if lower[o] == math.inf
                or _reading_purity(on_class, episodes, n_act, params, o, params.purity_margin)
                >= params.noisy_purity
            ]
            for key, chosen in sets.items():
                p, r = score(chosen, truth)
                acc[key]["r_plain"].append(score(chosen, plain)[1])
                acc[key]["p"].append(p)
                acc[key]["r"].append(r)
                acc[key]["n"].append(len(chosen))
                given = learn(model, "sarsa_landmark", episodes=args.episodes, seed=s,
                              landmarks=sorted(set(chosen) | set(goals)))  # fmt: skip
                steps[key].append(given.steps.mean())
        for key in keys:
            acc[key]["ratio"].append(np.mean(steps[key]) / none)
        print(f"map {map_seed}: {time.perf_counter() - t0:.0f} s", flush=True)
    print(f"{args.kind} seeds 0..{args.maps - 1} x run seeds 0..{args.seeds - 1}, "
          f"{args.episodes} episodes ({time.perf_counter() - t0:.0f} s); steps: SarsaLandmark "
          "given the set from episode 0")  # fmt: skip
    print(f"{'filter on history':<22} {'precision':>9} {'recall':>7} {'recall*':>7} {'found':>6} "
          f"{'steps/none':>10}")  # fmt: skip
    for key in keys:
        a = acc[key]
        p = [x for x in a["p"] if not math.isnan(x)]
        print(
            f"{key:<22} {np.mean(p) if p else math.nan:>9.3f} {np.nanmean(a['r']):>7.3f} "
            f"{np.nanmean(a['r_plain']):>7.3f} "
            f"{np.mean(a['n']):>6.1f} {np.mean(a['ratio']):>10.3f}"
            f"{'' if len(p) == len(a['p']) else f'  ({len(a[chr(112)]) - len(p)} empty)'}"
        )
    print("recall*: recall of the landmarks without a heard direction (all of them on other kinds)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
