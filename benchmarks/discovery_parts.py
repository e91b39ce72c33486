"""Where a discovery preset's identification CPU goes on the paper's five domains, against paper.

For runs 0..N-1 of the ``paper`` spec and MDD/DDCF, the identification episodes of the ``paper``
preset and of another (default ``history``) are regenerated as the CPU pass does
(``discovery_presets.paper_domains``: the preset takes the paper entry's run address and learning
parameters). Each run is replayed ``--repeats`` times through a fresh identifier
(``cpu_pass.replay``); the median identification CPU of both presets and their ratio are printed.
One more replay of the preset's runs, with a process-CPU timer around each part of the identifier
called once an episode, splits its CPU: the history test (``HistoryTest.add``), the aliasing
filter's counts (``PurityTest.add``), DD bags and structure (what the paper preset pays too), the
round (``Identifier._search``) and the rest (``observe_episode``'s own Python). Of the round,
``--repeats`` more replays time the aliasing filter's queries (``PurityTest.impure``, one call
for a round's concepts; the concepts asked for the first time replay the stored episodes together,
in one pass; ``shares`` / ``noisy_purity`` where a reference path asks them) with wall-clock
timers (CPU timers would cost more than many queries; the least replay, less what a timer pair
measures around an empty call): "purity queries", approximate (time waiting for the CPU adds to it
on a loaded machine); the rest of the round is the rule's numpy and Python and ``Identifier._pure``
around the queries. One thread, one process.

Usage::

    .venv/bin/python benchmarks/discovery_parts.py [--runs 2] [--preset history] [--repeats 3]
        [--domains a,b] [--json out.json]
"""

from __future__ import annotations

import os

for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

#: Part → the (module, class, method) timed for it, each called about once per episode.
PARTS = {
    "history test": [("history_test", "HistoryTest", "add")],
    "purity counts": [("purity_test", "PurityTest", "add")],
    "DD bags, structure": [
        ("diverse_density", "DiverseDensity", "add_bag"),
        ("diverse_density", "DiverseDensity", "set_distances"),
        ("identify", "MDDIdentifier", "_update_structure"),
        ("identify", "DDCFIdentifier", "_update_structure"),
    ],
    "round": [("identify", "Identifier", "_search")],
}
#: The aliasing filter's queries, called many times a round (timed in a replay of their own).
QUERIES = [
    ("purity_test", "PurityTest", "impure"),
    ("purity_test", "PurityTest", "shares"),
    ("purity_test", "PurityTest", "noisy_purity"),
]
#: The columns printed, in order ("purity queries" is a part of "round").
COLUMNS = ["history test", "purity counts", "round", "purity queries", "DD bags, structure"]
COLUMNS += ["rest"]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=2)
    parser.add_argument("--preset", default="history")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--domains", help="default: the paper spec's five")
    parser.add_argument("--json", metavar="PATH")
    args = parser.parse_args(argv)
    rows = measure(args.runs, args.preset, args.repeats, args.domains)
    names = COLUMNS
    print(f"\n{args.preset} vs paper, identification CPU per run (ms, mean over runs)")
    print(
        "| domain | method | paper | " + args.preset + " | × paper | "
        + " | ".join(names) + " |"
    )  # fmt: skip
    print("|---|---|" + "---:|" * (3 + len(names)))
    for domain in dict.fromkeys(r["domain"] for r in rows):
        for method in ("mdd", "ddcf"):
            mine = [r for r in rows if r["domain"] == domain and r["method"] == method]
            paper = np.mean([r["paper"] for r in mine]) * 1e3
            preset = np.mean([r["preset"] for r in mine]) * 1e3
            ratio = np.mean([r["preset"] / r["paper"] for r in mine])
            parts = [np.mean([r["parts"][n] for r in mine]) * 1e3 for n in names]
            print(
                f"| {domain} | {method.upper()} | {paper:.1f} | {preset:.1f} | {ratio:.1f} | "
                + " | ".join(f"{p:.1f}" for p in parts) + " |"
            )  # fmt: skip
    if args.json:
        with open(args.json, "w", encoding="utf-8") as handle:
            json.dump(rows, handle, indent=1)
    return 0


