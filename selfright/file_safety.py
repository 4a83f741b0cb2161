"""File safety: staging files, checksums, the folder lock and quarantine (docs/experiments.md).

Every file the toolkit writes goes through one staging policy (:func:`staging`): it is
written to a hidden file beside its target that only the writing process uses,
``.<stem>.<pid>-<random>.tmp<suffix>`` (the target's suffix last, so that writers which infer
the format from the name, such as matplotlib's ``savefig``, still work), and renamed over the
target once complete; a rename within one folder is atomic on POSIX file systems. Two writers
of one target never share a staging file. A write killed without a chance to clean up
(SIGKILL, a power cut) leaves at most hidden staging files, and the next write to the same
target removes those whose process has ended, whether that write succeeds or fails.

The results folders (a sweep's, a design map's) add a checksum file beside each data file
(:func:`write_checksum`, :func:`checksum_matches`), an OS lock on the folder
(:func:`folder_lock`), and a ``quarantine/`` folder that damaged or foreign files are moved
to, never deleted (:func:`quarantine`).
"""

from __future__ import annotations

import hashlib
import os
import re
import secrets
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

from selfright.errors import InputError

LOCK_FILE = ".lock"
"""The file in a results folder that its lock is taken on."""
QUARANTINE = "quarantine"
"""The folder in a results folder that damaged and foreign files are moved to."""
CHECKSUM_SUFFIX = ".sha256"
"""The checksum file of a file ``F`` is ``F`` + this suffix."""
STAGING_ROOM = 22
"""The most bytes that staging adds to a file's name: the leading dot and
``.<pid>-<random>.tmp`` (a pid of up to 7 digits, 8 hexadecimal digits)."""

_STAGING = re.compile(r"^\.(?P<stem>.+)\.(?P<pid>\d+)-[0-9a-f]{8}\.tmp(?P<suffix>\.[^.]+)?$")
"""A staging name, ``.<stem>.<pid>-<random>.tmp<suffix>``; it also matches the names of
earlier releases' results store, ``.<name>.<pid>-<random>.tmp``."""
_FIXED_STAGING = re.compile(r"^\.(?P<stem>.+)\.tmp(?P<suffix>\.[^.]+)?$")
"""The fixed staging name of earlier releases' whole-file writes, ``.<stem>.tmp<suffix>``."""
_IN_FLIGHT: set[str] = set()
"""The staging files that this process writes now: never stale, even under a reused pid."""


def staging_path(path: str | Path) -> Path:
    """A fresh staging name for ``path``: ``.<stem>.<pid>-<random>.tmp<suffix>`` beside it.

    Parameters
    ----------
    path : str or Path
        The target file.
    """
    path = Path(path)
    return path.with_name(f".{path.stem}.{os.getpid()}-{secrets.token_hex(4)}.tmp{path.suffix}")


def staged_target(name: str) -> str | None:
    """The name of the target that the staging file ``name`` stages, or None if it is none.

    Parameters
    ----------
    name : str
        A file name, without its folder.
    """
    match = _STAGING.match(name) or _FIXED_STAGING.match(name)
    if match is None:
        return None
    return match["stem"] + (match["suffix"] or "")


def is_stale_staging(folder: str | Path, name: str) -> bool:
    """Whether ``folder/name`` is a staging file that no running write uses.

    That is one of an ended process, one of this process that no write of it uses now (a
    process that reuses the pid of a killed one), or one of earlier releases' fixed names.
    One of another running process (under any user) is not stale.

    Parameters
    ----------
    folder : str or Path
        The folder of the file.
    name : str
        The file's name.
    """
    match = _STAGING.match(name)
    if match is None:
        return _FIXED_STAGING.match(name) is not None
    pid = int(match["pid"])
    if pid == os.getpid():
        return os.path.abspath(Path(folder) / name) not in _IN_FLIGHT
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except OSError:  # it runs, under another user
        return False
    return False


def remove_stale_staging(folder: str | Path, target: str | None = None) -> None:
    """Remove the stale staging files (:func:`is_stale_staging`) in ``folder``.

    Parameters
    ----------
    folder : str or Path
        The folder; a missing one holds none.
    target : str or None
        Only those that stage the file of this name, directly or through another staging
        file; None: every one.
    """
    folder = Path(folder)
    if not folder.is_dir():
        return
    for entry in folder.iterdir():
        if _stages(entry.name, target) and is_stale_staging(folder, entry.name):
            entry.unlink(missing_ok=True)


def _stages(name: str, target: str | None) -> bool:
    """Whether ``name`` is a staging file of ``target`` (any, for None), or of one of its
    staging files (a writer that stages a staging file once more)."""
    staged = staged_target(name)
    while staged is not None:
        if target is None or staged == target:
            return True
        staged = staged_target(staged)
    return False


@contextmanager
def staging(path: str | Path) -> Iterator[Path]:
    """Yield a staging name for ``path`` (:func:`staging_path`), removed when the block ends.

    Stale staging files of ``path`` are removed first (:func:`remove_stale_staging`). An OS
    error that names the staging file names ``path`` instead. The block renames the staging file over
    ``path`` itself (:func:`publish`), or leaves it to be removed.

    Parameters
    ----------
    path : str or Path
        The target file; its folder must exist.
    """
    path = Path(path)
    remove_stale_staging(path.parent, path.name)
    tmp = staging_path(path)
    key = os.path.abspath(tmp)
    _IN_FLIGHT.add(key)
    try:
        yield tmp
    except OSError as exc:
        if exc.filename is not None and os.fsdecode(exc.filename) == str(tmp):
            raise _naming(exc, path) from None
        raise
    finally:
        tmp.unlink(missing_ok=True)
        _IN_FLIGHT.discard(key)


