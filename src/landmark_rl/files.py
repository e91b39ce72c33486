"""Safe file input and output: nothing followed through planted links, nothing half-written.

Everything the project writes for a user (run files, manifests, reports, figures, curves,
exported ``.POMDP`` files) goes through :func:`atomic_open` / :func:`atomic_path`: the content is
written to a temporary file in the target's directory and moved over the target with
``os.replace`` only once it is complete, so an error or Ctrl-C never leaves a half-written file
behind.

Below an output *root* (an explicit ``root=``, else the outermost directory this process holds
with :func:`directory_lock` or :func:`writer_lock` that contains the target, else the target's
own directory) every path component is opened with ``O_NOFOLLOW`` through directory file
descriptors: a symbolic link planted in a results folder is refused, never followed, so no byte
lands outside the folder. The target itself must be absent, a regular file or a link (which is
replaced, not followed); a device, FIFO or socket is refused and left alone.

Inputs are read by :func:`read_input_bytes` / :func:`read_input_text`: only regular files (or
standard input for ``-``), opened without blocking on a FIFO, with the size cap enforced on the
bytes actually read.
"""

from __future__ import annotations

import errno
import fcntl
import os
import re
import secrets
import stat
import sys
import tempfile
from collections.abc import Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO

from landmark_rl.errors import LandmarkRLError

#: Names that become parts of paths (spec names, domains and algorithms in run metadata): a
#: letter or digit, then letters, digits, ``_ . + -``; at most 100 characters; never ``..``.
_SAFE_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,99}")

_DIR_FLAGS = os.O_RDONLY | os.O_DIRECTORY | getattr(os, "O_CLOEXEC", 0)
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)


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


def file_kind(mode: int) -> str:
    """A reader's word for the type of a file (``st_mode``): "a FIFO", "a character device"..."""
    for test, word in (
        (stat.S_ISREG, "a regular file"),
        (stat.S_ISDIR, "a directory"),
        (stat.S_ISLNK, "a symbolic link"),
        (stat.S_ISFIFO, "a FIFO (named pipe)"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISSOCK, "a socket"),
    ):
        if test(mode):
            return word
    return "not a regular file"


# ----------------------------------------------------------------------------- input


def read_input_bytes(
    path: str | Path, max_bytes: int, what: str = "input", cap_name: str = ""
) -> bytes:
    """The bytes of a regular file (or of standard input for ``-``), at most ``max_bytes``.

    A FIFO, device, socket or directory is refused at once (opened with ``O_NONBLOCK`` so a FIFO
    without a writer never blocks); the cap counts the bytes actually read, not ``st_size``
    (which is 0 for ``/dev/zero``). Links are followed: the file they name is what is read.

    Raises:
        LandmarkRLError: one line naming the file and the reason.
        OSError: the file cannot be opened (callers word it).
    """
    if str(path) == "-":
        data = sys.stdin.buffer.read(max_bytes + 1)
    else:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
        try:
            mode = os.fstat(fd).st_mode
            if not stat.S_ISREG(mode):
                raise LandmarkRLError(
                    f"{path}: is {file_kind(mode)}; expected a regular file as {what}"
                )
            chunks, total = [], 0
            while total <= max_bytes:
                chunk = os.read(fd, min(1 << 20, max_bytes + 1 - total))
                if not chunk:
                    break
                chunks.append(chunk)
                total += len(chunk)
            data = b"".join(chunks)
        finally:
            os.close(fd)
    if len(data) > max_bytes:
        cap = f" (the cap {cap_name}={max_bytes})" if cap_name else f" (the cap is {max_bytes})"
        raise LandmarkRLError(f"{path}: more than {max_bytes} bytes; too large for {what}{cap}")
    return data


def read_input_text(
    path: str | Path,
    max_bytes: int,
    what: str = "input",
    cap_name: str = "",
    errors: str = "strict",
) -> str:
    """:func:`read_input_bytes` decoded as UTF-8 (UnicodeDecodeError when ``errors='strict'``)."""
    return read_input_bytes(path, max_bytes, what, cap_name).decode("utf-8", errors=errors)


# ----------------------------------------------------------------------------- output


def _unsafe_component(path: Path, root: Path) -> LandmarkRLError:
    try:
        kind = file_kind(os.lstat(path).st_mode)
    except OSError:
        kind = "not a directory"
    return LandmarkRLError(
        f"{path}: is {kind} inside the output folder {str(root)!r}; links and other files are "
        "not followed there (remove it and rerun); nothing written"
    )


