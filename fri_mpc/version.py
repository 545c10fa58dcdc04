"""The package's version, written once: in ``pyproject.toml``.

:func:`package_version` reads it, in this order:

1. the ``pyproject.toml`` of the source checkout this package sits in (the
   folder above ``fri_mpc/``, when that file names the project ``fri-mpc``):
   in a checkout, editable install or not, it is the truth for the code being
   run, while an editable install's metadata keeps the version of the day it
   was installed;
2. the installed distribution's metadata (:func:`importlib.metadata.version`),
   which is where a wheel or a non-editable install keeps it;
3. ``"unknown"``: neither is there (a copied folder): no version is made up.
"""

from __future__ import annotations

import tomllib
from importlib import metadata
from pathlib import Path

#: the distribution name in ``pyproject.toml`` and in the installed metadata
DISTRIBUTION = "fri-mpc"
#: what :func:`package_version` returns when no source of the version is found
UNKNOWN = "unknown"


def checkout_version(root: Path) -> str | None:
    """``project.version`` of ``root/pyproject.toml`` when that file is this project's, else None."""
    path = Path(root) / "pyproject.toml"
    try:
        project = tomllib.loads(path.read_text(encoding="utf-8")).get("project", {})
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return None
    if project.get("name") != DISTRIBUTION or not isinstance(project.get("version"), str):
        return None
    return project["version"]


def package_version(root: Path | None = None) -> str:
    """The version of the code in ``root`` (default: the checkout around this package), see the module docstring."""
    found = checkout_version(Path(__file__).resolve().parents[1] if root is None else root)
    if found is not None:
        return found
    try:
        return metadata.version(DISTRIBUTION)
    except metadata.PackageNotFoundError:
        return UNKNOWN
