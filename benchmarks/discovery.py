"""Benchmark of landmark identification: MDD against DDCF on the paper's domains.

For each domain and identifier: mean identification CPU seconds per run (Figure 4), the ratio
MDD / DDCF, the learning CPU seconds of the whole run, mean |C| and mean searched-set size
(|C_f| for DDCF; Table 3), precision and recall (Figure 5), mean steps per episode. Runs one
process, one run at a time.

Usage::

    .venv/bin/python benchmarks/discovery.py [--seeds 2] [--episodes N] [--domains a,b]
        [--set peak_neighbourhood=adjacent ...]
"""

from __future__ import annotations

import argparse
import ast
import math
import time
import warnings

import numpy as np

from landmark_rl.agents import learn
from landmark_rl.discovery import DiscoveryParams
from landmark_rl.domains import DEFAULT_EPISODES, DOMAIN_NAMES, load_domain


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--episodes", type=int, default=None, help="default: the domain's")
    parser.add_argument("--domains", default=",".join(DOMAIN_NAMES))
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
    discovery = DiscoveryParams(**overrides)
    print(f"discovery parameters: {discovery}")
    # Compile the kernels before timing anything.
    learn(load_domain("four_rooms"), "sarsa_landmark_ddcf", episodes=3, seed=0)
    header = (
        f"{'domain':<20} {'id':<5} {'id cpu s':>9} {'learn cpu s':>11} {'|C|':>6} {'|Cf|':>6} "
        f"{'prec':>5} {'rec':>5} {'found':>5} {'steps':>7}"
    )
    print(header)
    ratios = {}
    for name in args.domains.split(","):
        model = load_domain(name)
        episodes = args.episodes or DEFAULT_EPISODES[name]
        cpu = {}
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
                        s.identification_cpu_seconds, result.learning_cpu_seconds,
                        s.mean_concepts, s.mean_filtered_concepts, s.precision, s.recall,
                        len(s.landmarks), result.steps.mean(),
                    )
                )  # fmt: skip
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN precision columns
                m = np.nanmean(np.array(rows, dtype=float), axis=0)
            cpu[kind] = m[0]
            print(
                f"{name:<20} {kind:<5} {m[0]:>9.3f} {m[1]:>11.2f} {m[2]:>6.1f} {m[3]:>6.1f} "
                f"{m[4]:>5.2f} {m[5]:>5.2f} {m[6]:>5.1f} {m[7]:>7.1f}",
                flush=True,
            )
        ratios[name] = cpu["mdd"] / cpu["ddcf"] if cpu["ddcf"] > 0 else math.nan
    print("identification CPU ratio MDD / DDCF:")
    for name, ratio in ratios.items():
        print(f"  {name:<20} {ratio:.2f}")
    return 0


if __name__ == "__main__":
    t0 = time.perf_counter()
    status = main()
    print(f"wall {time.perf_counter() - t0:.0f} s")
    raise SystemExit(status)