def _open_root(root: Path) -> int:
    """A descriptor of ``root`` (the caller's path: its links are followed), created if needed."""
    for ancestor in (root, *root.parents):
        if ancestor.exists() or ancestor.is_symlink():
            if not ancestor.is_dir():  # mkdir would say "File exists", which misleads
                raise NotADirectoryError(errno.ENOTDIR, os.strerror(errno.ENOTDIR), str(ancestor))
            break
    root.mkdir(parents=True, exist_ok=True)
    return os.open(root, _DIR_FLAGS)


def _open_subdirectory(parent_fd: int, name: str, shown: Path, root: Path, create: bool) -> int:
    """``name`` under ``parent_fd`` as a real directory (never a link), created when asked."""
    if create:
        try:
            os.mkdir(name, 0o777, dir_fd=parent_fd)
        except FileExistsError:
            pass
    try:
        return os.open(name, _DIR_FLAGS | _NOFOLLOW, dir_fd=parent_fd)
    except OSError as error:
        if error.errno in (errno.ELOOP, errno.ENOTDIR, errno.EMLINK):
            raise _unsafe_component(shown, root) from None
        raise


def open_directory(directory: str | Path, root: str | Path | None = None) -> int:
    """A descriptor of ``directory``, created if needed, every component below ``root`` a real
    directory (no links followed); ``root`` (default: ``directory`` itself) is the caller's."""
    directory = Path(os.path.abspath(directory))
    top = directory if root is None else Path(os.path.abspath(root))
    try:
        relative = directory.relative_to(top)
    except ValueError:
        raise ValueError(f"{directory} is not below {top}") from None
    fd = _open_root(top)
    shown = top
    try:
        for part in relative.parts:
            shown = shown / part
            next_fd = _open_subdirectory(fd, part, shown, top, create=True)
            os.close(fd)
            fd = next_fd
    except BaseException:
        os.close(fd)
        raise
    return fd


#: Directories this process holds (abspath -> count): their contents are written without
#: following links (see the module docstring).
_ROOTS: dict[str, int] = {}


def _output_root(path: Path, root: str | Path | None) -> Path:
    if root is not None:
        return Path(os.path.abspath(root))
    parent = Path(os.path.abspath(path.parent))
    held = [Path(r) for r in _ROOTS if parent == Path(r) or Path(r) in parent.parents]
    return min(held, key=lambda r: len(r.parts)) if held else parent


def _check_target(dir_fd: int, name: str, path: Path) -> None:
    """Refuse a target that is a directory, a device, a FIFO or a socket, or a link to one."""
    try:
        mode = os.stat(name, dir_fd=dir_fd, follow_symlinks=False).st_mode
    except FileNotFoundError:
        return
    if stat.S_ISLNK(mode):  # the link is replaced, not followed; but not a link to a device
        try:
            mode = os.stat(name, dir_fd=dir_fd).st_mode
        except OSError:
            return
        if stat.S_ISREG(mode):
            return
        raise LandmarkRLError(
            f"{path}: is a link to {file_kind(mode)}; expected the path of a regular file to "
            "write; not written"
        )
    if stat.S_ISDIR(mode):
        raise LandmarkRLError(f"{path}: is a directory; expected the path of a file to write")
    if not stat.S_ISREG(mode):
        raise LandmarkRLError(
            f"{path}: is {file_kind(mode)}; expected the path of a regular file to write; "
            "not written (the existing file is left alone)"
        )


def check_output_file(path: str | Path, what: str = "output") -> Path:
    """``path`` unchanged when a file may be written there (see :func:`atomic_open`), else one
    LandmarkRLError line; for checking options before any work. Nothing is created."""
    path = Path(path)
    try:
        mode = os.lstat(path).st_mode
    except OSError as error:  # absent, or a folder in the way: the write itself says which
        if error.errno == errno.ENAMETOOLONG:  # no write could ever say otherwise: said now
            raise LandmarkRLError(f"{what} {path}: {error.strerror}; not written") from None
        return path
    if stat.S_ISLNK(mode):
        try:
            mode = os.stat(path).st_mode
        except OSError:
            return path  # a dangling link: replaced, not followed
    if not stat.S_ISREG(mode):
        raise LandmarkRLError(
            f"{what} {path}: is {file_kind(mode)}; expected the path of a regular file to write; "
            "not written"
        )
    return path


