"""Atomic file output: a result, report or figure is either complete on disk or absent.

Everything the project writes for a user (run files, manifests, reports, figures, curves,
exported ``.POMDP`` files) goes through :func:`atomic_path`: the content is written to a
temporary file in the target's directory and moved over the target with ``os.replace`` only
once it is complete, so an error or Ctrl-C never leaves a half-written file behind.
"""

from __future__ import annotations

import errno
import fcntl
import os
import re
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

from landmark_rl.errors import LandmarkRLError

_UMASK: int | None = None

#: Names that become parts of paths (spec names, domains and algorithms in run metadata): a
#: letter or digit, then letters, digits, ``_ . + -``; at most 100 characters; never ``..``.
_SAFE_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,99}")


def is_safe_name(name: object) -> bool:
    """True when ``name`` may become one path component (see :data:`_SAFE_NAME_RE`)."""
    return isinstance(name, str) and bool(_SAFE_NAME_RE.fullmatch(name)) and ".." not in name


def check_safe_name(name: object, what: str) -> str:
    """``name`` unchanged, or LandmarkRLError when it could escape or clutter a directory."""
    if not is_safe_name(name):
        raise LandmarkRLError(
            f"{what} {name!r}: expected a name of letters, digits and '_ . + -' (at most 100, "
            "starting with a letter or digit, no '..', no path separators)"
        )
    return str(name)


def check_inside(path: str | Path, root: str | Path, what: str = "output") -> Path:
    """``path`` unchanged when it resolves inside ``root`` (links followed), else an error."""
    resolved, top = Path(path).resolve(), Path(root).resolve()
    if resolved != top and top not in resolved.parents:
        raise LandmarkRLError(f"{what} {str(path)!r} resolves outside {str(root)!r}; not written")
    return Path(path)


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
    if path.is_dir():
        raise LandmarkRLError(f"{path}: is a directory; expected the path of a file to write")
    for ancestor in (path.parent, *path.parent.parents):
        if ancestor.exists() or ancestor.is_symlink():
            if not ancestor.is_dir():  # mkdir would say "File exists", which misleads
                raise NotADirectoryError(errno.ENOTDIR, os.strerror(errno.ENOTDIR), str(ancestor))
            break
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
        try:
            os.replace(tmp, path)
        except OSError as error:  # name the target, not the temporary file
            raise OSError(error.errno, error.strerror, str(path)) from None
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


# ----------------------------------------------------------------------------- locks
#: The advisory lock of a results (spec) directory, held by the process that sweeps or reports.
LOCK_FILE = ".lock"
#: Held shared by every process that writes run files (the workers); a cleanup of temporary
#: files runs only when it can take this one exclusively, i.e. when no writer is alive.
WRITERS_FILE = ".writers"
_HELD: dict[str, int] = {}


class DirectoryBusyError(LandmarkRLError):
    """Another live process holds a results directory's lock."""


@contextmanager
def directory_lock(directory: str | Path) -> Iterator[None]:
    """Hold the exclusive advisory lock (``fcntl.flock``) of ``directory`` for the block.

    Re-entrant within one process; a second process is refused at once with a clear error
    (the lock dies with its holder, so a killed sweep never leaves it behind).
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    key = str(directory.resolve())
    if key in _HELD:
        _HELD[key] += 1
        try:
            yield
        finally:
            _HELD[key] -= 1
        return
    fd = os.open(directory / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
        os.close(fd)
        raise DirectoryBusyError(
            f"{directory}: another landmark-rl process (pid {holder}) is writing here; wait "
            "for it to finish (or stop it) and rerun, or use another --out"
        ) from None
    os.ftruncate(fd, 0)
    os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
    _HELD[key] = 1
    try:
        yield
    finally:
        del _HELD[key]
        os.close(fd)  # releases the lock


@contextmanager
def writer_lock(directory: str | Path) -> Iterator[None]:
    """Mark this process as a live writer of ``directory`` (a shared lock) for the block."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    fd = os.open(directory / WRITERS_FILE, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_SH)
        yield
    finally:
        os.close(fd)


def no_live_writers(directory: str | Path) -> bool:
    """True when no process holds :func:`writer_lock` on ``directory`` right now."""
    path = Path(directory) / WRITERS_FILE
    if not path.exists():
        return True
    fd = os.open(path, os.O_RDWR)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    finally:
        os.close(fd)
    return True


def remove_temporaries(directory: str | Path, pattern: str = ".*.tmp") -> int:
    """Delete temporary files of :func:`atomic_path` matching ``pattern`` under ``directory``,
    but only when no live writer holds :func:`writer_lock` there (their files are in use)."""
    directory = Path(directory)
    if not directory.is_dir() or not no_live_writers(directory):
        return 0
    count = 0
    for tmp in directory.glob(pattern):
        if tmp.is_file():
            tmp.unlink(missing_ok=True)
            count += 1
    return count
