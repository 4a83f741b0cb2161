"""Bad output (and input) paths at the command line: each is one line, exit 2, and no file.

The rule of every output path (README, "The command line"): it is checked before any work;
missing folders on its way are made when it is written and removed again if the write fails;
an OS error is one ``error:`` line naming the flag; and file names made from a morphology's
name are sanitised so that they stay in the folder asked for.

The conditions are real ones that hold for every user, root included (the suite may run as
root, which ignores permission bits): a path under a regular file (ENOTDIR), names longer
than the file system allows (ENAMETOOLONG), a folder where a file is asked for (EISDIR), a
FIFO, a symbolic-link loop (ELOOP), kernel file systems where nobody can create files
(``/sys``, ``/proc``; Linux only), and a full disk, as a file size limit
(``RLIMIT_FSIZE``) in a child process, which then gets EFBIG. Every case compares the
listing of its folder, hidden files included, before and after. A closed stdout (EPIPE, as
in ``selfright --help | head -1``) is no error: the command ends quietly.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import pytest
from bad_input import assert_one_error_line, listing
from typer.testing import CliRunner

from selfright import presets
from selfright.cli.app import app

runner = CliRunner()

LONG = "n" * 300  # over the 255 bytes of one name
FAST_STATICS = ["--step-deg", "2", "--n-arc", "40"]
SIMULATE = [
    "simulate",
    "--preset",
    "study-planar-robot",  # no calibration, so no MuJoCo-release warning on stderr
    "--theta-wing-deg",
    "60",
    "--omega-wing-deg-s",
    "125",
    "--duration-s",
    "0.5",
    "--no-variation",
]
SWEEP = ["sweep", "symmetric", "--preset", "robot-83g", "--trials", "1", "--theta-deg", "60"]
SWEEP += ["--omega-deg-s", "125", "--hold-s", "0.2"]


def _cannot_create_in(folder: str) -> bool:
    """Whether nobody, root included, can create a file in ``folder`` here."""
    if not Path(folder).is_dir():
        return False
    try:
        fd, probe = tempfile.mkstemp(dir=folder)
    except OSError:
        return True
    os.close(fd)
    os.unlink(probe)
    return False


needs_sys = pytest.mark.skipif(not _cannot_create_in("/sys"), reason="needs Linux's /sys")
needs_proc = pytest.mark.skipif(not _cannot_create_in("/proc"), reason="needs Linux's /proc")


def _file(tmp: Path) -> Path:
    f = tmp / "afile"
    f.write_text("x")
    return f


def _folder(tmp: Path, name: str) -> Path:
    d = tmp / name
    d.mkdir()
    return d


def _morphology(tmp: Path) -> Path:
    path = tmp / "robot.toml"
    path.write_text(presets.preset_text("cockroach"))
    return path


def _loop(tmp: Path) -> Path:
    link = tmp / "loop.toml"
    link.symlink_to(link.name)
    return link


Build = Callable[[Path], list[str]]
"""Prepares the condition in a folder and returns the command line."""

CASES: dict[str, tuple[Build, str]] = {
    # presets --export -o
    "presets -o names a folder": (
        lambda t: ["presets", "--export", "cockroach", "-o", str(_folder(t, "x.toml"))],
        "-o must name a file",
    ),
    "presets -o under a regular file": (
        lambda t: ["presets", "--export", "cockroach", "-o", str(_file(t) / "x.toml")],
        "is a file, not a folder",
    ),
    "presets -o under a regular file, deeper": (
        lambda t: ["presets", "--export", "cockroach", "-o", str(_file(t) / "a" / "x.toml")],
        "is a file, not a folder",
    ),
    "presets -o file name too long": (
        lambda t: ["presets", "--export", "cockroach", "-o", str(t / f"{LONG}.toml")],
        "-o: the name must be at most",
    ),
    "presets -o folder name too long": (
        lambda t: ["presets", "--export", "cockroach", "-o", str(t / LONG / "x.toml")],
        "-o: a folder name must be at most",
    ),
    "presets -o path too long": (
        lambda t: [
            "presets",
            "--export",
            "cockroach",
            "-o",
            str(t / (("d" * 200 + "/") * 21) / "x.toml"),
        ],
        "-o: the path must be shorter than",
    ),
    "presets -o a FIFO": (
        lambda t: [
            "presets",
            "--export",
            "cockroach",
            "-o",
            str((os.mkfifo(t / "fifo"), t / "fifo")[1]),
        ],
        "-o must name a regular file",
    ),
    "presets -o the current folder": (
        lambda t: ["presets", "--export", "cockroach", "-o", "."],
        "-o must name a file",
    ),
    # export-mjcf -o
    "export-mjcf -o names a folder": (
        lambda t: ["export-mjcf", "--preset", "cockroach", "-o", str(_folder(t, "m.xml"))],
        "-o must name a file",
    ),
    "export-mjcf -o under a regular file": (
        lambda t: ["export-mjcf", "--preset", "cockroach", "-o", str(_file(t) / "m.xml")],
        "is a file, not a folder",
    ),
    "export-mjcf -o file name too long": (
        lambda t: ["export-mjcf", "--preset", "cockroach", "-o", str(t / f"{LONG}.xml")],
        "-o: the name must be at most",
    ),
    # simulate --video, --png, --markers-csv (all refused before the trial is run)
    "simulate --video names a folder": (
        lambda t: [*SIMULATE, "--video", str(_folder(t, "v.mp4"))],
        "--video must name a file",
    ),
    "simulate --png under a regular file": (
        lambda t: [*SIMULATE, "--png", str(_file(t) / "f.png")],
        "--png: ",
    ),
    "simulate --markers-csv file name too long": (
        lambda t: [*SIMULATE, "--markers-csv", str(t / f"{LONG}.csv")],
        "--markers-csv: the name must be at most",
    ),
    "simulate --markers-csv a FIFO": (
        lambda t: [*SIMULATE, "--markers-csv", str((os.mkfifo(t / "m.csv"), t / "m.csv")[1])],
        "--markers-csv must name a regular file",
    ),
    "simulate --markers-csv whose marker definition is a folder": (
        lambda t: [*SIMULATE, "--markers-csv", str(_folder(t, "m.markers.json").parent / "m.csv")],
        "--markers-csv must name a file, got the folder",
    ),
    # calibrate --out, --out-preset (refused before the fit)
    "calibrate --out-preset names a folder": (
        lambda t: [
            "calibrate",
            "--quick",
            "--out",
            str(t / "c"),
            "--out-preset",
            str(_folder(t, "p.toml")),
        ],
        "--out-preset must name a file",
    ),
    "calibrate --out under a regular file": (
        lambda t: ["calibrate", "--quick", "--out", str(_file(t) / "c")],
        "--out: ",
    ),
    "calibrate --out folder name too long": (
        lambda t: ["calibrate", "--quick", "--out", str(t / LONG)],
        "--out: the name must be at most",
    ),
    # --plot-dir of statics, statics-map and landscape
    "statics --plot-dir under a regular file": (
        lambda t: [
            "statics",
            "--preset",
            "cockroach",
            *FAST_STATICS,
            "--plot-dir",
            str(_file(t) / "p"),
        ],
        "--plot-dir: ",
    ),
    "statics --plot-dir name too long": (
        lambda t: ["statics", "--preset", "cockroach", *FAST_STATICS, "--plot-dir", str(t / LONG)],
        "--plot-dir: the name must be at most",
    ),
    "statics --plot-dir where one plot's name is a folder": (
        lambda t: [
            "statics",
            "--preset",
            "cockroach",
            *FAST_STATICS,
            "--plot-dir",
            str(_folder(_folder(t, "p"), "cockroach_stable_states.png").parent),
        ],
        "--plot-dir: could not write",
    ),
    "statics-map --plot-dir under a regular file": (
        lambda t: ["statics-map", "--eps-step", "0.1", "--plot-dir", str(_file(t) / "p")],
        "--plot-dir: ",
    ),
    "landscape --plot-dir under a regular file, deeper": (
        lambda t: ["landscape", "--preset", "cockroach", "--plot-dir", str(_file(t) / "a" / "b")],
        "--plot-dir: ",
    ),
    "landscape --plot-dir name too long": (
        lambda t: ["landscape", "--preset", "cockroach", "--plot-dir", str(t / LONG)],
        "--plot-dir: the name must be at most",
    ),
    "landscape --plot-dir where the plot's name is a folder": (
        lambda t: [
            "landscape",
            "--ellipsoid-cm",
            "18",
            "13",
            "3",
            "--resolution-deg",
            "10",
            "--plot-dir",
            str(_folder(_folder(t, "p"), "landscape_ellipsoid_18_13_3cm.png").parent),
        ],
        "--plot-dir: could not write",
    ),
    # sweep --out and --workers (refused before the folder is made)
    "sweep --out under a regular file": (
        lambda t: [*SWEEP, "--out", str(_file(t) / "s")],
        "--out: ",
    ),
    "sweep --out name too long": (
        lambda t: [*SWEEP, "--out", str(t / LONG)],
        "--out: the name must be at most",
    ),
    "sweep --workers 100000": (
        lambda t: [*SWEEP, "--workers", "100000", "--out", str(t / "s")],
        "--workers must be an integer in [1, 256], got 100000",
    ),
    "calibrate --workers 100000": (
        lambda t: ["calibrate", "--quick", "--workers", "100000", "--out", str(t / "c")],
        "--workers must be an integer in [1, 256], got 100000",
    ),
    # reproduce --out (refused at once, not after the work)
    "reproduce --out names a file": (
        lambda t: ["reproduce", "--quick", "--out", str(_file(t))],
        "--out must be a folder, but",
    ),
    "reproduce --out under a regular file": (
        lambda t: ["reproduce", "--quick", "--out", str(_file(t) / "r")],
        "--out: ",
    ),
    "reproduce --out name too long": (
        lambda t: ["reproduce", "--quick", "--out", str(t / LONG)],
        "--out: the name must be at most",
    ),
    # input files
    "statics --morphology names a folder": (
        lambda t: ["statics", "--morphology", str(_folder(t, "m.toml")), *FAST_STATICS],
        "--morphology must name a file, got the folder",
    ),
    "sweep --morphology names a folder": (
        lambda t: [
            "sweep",
            "symmetric",
            "--morphology",
            str(_folder(t, "m.toml")),
            "--out",
            str(t / "s"),
        ],
        "--morphology must name a file, got the folder",
    ),
    "--morphology is a symbolic-link loop": (
        lambda t: ["statics", "--morphology", str(_loop(t)), *FAST_STATICS],
        "loop.toml",
    ),
    "analyze --markers names a folder": (
        lambda t: [
            "analyze",
            "--markers",
            str(_folder(t, "x.csv")),
            "--marker-def",
            str(t / "d.json"),
            "--fps",
            "100",
        ],
        "--markers must name a file, got the folder",
    ),
    "analyze --marker-def names a folder": (
        lambda t: [
            "analyze",
            "--markers",
            str(_file(t)),
            "--marker-def",
            str(_folder(t, "d.json")),
            "--fps",
            "100",
        ],
        "--marker-def must name a file, got the folder",
    ),
}

KERNEL_CASES: dict[str, tuple[Build, str]] = {
    "presets -o in /sys": (
        lambda t: ["presets", "--export", "cockroach", "-o", "/sys/selfright-test.toml"],
        "-o: cannot write into the folder '/sys'",
    ),
    "simulate --markers-csv in /sys": (
        lambda t: [*SIMULATE, "--markers-csv", "/sys/selfright-test/m.csv"],
        "--markers-csv: cannot write into the folder '/sys'",
    ),
    "statics-map --plot-dir in /sys": (
        lambda t: ["statics-map", "--eps-step", "0.1", "--plot-dir", "/sys/selfright-test"],
        "--plot-dir: cannot write into the folder '/sys'",
    ),
    "calibrate --out in /sys": (
        lambda t: ["calibrate", "--quick", "--out", "/sys/selfright-test"],
        "--out: cannot write into the folder '/sys'",
    ),
    "sweep --out in /proc": (
        lambda t: [*SWEEP, "--out", "/proc/selfright-test"],
        "--out: cannot write into the folder '/proc'",
    ),
}


@pytest.mark.parametrize("kind", list(CASES))
def test_bad_path_is_one_error_line_and_leaves_no_file(tmp_path, kind):
    build, message = CASES[kind]
    args = build(tmp_path)
    before = listing(tmp_path)
    res = runner.invoke(app, args)
    assert_one_error_line(res.exit_code, res.stderr, message)
    assert res.stdout == ""
    assert listing(tmp_path) == before


@pytest.mark.parametrize(
    "kind",
    [pytest.param(k, marks=needs_proc if "/proc" in k else needs_sys) for k in KERNEL_CASES],
)
def test_kernel_folders_nobody_can_write_into_are_refused(tmp_path, kind):
    build, message = KERNEL_CASES[kind]
    res = runner.invoke(app, build(tmp_path))
    assert_one_error_line(res.exit_code, res.stderr, message)
    assert not Path("/sys/selfright-test").exists()
    assert not Path("/sys/selfright-test.toml").exists()


# A full disk: a file size limit in a child process gives EFBIG at the first large write.

FSIZE_LIMIT = 2048  # bytes: below every output below, above nothing the child must write

FULL_DISK_CASES: dict[str, tuple[list[str], str]] = {
    "presets -o on a full disk, in missing folders": (
        ["presets", "--export", "robot-83g", "-o", "a/b/robot.toml"],
        "-o: could not write 'a/b/robot.toml': File too large",
    ),
    "export-mjcf -o on a full disk": (
        ["export-mjcf", "--preset", "cockroach", "-o", "m.xml"],
        "-o: could not write 'm.xml': File too large",
    ),
    "statics --plot-dir on a full disk": (
        ["statics", "--preset", "cockroach", *FAST_STATICS, "--plot-dir", "plots/statics"],
        "--plot-dir: could not write",
    ),
    "landscape --plot-dir on a full disk": (
        ["landscape", "--ellipsoid-cm", "18", "13", "3", "--resolution-deg", "10"]
        + ["--plot-dir", "plots"],
        "--plot-dir: could not write",
    ),
    "simulate --markers-csv on a full disk": (
        [*SIMULATE, "--json", "--markers-csv", "tracks/m.csv"],
        "File too large",
    ),
}


def _limit_file_size() -> None:
    import resource

    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # EFBIG instead of death by SIGXFSZ
    resource.setrlimit(resource.RLIMIT_FSIZE, (FSIZE_LIMIT, FSIZE_LIMIT))


@pytest.fixture(scope="module")
def font_cache() -> None:
    """Build matplotlib's font cache here, so that a child with a file size limit only reads it."""
    import matplotlib.font_manager  # noqa: F401


