"""``landmark-rl generate``: write a generated landmark POMDP (a room layout) as a map file.

The layouts come from :mod:`landmark_rl.domains.generator` (seeded; the same kind and seed give
the same map). The file is an ordinary ``.map`` (docs/map-format.md): ``landmark-rl run x.map``
learns on it, ``landmark-rl show x.map`` draws it.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

import numpy as np

from landmark_rl.cli.options import nonempty, plural
from landmark_rl.domains.generator import (
    KINDS,
    MAX_ROOM_LATTICE,
    generate_map,
    max_room_lattice_rooms,
    room_lattice_excess,
    room_lattice_states,
    room_lattice_text,
)
from landmark_rl.domains.mapfile import build_grid_pomdp, parse_map
from landmark_rl.errors import LandmarkRLError
from landmark_rl.files import atomic_open, check_output_writable
from landmark_rl.targets import MAP_SUFFIX

#: The scalable kind: a ``--rooms`` × ``--rooms`` lattice of square rooms.
LATTICE_KIND = "room_lattice"
#: Its former name, a near-twin of ``rooms_grid`` (a generated 2×2 or 2×3 layout): still
#: accepted, with a warning (the CLI's kinds are public; the Python functions were renamed).
DEPRECATED_LATTICE_KIND = "room_grid"

#: ``--rooms`` and ``--room-size`` when not given (room_lattice only).
DEFAULT_ROOMS = 10
DEFAULT_ROOM_SIZE = 9


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "generate",
        help="write a generated room layout (a landmark POMDP) as a .map file",
        description="Generate a seeded room layout (docs/map-format.md semantics, ground-truth "
        "landmarks by the place rule) and write it as a map file, or print it.",
    )
    parser.add_argument(
        "--kind",
        required=True,
        metavar="KIND",
        help=f"one of {', '.join(KINDS)}, or {LATTICE_KIND} (a --rooms × --rooms lattice of "
        "square rooms, for size sweeps: --rooms 100 gives the 1001×1001 map of 829 800 states; "
        f"formerly {DEPRECATED_LATTICE_KIND})",
    )
    parser.add_argument("--seed", type=int, default=0, help="layout seed ≥ 0 (default: 0)")
    parser.add_argument(
        "--rooms",
        type=int,
        default=None,
        help=f"{LATTICE_KIND}: rooms per side, up to the map caps "
        f"({max_room_lattice_rooms(9)} with --room-size 9; default: 10, "
        f"{room_lattice_states(10, 9)} states)",
    )
    parser.add_argument(
        "--room-size",
        type=int,
        default=None,
        help=f"{LATTICE_KIND}: cells per room side, 3..15 (default: 9)",
    )
    parser.add_argument(
        "--out",
        metavar="PATH",
        type=nonempty,
        help="write the map here (a path ending in .map), creating missing directories "
        "(default: print it)",
    )
    parser.add_argument(
        "--json", action="store_true", help="print a JSON summary (size, ground truth) instead"
    )
    parser.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    if args.kind == DEPRECATED_LATTICE_KIND:
        warnings.warn(
            f"--kind {DEPRECATED_LATTICE_KIND} is deprecated (too close to rooms_grid, another "
            f"kind); it is now --kind {LATTICE_KIND}",
            FutureWarning,  # shown by default, unlike DeprecationWarning
            stacklevel=1,
        )
        args.kind = LATTICE_KIND
    if args.seed < 0:  # the generators' messages would not name the flag
        raise LandmarkRLError(f"generate: --seed must be an integer ≥ 0, got {args.seed}")
    if args.kind != LATTICE_KIND and args.kind not in KINDS:
        raise LandmarkRLError(
            f"generate: --kind {args.kind!r}: expected one of {', '.join(KINDS)} or {LATTICE_KIND}"
        )
    if args.kind != LATTICE_KIND:
        for flag, value in (("--rooms", args.rooms), ("--room-size", args.room_size)):
            if value is not None:
                raise LandmarkRLError(
                    f"generate: {flag} applies to --kind {LATTICE_KIND} only, not {args.kind!r}"
                )
    if args.out:
        check_output_writable(args.out, "--out")
        if Path(args.out).suffix.lower() != MAP_SUFFIX:
            # Every command reads a file that does not end in .map as a .POMDP file.
            raise LandmarkRLError(
                f"--out {args.out}: expected a path ending in {MAP_SUFFIX} (landmark-rl reads any "
                "other file as a .POMDP file); not written"
            )
    if args.rooms is None:
        args.rooms = DEFAULT_ROOMS
    if args.room_size is None:
        args.room_size = DEFAULT_ROOM_SIZE
    if args.kind == LATTICE_KIND:
        # Said with the flags' names (room_lattice_text's messages name its parameters).
        for flag, value, low, high in (
            ("--rooms", args.rooms, 1, MAX_ROOM_LATTICE),
            ("--room-size", args.room_size, 3, 15),
        ):
            if not low <= value <= high:
                raise LandmarkRLError(f"generate: {flag} must lie in {low}..{high}, got {value}")
        excess = room_lattice_excess(args.rooms, args.room_size)
        if excess is not None:
            raise LandmarkRLError(
                f"generate: --rooms {args.rooms} with --room-size {args.room_size} gives "
                f"{excess}; at most {max_room_lattice_rooms(args.room_size)} rooms fit with "
                f"--room-size {args.room_size}"
            )
        text = room_lattice_text(args.rooms, args.room_size, args.seed)
        model = build_grid_pomdp(parse_map(text, source=f"<{LATTICE_KIND}>"))
    else:
        generated = generate_map(args.kind, args.seed)
        model, text = generated.model, generated.text
    if args.out:
        with atomic_open(args.out, "w", encoding="utf-8") as handle:
            handle.write(text)
    truth = np.setdiff1d(model.landmark_observations, model.goal_observations)
    names = model.observation_names
    summary = {
        "name": model.name,
        "kind": args.kind,
        "seed": args.seed,
        "states": model.n_states,
        "actions": model.n_actions,
        "observations": model.n_observations,
        "landmark_observations": [names[o] for o in truth],
        "goal_observations": [names[o] for o in model.goal_observations],
        "out": args.out,
    }
    if args.json:
        print(json.dumps(summary))
    elif args.out:
        print(
            f"wrote {args.out}: {plural(model.n_states, 'state')}, "
            f"{plural(model.n_observations, 'observation')}, "
            f"{plural(len(truth), 'landmark observation')} besides the goals",
            file=sys.stderr,
        )
    else:
        sys.stdout.write(text)
    return 0
