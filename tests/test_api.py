"""The public Python API: fri_mpc.simulate, load_config, the settings types and the registry."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import fri_mpc
from fri_mpc.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted(p for p in (ROOT / "configs").glob("*.toml") if not p.stem.startswith("campaign_"))
#: the benchmark's scenarios and capability-sweep files, shipped as package data too
SCENARIOS = sorted((ROOT / "benchmarks" / "scenarios").glob("*.toml"))
SCENARIOS += sorted((ROOT / "benchmarks" / "scenarios" / "capability").glob("*.toml"))
CAMPAIGNS = sorted((ROOT / "configs").glob("campaign_*.toml"))
SHORT = {"simulation.duration_s": 0.3, "simulation.transient_s": 0.1}


def test_a_packaged_name_a_path_a_dict_and_a_config_give_the_same_run():
    """Four ways to name the paper scenario; the same numbers come out (the run is deterministic)."""
    by_name = fri_mpc.simulate("paper", SHORT).metrics
    by_path = fri_mpc.simulate(ROOT / "configs" / "paper.toml", SHORT).metrics
    raw = fri_mpc.load_config("paper").as_dict()
    by_dict = fri_mpc.simulate(raw, SHORT).metrics
    by_cfg = fri_mpc.simulate(fri_mpc.load_config("paper", SHORT)).metrics
    for m in (by_path, by_dict, by_cfg):
        assert m["axes"]["x"]["fri_error_rms_m"] == by_name["axes"]["x"]["fri_error_rms_m"]
        assert m["axes"]["y"]["ude_error_max_mps2"] == by_name["axes"]["y"]["ude_error_max_mps2"]


@pytest.mark.parametrize(
    "overrides,key",
    [
        ({"controller.horizn": 20}, "controller.horizn"),  # misspelt: refused, not ignored
        ({"plant.initial_com_m": 0.01}, "plant.initial_com_m"),  # a scalar where [x, y] is expected
        ({"plant.mass_kg": "heavy"}, "plant.mass_kg"),
        ({"plant.mass_kg": True}, "plant.mass_kg"),
        ({"estimator.time_constant_s": [0.05, 0.05, 0.05]}, "estimator.time_constant_s"),
        ({"nosection.key": 1}, "nosection.key"),
        ({"controller": 1}, "overrides"),  # not a dotted key
    ],
)
def test_a_dict_from_python_is_refused_like_a_toml_file(overrides, key):
    """The same one-line refusal as for a TOML file, as a ValueError naming the key."""
    with pytest.raises(ValueError) as info:
        fri_mpc.simulate("paper", overrides)
    assert isinstance(info.value, ConfigError)
    assert str(info.value).startswith(f"{key} = ") and "\n" not in str(info.value)


def test_settings_objects_refuse_bad_values_and_are_frozen():
    """PlantSettings(mass_kg=-1) names plant.mass_kg; a settings object cannot be changed after it is built."""
    with pytest.raises(ConfigError, match=r"^plant\.mass_kg = -1: expected a number in \(0, 10000\] \[kg\]$"):
        fri_mpc.PlantSettings(mass_kg=-1)
    s = fri_mpc.MPCSettings(horizon=20)
    assert s.horizon == 20 and s.backend == "daqp"  # the single default of the backend
    with pytest.raises(Exception):
        s.horizon = 30


def test_wrong_argument_types_are_refused():
    with pytest.raises(ConfigError, match=r"^config = 3: "):
        fri_mpc.simulate(3)
    with pytest.raises(ConfigError, match=r"^overrides = "):
        fri_mpc.simulate("paper", ["controller.name=sfc"])
    with pytest.raises(ConfigError, match=r"^config = 'no_such_scenario': expected .*paper"):
        fri_mpc.simulate("no_such_scenario")


def test_a_three_element_state_is_refused_naming_the_argument():
    """Measurement takes [x, y]; a 3-vector is a clear error, not a broadcast."""
    with pytest.raises(ValueError, match=r"^Measurement\.com_m = .*shape \(2,\)"):
        fri_mpc.Measurement(0.0, np.zeros(3), np.zeros(2))


def test_log_has_the_columns_of_log_csv(tmp_path):
    """result.log answers every log.csv column, with the values written there (9 significant digits)."""
    res = fri_mpc.simulate("paper", SHORT)
    out = res.save(tmp_path / "run", figures=False)
    with open(out / "log.csv") as fh:
        reader = csv.reader(fh)
        header = next(reader)
        rows = np.array([[float(v) for v in r] for r in reader])
    assert header == res.log.columns
    for j, name in enumerate(header):
        np.testing.assert_allclose(res.log[name], rows[:, j], rtol=1e-8, atol=1e-300, equal_nan=True)
    assert res.log["com_m"].shape == (len(rows), 2)


def test_save_writes_what_fri_mpc_run_writes(tmp_path):
    res = fri_mpc.simulate("paper", SHORT)
    out = res.save(tmp_path / "run")
    assert sorted(p.name for p in out.iterdir()) == sorted(
        ["metrics.json", "log.csv", "config.toml", "fig4_fri.png", "fig5_ude.png", "support.png"])
    # the saved config reproduces the run
    again = fri_mpc.simulate(out / "config.toml").metrics
    assert again["axes"]["x"]["fri_error_rms_m"] == res.metrics["axes"]["x"]["fri_error_rms_m"]


def test_save_refuses_a_file_as_the_folder(tmp_path):
    f = tmp_path / "afile"
    f.write_text("x")
    with pytest.raises(ConfigError, match="an output folder, not an existing file"):
        fri_mpc.simulate("paper", SHORT).save(f)


def test_importing_and_simulating_sfc_ude_loads_no_solver_stack_and_no_matplotlib():
    """The MPC's solvers and matplotlib are loaded only by what needs them."""
    code = (
        "import sys, fri_mpc\n"
        "fri_mpc.simulate('paper', {'simulation.duration_s': 0.2, 'simulation.transient_s': 0.1})\n"
        "heavy = sorted({m.split('.')[0] for m in sys.modules} & {'casadi', 'osqp', 'daqp', 'qpsolvers', 'matplotlib'})\n"
        "print(','.join(heavy))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


@pytest.mark.parametrize("path", CONFIGS + SCENARIOS, ids=[str(p.relative_to(ROOT)) for p in CONFIGS + SCENARIOS])
def test_every_shipped_config_loads_and_runs_briefly(path):
    """Each file of configs/ and benchmarks/scenarios/ validates, builds and runs 0.3 s with finite states."""
    res = fri_mpc.simulate(path, SHORT)
    assert np.all(np.isfinite(res.log["com_m"]))
    assert res.metrics["config"] == path.name


@pytest.mark.parametrize("path", CAMPAIGNS, ids=[p.stem for p in CAMPAIGNS])
def test_every_shipped_campaign_file_loads_and_its_tasks_validate(path):
    """A campaign file is not a run configuration (refused as one, saying what to do) but loads as a campaign."""
    from fri_mpc.campaign import plan_tasks
    from fri_mpc.campaign.spec import load_spec

    with pytest.raises(ConfigError, match=r"^campaign = .*fri-mpc campaign FILE"):
        fri_mpc.load_config(path)
    spec = load_spec(path)
    assert len(plan_tasks(spec)) == spec.samples * len(spec.controllers)


def test_backend_names_match_the_backend_registry():
    """The settings list the MPC backends without importing them; the registry must agree."""
    from fri_mpc.config.settings import BACKEND_NAMES
    from fri_mpc.mpc import backends

    builtin = {cls.name for cls in (backends.CasadiBackend, backends.DAQPBackend, backends.OSQPBackend,
                                    backends.QPSolversBackend)}
    assert set(BACKEND_NAMES) == builtin


def test_every_package_directory_is_listed_in_pyproject():
    """pyproject.toml lists packages explicitly (package data needs it): a new package must be added there."""
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "fri_mpc").rglob("__init__.py")}
    found |= {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "ude").rglob("__init__.py")}
    assert found <= listed


