"""Benchmark of the discovery presets (``paper``, ``improved``) on generated maps (issue 13).

For each preset, side by side, over the maps of a set (``landmark_rl.domains.generator``) × run
seeds: MDD and DDCF precision and recall (mean over runs; runs with an empty identified set have
no precision and are skipped, their count is printed), mean steps per episode as a ratio to
``sarsa_landmark_none`` on the same map and seed (mean of the per-map ratios), and the fraction of
maps where the method is no slower than ``sarsa_landmark_none`` (mean steps over the seeds ≤ its
mean). The reference rows ``sarsa_landmark`` (given the ground-truth landmarks) are printed too.

``--set evaluation`` (default) is the fixed evaluation set of the first two kinds; ``--set
design`` the maps the ``improved`` preset was first designed on; ``--set evaluation2`` /
``design2`` the second sets; ``--set evaluation3`` / ``design3`` the third (stochastic
observations, starts spread over the map; ``evaluation3`` runs with its own run seeds; the second
sets have ``equal_rooms_row``, where the ground-truth landmarks pay off; ``evaluation4``, of the
third set's kinds, with its own run seeds, is the fourth design's held-out set; ``evaluation5``
(with ``hidden_exit_rooms``, ten run seeds a map) the fifth's, ``design5`` every earlier set;
docs/history.md, session 5, improved). ``--param key=value`` overrides preset parameters of the
``improved`` column (design experiments: one change at a time). One process, one run at a time.

Usage::

    .venv/bin/python benchmarks/discovery_presets.py [--set evaluation|design] [--episodes 2000]
        [--presets paper,improved] [--param min_support=0.5 ...] [--json out.json]
"""

from __future__ import annotations

import argparse
import ast
import contextlib
import json
import math
import time

import numpy as np

from landmark_rl.agents import learn
from landmark_rl.discovery import DiscoveryParams
from landmark_rl.domains import generator

SETS = {
    "evaluation": generator.EVALUATION_SET,
    "design": generator.DESIGN_SET,
    "evaluation2": generator.EVALUATION_SET_2,
    "design2": generator.DESIGN_SET_2,
    "design3": generator.DESIGN_SET_3,
    "evaluation3": generator.EVALUATION_SET_3,
    "evaluation4": generator.EVALUATION_SET_4,
    "design5": generator.DESIGN_SET_5,
    "evaluation5": generator.EVALUATION_SET_5,
}
#: Run seeds of each set (default :data:`generator.EVALUATION_RUN_SEEDS`).
RUN_SEEDS = {
    "evaluation3": generator.EVALUATION_RUN_SEEDS_3,
    "evaluation4": generator.EVALUATION_RUN_SEEDS_4,
    "evaluation5": generator.EVALUATION_RUN_SEEDS_5,
}


def _value(text: str):
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def measure(maps, seeds, presets, episodes, overrides=None):
    """Per map: mean steps of every algorithm and per-run discovery statistics."""
    rows = []
    for kind, map_seed in maps:
        model = generator.generate(kind, map_seed)
        row = {"map": f"{kind}/{map_seed}", "steps": {}, "precision": {}, "recall": {}}
        for algorithm in ("sarsa_landmark_none", "sarsa_landmark"):
            row["steps"][algorithm] = [
                float(learn(model, algorithm, episodes=episodes, seed=s).steps.mean())
                for s in seeds
            ]
        for preset in presets:
            params = DiscoveryParams.preset(
                preset, **(overrides if overrides and preset != "paper" else {})
            )
            for kind_ in ("mdd", "ddcf"):
                key = f"{kind_}/{preset}"
                runs = [
                    learn(model, f"sarsa_landmark_{kind_}", episodes=episodes, seed=s,
                          discovery=params)
                    for s in seeds
                ]  # fmt: skip
                row["steps"][key] = [float(r.steps.mean()) for r in runs]
                row["precision"][key] = [r.discovery.precision for r in runs]
                row["recall"][key] = [r.discovery.recall for r in runs]
                row.setdefault("cpu", {})[key] = [
                    r.discovery.identification_cpu_seconds for r in runs
                ]
        rows.append(row)
    return rows


