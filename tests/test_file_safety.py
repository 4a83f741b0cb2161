"""File safety (selfright.file_safety): the one staging policy, checksums and quarantine."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from bad_input import listing

from selfright import file_safety


def _ended_pid() -> int:
    ended = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"],
        capture_output=True,
        text=True,
        check=True,
    )
    return int(ended.stdout)


@pytest.mark.parametrize(
    ("name", "target"),
    [
        (".plot.123-0123abcd.tmp.png", "plot.png"),
        (".trials.parquet.123-0123abcd.tmp.sha256", "trials.parquet.sha256"),
        (".part-0001.parquet.123-0123abcd.tmp", "part-0001.parquet"),  # earlier store name
        (".m.markers.tmp.json", "m.markers.json"),  # earlier fixed name
        ("plot.png", None),
        (".hidden", None),
    ],
)
def test_a_staging_name_gives_its_target(name, target):
    assert file_safety.staged_target(name) == target


def test_a_write_removes_the_stale_staging_files_of_its_target_only(tmp_path):
    dead, alive = _ended_pid(), os.getppid()
    stale = [
        f".t.{dead}-0123abcd.tmp.txt",
        f"..t.{dead}-0123abcd.tmp.{dead}-4567cdef.tmp.txt",  # a staging file staged again
        ".t.tmp.txt",
    ]
    kept = [f".t.{alive}-89abcdef.tmp.txt", f".u.{dead}-0123abcd.tmp.txt"]
    for name in stale + kept:
        (tmp_path / name).write_text("left by SIGKILL")
    file_safety.publish_text(tmp_path / "t.txt", "new")
    assert listing(tmp_path) == sorted([*kept, "t.txt"])
    file_safety.remove_stale_staging(tmp_path)
    assert listing(tmp_path) == sorted([kept[0], "t.txt"])


def test_an_error_on_the_staging_file_names_the_target(tmp_path):
    def write(tmp):
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError, match="No space left") as info:
        file_safety.publish(tmp_path / "t.txt", write)
    assert info.value.filename == str(tmp_path / "t.txt") and listing(tmp_path) == []


def test_checksums_and_quarantine(tmp_path):
    data = tmp_path / "d.parquet"
    data.write_bytes(b"rows")
    assert file_safety.checksum_matches(data, b"rows") is None
    file_safety.write_checksum(data, b"rows")
    assert file_safety.checksum_matches(data, b"rows") is True
    assert file_safety.checksum_matches(data, b"edited") is False
    first = file_safety.quarantine(tmp_path, data)
    data.write_bytes(b"again")
    second = file_safety.quarantine(tmp_path, data)
    assert (first.name, second.name) == ("d.parquet", "d.1.parquet")
    assert listing(tmp_path) == [
        "quarantine",
        "quarantine/d.1.parquet",
        "quarantine/d.parquet",
        "quarantine/d.parquet.sha256",
    ]