def test_a_user_controller_registers_and_runs():
    """register() makes a controller of one's own constructible by name, from a config."""

    @fri_mpc.register("test_zero_torque", uses_estimator=True, summary="zero torque (test)")
    class ZeroTorque(fri_mpc.Controller):
        def _control(self, measurement, dhat_mps2):
            return np.zeros(2)

    try:
        res = fri_mpc.simulate("paper", {**SHORT, "controller.name": "test_zero_torque"})
    finally:  # keep the registry as the other tests expect it
        from fri_mpc.controllers.registry import CONTROLLERS

        CONTROLLERS.pop("test_zero_torque", None)
    np.testing.assert_array_equal(res.log["torque_demanded_Nm"], 0.0)
    # the base class wired the estimator: an estimate is logged
    assert np.all(np.isfinite(res.log["disturbance_estimate_mps2"]))


def _readme_python_api() -> str:
    """The README's "The Python API" section (up to the next heading)."""
    text = (ROOT / "README.md").read_text()
    start = text.index("## The Python API")
    return text[start : text.index("\n## ", start + 1)]


def test_the_exported_names_are_exactly_the_readmes_list():
    """fri_mpc.__all__ is the list the README gives, every name in it resolves, and every fri_mpc.X it cites is public.

    The list is read from the README's bullet "fri_mpc.__all__ is exactly: ..."
    (backticked names up to the parenthesis); a name added to one side only
    fails here.
    """
    import re

    section = _readme_python_api()
    bullet = section[section.index("`fri_mpc.__all__` is exactly:") :]
    bullet = bullet[: bullet.index("(a test keeps")]
    listed = re.findall(r"`(\w+)`", bullet.split(":", 1)[1])
    assert len(listed) == len(set(listed)) >= 30
    assert sorted(listed) == sorted(fri_mpc.__all__)
    for name in fri_mpc.__all__:
        assert hasattr(fri_mpc, name), name
    for internal in ("Run", "build_run", "registry_entry"):  # the run builder and the registry's entries are not API
        assert internal not in fri_mpc.__all__
    import importlib

    for name in set(re.findall(r"fri_mpc\.(\w+)", section)) - {"__all__"}:
        if name in fri_mpc.__all__:
            continue
        importlib.import_module(f"fri_mpc.{name}")  # otherwise a module path the README names (fri_mpc.plants ...)