def measure(runs: int, preset: str, repeats: int, domains: str | None) -> list[dict]:
    """One row per (domain, method, run): median CPU seconds of both presets and the parts."""
    from importlib.resources import files

    from discovery_presets import _discovery_override

    from landmark_rl.discovery import DiscoveryParams
    from landmark_rl.domains import load_domain
    from landmark_rl.experiments.cpu_pass import discovery_episodes, replay
    from landmark_rl.experiments.spec import DISCOVERY_ALGORITHMS, load_spec
    from landmark_rl.experiments.store import RunAddress
    from landmark_rl.experiments.worker import run_params

    spec = load_spec(str(files("landmark_rl.experiments_specs") / "paper.toml"))
    rows = []
    for domain in domains.split(",") if domains else spec.domains:
        model = load_domain(domain)
        for algorithm in ("sarsa_landmark_mdd", "sarsa_landmark_ddcf"):
            kind = DISCOVERY_ALGORITHMS[algorithm]
            other = DiscoveryParams.preset(preset)
            for run in range(runs):
                address = RunAddress(spec.name, domain, algorithm, run)
                paper_episodes, _, _ = discovery_episodes(spec, address, model)
                with _discovery_override(other):
                    episodes, stats, _ = discovery_episodes(spec, address, model)
                paper = run_params(spec, algorithm)[1]

                def cpu(params, recorded, kind=kind, model=model):
                    seconds = [
                        replay(kind, model, params, recorded).identification_cpu_seconds
                        for _ in range(repeats)
                    ]
                    return float(np.median(seconds))

                row = {
                    "domain": domain, "method": algorithm.rsplit("_", 1)[1], "run": run,
                    "paper": cpu(paper, paper_episodes), "preset": cpu(other, episodes),
                    "steps": int(sum(len(item[1]) for item in episodes)),
                    "landmarks": list(stats.landmarks),
                }  # fmt: skip
                with _timed(PARTS, time.process_time) as spent:
                    timed = replay(kind, model, other, episodes)
                # The queries: wall-clock timers (cheaper than CPU ones at this call rate; the
                # least of `repeats` replays, as waiting for the CPU only adds) less what a
                # timer pair measures around a call that does nothing.
                queries = []
                for _ in range(repeats):
                    with _timed({"purity queries": QUERIES}, time.perf_counter) as timed_queries:
                        replay(kind, model, other, episodes)
                    queries.append(timed_queries)
                least = min(queries, key=lambda q: q.get("purity queries", 0.0))
                spent["purity queries"] = least.get("purity queries", 0.0) - (
                    least["calls"] * _timer_cost()
                )
                row["queries"] = least["calls"]
                row["parts"] = _split(spent, timed.identification_cpu_seconds)
                rows.append(row)
                print(json.dumps(row), flush=True)
    return rows


def _split(spent: dict[str, float], total: float) -> dict[str, float]:
    """The timed replay's seconds by part (the purity queries, a part of the round, aside)."""
    parts = {name: spent.get(name, 0.0) for name in PARTS}
    parts["rest"] = total - sum(parts.values())
    parts["purity queries"] = spent["purity queries"]
    parts["total"] = total
    return parts


def _timer_cost() -> float:
    """Seconds a timer pair of :class:`_timed` measures around a call that does nothing."""

    class Empty:
        def nothing(self) -> None:
            return None

    with _timed({"nothing": [(Empty, "nothing")]}, time.perf_counter) as spent:
        empty = Empty()
        for _ in range(20000):
            empty.nothing()
    return spent["nothing"] / spent["calls"]


class _timed:
    """Timers (``clock``) around the methods of ``parts`` (restored on exit); counts calls."""

    def __init__(self, parts: dict, clock) -> None:
        self.parts, self.clock = parts, clock

    def __enter__(self) -> dict[str, float]:
        import importlib

        self.spent: dict[str, float] = {"calls": 0}
        self.saved = []
        for name, targets in self.parts.items():
            for target in targets:
                if len(target) == 2:
                    cls, method = target
                else:
                    module = importlib.import_module(f"landmark_rl.discovery.{target[0]}")
                    cls, method = getattr(module, target[1]), target[2]
                original = cls.__dict__.get(method)
                if original is None:  # inherited: timed where it is defined
                    continue
                self.saved.append((cls, method, original))
                setattr(cls, method, self._wrap(original, name))
        return self.spent

    def _wrap(self, function, name):
        spent, clock = self.spent, self.clock

        def timed(*args, **kwargs):
            start = clock()
            try:
                return function(*args, **kwargs)
            finally:
                spent[name] = spent.get(name, 0.0) + clock() - start
                spent["calls"] += 1

        return timed

    def __exit__(self, *exc) -> None:
        for cls, method, original in reversed(self.saved):
            setattr(cls, method, original)


if __name__ == "__main__":
    raise SystemExit(main())
