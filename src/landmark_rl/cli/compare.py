"""``landmark-rl compare DIR...``: tables and one figure comparing entries over stored runs.

Each DIR is a sweep store's spec directory (``results/<hash>``), a directory below one (a domain
or a domain's algorithm), a curve CSV of ``run --curve-out`` or a directory of them. The score of
a run is its mean steps per episode (lower is better); the aggregates are rliable-style (IQM,
performance profiles, probability of improvement) with stratified bootstrap intervals
(:mod:`landmark_rl.report.compare`, docs/compare.md).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from landmark_rl.cli.options import nonempty
from landmark_rl.errors import LandmarkRLError


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "compare",
        help="compare stored runs or curve CSVs: IQM, performance profiles, probability of "
        "improvement",
        description="Tables and one figure over stored runs (results/<hash>, or a domain or "
        "algorithm directory below it) or curve CSVs (run --curve-out): IQM, mean and median of "
        "normalised steps, performance profiles and the probability of improvement over the "
        "reference, with 95% stratified bootstrap intervals, and paired comparisons by run "
        "index. Lower steps are better.",
    )
    parser.add_argument(
        "paths",
        metavar="DIR",
        nargs="+",
        type=nonempty,
        help="a spec directory or a directory below it, a curve CSV or a directory of them",
    )
    parser.add_argument(
        "--reference",
        metavar="ENTRY",
        help="the entry the others are compared with (default: the tables' first entry: the "
        "paper's entries in Table 2's order, Sarsa(λ) first, then the others as found)",
    )
    parser.add_argument(
        "--normalise",
        default="median",
        choices=("median", "none"),
        help="per-task scale of the steps before pooling tasks: median (steps / the task's "
        "median over all runs) or none (default: %(default)s)",
    )
    parser.add_argument(
        "--out",
        metavar="DIR",
        type=nonempty,
        help="write compare.md, compare.json and the figure compare.png / .svg here",
    )
    parser.add_argument("--no-figures", action="store_true", help="with --out: tables only")
    parser.add_argument("--json", action="store_true", help="print the comparison as JSON")
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    # scipy.stats and the store load here, not when the CLI starts.
    from landmark_rl.files import check_output_directory, check_output_file
    from landmark_rl.report.compare import (
        compare_scores,
        comparison_paths,
        json_text,
        load_scores,
        markdown,
        write_comparison,
    )

    if args.no_figures and not args.out:  # as show --svg: an option without effect is said
        raise LandmarkRLError("--no-figures has no effect without --out DIR (no figure is written)")
    if args.out:
        check_output_directory(args.out)
        # Each file too: a folder in the way of the last one would leave the others written.
        for planned in comparison_paths(Path(args.out), figures=not args.no_figures):
            check_output_file(planned, "--out")
    scores = load_scores(args.paths)
    comparison = compare_scores(scores, normalise=args.normalise, reference=args.reference)
    if args.json:
        print(json_text(comparison))
    else:
        print(markdown(comparison), end="")
    if args.out:
        for path in write_comparison(comparison, Path(args.out), figures=not args.no_figures):
            print(f"wrote {path}", file=sys.stderr)
    return 0
