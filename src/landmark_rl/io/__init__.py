"""Cassandra ``.POMDP`` files in and out.

:func:`read_pomdp` / :func:`parse_pomdp` turn a file (or its text) into a
:class:`~landmark_rl.model.FinitePOMDP`; :func:`write_pomdp` / :func:`format_pomdp` write one so
that it reads back exactly. The command line's
``.POMDP`` options are in :mod:`landmark_rl.cli.options`; what a TARGET names is read by
:mod:`landmark_rl.targets`.
"""

from landmark_rl.io.reader import DEFAULT_TOLERANCE, PomdpFileError, parse_pomdp, read_pomdp
from landmark_rl.io.writer import format_pomdp, write_pomdp

__all__ = [
    "DEFAULT_TOLERANCE",
    "PomdpFileError",
    "format_pomdp",
    "parse_pomdp",
    "read_pomdp",
    "write_pomdp",
]
