"""``CITATION.cff`` (Citation File Format 1.2.0): it parses, has the keys that the format
requires, gives the package's version, and names the study that the toolkit implements."""

from __future__ import annotations

from pathlib import Path

import yaml

import selfright

CITATION = Path(__file__).resolve().parents[1] / "CITATION.cff"


def _citation() -> dict:
    data = yaml.safe_load(CITATION.read_text(encoding="utf-8"))
    assert isinstance(data, dict)
    return data


def test_the_citation_file_has_the_required_keys_and_the_package_version():
    data = _citation()
    assert {"cff-version", "message", "title", "authors"} <= set(data)
    assert data["cff-version"] == "1.2.0"
    assert str(data["version"]) == selfright.__version__
    assert data["license"] == "MIT"
    assert data["authors"] == [{"name": "the selfright developers"}]  # an entity


def test_the_citation_file_names_the_study():
    (study,) = [r for r in _citation()["references"] if r["type"] == "article"]
    assert (
        study["title"] == "Mechanical principles of dynamic terrestrial self-righting using wings"
    )
    assert [a["family-names"] for a in study["authors"]] == ["Li", "Kessens", "Fearing", "Full"]
    assert (study["journal"], study["year"], study["volume"], study["issue"]) == (
        "Advanced Robotics",
        2017,
        31,
        "17",  # the format's issue is a string
    )
    assert (study["start"], study["end"]) == (881, 900)
    assert {"type": "other", "value": "arXiv:2103.09450"}.items() <= study["identifiers"][0].items()
    for entry in (study, *study["authors"]):  # the format's rule: titles and names are strings
        assert all(isinstance(v, str) for k, v in entry.items() if k in ("title", "given-names"))
