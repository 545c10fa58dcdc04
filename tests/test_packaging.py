"""What a maintained package ships: a licence that matches the metadata and a PEP 561 type marker."""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_the_licence_file_is_the_mit_licence_the_metadata_names():
    """LICENSE holds the MIT text for 'the fri-mpc authors', 2026, as pyproject's license field says."""
    assert PYPROJECT["project"]["license"] == {"text": "MIT"}
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License\n")
    assert "Copyright (c) 2026 the fri-mpc authors" in text
    assert "THE SOFTWARE IS PROVIDED \"AS IS\", WITHOUT WARRANTY OF ANY KIND" in text


def test_the_type_marker_is_in_the_package_and_in_its_package_data():
    """fri_mpc/py.typed exists, is installed (package data) and is what the installed package carries."""
    assert "py.typed" in PYPROJECT["tool"]["setuptools"]["package-data"]["fri_mpc"]
    assert (ROOT / "fri_mpc" / "py.typed").is_file()
    assert resources.files("fri_mpc").joinpath("py.typed").is_file()


def test_the_main_commands_extra_holds_every_optional_section_of_the_bench():
    """README's main command installs ``.[bench]``: it must bring the humanoid extra (the G1 section and its clips)
    and the peers extra (the peer table), else the bench silently shrinks to the sections of a plain install."""
    extras = PYPROJECT["project"]["optional-dependencies"]
    assert set(extras["humanoid"]) | set(extras["peers"]) <= set(extras["bench"])
    assert "pip install -e '.[bench]' && fri-mpc bench" in (ROOT / "README.md").read_text()