def summarise(rows, key):
    ratios, true_ratios, no_slower = [], [], []
    for row in rows:
        none = np.mean(row["steps"]["sarsa_landmark_none"])
        true = np.mean(row["steps"]["sarsa_landmark"])
        mine = np.mean(row["steps"][key])
        ratios.append(mine / none)
        true_ratios.append(mine / true)
        no_slower.append(mine <= none)
    out = {
        "ratio": float(np.mean(ratios)),
        "true_ratio": float(np.mean(true_ratios)),
        "no_slower": float(np.mean(no_slower)),
    }
    if key in rows[0]["precision"]:
        precision = [p for row in rows for p in row["precision"][key] if not math.isnan(p)]
        recall = [p for row in rows for p in row["recall"][key] if not math.isnan(p)]
        total = sum(len(row["precision"][key]) for row in rows)
        out["precision"] = float(np.mean(precision)) if precision else math.nan
        out["recall"] = float(np.mean(recall)) if recall else math.nan
        out["empty"] = total - len(precision)
    paper = key.split("/")[0] + "/paper"
    if "/" in key and all(paper in row.get("cpu", {}) for row in rows):
        # mean over maps of the per-map ratio of mean identification CPU, same runs
        out["cpu_x_paper"] = float(
            np.mean([np.mean(row["cpu"][key]) / np.mean(row["cpu"][paper]) for row in rows])
        )
    return out