@pytest.mark.skipif(not hasattr(signal, "SIGXFSZ"), reason="needs POSIX file size limits")
@pytest.mark.parametrize("kind", list(FULL_DISK_CASES))
def test_full_disk_is_one_error_line_and_leaves_no_file(tmp_path, kind, font_cache):
    args, message = FULL_DISK_CASES[kind]
    before = listing(tmp_path)
    proc = subprocess.run(
        [sys.executable, "-m", "selfright", *args],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        preexec_fn=_limit_file_size,
        timeout=300,
    )
    assert_one_error_line(proc.returncode, proc.stderr, message)
    assert listing(tmp_path) == before


def test_a_closed_stdout_ends_quietly():
    """``selfright --help | head -1``: the reader is gone before the writer is done."""
    for args in (["--help"], ["--version"], ["statics", "--help"], ["presets", "--json"]):
        read, write = os.pipe()
        os.close(read)  # every write now fails with EPIPE
        try:
            res = subprocess.run(
                [sys.executable, "-m", "selfright", *args],
                stdout=write,
                stderr=subprocess.PIPE,
                text=True,
                timeout=120,
            )
        finally:
            os.close(write)
        assert res.stderr == "", (args, res.stderr)
        assert res.returncode == 1, args


def test_there_are_at_least_30_kinds():
    assert len(CASES) + len(KERNEL_CASES) + len(FULL_DISK_CASES) >= 30


