"""Shared fixtures of the test suite.

Rendering: tests that need an OpenGL context take the ``gl_backend`` fixture. In CI (the
environment variable ``CI`` is ``true``, ``1`` or ``yes``) a missing backend fails those
tests, so they never skip there; elsewhere they skip, with the one-line reason of
:class:`selfright.sim.render.RenderError` (the backends tried and the packages to install).
"""

from __future__ import annotations

import os
from collections.abc import Callable

import pytest

NO_GL = "no OpenGL backend for offscreen rendering"


def in_ci() -> bool:
    """Whether the suite runs in CI, where nothing that CI installs may be skipped."""
    return os.environ.get("CI", "").strip().lower() in ("true", "1", "yes")


@pytest.fixture(scope="session")
def gl_unavailable() -> Callable[[str], None]:
    """Call with a reason to fail the test in CI, or to skip it elsewhere."""

    def unavailable(reason: str) -> None:
        message = reason if reason.startswith(NO_GL) else f"{NO_GL}: {reason}"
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


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    """Say once, at the end, why rendering tests were skipped (``-q`` hides skip reasons)."""
    skipped = terminalreporter.stats.get("skipped", [])
    reasons = [str(r.longrepr[2]) for r in skipped if isinstance(r.longrepr, tuple)]
    gl = [r.removeprefix("Skipped: ") for r in reasons if NO_GL in r]
    if gl:
        terminalreporter.write_line(f"{len(gl)} rendering tests skipped: {gl[0]}", yellow=True)