def print_table(rows, keys, title=None):
    """One line a method: precision, recall, empty runs, steps ratios, no-slower share, CPU."""
    if title:
        print(title)
    print(f"{'method':<22} {'precision':>9} {'recall':>7} {'empty':>5} {'steps/none':>10} "
          f"{'steps/true':>10} {'no slower':>9} {'cpu/paper':>9}")  # fmt: skip
    for key in keys:
        s = summarise(rows, key)
        print(
            f"{key:<22} {s.get('precision', math.nan):>9.3f} {s.get('recall', math.nan):>7.3f} "
            f"{s.get('empty', 0):>5} {s['ratio']:>10.3f} {s['true_ratio']:>10.3f} "
            f"{s['no_slower']:>9.2f} {s.get('cpu_x_paper', math.nan):>9.2f}"
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--set", choices=tuple(SETS), default="evaluation")
    parser.add_argument("--episodes", type=int, default=2000)
    parser.add_argument("--presets", default="paper,improved")
    parser.add_argument("--seeds", type=int, help="run seeds 0..N-1 (default: the set's)")
    parser.add_argument("--maps", type=int, help="only the first N maps of the set")
    parser.add_argument("--kind", help="only the maps of this generator kind")
    parser.add_argument("--param", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--json", metavar="PATH", help="also write the per-map numbers")
    parser.add_argument(
        "--paper-domains", type=int, metavar="RUNS",
        help="instead: measure both presets on the paper's five domains over RUNS runs",
    )  # fmt: skip
    args = parser.parse_args(argv)
    if args.paper_domains:
        presets = tuple(p.strip() for p in args.presets.split(",") if p.strip())
        rows = paper_domains(args.paper_domains, presets=presets)
        if args.json:
            with open(args.json, "w", encoding="utf-8") as handle:
                json.dump(rows, handle, indent=1)
        return 0
    maps = SETS[args.set]
    maps = tuple(m for m in maps if m[0] == args.kind) if args.kind else maps
    maps = maps[: args.maps] if args.maps else maps
    default_seeds = RUN_SEEDS.get(args.set, generator.EVALUATION_RUN_SEEDS)
    seeds = tuple(range(args.seeds)) if args.seeds else default_seeds
    overrides = dict(item.split("=", 1) for item in args.param)
    overrides = {k: _value(v) for k, v in overrides.items()}
    presets = [p.strip() for p in args.presets.split(",") if p.strip()]
    t0 = time.perf_counter()
    rows = measure(maps, seeds, presets, args.episodes, overrides)
    print(
        f"{args.set} set: {len(maps)} maps x {len(seeds)} seeds, {args.episodes} episodes"
        + (f", improved with {overrides}" if overrides else "")
        + f" ({time.perf_counter() - t0:.0f} s)"
    )
    keys = ["sarsa_landmark"] + [f"{k}/{p}" for p in presets for k in ("mdd", "ddcf")]
    print_table(rows, keys)
    kinds = sorted({row["map"].split("/")[0] for row in rows})
    for kind in kinds if len(kinds) > 1 else ():
        family = [row for row in rows if row["map"].split("/")[0] == kind]
        print_table(family, keys, title=f"\n{kind} ({len(family)} maps)")
    if args.json:
        with open(args.json, "w", encoding="utf-8") as handle:
            json.dump(rows, handle, indent=1)
    return 0


def paper_domains(
    runs: int = 3, repeats: int = 3, presets: tuple[str, ...] = ("paper", "improved")
) -> list[dict]:
    """Measure (never tune) presets on the paper's five domains, as the CPU pass does.

    For runs 0..``runs``-1 of the ``paper`` spec (its root seed, episodes and parameters) and
    each MDD/DDCF entry of every preset: the identification episodes are regenerated
    (``experiments.cpu_pass.discovery_episodes``; a preset without entries in the spec, such as
    ``history``, takes the paper entry's run address and learning parameters with its own
    discovery parameters) and replayed ``repeats`` times through a fresh identifier
    (``cpu_pass.replay``); the row holds precision, recall and the median identification CPU
    seconds. Run with one thread (``OMP_NUM_THREADS=1``) as the pass does.
    """
    from importlib.resources import files

    from landmark_rl.domains import load_domain
    from landmark_rl.experiments.cpu_pass import discovery_episodes, replay
    from landmark_rl.experiments.spec import DISCOVERY_ALGORITHMS, load_spec
    from landmark_rl.experiments.store import RunAddress
    from landmark_rl.experiments.worker import run_params

    spec = load_spec(str(files("landmark_rl.experiments_specs") / "paper.toml"))
    rows = []
    for domain in spec.domains:
        model = load_domain(domain)
        for algorithm in ("sarsa_landmark_mdd", "sarsa_landmark_ddcf"):
            for preset in presets:
                entry = algorithm if preset == "paper" else f"{algorithm}_{preset}"
                in_spec = entry in DISCOVERY_ALGORITHMS
                entry = entry if in_spec else algorithm
                discovery = (
                    run_params(spec, entry)[1] if in_spec else DiscoveryParams.preset(preset)
                )
                kind = DISCOVERY_ALGORITHMS[entry]
                for run in range(runs):
                    address = RunAddress(spec.name, domain, entry, run)
                    if in_spec:
                        episodes, stats, _ = discovery_episodes(spec, address, model)
                    else:
                        with _discovery_override(discovery):
                            episodes, stats, _ = discovery_episodes(spec, address, model)
                    cpu = [
                        replay(kind, model, discovery, episodes).identification_cpu_seconds
                        for _ in range(repeats)
                    ]
                    rows.append({
                        "domain": domain, "algorithm": algorithm, "preset": preset, "run": run,
                        "precision": stats.precision, "recall": stats.recall,
                        "landmarks": len(stats.landmarks), "cpu": float(np.median(cpu)),
                    })  # fmt: skip
                    print(json.dumps(rows[-1]), flush=True)
    return rows


@contextlib.contextmanager
def _discovery_override(discovery):
    """``cpu_pass.discovery_episodes`` with other discovery parameters than the spec entry's."""
    from landmark_rl.experiments import cpu_pass

    original = cpu_pass.run_params

    def run_params(spec, algorithm):
        return original(spec, algorithm)[0], discovery

    cpu_pass.run_params = run_params
    try:
        yield
    finally:
        cpu_pass.run_params = original


if __name__ == "__main__":
    raise SystemExit(main())
