"""Presets on design maps of ``hidden_exit_rooms`` (map seeds < 100), with a diagnosis.

For every map × run seed: mean steps of ``sarsa_landmark_none``, ``sarsa_landmark`` (every
true landmark) and DDCF with the ``paper``, ``improved`` and ``history`` presets (precision,
recall as the identifier reports them). For the ``history`` runs the identification episodes
are recorded (a wrapper around ``make_identifier``), and every identified or true non-goal
landmark is described: how many places emit it, whether it carries a hearing reading, the
history-independence G-test recomputed from the episodes (``history_reference``: the largest
G / critical value over the actions, total visits, the table's cells seen) and the aliasing
filter's scores (``purity_reference``: share, single-action share, lowest s + m/√n).

Usage (from the worktree)::

    .venv/bin/python docs/design/hidden_exit/hidden_exit_design.py --maps 10 --seeds 2 \
        --json /tmp/hidden_exit_design.json
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np
from scipy.stats import chi2, norm

import landmark_rl.agents.api as api
from landmark_rl.agents import learn
from landmark_rl.discovery import DiscoveryParams
from landmark_rl.discovery.history_test import history_reference
from landmark_rl.discovery.purity_test import purity_reference
from landmark_rl.domains import generator

KIND = "hidden_exit_rooms"
PRESETS = ("paper", "improved", "history")
_real_make_identifier = api.make_identifier
_recorded: list = []


def _recording_make_identifier(kind, model, discovery):
    identifier = _real_make_identifier(kind, model, discovery)
    observe = identifier.observe_episode

    def observe_episode(observations, actions, steps, success):
        _recorded.append((np.array(observations, dtype=np.int64)[: steps + 1],
                          np.array(actions, dtype=np.int64)[:steps]))  # fmt: skip
        return observe(observations, actions, steps, success)

    identifier.observe_episode = observe_episode
    return identifier


def describe(model, episodes, params, observations):
    """Per observation: places, hearing, G-test and purity numbers on ``episodes``."""
    n_obs, n_act = model.n_observations, model.n_actions
    z = float(norm.isf(params.history_alpha / n_act))
    cells, statistic, candidate, dependent = history_reference(
        episodes, n_obs, n_act, z, params.history_min_visits
    )
    rows_seen: dict = {}
    cols_seen: dict = {}
    totals: dict = {}
    for (o, a, h, x), n in cells.items():
        rows_seen.setdefault((o, a), set()).add(h)
        cols_seen.setdefault((o, a), set()).add(x)
        totals[o, a] = totals.get((o, a), 0) + n
    places = model.places
    out = []
    for o in observations:
        o = int(o)
        ratio, best = 0.0, None
        for a in range(n_act):
            r, c = len(rows_seen.get((o, a), ())), len(cols_seen.get((o, a), ()))
            df = (r - 1) * (c - 1)
            if r < 2 or c < 2:
                continue
            g = float(statistic[o * n_act + a])
            crit = float(chi2.isf(params.history_alpha / n_act, df))
            if g / crit >= ratio:
                ratio, best = g / crit, (a, totals[o, a], r, c)
        purity, single, score = purity_reference(
            episodes, n_act, params.purity_depth, params.purity_samples, params.purity_margin, o
        )
        emitting = model.states_emitting(o)
        out.append({
            "observation": model.observation_names[o],
            "places": len(set(places[emitting].tolist())),
            "landmark": bool(model.landmark_mask[o]),
            "hearing": " hear " in model.observation_names[o],
            "visits": int(sum(totals.get((o, a), 0) for a in range(n_act))),
            "g_over_critical": ratio,
            "table": best,  # (action, N, rows seen, columns seen) of the largest G / critical
            "candidate": bool(candidate[o]),
            "dependent": bool(dependent[o]),
            "purity": purity, "single": single, "score": score,
        })  # fmt: skip
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--maps", type=int, default=10, help="map seeds 0..N-1 (N ≤ 100)")
    parser.add_argument("--seeds", type=int, default=2, help="run seeds 0..N-1")
    parser.add_argument("--episodes", type=int, default=2000)
    parser.add_argument("--json", help="write the per-map rows here")
    args = parser.parse_args(argv)
    if not 1 <= args.maps <= 100:
        parser.error("--maps: design map seeds are 0..99")
    api.make_identifier = _recording_make_identifier
    rows = []
    t0 = time.perf_counter()
    for map_seed in range(args.maps):
        model = generator.generate(KIND, map_seed)
        truth = np.setdiff1d(model.landmark_observations, model.goal_observations)
        row = {"map": map_seed, "states": model.n_states, "truth": int(truth.size)}
        row.update(steps={}, precision={}, recall={}, found={}, diagnosis=[])
        for algorithm in ("sarsa_landmark_none", "sarsa_landmark"):
            row["steps"][algorithm] = [
                float(learn(model, algorithm, episodes=args.episodes, seed=s).steps.mean())
                for s in range(args.seeds)
            ]
        for preset in PRESETS:
            params = DiscoveryParams.preset(preset)
            key = f"ddcf/{preset}"
            row["steps"][key], row["precision"][key], row["recall"][key] = [], [], []
            row["found"][key] = []
            for s in range(args.seeds):
                _recorded.clear()
                run = learn(model, "sarsa_landmark_ddcf", episodes=args.episodes, seed=s,
                            discovery=params)  # fmt: skip
                found = sorted(set(run.discovery.landmarks) - set(model.goal_observations))
                row["steps"][key].append(float(run.steps.mean()))
                row["precision"][key].append(run.discovery.precision)
                row["recall"][key].append(run.discovery.recall)
                row["found"][key].append(len(found))
                if preset == "history":
                    asked = sorted(set(found) | set(truth.tolist()))
                    for item in describe(model, list(_recorded), params, asked):
                        item.update(seed=s, identified=item["observation"] in
                                    {model.observation_names[o] for o in found})  # fmt: skip
                        row["diagnosis"].append(item)
        rows.append(row)
        print(f"map {map_seed}: {time.perf_counter() - t0:.0f} s", flush=True)
    print(f"{KIND} seeds 0..{args.maps - 1} x run seeds 0..{args.seeds - 1}, {args.episodes} "
          f"episodes ({time.perf_counter() - t0:.0f} s)")  # fmt: skip
    print(f"{'method':<16} {'precision':>9} {'recall':>7} {'found':>6} {'steps/none':>10} "
          f"{'steps/true':>10} {'no slower':>9}")  # fmt: skip
    for key in ("sarsa_landmark", *(f"ddcf/{p}" for p in PRESETS)):
        ratio = [
            np.mean(r["steps"][key]) / np.mean(r["steps"]["sarsa_landmark_none"]) for r in rows
        ]
        true = [np.mean(r["steps"][key]) / np.mean(r["steps"]["sarsa_landmark"]) for r in rows]
        slower = [np.mean(r["steps"][key]) <= np.mean(r["steps"]["sarsa_landmark_none"])
                  for r in rows]  # fmt: skip
        p = [x for r in rows for x in r["precision"].get(key, []) if not math.isnan(x)]
        rc = [x for r in rows for x in r["recall"].get(key, []) if not math.isnan(x)]
        n = [x for r in rows for x in r["found"].get(key, [])]
        mp, mr = (np.mean(p) if p else math.nan), (np.mean(rc) if rc else math.nan)
        mn = np.mean(n) if n else math.nan
        print(f"{key:<16} {mp:>9.3f} {mr:>7.3f} {mn:>6.1f} {np.mean(ratio):>10.3f} "
              f"{np.mean(true):>10.3f} {np.mean(slower):>9.2f}")  # fmt: skip
    if args.json:
        with open(args.json, "w", encoding="utf-8") as handle:
            json.dump(rows, handle, separators=(",", ":"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
