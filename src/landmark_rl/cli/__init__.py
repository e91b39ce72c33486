"""The ``landmark-rl`` command line.

Each subcommand lives in its own module of this package and exposes ``register(subparsers)``,
which adds its parser and sets ``handler`` (a function taking the parsed arguments and returning
an exit status). Errors of the project (:class:`landmark_rl.errors.LandmarkRLError`) are printed
as one line, without a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from landmark_rl.errors import LandmarkRLError

#: Subcommand modules, in the order ``--help`` lists them.
COMMAND_MODULES = (
    "domains",
    "show",
    "run",
    "landmarks",
    "reproduce",
    "report",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="landmark-rl",
        description="Sarsa(λ), SarsaLandmark and automatic landmark discovery on POMDPs.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(f"landmark_rl.cli.{name}").register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.handler(args) or 0)
    except LandmarkRLError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
