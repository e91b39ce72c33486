"""The ``landmark-rl`` command line.

Each subcommand lives in its own module of this package and exposes ``register(subparsers)``,
which adds its parser and sets ``handler`` (a function taking the parsed arguments and returning
an exit status). Errors of the project (:class:`landmark_rl.errors.LandmarkRLError`), bad flags
and operating-system errors (an output path that is a file, a full disk) are printed as one
``error:`` line, without a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.metadata
import os
import re
import signal
import sys
import threading
import unicodedata
import warnings
from pathlib import Path
from typing import NoReturn, TextIO

from landmark_rl.cli.signals import interrupt_status, interrupted_by, terminate
from landmark_rl.errors import LINE_BREAKING_CATEGORIES, LandmarkRLError

#: Subcommand modules, in the order ``--help`` lists them.
COMMAND_MODULES = (
    "domains",
    "show",
    "run",
    "evaluate",
    "compare",
    "landmarks",
    "reproduce",
    "report",
    "generate",
)

#: Exit status of bad input (LandmarkRLError, bad flags), as argparse uses for bad flags.
EXIT_BAD_INPUT = 2
#: Exit status of an operating-system error while running a command.
EXIT_OS_ERROR = 1
#: Exit status after Ctrl-C (128 + SIGINT), as shells report it.
EXIT_INTERRUPTED = 130


class OneLineErrorParser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one ``error:`` line pointing at ``--help``."""

    def error(self, message: str) -> NoReturn:
        message = one_line(f"{self.prog}: {message} (see {self.prog} --help)")
        self.exit(EXIT_BAD_INPUT, f"error: {message}\n")


def one_line(text: str) -> str:
    """``text`` with every control character and line separator written as its escape (``\\n``,
    ``\\x1b``, ``\\u2028``), so a message naming a file whose name holds a line feed, or quoting
    a value with a terminal escape, is still one line and cannot move the terminal's cursor."""
    return "".join(
        repr(ch)[1:-1]
        if ch != "\t" and unicodedata.category(ch) in LINE_BREAKING_CATEGORIES
        else ch
        for ch in text
    )


def _version() -> str:
    try:
        return importlib.metadata.version("landmark-rl")
    except importlib.metadata.PackageNotFoundError:  # run from a source tree without installing
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineErrorParser(
        prog="landmark-rl",
        description="Sarsa(λ), SarsaLandmark and automatic landmark discovery on POMDPs.",
        epilog="Every output (--out, --save, --curve-out, export PATH) creates its missing "
        "folders and is checked before any work: a file or folder in the way, or a place no file "
        "can be written, is one error line before anything runs.",
    )
    parser.add_argument("--version", action="version", version=f"landmark-rl {_version()}")
    # Subparsers inherit the parser class, so their errors are one line too.
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(f"landmark_rl.cli.{name}").register(subparsers)
    return parser


def _parse_args(parser: argparse.ArgumentParser, argv: list[str] | None) -> argparse.Namespace:
    """``parser.parse_args(argv)``, but an unknown flag after a command is reported by that
    command's parser (``landmark-rl run: unrecognized arguments: ...``, pointing at its
    ``--help``), not by the top-level one, whose help does not list the command's flags."""
    args, extra = parser.parse_known_args(argv)
    if extra:
        commands = next(
            (a.choices for a in parser._actions if isinstance(a, argparse._SubParsersAction)), {}
        )
        owner = commands.get(str(getattr(args, "command", "")), parser)
        owner.error(f"unrecognized arguments: {' '.join(extra)}")
    return args


def _silence_stdout() -> None:
    # The reader of our stdout went away (``| head``): further writes, including the interpreter's
    # flush at exit, must not raise again.
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass
    finally:
        os.close(devnull)


class StandardOutputError(OSError):
    """Writing to standard output failed (a full disk or device behind ``> file``)."""