def test_every_configuration_sections_settings_type_is_exported():
    """The README says the settings types are exported and can be built directly: one per section of the config,
    so a section added to fri_mpc.config.SECTIONS without its type in fri_mpc.__all__ fails here."""
    from fri_mpc.config import SECTIONS

    for section, cls in SECTIONS.items():
        assert cls.__name__ in fri_mpc.__all__ and getattr(fri_mpc, cls.__name__) is cls, section


def test_the_docstring_examples_of_the_public_modules_run_as_doctests():
    """The >>> lines of fri_mpc, fri_mpc.api, fri_mpc.version and ude run and print what they show.

    api.py's example simulates 2 s of the paper's scenario; a doctest that was
    never run could show anything (the first release's would have failed).
    """
    import doctest

    import ude
    from fri_mpc import api, version

    attempted = 0
    for module in (fri_mpc, api, version, ude):
        result = doctest.testmod(module, optionflags=doctest.ELLIPSIS)
        assert result.failed == 0, module.__name__
        attempted += result.attempted
    assert attempted >= 15  # api.py's nine lines and ude's six are there and were run


def test_the_version_is_pyprojects_and_has_a_fallback_outside_a_checkout(tmp_path, monkeypatch):
    """__version__ is pyproject.toml's; without one beside the package, the metadata's; without either, "unknown"."""
    import tomllib
    from importlib import metadata

    from fri_mpc import version

    pyproject = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert fri_mpc.__version__ == pyproject["version"] == version.package_version(ROOT)
    # a pyproject.toml of another project beside the package is not ours: ignored
    (tmp_path / "pyproject.toml").write_text('[project]\nname = "other"\nversion = "9.9"\n')
    assert version.checkout_version(tmp_path) is None
    monkeypatch.setattr(version.metadata, "version", {"fri-mpc": "1.2.3"}.__getitem__)
    assert version.package_version(tmp_path) == "1.2.3"  # an installed wheel: its metadata

    def missing(name):
        raise metadata.PackageNotFoundError(name)

    monkeypatch.setattr(version.metadata, "version", missing)
    assert version.package_version(tmp_path) == version.UNKNOWN == "unknown"


def test_an_uninstalled_checkout_finds_its_packaged_configs(monkeypatch):
    """With no package data installed (fri_mpc.configs missing), the checkout's configs/ and scenarios are used.

    A fresh clone run with PYTHONPATH=. has no ``fri_mpc.configs`` package;
    ``load_config("paper")`` used to be refused with an empty list of names.
    """
    from fri_mpc import resources

    def not_installed(package):
        raise ModuleNotFoundError(package)

    monkeypatch.setattr(resources.resources, "files", not_installed)
    names = resources.config_names()
    assert {p.stem for p in CONFIGS} <= set(names)
    assert {p.stem for p in (ROOT / "benchmarks" / "scenarios").glob("*.toml")} <= set(names)
    assert resources.find_config("paper") == ROOT / "configs" / "paper.toml"
    assert resources.scenario_dir() == ROOT / "benchmarks" / "scenarios"
    assert fri_mpc.load_config("paper").as_dict() == fri_mpc.load_config(ROOT / "configs" / "paper.toml").as_dict()