# What the rule gives where nothing is wrong.


def _with_name(tmp_path: Path, name: str) -> Path:
    text = presets.preset_text("cockroach").replace('name = "cockroach"', f"name = {name!r}", 1)
    assert f"name = {name!r}" in text
    path = tmp_path / "named.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "name",
    ["../../../../outside/pwned", "n" * 300, r"$\frac{a$ robot $x^$", "/etc/passwd"],
    ids=["traversal", "300 characters", "math text", "absolute path"],
)
def test_names_from_morphology_files_stay_inside_the_plot_folder(tmp_path, name):
    work = tmp_path / "a" / "b" / "c" / "d"
    work.mkdir(parents=True)
    path = _with_name(tmp_path, name)
    plots = work / "plots"
    for args in (
        ["statics", "--morphology", str(path), *FAST_STATICS],
        ["landscape", "--morphology", str(path), "--resolution-deg", "10"],
    ):
        res = runner.invoke(app, [*args, "--plot-dir", str(plots)])
        assert res.exit_code == 0, res.stderr
    others = [p for p in listing(tmp_path) if not p.startswith("a/b/c/d/plots/")]
    assert others == ["a", "a/b", "a/b/c", "a/b/c/d", "a/b/c/d/plots", "named.toml"]
    files = list(plots.iterdir())
    assert len(files) == 4 and all(f.suffix == ".png" for f in files)
    assert all(len(f.name) <= 120 for f in files)
    assert not (tmp_path / "outside").exists()