class _GuardedStdout:
    """Standard output whose failed writes raise :class:`StandardOutputError`.

    An ``OSError`` from ``print`` carries no file name, so without this a full disk behind
    ``> out.json`` would read as ``error: No space left on device``, not naming what was being
    written. The first failure is kept in ``failure``: argparse swallows errors of its own
    writes (``--help``, ``--version``). A vanished reader (``BrokenPipeError``) passes through
    unchanged: it is not an error.
    """

    def __init__(self, stream: TextIO) -> None:
        self._stream = stream
        self.failure: OSError | None = None

    def _failed(self, error: OSError) -> StandardOutputError:
        self.failure = self.failure or error
        return StandardOutputError(error.errno, error.strerror)

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except BrokenPipeError:
            raise
        except OSError as error:
            raise self._failed(error) from error

    def flush(self) -> None:
        try:
            self._stream.flush()
        except BrokenPipeError:
            raise
        except OSError as error:
            raise self._failed(error) from error

    def __getattr__(self, name: str) -> object:
        return getattr(self._stream, name)


def _report_stdout_failure(error: OSError) -> int:
    if isinstance(error, BrokenPipeError):
        _silence_stdout()
        return 0
    # What could not be written stays in the buffer: drop it, or the interpreter's flush at exit
    # fails again with a traceback.
    _silence_stdout()
    print(f"error: cannot write to standard output: {error.strerror or error}", file=sys.stderr)
    return EXIT_OS_ERROR


def _reopen_closed_streams() -> None:
    # Started with stdout or stderr closed (``>&-``), Python sets them to None: print() would
    # raise AttributeError. Output to a closed stream is discarded, as a shell's would be.
    if sys.stdout is None:
        sys.stdout = open(os.devnull, "w", encoding="utf-8")
    if sys.stderr is None:
        sys.stderr = open(os.devnull, "w", encoding="utf-8")


def main(argv: list[str] | None = None) -> int:
    _reopen_closed_streams()
    real_stdout = sys.stdout
    guarded = _GuardedStdout(real_stdout)
    sys.stdout = guarded
    try:
        return _parse_and_run(argv, guarded)
    finally:
        sys.stdout = real_stdout


def _parse_and_run(argv: list[str] | None, stdout: _GuardedStdout) -> int:
    try:
        # Building the parser imports every command's module (numba, scipy): a Ctrl-C this
        # early is an interruption like any other, not a traceback.
        parser = build_parser()
        args = _parse_args(parser, argv)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except SystemExit as done:
        if done.code in (0, None):  # --help or --version: was it written?
            try:
                stdout.flush()
            except OSError:
                pass
            if stdout.failure is not None:
                return _report_stdout_failure(stdout.failure)
        raise
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGTERM, terminate)
    try:
        return _main(args)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _show_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    file: TextIO | None = None,
    line: str | None = None,
) -> None:
    """Print a Python warning as one ``warning:`` line on stderr: the project's own warnings
    (a deprecated spec key, say) as their message alone, others with their category, never with
    a source path and code line, which mean nothing to a user of the command line."""
    # Gymnasium colours its warnings with ANSI escapes, which print as raw codes in a log.
    text = " ".join(_ANSI_ESCAPE.sub("", str(message)).split())
    if not Path(filename).resolve().is_relative_to(_PACKAGE_DIR):
        text = f"{category.__name__}: {text}"
    try:
        print(f"warning: {text}", file=sys.stderr if file is None else file)
    except (OSError, ValueError):  # stderr closed: a warning is not worth an error
        pass


_PACKAGE_DIR = Path(__file__).resolve().parents[1]
#: An ANSI escape sequence (colour and cursor codes: ESC [ parameters final-byte).
_ANSI_ESCAPE = re.compile(r"\x1b\[[0-?]*[ -/]*[@-~]")


def _main(args: argparse.Namespace) -> int:
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        return _run_handler(args)


def _run_handler(args: argparse.Namespace) -> int:
    try:
        status = int(args.handler(args) or 0)
        sys.stdout.flush()
        return status
    except LandmarkRLError as error:
        print(f"error: {one_line(str(error))}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except BrokenPipeError:
        _silence_stdout()
        return 0
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return interrupt_status() if interrupted_by else EXIT_INTERRUPTED
    except StandardOutputError as error:
        return _report_stdout_failure(error)
    except OSError as error:
        where = f"{error.filename}: " if error.filename else ""
        print(f"error: {one_line(f'{where}{error.strerror or error}')}", file=sys.stderr)
        return EXIT_OS_ERROR


if __name__ == "__main__":
    sys.exit(main())
