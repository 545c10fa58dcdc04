"""The humanoid through the project's build and simulator: the shipped configs, the LIPM controllers, bad input."""

from __future__ import annotations

from pathlib import Path

import pytest

from fri_mpc.build import build_run
from fri_mpc.config import load_config
from fri_mpc.errors import ConfigError

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


def _run(name: str, *overrides: str):
    run = build_run(load_config(CONFIGS / name, list(overrides)))
    log, metrics = run.simulate()
    return run, log, metrics


@pytest.mark.parametrize("controller", ["sfc_ude", "mpc_ude"])
def test_g1_push_survives_under_the_ude_controllers(controller):
    """g1_push's 70 N forward push (about half the hull's LIPM bound) is survived; the residual is reported."""
    _, _, m = _run("g1_push.toml", f"controller.name={controller}", "simulation.duration_s=1.6",
                       "humanoid.settle_s=0.1")
    assert m["engine"] == "humanoid" and not m["fell"]
    res = m["lipm_residual"]
    # the push acts above the CoM and pitches the body: the LIPM misses tenths of m/s^2 at its peak
    assert 0.05 < res["max_mps2"] < 10.0 and res["rms_mps2"] < res["max_mps2"]
    assert res["ude_error_rms_mps2"] is not None
    assert m["faults"]["wbc_qp_failures"] == 0


def test_payload_error_is_smaller_with_the_ude():
    """A 3 kg unmodelled payload: sfc keeps a steady CoM offset, sfc_ude removes it (at least 3x smaller)."""
    errs = {}
    for controller in ("sfc", "sfc_ude"):
        _, _, m = _run("g1_payload.toml", f"controller.name={controller}", "simulation.duration_s=2.0",
                         "simulation.transient_s=1.5", "humanoid.settle_s=0.1")
        assert not m["fell"]
        errs[controller] = m["axes"]["x"]["com_error_rms_m"]
    assert errs["sfc_ude"] * 3 < errs["sfc"]


@pytest.mark.parametrize("override, key", [
    ("plant.mass_kg=30.0", "plant.mass_kg"),
    ("plant.com_height_m=0.5", "plant.com_height_m"),
    ("support.vertices_m=[[0.1, 0.1], [-0.1, 0.1], [-0.1, -0.1], [0.1, -0.1]]", "support.vertices_m"),
    ("humanoid.push_body=\"no_such_body\"", "humanoid.push_body"),
    ("humanoid.urdf=\"/nonexistent.urdf\"", "humanoid.urdf"),
])
def test_bad_input_is_refused_before_running(override, key):
    with pytest.raises(ConfigError) as err:
        build_run(load_config(CONFIGS / "g1_stand.toml", [override]))
    assert err.value.name == key


def test_a_nao_walk_is_refused_on_the_humanoid():
    """The humanoid walks plans on its own feet: a NAO plan (reference.feet = 'nao') is refused naming that key."""
    with pytest.raises(ConfigError) as err:
        build_run(load_config(CONFIGS / "walk.toml", ["plant.engine=\"humanoid\""]))
    assert err.value.name == "reference.feet"
