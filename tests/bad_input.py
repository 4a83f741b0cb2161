"""What every bad-input case asserts: exit code 2, one ``error:`` line, and no file left behind."""

from __future__ import annotations

from pathlib import Path


def listing(root: Path) -> list[str]:
    """Every path under ``root``, hidden ones included, relative and sorted."""
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def assert_one_error_line(exit_code: int, stderr: str, fragment: str) -> None:
    """Exit code 2 and a single stderr line that starts with ``error:`` and holds ``fragment``."""
    assert exit_code == 2, (exit_code, stderr)
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith("error: "), stderr
    assert fragment in lines[0], stderr
    assert "Traceback" not in stderr
