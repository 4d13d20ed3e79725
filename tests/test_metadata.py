"""What a user sees of the package: its version, licence and how to cite it."""

import tomllib
from importlib.metadata import version

import yaml
from conftest import ROOT


def test_version_licence_and_python_from_one_place():
    import bearstudy

    assert bearstudy.__version__ == version("bearstudy")
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["requires-python"] == ">=3.11"  # zarr 3 needs 3.11
    assert project["license"] == "MIT"
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License") and "bearstudy developers" in text


def test_citation_cites_the_software_and_the_paper():
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software"
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert cff["version"] == project["version"] and cff["license"] == project["license"]
    paper = cff["preferred-citation"]
    assert paper["type"] == "article"
    assert "cylindrical roller bearing-pedestal system" in " ".join(paper["title"].split())
    assert [a["family-names"] for a in paper["authors"]] == ["Li", "Li", "Su", "Shang"]
    assert all("Northeastern University, Shenyang" in a["affiliation"] for a in paper["authors"])
    assert "doi" not in paper  # our copy of the paper gives none