def _check_creatable(folder: Path, path: Path, what: str) -> None:
    """Refuse ``path`` when no file can be created in ``folder`` or, where it is missing, in its
    nearest existing ancestor (the missing folders are created on the write): that folder takes
    (and gives back) an empty probe file."""
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    try:
        fd, probe = tempfile.mkstemp(prefix=".landmark-rl-probe-", dir=folder)
    except OSError as error:
        reason = error.strerror or type(error).__name__
        raise LandmarkRLError(f"{what} {path}: cannot write in {folder}: {reason}") from None
    os.close(fd)
    os.unlink(probe)


def check_output_writable(path: str | Path, what: str = "output") -> Path:
    """:func:`check_output_file`, and a file can be created where ``path`` will be written: the
    nearest existing folder of its parents takes (and gives back) an empty probe file, so a long
    run is refused before it starts, not after (permissions, a read-only or pseudo file system).
    Missing folders are fine: the write creates them. One LandmarkRLError line; nothing is left
    behind."""
    path = check_output_file(path, what)
    _check_folders_on_the_way(path, path.parents, what)
    _check_creatable(path.parent, path, what)
    return path


def check_output_directory(path: str | Path, what: str = "--out") -> Path:
    """``path`` unchanged when it is a directory or absent (it is created on the write, with
    any missing parents), and a file can be created in it or in its nearest existing ancestor
    (an empty probe file, removed at once); else one LandmarkRLError line. For checking
    options before any work."""
    path = Path(path)
    _check_folders_on_the_way(path, (path, *path.parents), what)
    _check_creatable(path, path, what)
    return path


def _check_folders_on_the_way(path: Path, ancestors: Iterable[Path], what: str) -> None:
    """The nearest existing one of ``ancestors`` (nearest first) is a directory: a file where a
    folder is needed is said now, not on the write. Missing ones are skipped (the write creates
    them); one that cannot be looked at is named with the system's reason."""
    for ancestor in ancestors:
        try:
            mode = os.stat(ancestor).st_mode
        except (FileNotFoundError, NotADirectoryError):  # the ancestor that is not is named
            continue
        except OSError as error:
            raise LandmarkRLError(f"{what} {path}: {error.strerror}") from None
        if not stat.S_ISDIR(mode):
            raise LandmarkRLError(
                f"{what} {path}: {ancestor} is {file_kind(mode)}; expected a directory"
            )
        return


@contextmanager
def _atomic_fd(
    path: str | Path, durable: bool, root: str | Path | None
) -> Iterator[tuple[int, Path]]:
    """The temporary file's descriptor and shown path; moved over ``path`` on success."""
    path = Path(path)
    if not path.name or path.name in (".", ".."):
        raise LandmarkRLError(f"{str(path)!r}: expected the path of a file to write")
    dir_fd = open_directory(path.parent, _output_root(path, root))
    try:
        _check_target(dir_fd, path.name, path)
        tmp_name = f".{path.name[:200]}.{secrets.token_hex(4)}.tmp"
        try:
            fd = os.open(
                tmp_name,
                os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW | getattr(os, "O_CLOEXEC", 0),
                0o666,  # an ordinary open()'s mode: the umask applies
                dir_fd=dir_fd,
            )
        except OSError as error:  # name the file asked for, not the temporary one
            raise OSError(error.errno, error.strerror, str(path)) from None
        try:
            try:
                yield fd, path.parent / tmp_name
                if durable:
                    os.fsync(fd)
            finally:
                try:
                    os.close(fd)
                except OSError:
                    pass  # already closed by the handle that wrapped it
            _check_target(dir_fd, path.name, path)
            try:
                os.replace(tmp_name, path.name, src_dir_fd=dir_fd, dst_dir_fd=dir_fd)
            except OSError as error:  # name the target, not the temporary file
                raise OSError(error.errno, error.strerror, str(path)) from None
        except BaseException:
            try:
                os.unlink(tmp_name, dir_fd=dir_fd)
            except OSError:
                pass
            raise
        if durable:
            try:
                os.fsync(dir_fd)
            except OSError:
                pass
    finally:
        os.close(dir_fd)


