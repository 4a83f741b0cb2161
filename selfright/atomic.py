"""Whole-or-nothing file output: bad input or an interruption leaves no partial file.

Every file the toolkit writes is first written to a hidden temporary file beside its target,
``.<stem>.tmp<suffix>`` (so that writers which infer the format from the name still work), and
renamed over the target once complete (a rename within one folder is atomic on POSIX file
systems). The temporary name depends only on the target's, so a write killed without a chance
to clean up (SIGKILL, a power cut) leaves at most that one recognisable hidden file, and the
next write to the same path reuses it and removes it, whether that write succeeds or fails.

:func:`staged_files` stages several files that belong together (a CSV and its marker
definition, the plots of one command) so that either all of them replace their targets or
none does, and :func:`written_folders` makes the missing folders of a write and removes them
again if the write fails.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from contextlib import contextmanager, suppress
from pathlib import Path


def temporary_path(path: str | Path) -> Path:
    """The hidden temporary file that stages ``path``: ``.<stem>.tmp<suffix>`` beside it.

    Parameters
    ----------
    path : str or Path
        The target file.
    """
    path = Path(path)
    return path.with_name(f".{path.stem}.tmp{path.suffix}")


@contextmanager
def staged(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces ``path``, on error it is removed.

    Parameters
    ----------
    path : str or Path
        The target file; its folder must exist.
    """
    path = Path(path)
    tmp = temporary_path(path)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


@contextmanager
def staged_files(paths: Sequence[str | Path]) -> Iterator[list[Path]]:
    """Yield one temporary path per target; on success all replace their targets, else none.

    The targets are checked before the first rename (none may be a folder), so that a failure
    while the block runs or at that check leaves every target as it was. The temporary files
    are removed either way.

    Parameters
    ----------
    paths : sequence of str or Path
        The target files, in the order of the yielded temporary paths.
    """
    targets = [Path(p) for p in paths]
    tmps = [temporary_path(p) for p in targets]
    try:
        yield tmps
        for target in targets:
            if target.is_dir():
                raise IsADirectoryError(21, os.strerror(21), str(target))
        for tmp, target in zip(tmps, targets, strict=True):
            os.replace(tmp, target)
    finally:
        for tmp in tmps:
            tmp.unlink(missing_ok=True)


@contextmanager
def written_folders(folders: Sequence[str | Path]) -> Iterator[None]:
    """Make the missing ``folders`` (and missing folders above them) for the block to write into.

    If the block raises, every folder made here is removed again when it is empty, deepest
    first, so that a failed write leaves nothing behind.

    Parameters
    ----------
    folders : sequence of str or Path
        Folders that the block writes into; those that exist are left alone.
    """
    made: list[Path] = []
    try:
        for folder in map(Path, folders):
            missing = []
            level = folder
            while not level.exists() and level.parent != level:
                missing.append(level)
                level = level.parent
            made += [p for p in missing if p not in made]
            folder.mkdir(parents=True, exist_ok=True)
        yield
    except BaseException:
        for folder in sorted(made, key=lambda p: len(p.parts), reverse=True):
            with suppress(OSError):
                folder.rmdir()
        raise


def write_atomic(path: str | Path, data: str | bytes) -> Path:
    """Write ``data`` (text or bytes) to ``path`` whole, or not at all.

    Parameters
    ----------
    path : str or Path
        The target file; its folder must exist.
    data : str or bytes
        The contents; text is written in the platform's default encoding.
    """
    path = Path(path)
    with staged(path) as tmp:
        if isinstance(data, bytes):
            tmp.write_bytes(data)
        else:
            tmp.write_text(data)
    return path