def test_missing_folders_of_every_output_are_made(tmp_path):
    """The one rule: missing folders on the way to an output are made, for files and folders."""
    for args in (
        ["presets", "--export", "cockroach", "-o", str(tmp_path / "p" / "q" / "c.toml")],
        ["export-mjcf", "--preset", "cockroach", "-o", str(tmp_path / "m" / "n" / "c.xml")],
        [*SIMULATE, "--markers-csv", str(tmp_path / "s" / "t" / "m.csv")],
        ["statics", "--preset", "cockroach", *FAST_STATICS, "--plot-dir", str(tmp_path / "f/g")],
    ):
        res = runner.invoke(app, args)
        assert res.exit_code == 0, res.stderr
    assert (tmp_path / "p/q/c.toml").is_file() and (tmp_path / "m/n/c.xml").is_file()
    assert sorted(p.name for p in (tmp_path / "s/t").iterdir()) == ["m.csv", "m.markers.json"]
    assert len(list((tmp_path / "f/g").iterdir())) == 3


def test_staging_files_left_by_a_killed_write_go_at_the_next_write(tmp_path):
    """SIGKILL during a write leaves at most the hidden ``.<stem>.tmp<suffix>`` files; the next
    write to the same path reuses and removes them."""
    for stale in (".m.tmp.csv", ".m.markers.tmp.json"):
        (tmp_path / stale).write_text("half a file")
    res = runner.invoke(app, [*SIMULATE, "--markers-csv", str(tmp_path / "m.csv")])
    assert res.exit_code == 0, res.stderr
    assert listing(tmp_path) == ["m.csv", "m.markers.json"]
    assert (tmp_path / "m.csv").read_text().startswith("pt1_X,")
