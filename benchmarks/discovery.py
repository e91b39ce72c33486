"""Benchmark of landmark identification: MDD against DDCF on the paper's domains.

For each domain and identifier: mean identification CPU seconds per run (Figure 4) and the part
spent on distances and structure, the ratio DDCF / MDD, the learning CPU seconds of the whole
run, mean |C| and mean searched-set size (|C_f| for DDCF; Table 3), precision and recall
(Figure 5), mean steps per episode. Both DD accounting modes are measured (``dd_update``:
"incremental", the default, and "full", Algorithm 1 as written); their identification results are
identical, only the cost differs. Runs one process, one run at a time, BLAS on one thread.

Usage::

    .venv/bin/python benchmarks/discovery.py [--seeds 2] [--episodes N] [--domains a,b]
        [--modes incremental,full] [--set peak_radius=3 --set min_support=0.5 ...]
"""

from __future__ import annotations

import os

# CPU seconds of a process count every thread: a multi-threaded BLAS spinning on small products
# would bill idle threads to whichever identifier calls it. One thread measures the work itself.
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

import argparse  # noqa: E402
import ast  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402

from landmark_rl.agents import learn  # noqa: E402
from landmark_rl.discovery import DiscoveryParams  # noqa: E402
from landmark_rl.domains import DEFAULT_EPISODES, DOMAIN_NAMES, load_domain  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--episodes", type=int, default=None, help="default: the domain's")
    parser.add_argument("--domains", default=",".join(DOMAIN_NAMES))
    parser.add_argument("--modes", default="incremental,full", help="dd_update modes to measure")
    parser.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE",
        help="override a DiscoveryParams field (value parsed as a Python literal or kept as text)",
    )  # fmt: skip
    args = parser.parse_args(argv)
    overrides = {}
    for item in args.set:
        key, _, text = item.partition("=")
        try:
            overrides[key] = ast.literal_eval(text)
        except (ValueError, SyntaxError):
            overrides[key] = text
    modes = args.modes.split(",")
    print(f"discovery parameters: {DiscoveryParams(**overrides)}")
    # Compile (or load) every kernel and touch every code path before timing anything.
    for kind in ("mdd", "ddcf"):
        for mode in modes:
            learn(
                load_domain("four_rooms"), f"sarsa_landmark_{kind}", episodes=30, seed=0,
                discovery=DiscoveryParams(**{**overrides, "dd_update": mode}),
            )  # fmt: skip
    tables = {}
    for mode in modes:
        discovery = DiscoveryParams(**{**overrides, "dd_update": mode})
        print(f"\ndd_update={mode}")
        tables[mode] = _measure(args, discovery)
    for mode, table in tables.items():
        _summary(mode, table)
    return 0


def _measure(args, discovery: DiscoveryParams) -> dict:
    """Per domain and identifier, the means over seeds (printed as they come)."""
    header = (
        f"{'domain':<20} {'id':<5} {'id cpu s':>9} {'struct s':>9} {'learn cpu s':>11} "
        f"{'|C|':>6} {'|Cf|':>6} {'prec':>5} {'rec':>5} {'found':>5} {'steps':>7}"
    )
    print(header)
    table = {}
    for name in args.domains.split(","):
        model = load_domain(name)
        episodes = args.episodes or DEFAULT_EPISODES[name]
        means = {}
        for kind in ("mdd", "ddcf"):
            rows = []
            for seed in range(args.seeds):
                result = learn(
                    model, f"sarsa_landmark_{kind}", episodes=episodes, seed=seed,
                    discovery=discovery,
                )  # fmt: skip
                s = result.discovery
                rows.append(
                    (
                        s.identification_cpu_seconds, s.structure_cpu_seconds,
                        result.learning_cpu_seconds, s.mean_concepts, s.mean_filtered_concepts,
                        s.precision, s.recall, len(s.landmarks), result.steps.mean(),
                    )
                )  # fmt: skip
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN precision columns
                m = np.nanmean(np.array(rows, dtype=float), axis=0)
            means[kind] = m
            print(
                f"{name:<20} {kind:<5} {m[0]:>9.3f} {m[1]:>9.3f} {m[2]:>11.2f} {m[3]:>6.1f} "
                f"{m[4]:>6.1f} {m[5]:>5.2f} {m[6]:>5.2f} {m[7]:>5.1f} {m[8]:>7.1f}",
                flush=True,
            )
        table[name] = means
    return table


def _summary(mode: str, table: dict) -> None:
    """The acceptance table of one mode: DDCF vs MDD cost, identification vs learning."""
    print(
        f"\n[dd_update={mode}] mean identification (DD) CPU seconds per run, its structure part "
        "(MDD: distance\nprecomputation; DDCF: G, D_G, BC/CC/CR, C_f), and the learning CPU of "
        "the whole run:"
    )
    print(
        f"  {'domain':<20} {'MDD':>7} {'DDCF':>7} {'DDCF/MDD':>8} {'MDD st':>7} {'DDCF st':>7} "
        f"{'learn':>7}  checks"
    )
    for name, means in table.items():
        mdd, ddcf = means["mdd"], means["ddcf"]
        learning = min(mdd[2], ddcf[2])
        ratio = ddcf[0] / mdd[0] if mdd[0] > 0 else math.nan
        checks = (
            f"DDCF<MDD {'yes' if ddcf[0] < mdd[0] else 'NO'}, "
            f"id<learn {'yes' if max(mdd[0], ddcf[0]) < learning else 'NO'}"
        )
        print(
            f"  {name:<20} {mdd[0]:>7.3f} {ddcf[0]:>7.3f} {ratio:>8.2f} {mdd[1]:>7.3f} "
            f"{ddcf[1]:>7.3f} {learning:>7.3f}  {checks}"
        )


if __name__ == "__main__":
    t0 = time.perf_counter()
    status = main()
    print(f"wall {time.perf_counter() - t0:.0f} s")
    raise SystemExit(status)