@contextmanager
def atomic_path(
    path: str | Path, *, durable: bool = False, root: str | Path | None = None
) -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces ``path``, on error it is removed.

    The temporary file lies in ``path``'s directory (created if needed) and is named
    ``.<name>.<random>.tmp``, so a writer killed outright leaves only a hidden ``*.tmp`` file that
    its owner can recognise and delete. Prefer :func:`atomic_open`, which writes through the
    descriptor it created (a path is opened again by its writer).

    Args:
        path: the final file.
        durable: fsync the file and its directory, so the file survives a power cut (run files).
        root: the output folder below which no link is followed (see the module docstring).
    """
    with _atomic_fd(path, durable, root) as (_, tmp):
        yield tmp


@contextmanager
def atomic_open(
    path: str | Path,
    mode: str = "w",
    *,
    durable: bool = False,
    root: str | Path | None = None,
    **open_kwargs,
) -> Iterator[IO]:
    """``open(path, mode)`` written atomically (text modes default to UTF-8); see
    :func:`atomic_path` for ``durable`` and ``root``."""
    if "b" not in mode:
        open_kwargs.setdefault("encoding", "utf-8")
    with _atomic_fd(path, durable, root) as (fd, _):
        with os.fdopen(fd, mode, closefd=False, **open_kwargs) as handle:
            yield handle
            handle.flush()


def write_text_atomically(
    path: str | Path, text: str, *, durable: bool = False, root: str | Path | None = None
) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns the path."""
    with atomic_open(path, "w", durable=durable, root=root) as handle:
        handle.write(text)
    return Path(path)


def save_figure_atomically(
    figure, path: str | Path, *, root: str | Path | None = None, **savefig_kwargs
) -> Path:
    """``figure.savefig(path, ...)`` atomically (the format follows ``path``'s suffix).

    An SVG is written without its date and with fixed element ids, so the same figure gives the
    same bytes on every render (committed figures change only when their content does).
    """
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower() or None
    if fmt == "svg":
        savefig_kwargs.setdefault("metadata", {"Date": None})
    # matplotlib only where a figure is saved (the caller has already imported it).
    import matplotlib

    with (
        atomic_path(path, root=root) as tmp,
        matplotlib.rc_context({"svg.hashsalt": "landmark-rl"}),
    ):
        figure.savefig(tmp, format=fmt, **savefig_kwargs)
    return path


# ----------------------------------------------------------------------------- locks
#: The advisory lock of a results (spec) directory, held by the process that sweeps or reports.
#: The lock itself is taken on the directory's descriptor (deleting this file does not release
#: it); the file names the holder's process id for the message a second process gets.
LOCK_FILE = ".lock"
#: Held shared by every process that writes run files (the workers); a cleanup of temporary
#: files runs only when it can take this one exclusively, i.e. when no writer is alive.
WRITERS_FILE = ".writers"
_HELD: dict[str, int] = {}


class DirectoryBusyError(LandmarkRLError):
    """Another live process holds a results directory's lock."""


def _open_lock_file(dir_fd: int, name: str, directory: Path) -> int:
    try:
        fd = os.open(
            name, os.O_RDWR | os.O_CREAT | _NOFOLLOW | getattr(os, "O_CLOEXEC", 0), 0o644,
            dir_fd=dir_fd,
        )  # fmt: skip
    except OSError as error:
        if error.errno == errno.ELOOP:
            raise _unsafe_component(directory / name, directory) from None
        raise
    mode = os.fstat(fd).st_mode
    if not stat.S_ISREG(mode):
        os.close(fd)
        raise LandmarkRLError(
            f"{directory / name}: is {file_kind(mode)}; expected the regular lock file; "
            "remove it and rerun"
        )
    return fd


@contextmanager
def _rooted(directory: Path) -> Iterator[None]:
    key = os.path.abspath(directory)
    _ROOTS[key] = _ROOTS.get(key, 0) + 1
    try:
        yield
    finally:
        _ROOTS[key] -= 1
        if not _ROOTS[key]:
            del _ROOTS[key]


