"""Atomic file output: a result, report or figure is either complete on disk or absent.

Everything the project writes for a user (run files, manifests, reports, figures, curves,
exported ``.POMDP`` files) goes through :func:`atomic_path`: the content is written to a
temporary file in the target's directory and moved over the target with ``os.replace`` only
once it is complete, so an error or Ctrl-C never leaves a half-written file behind.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

_UMASK: int | None = None


def _file_mode() -> int:
    # mkstemp creates files readable by the owner only; give the result the mode an ordinary
    # open() would (0o666 minus the umask). Reading the umask means setting it, so do it once.
    global _UMASK
    if _UMASK is None:
        _UMASK = os.umask(0o022)
        os.umask(_UMASK)
    return 0o666 & ~_UMASK


def fsync_directory(directory: Path) -> None:
    """Flush a directory entry to disk (after a rename), where the platform allows it."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextmanager
def atomic_path(path: str | Path, *, durable: bool = False) -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces ``path``, on error it is removed.

    The temporary file lies in ``path``'s directory (created if needed) and is named
    ``.<name>.<random>.tmp``, so a writer killed outright leaves only a hidden ``*.tmp`` file that
    its owner can recognise and delete.

    Args:
        path: the final file.
        durable: fsync the file and its directory, so the file survives a power cut (run files).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        os.chmod(tmp, _file_mode())
        if durable:
            with open(tmp, "rb+") as handle:
                os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    if durable:
        fsync_directory(path.parent)


@contextmanager
def atomic_open(
    path: str | Path, mode: str = "w", *, durable: bool = False, **open_kwargs
) -> Iterator[IO]:
    """``open(path, mode)`` through :func:`atomic_path` (text modes default to UTF-8)."""
    if "b" not in mode:
        open_kwargs.setdefault("encoding", "utf-8")
    with atomic_path(path, durable=durable) as tmp, open(tmp, mode, **open_kwargs) as handle:
        yield handle


def write_text_atomically(path: str | Path, text: str, *, durable: bool = False) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns the path."""
    with atomic_open(path, "w", durable=durable) as handle:
        handle.write(text)
    return Path(path)


def save_figure_atomically(figure, path: str | Path, **savefig_kwargs) -> Path:
    """``figure.savefig(path, ...)`` atomically (the format follows ``path``'s suffix)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        figure.savefig(tmp, format=path.suffix.lstrip(".").lower() or None, **savefig_kwargs)
    return path
