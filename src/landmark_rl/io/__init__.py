"""Cassandra ``.POMDP`` files in and out.

:func:`read_pomdp` / :func:`parse_pomdp` turn a file (or its text) into a
:class:`~landmark_rl.model.FinitePOMDP`; :func:`write_pomdp` / :func:`format_pomdp` write one so
that it reads back exactly. :func:`add_pomdp_arguments` and :func:`pomdp_options` give every
subcommand that accepts a ``.POMDP`` file the same episode options.
"""

from landmark_rl.io.cli_options import (
    add_pomdp_arguments,
    is_pomdp_path,
    load_target,
    pomdp_options,
)
from landmark_rl.io.reader import DEFAULT_TOLERANCE, PomdpFileError, parse_pomdp, read_pomdp
from landmark_rl.io.writer import format_pomdp, write_pomdp

__all__ = [
    "DEFAULT_TOLERANCE",
    "PomdpFileError",
    "add_pomdp_arguments",
    "format_pomdp",
    "is_pomdp_path",
    "load_target",
    "parse_pomdp",
    "pomdp_options",
    "read_pomdp",
    "write_pomdp",
]
