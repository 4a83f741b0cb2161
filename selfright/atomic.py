"""Whole-or-nothing file output: bad input or an interruption leaves no partial file.

Every file the toolkit writes is first written to a hidden staging file beside its target and
renamed over the target once complete (a rename within one folder is atomic on POSIX file
systems). The staging policy is the one of :mod:`selfright.file_safety`: the name,
``.<stem>.<pid>-<random>.tmp<suffix>``, is used by one process only, so two writers of the
same target never share it, and it keeps the target's suffix last, so that writers which infer
the format from the name still work. A write killed without a chance to clean up (SIGKILL, a
power cut) leaves at most such hidden staging files, and the next write to the same path
removes those of ended processes (and the fixed ``.<stem>.tmp<suffix>`` names of earlier
releases), whether that write succeeds or fails.

:func:`staged_files` stages several files that belong together (a CSV and its marker
definition, the plots of one command) so that either all of them replace their targets or
none does, and :func:`written_folders` makes the missing folders of a write and removes them
again if the write fails.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from contextlib import ExitStack, contextmanager, suppress
from pathlib import Path

from selfright.file_safety import staging, staging_path


def temporary_path(path: str | Path) -> Path:
    """A fresh hidden staging name for ``path``, ``.<stem>.<pid>-<random>.tmp<suffix>``
    beside it (:func:`selfright.file_safety.staging_path`).

    Parameters
    ----------
    path : str or Path
        The target file.
    """
    return staging_path(path)


@contextmanager
def staged(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces ``path``, on error it is removed.

    Parameters
    ----------
    path : str or Path
        The target file; its folder must exist.
    """
    path = Path(path)
    with staging(path) as tmp:
        yield tmp
        os.replace(tmp, path)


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
    with ExitStack() as stack:
        tmps = [stack.enter_context(staging(p)) for p in targets]
        yield tmps
        for target in targets:
            if target.is_dir():
                raise IsADirectoryError(21, os.strerror(21), str(target))
        for tmp, target in zip(tmps, targets, strict=True):
            os.replace(tmp, target)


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
