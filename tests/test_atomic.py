"""Whole-or-nothing output (selfright.atomic): staged files, groups of files, made folders."""

from __future__ import annotations

import os
import re

import pytest
from bad_input import listing

from selfright.atomic import staged, staged_files, temporary_path, write_atomic, written_folders


def test_the_staging_name_is_hidden_beside_the_target_and_keeps_the_suffix(tmp_path):
    staging = temporary_path(tmp_path / "a" / "plot.png")
    assert staging.parent == tmp_path / "a"
    assert re.fullmatch(rf"\.plot\.{os.getpid()}-[0-9a-f]{{8}}\.tmp\.png", staging.name)
    assert temporary_path(tmp_path / "a" / "plot.png") != staging  # one per write


def test_two_writes_of_one_target_never_share_a_staging_file(tmp_path):
    target = tmp_path / "t.txt"
    with staged(target) as first, staged(target) as second:
        assert first != second
        first.write_text("first")
        second.write_text("second")
        assert first.read_text() == "first"  # the second write left the first's file alone
    assert target.read_text() == "first" and listing(tmp_path) == ["t.txt"]


def test_a_failed_write_leaves_the_old_file_and_no_staging_file(tmp_path):
    target = tmp_path / "t.txt"
    write_atomic(target, "old")
    with pytest.raises(RuntimeError), staged(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError
    assert listing(tmp_path) == ["t.txt"] and target.read_text() == "old"


def test_a_staging_file_left_by_a_killed_write_goes_at_the_next_write(tmp_path):
    target = tmp_path / "t.txt"
    temporary_path(target).write_text("left by SIGKILL")
    with pytest.raises(RuntimeError), staged(target):
        raise RuntimeError  # even a failed next write removes it
    assert listing(tmp_path) == []
    temporary_path(target).write_text("left by SIGKILL")
    write_atomic(target, "new")
    assert listing(tmp_path) == ["t.txt"] and target.read_text() == "new"


def test_a_group_replaces_all_its_targets_or_none(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.json"
    with staged_files([a, b]) as (ta, tb):
        ta.write_text("1")
        tb.write_text("2")
    assert (a.read_text(), b.read_text()) == ("1", "2")
    with pytest.raises(OSError), staged_files([a, b]) as (ta, tb):
        ta.write_text("3")
        raise OSError(27, "File too large")
    assert (a.read_text(), b.read_text()) == ("1", "2")
    assert listing(tmp_path) == ["a.csv", "b.json"]


def test_a_group_with_a_folder_as_target_renames_nothing(tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.json"
    b.mkdir()
    with pytest.raises(IsADirectoryError), staged_files([a, b]) as (ta, tb):
        ta.write_text("1")
        tb.write_text("2")
    assert listing(tmp_path) == ["b.json"]


def test_folders_made_for_a_failed_write_are_removed_again(tmp_path):
    (tmp_path / "kept").mkdir()
    with pytest.raises(RuntimeError), written_folders([tmp_path / "x/y/z", tmp_path / "kept/w"]):
        assert (tmp_path / "x/y/z").is_dir() and (tmp_path / "kept/w").is_dir()
        raise RuntimeError
    assert listing(tmp_path) == ["kept"]
    with written_folders([tmp_path / "x/y/z"]):
        (tmp_path / "x/y/z/f").write_text("done")
    assert (tmp_path / "x/y/z/f").read_text() == "done"


def test_a_folder_that_is_not_empty_is_kept(tmp_path):
    with pytest.raises(RuntimeError), written_folders([tmp_path / "x"]):
        (tmp_path / "x" / "other").write_text("someone else's")
        raise RuntimeError
    assert listing(tmp_path) == ["x", "x/other"]
