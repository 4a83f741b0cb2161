"""``selfright plot`` (docs/experiments.md): every figure of a sweep folder, and its summary."""

from __future__ import annotations

import json

import pytest
from bad_input import assert_one_error_line
from typer.testing import CliRunner

from selfright.cli.app import app

runner = CliRunner()


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory):
    root = tmp_path_factory.mktemp("sweeps")
    common = ["--trials", "1", "--hold-s", "0.4", "--json"]
    runs = {
        "sym": ["symmetric", "--theta-deg", "45,70", "--omega-deg-s", "50,125"],
        "asym": ["asymmetric", "--theta-deg", "30,60"],
    }
    for name, args in runs.items():
        res = runner.invoke(app, ["sweep", *args, *common, "--out", str(root / name)])
        assert res.exit_code == 0, res.stderr
    return root


@pytest.mark.parametrize(
    ("name", "tags"),
    [
        ("sym", ["outcomes", "p_right", "rise_fall", "t_right"]),
        ("asym", ["beta", "dz", "outcome_map", "outcomes", "p_right"]),
    ],
)
def test_plot_draws_every_figure_that_applies(sweeps, tmp_path, name, tags):
    res = runner.invoke(app, ["plot", str(sweeps / name), "--out", str(tmp_path), "--json"])
    assert res.exit_code == 0, res.stderr
    files = json.loads(res.stdout)["files"]
    preset = "robot-100g" if name == "asym" else "robot-83g"
    assert [f.rsplit("/", 1)[-1] for f in files[-2:]] == ["summary.md", "summary.html"]
    pngs = sorted(f.split(f"{preset}_")[-1].removesuffix(".png") for f in files[:-2])
    assert pngs == tags
    md = (tmp_path / "summary.md").read_text()
    assert md.count("![") == len(tags)
    html = (tmp_path / "summary.html").read_text()
    assert "data:image/png;base64," in html and 'src="' not in html.replace('src="data:', "")


def test_plot_refuses_a_folder_that_is_neither(tmp_path):
    res = runner.invoke(app, ["plot", str(tmp_path)])
    assert_one_error_line(res.exit_code, res.stderr, "neither a sweep folder")
    res = runner.invoke(app, ["plot", str(tmp_path / "missing")])
    assert_one_error_line(res.exit_code, res.stderr, "DIR must be a sweep or design folder")
