"""The words of the rendering failures (docs/simulation.md#rendering): each backend tried and
why it failed, and the test summary's count, in correct grammar."""

from __future__ import annotations

from conftest import RENDER_SKIP, skip_summary

from selfright.sim import render


def test_the_failure_names_each_backend_tried_with_its_reason_in_the_right_number():
    one = render._tried(["osmesa: ImportError: no libOSMesa"])
    assert one == "tried 1 backend, and it failed: osmesa: ImportError: no libOSMesa"
    two = render._tried(["egl: EGLError: no display", "osmesa: ImportError: no libOSMesa"])
    assert two.startswith("tried 2 backends, and each failed: egl: EGLError: no display; osmesa:")


def test_the_install_hint_says_package_for_one_and_packages_for_more():
    assert render._install_hint(["osmesa"]) == "install the Debian package libosmesa6 (OSMesa)"
    assert render._install_hint(["egl"]).startswith("install the Debian packages libegl1 and ")
    assert render._install_hint(["glfw"]) == ""


def test_the_skip_summary_counts_rendering_tests_in_the_right_number():
    reason = "no OpenGL backend for offscreen rendering (MUJOCO_GL unset; tried ...)"
    skip = f"Skipped: {RENDER_SKIP}: {reason}"
    assert skip_summary([skip]) == f"1 rendering test skipped: {reason}"
    assert skip_summary([skip, skip, "Skipped: other"]) == f"2 rendering tests skipped: {reason}"
    other = f"Skipped: {RENDER_SKIP}: no fallback to test: osmesa failed: X"
    assert skip_summary([skip, skip, other]) == (
        f"3 rendering tests skipped: 2 rendering tests: {reason}; "
        "1 rendering test: no fallback to test: osmesa failed: X"
    )
    assert skip_summary(["Skipped: something else"]) is None
