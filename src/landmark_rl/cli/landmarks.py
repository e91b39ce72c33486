"""``landmark-rl landmarks`` and ``landmark-rl export``: inspect and write models as .POMDP files.

``landmarks TARGET`` lists the ground-truth landmark observations (observations emitted by
exactly one place) with the states that emit them, and the size of the model; ``--json`` prints
one object instead. ``export DOMAIN PATH`` writes a domain (or a re-read .POMDP file) as a
``.POMDP`` file that reads back exactly.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from landmark_rl.cli.options import (
    TARGET_HELP,
    add_pomdp_arguments,
    load_target,
    nonempty,
    plural,
)
from landmark_rl.errors import LandmarkRLError
from landmark_rl.io import write_pomdp
from landmark_rl.model import FinitePOMDP
from landmark_rl.targets import MAP_SUFFIX


def landmark_listing(model: FinitePOMDP) -> dict:
    """Sizes, discount and the landmark observations with their emitting states, as plain data."""
    names = model.state_names
    emitters = {
        model.observation_names[o]: [names[s] for s in states.tolist()]
        for o, states in model.landmark_emitters().items()
    }
    return {
        "name": model.name,
        "states": model.n_states,
        "actions": model.n_actions,
        "observations": model.n_observations,
        "discount": model.discount,
        "landmark_states": len(model.landmark_states),
        "terminal_states": [model.state_names[s] for s in model.terminal.nonzero()[0]],
        "goal_states": [model.state_names[s] for s in model.goal.nonzero()[0]],
        "landmarks": list(emitters),
        "landmark_emitters": emitters,
    }


def _landmarks(args: argparse.Namespace) -> int:
    listing = landmark_listing(load_target(args.target, args))
    if args.json:
        print(json.dumps(listing))
        return 0
    print(
        f"{listing['name']}: {plural(listing['states'], 'state')}, "
        f"{plural(listing['actions'], 'action')}, "
        f"{plural(listing['observations'], 'observation')}, discount {listing['discount']:g}"
    )
    print(
        f"terminal states: {len(listing['terminal_states'])}, "
        f"goal states: {len(listing['goal_states'])}"
    )
    print(
        f"{plural(len(listing['landmarks']), 'landmark observation')}, "
        f"{plural(listing['landmark_states'], 'landmark state')}:"
    )
    for obs, states in listing["landmark_emitters"].items():
        shown = ", ".join(states[:8]) + (f", … ({len(states)} states)" if len(states) > 8 else "")
        print(f"  {obs}: {shown}")
    return 0


#: Suffixes that name another kind of file the CLI reads, with what it reads it as (a result
#: saved by ``run --save`` must not be overwritten by a model by a slip of the suffix).
_NOT_POMDP_SUFFIXES = {
    MAP_SUFFIX: "read as a map file",
    ".npz": "a result file (run --save, evaluate)",
}


def _export(args: argparse.Namespace) -> int:
    from landmark_rl.files import check_output_writable

    check_output_writable(args.path, "PATH")
    suffix = Path(args.path).suffix.lower()
    if suffix in _NOT_POMDP_SUFFIXES:
        raise LandmarkRLError(
            f"PATH {args.path}: export writes a .POMDP file, and a path ending in {suffix} is "
            f"{_NOT_POMDP_SUFFIXES[suffix]}; expected a path ending in .POMDP; not written"
        )
    model = load_target(args.target, args)
    path = write_pomdp(model, args.path)
    print(
        f"wrote {path} ({model.n_states} states, {model.n_actions} actions, "
        f"{model.n_observations} observations)"
    )
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``landmarks`` and ``export`` subcommands."""
    parser = subparsers.add_parser(
        "landmarks",
        help="list a model's ground-truth landmark observations",
        description="List the landmark observations of a TARGET (an observation emitted by "
        f"exactly one place) with the states emitting them. TARGET: {TARGET_HELP}.",
    )
    parser.add_argument("target", metavar="TARGET", help=TARGET_HELP)
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    add_pomdp_arguments(parser)
    parser.set_defaults(handler=_landmarks)

    parser = subparsers.add_parser(
        "export",
        help="write a domain as a .POMDP file",
        description="Write a domain (or a .POMDP file, with episode options applied) as a "
        ".POMDP file that landmark-rl reads back exactly; terminal and goal states, places, "
        "layout and names the format cannot hold travel in '# landmark-rl' comments.",
    )
    parser.add_argument(
        "target",
        metavar="DOMAIN",
        help="a domain name or any TARGET with a model: a .map or .POMDP file, "
        "generate:<kind>[?seed=N], minigrid:<env-id>, a tabular gym:<id>",
    )
    parser.add_argument("path", metavar="PATH", type=nonempty, help="the .POMDP file to write")
    add_pomdp_arguments(parser)
    parser.set_defaults(handler=_export)