@contextmanager
def directory_lock(directory: str | Path, *, root: str | Path | None = None) -> Iterator[None]:
    """Hold the exclusive lock (``fcntl.flock``) of ``directory`` for the block.

    The lock is taken on a descriptor of the directory itself, kept open for the block, so
    deleting or replacing the ``.lock`` file admits no second holder; :func:`lock_is_held`
    checks it again before each write. Re-entrant within one process; a second process is
    refused at once with a clear error (the lock dies with its holder, so a killed sweep never
    leaves it behind). While held, files below ``directory`` are written without following
    links. ``root``: the folder below which ``directory``'s own components must be real
    directories (default: none checked).
    """
    directory = Path(directory)
    dir_fd = open_directory(directory, root)
    key = str(directory.resolve())
    if key in _HELD:
        os.close(dir_fd)
        _HELD[key] += 1
        try:
            with _rooted(directory):
                yield
        finally:
            _HELD[key] -= 1
        return
    fd = -1
    try:
        try:
            fcntl.flock(dir_fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = "unknown"
            try:
                fd = os.open(LOCK_FILE, os.O_RDONLY | os.O_NONBLOCK | _NOFOLLOW, dir_fd=dir_fd)
                if stat.S_ISREG(os.fstat(fd).st_mode):
                    holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or holder
            except OSError:
                pass
            raise DirectoryBusyError(
                f"{directory}: another landmark-rl process (pid {holder}) is writing here; wait "
                "for it to finish (or stop it) and rerun, or use another --out"
            ) from None
        fd = _open_lock_file(dir_fd, LOCK_FILE, directory)
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        _HELD[key] = 1
        try:
            with _rooted(directory):
                yield
        finally:
            del _HELD[key]
    finally:
        if fd >= 0:
            os.close(fd)
        os.close(dir_fd)  # releases the lock


def lock_is_held(directory: str | Path) -> bool:
    """True when some live process (this one included) holds :func:`directory_lock` on
    ``directory`` — the directory now at that path, so a replaced directory is not held."""
    try:
        fd = os.open(directory, _DIR_FLAGS)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)  # releases the lock when it was taken here
    return False


#: Directories this process writes as a worker of a sweep (see :func:`check_writing_allowed`).
_WRITING: dict[str, int] = {}


@contextmanager
def writer_lock(directory: str | Path, *, root: str | Path | None = None) -> Iterator[None]:
    """Mark this process as a live writer of ``directory`` (a shared lock) for the block.

    While held, files below ``directory`` are written without following links, and
    :func:`check_writing_allowed` refuses a write once no sweep holds the directory's lock.
    """
    directory = Path(directory)
    dir_fd = open_directory(directory, root)
    try:
        fd = _open_lock_file(dir_fd, WRITERS_FILE, directory)
    finally:
        os.close(dir_fd)
    key = os.path.abspath(directory)
    try:
        fcntl.flock(fd, fcntl.LOCK_SH)
        _WRITING[key] = _WRITING.get(key, 0) + 1
        try:
            with _rooted(directory):
                yield
        finally:
            _WRITING[key] -= 1
            if not _WRITING[key]:
                del _WRITING[key]
    finally:
        os.close(fd)


def check_writing_allowed(directory: str | Path) -> None:
    """Inside :func:`writer_lock`: LandmarkRLError unless a sweep still holds the directory's lock.

    A worker whose sweep died, or whose directory was moved away or replaced, stops instead of
    writing beside a second sweep. Outside :func:`writer_lock` (tests, tools) nothing is checked.
    """
    if os.path.abspath(directory) in _WRITING and not lock_is_held(directory):
        raise LandmarkRLError(
            f"{directory}: no sweep holds this directory's lock any more (it stopped, or the "
            "directory was replaced); not writing"
        )


def no_live_writers(directory: str | Path) -> bool:
    """True when no process holds :func:`writer_lock` on ``directory`` right now."""
    try:
        fd = os.open(Path(directory) / WRITERS_FILE, os.O_RDWR | os.O_NONBLOCK | _NOFOLLOW)
    except FileNotFoundError:
        return True
    except OSError:
        return False  # a link or something else planted there: do not clean up
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return False
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return False
    finally:
        os.close(fd)
    return True


def remove_temporaries(directory: str | Path, pattern: str = ".*.tmp") -> int:
    """Delete temporary files of :func:`atomic_path` matching ``pattern`` under ``directory``,
    but only when no live writer holds :func:`writer_lock` there (their files are in use).

    Nothing is deleted through a link: neither ``directory`` nor a folder below it may be one.
    """
    directory = Path(directory)
    if directory.is_symlink() or not directory.is_dir() or not no_live_writers(directory):
        return 0
    count = 0
    for tmp in directory.glob(pattern):
        between = tmp.relative_to(directory).parents
        if any((directory / p).is_symlink() for p in between if str(p) != "."):
            continue
        if tmp.is_file() and not tmp.is_symlink():
            tmp.unlink(missing_ok=True)
            count += 1
    return count
