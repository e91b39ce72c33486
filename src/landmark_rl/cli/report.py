"""``landmark-rl report RESULTS_DIR``: write the report from whatever runs are stored.

``RESULTS_DIR`` is a spec directory (``results/<spec hash>``) or a results root; a root holding
several specs gets one report per spec. Each report is ``report.md``, ``report.json`` and
``figures/`` (PNG and SVG) in the spec directory, or under ``--out``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from landmark_rl.cli.options import nonempty
from landmark_rl.cli.reproduce import add_cpu_pass_options, check_cpu_pass_options, cpu_pass


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "report",
        help="write report.md / report.json / figures from stored results",
        description="Tables 1-3, Figures 4-5, learning curves, domain figures and the paper's "
        "claims (holds / does not hold) from the runs stored under RESULTS_DIR.",
    )
    parser.add_argument(
        "results_dir", metavar="RESULTS_DIR", type=nonempty, help="results root or spec directory"
    )
    parser.add_argument(
        "--out",
        metavar="DIR",
        type=nonempty,
        help="write the report here (default: the spec directory)",
    )
    parser.add_argument("--no-figures", action="store_true", help="tables and claims only")
    parser.add_argument(
        "--no-progress", action="store_true", help="no progress lines of the CPU pass"
    )
    add_cpu_pass_options(parser)
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    # experiments and report (matplotlib, scipy.stats) load here, not when the CLI starts.
    from landmark_rl.experiments.store import find_spec_dirs
    from landmark_rl.files import check_output_directory
    from landmark_rl.report import write_report

    check_cpu_pass_options(args)
    if args.out:
        check_output_directory(args.out)
    spec_dirs = find_spec_dirs(args.results_dir)
    for spec_dir in spec_dirs:
        cpu_pass(spec_dir, args)
        out = None
        if args.out:
            out = Path(args.out) if len(spec_dirs) == 1 else Path(args.out) / spec_dir.name
        path = write_report(spec_dir, out, figures=not args.no_figures)
        print(f"report: {path}", file=sys.stderr)
    return 0