def publish(path: str | Path, write: Callable[[Path], object]) -> None:
    """Write ``path`` whole or not at all: ``write`` fills a staging file (:func:`staging`),
    which is then renamed over ``path``; an OS error of ``write`` that names no file names
    ``path``.

    Parameters
    ----------
    path : str or Path
        The target file; its folder must exist.
    write : callable
        Called with the staging file's path; writes the content there.
    """
    path = Path(path)
    with staging(path) as tmp:
        try:
            write(tmp)
        except OSError as exc:
            if exc.filename is None:  # a writer's error on the file it was given
                raise _naming(exc, path) from None
            raise
        os.replace(tmp, path)


def _naming(exc: OSError, path: Path) -> OSError:
    """``exc`` (of its errno's class) naming ``path``."""
    return OSError(exc.errno, exc.strerror or one_line(exc), str(path))


def publish_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` whole or not at all (:func:`publish`).

    Parameters
    ----------
    path : str or Path
        The file.
    text : str
        Its content, in the platform's default encoding.
    """
    publish(path, lambda tmp: tmp.write_text(text))


def checksum_path(path: str | Path) -> Path:
    """The checksum file of ``path``: ``path`` + :data:`CHECKSUM_SUFFIX`.

    Parameters
    ----------
    path : str or Path
        The data file.
    """
    path = Path(path)
    return path.with_name(path.name + CHECKSUM_SUFFIX)


def write_checksum(path: str | Path, data: bytes) -> None:
    """Write the checksum file of ``path`` for its content ``data``, whole or not at all:
    the SHA-256 of ``data`` and the file's name, in the format of ``sha256sum``.

    Parameters
    ----------
    path : str or Path
        The data file (written by the caller, usually after its checksum file).
    data : bytes
        Its content.
    """
    path = Path(path)
    publish_text(checksum_path(path), f"{hashlib.sha256(data).hexdigest()}  {path.name}\n")


def checksum_matches(path: str | Path, data: bytes) -> bool | None:
    """Whether ``data`` (the content of ``path``) matches ``path``'s checksum file; None
    without a checksum file.

    Parameters
    ----------
    path : str or Path
        The data file.
    data : bytes
        Its content.
    """
    try:
        words = checksum_path(path).read_text(errors="replace").split()
    except FileNotFoundError:
        return None
    return bool(words) and words[0] == hashlib.sha256(data).hexdigest()


def quarantine(directory: str | Path, path: str | Path) -> Path:
    """Move ``path`` and its checksum file (if any) to ``directory/quarantine``, never over
    another file: ``NAME``, or ``STEM.N.SUFFIX`` with the first N whose name and checksum
    name are both free there.

    Parameters
    ----------
    directory : str or Path
        The results folder.
    path : str or Path
        The file to move.

    Returns
    -------
    Path
        Where the file now is.
    """
    path = Path(path)
    folder = Path(directory) / QUARANTINE
    folder.mkdir(exist_ok=True)
    stem, dot, suffix = path.name.partition(".")
    target, n = folder / path.name, 0
    while target.exists() or checksum_path(target).exists():
        n += 1
        target = folder / f"{stem}.{n}{dot}{suffix}"
    os.replace(path, target)
    if checksum_path(path).exists():
        os.replace(checksum_path(path), checksum_path(target))
    return target


@contextmanager
def folder_lock(directory: str | Path, what: str) -> Iterator[None]:
    """Hold the OS lock (``flock``) on ``directory/.lock`` for the block, creating the folder.

    The lock is released when the block ends or the process dies, however it dies; a second
    holder is refused with :class:`~selfright.errors.InputError` naming the process that
    holds it.

    Parameters
    ----------
    directory : str or Path
        A results folder (a sweep's or a design map's).
    what : str
        What writes to such a folder (``"sweep"``), for the message.
    """
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    fd = os.open(directory / LOCK_FILE, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        if not _try_lock(fd):
            holder = _lock_holder(fd)
            raise InputError(
                f"out folder {directory} is in use by another {what}{holder}; "
                "wait for it to finish or use another folder"
            )
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode())
        yield
    finally:
        os.close(fd)


def one_line(exc: BaseException) -> str:
    """``exc``'s message on one line of at most 120 characters (its type if it has none).

    Parameters
    ----------
    exc : BaseException
        The error.
    """
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) <= 120 else text[:117] + "..."


if sys.platform == "win32":
    import msvcrt

    def _try_lock(fd: int) -> bool:
        try:
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        except OSError:
            return False
        return True

else:
    import fcntl

    def _try_lock(fd: int) -> bool:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return False
        return True


def _lock_holder(fd: int) -> str:
    """`` (process PID)`` as the lock file names its holder, or nothing."""
    try:
        text = os.pread(fd, 32, 0).decode().strip()
    except (OSError, UnicodeDecodeError):
        return ""
    return f" (process {text})" if text.isdigit() else ""
