"""Configuration files shipped with the package: example configs and benchmark scenarios.

The repository's ``configs/`` and ``benchmarks/scenarios/`` folders are
installed as the package data ``fri_mpc.configs`` and ``fri_mpc.scenarios``
(see ``pyproject.toml``), so a non-editable install can run
``fri-mpc run paper`` and ``fri-mpc bench`` from any directory. A packaged
configuration is found by its file stem.

A source checkout that is not installed (``PYTHONPATH=.``, or a test run
from a fresh clone) has no such packages; the same folders are then read
where they sit in the checkout, beside ``fri_mpc/`` (the mapping
:data:`CHECKOUT_FOLDERS` is ``pyproject.toml``'s ``package-dir``).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Callable, Sequence

from .errors import ConfigError
from .paths import path_kind

#: packages that hold packaged TOML files, searched in this order
_CONFIG_PACKAGES = ("fri_mpc.configs", "fri_mpc.scenarios")

#: package -> its folder in a source checkout, relative to the checkout's root (pyproject.toml's package-dir)
CHECKOUT_FOLDERS = {"fri_mpc.configs": "configs", "fri_mpc.scenarios": "benchmarks/scenarios"}


def _checkout_folder(package: str) -> Path | None:
    """The folder of ``package`` in the source checkout this module sits in, when there is one."""
    relative = CHECKOUT_FOLDERS.get(package)
    if relative is None:
        return None
    path = Path(__file__).resolve().parents[1] / relative
    return path if path.is_dir() else None


def _folder(package: str) -> Path | None:
    try:
        root = resources.files(package)
    except ModuleNotFoundError:  # not installed: a source checkout keeps the files beside the package
        return _checkout_folder(package)
    path = Path(str(root))
    return path if path.is_dir() else _checkout_folder(package)


def _tomls(package: str) -> dict[str, Path]:
    folder = _folder(package)
    if folder is None:
        return {}
    return {p.stem: p for p in sorted(folder.glob("*.toml"))}


def config_paths() -> dict[str, Path]:
    """Every packaged configuration by name: the example configs, then the benchmark scenarios."""
    out: dict[str, Path] = {}
    for package in reversed(_CONFIG_PACKAGES):  # configs/ wins a name clash
        out.update(_tomls(package))
    return dict(sorted(out.items()))


def config_names() -> list[str]:
    return list(config_paths())


def find_config(name: str) -> Path | None:
    """The packaged configuration called ``name`` (a file stem), or None."""
    return config_paths().get(name)


def scenario_dir() -> Path:
    """The folder of the benchmark scenarios (one TOML file per scenario)."""
    folder = _folder("fri_mpc.scenarios")
    if folder is None:  # a broken install: say what is missing rather than run an empty benchmark
        raise FileNotFoundError("the packaged benchmark scenarios (fri_mpc.scenarios) are not installed, and no "
                                "benchmarks/scenarios/ folder sits beside the package")
    return folder


def scenario_paths() -> dict[str, Path]:
    """Benchmark scenarios by name."""
    return _tomls("fri_mpc.scenarios")


def capability_path(name: str = "sinusoid") -> Path:
    """A capability-sweep configuration shipped under ``benchmarks/scenarios/capability/``."""
    return scenario_dir() / "capability" / f"{name}.toml"


def resolve_file(path_or_name: str | Path, key: str, kind: str, packaged: str,
                 names: Callable[[], Sequence[str]]) -> Path:
    """An existing file, or the packaged one of a bare name among ``names()``; the one rule of ``fri-mpc run``'s
    configuration and ``fri-mpc campaign``'s file.

    Refused as ``key`` (one line): a directory (``"a <kind>, not a directory"``), and a missing file or unknown
    name (``"an existing <kind> or <packaged>: <names>"``). A bare name has no folder and no ``.toml``.
    """
    p = Path(path_or_name)
    found = path_kind(p, key)
    if found == "dir":
        raise ConfigError(key, str(p), f"a {kind}, not a directory")
    if found == "file":
        return p
    text = str(path_or_name)
    if "/" not in text and "\\" not in text and not text.endswith(".toml") and text in names():
        return config_paths()[text]
    raise ConfigError(key, text, f"an existing {kind} or {packaged}: " + ", ".join(names()))
