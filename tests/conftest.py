"""Shared fixtures of the test suite.

Rendering: tests that need an OpenGL context take the ``gl_backend`` fixture. In CI (the
environment variable ``CI`` is ``true``, ``1`` or ``yes``) a missing backend fails those
tests, so they never skip there; elsewhere they skip, with the one-line reason of
:class:`selfright.sim.render.RenderError` (each backend tried, why it failed, and the packages
to install), and the summary counts them in one line.
"""

from __future__ import annotations

import os
from collections.abc import Callable

import pytest

RENDER_SKIP = "rendering unavailable"
"""The start of every rendering test's skip reason, so that the summary can count them."""


def in_ci() -> bool:
    """Whether the suite runs in CI, where nothing that CI installs may be skipped."""
    return os.environ.get("CI", "").strip().lower() in ("true", "1", "yes")


@pytest.fixture(scope="session")
def gl_unavailable() -> Callable[[str], None]:
    """Call with a reason (which backends were tried and why each failed) to fail the test in
    CI, or to skip it elsewhere."""

    def unavailable(reason: str) -> None:
        message = f"{RENDER_SKIP}: {reason}"
        if in_ci():
            pytest.fail(f"in CI, where rendering must work: {message}", pytrace=False)
        pytest.skip(message)

    return unavailable


@pytest.fixture(scope="session")
def gl_backend(gl_unavailable: Callable[[str], None]) -> str:
    """The OpenGL backend this test process renders with (e.g. ``"egl"``)."""
    from selfright.sim import render

    reason = render.check_gl()
    if reason is not None:
        gl_unavailable(reason)
    return render.gl_backend()


def skip_summary(reasons: list[str]) -> str | None:
    """One line on the rendering tests among skip ``reasons``: how many, and each distinct
    reason with its count (singular or plural as the counts need); None if there are none."""
    gl = [
        r.removeprefix("Skipped: ").removeprefix(f"{RENDER_SKIP}: ")
        for r in reasons
        if RENDER_SKIP in r
    ]
    if not gl:
        return None
    counts = {reason: gl.count(reason) for reason in dict.fromkeys(gl)}

    def tests(n: int) -> str:
        return f"{n} rendering test" + ("" if n == 1 else "s")

    if len(counts) == 1:
        return f"{tests(len(gl))} skipped: {gl[0]}"
    return f"{tests(len(gl))} skipped: " + "; ".join(f"{tests(n)}: {r}" for r, n in counts.items())


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    """Say once, at the end, why rendering tests were skipped (``-q`` hides skip reasons)."""
    skipped = terminalreporter.stats.get("skipped", [])
    line = skip_summary([str(r.longrepr[2]) for r in skipped if isinstance(r.longrepr, tuple)])
    if line is not None:
        terminalreporter.write_line(line, yellow=True)
