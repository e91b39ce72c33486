"""``landmark-rl show DOMAIN``: a domain's map with landmarks and goals marked, and its figures.

DOMAIN is one of the paper's domains, a MiniGrid layout (``minigrid:<env-id>?seed=N``), the path
of a map file
(:func:`landmark_rl.domains.load_map`) or of a Cassandra ``.POMDP`` file (:mod:`landmark_rl.io`;
drawn as one tile per state, its graph with a spectral layout). The text output is the map of
every phase and the lists of goal and landmark observations; ``--out DIR`` also writes
``domain_<domain>_map.png`` (Figure 2 style) and ``domain_<domain>_observation_graph.png``
(Figure 3 style), the names the report uses (:func:`landmark_rl.figures.figure_stem`); ``--svg``
adds SVG copies.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from landmark_rl.cli.options import add_pomdp_arguments
from landmark_rl.cli.options import load_target as load_model
from landmark_rl.model import FinitePOMDP


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "show",
        help="print a domain's map with landmarks and goals marked; write its figures",
        description="Print a domain's map (every phase) with goals (G), landmarks (L) and extra "
        "landmarks (*, the paper's L*) marked; with --out, write the map and the observation "
        "transition graph as figures.",
    )
    parser.add_argument(
        "domain", metavar="DOMAIN", help="a domain name, a map file or a .POMDP file"
    )
    parser.add_argument(
        "--out",
        metavar="DIR",
        type=Path,
        help="write domain_<domain>_map.png and domain_<domain>_observation_graph.png here",
    )
    parser.add_argument("--svg", action="store_true", help="with --out, also write SVG files")
    parser.add_argument("--card", action="store_true", help="also print the domain's model card")
    add_pomdp_arguments(parser)
    parser.set_defaults(handler=run)


def load_target(target: str, args: argparse.Namespace | None = None) -> tuple[FinitePOMDP, str]:
    """The model named by ``target`` (domain name, map or .POMDP file, MiniGrid layout) and a stem
    for file names (a MiniGrid layout's is its domain name, ``minigrid_<env-id>_seed<N>``)."""
    from landmark_rl import domains

    model = load_model(target, args)
    if domains.minigrid.is_minigrid_name(target):
        return model, model.name
    return model, target if target in domains.DOMAIN_NAMES else Path(target).stem


def run(args: argparse.Namespace) -> int:
    from landmark_rl import figures

    model, stem = load_target(args.domain, args)
    print(
        f"{model.name}: {model.n_states} states, {model.n_actions} actions, "
        f"{model.n_observations} observations, {len(model.landmark_states)} landmark states "
        f"({len(model.landmark_observations)} landmark observations), "
        f"{int(model.goal.sum())} goal states"
    )
    print()
    print(figures.describe(model))
    if args.card and model.card:
        print()
        print(model.card.rstrip())
    if args.out is not None:
        suffixes = [".png", ".svg"] if args.svg else [".png"]
        written = []
        for suffix in suffixes:
            map_stem = figures.figure_stem(stem, "map")
            graph_stem = figures.figure_stem(stem, "observation graph")
            written.append(figures.plot_domain(model, args.out / f"{map_stem}{suffix}"))
            written.append(
                figures.plot_observation_graph(model, args.out / f"{graph_stem}{suffix}")
            )
        print()
        for path in written:
            print(f"wrote {path}")
    return 0
