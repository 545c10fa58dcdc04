"""Configuration: schema-driven refusals, overrides, round trip, the CLI's exit code."""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from fri_mpc.build import build_run
from fri_mpc.config import SCHEMA, explain, load_config, parse_override, to_toml, validate
from fri_mpc.errors import ConfigError

CONFIGS = Path(__file__).resolve().parents[1] / "configs"

PAPER = CONFIGS / "paper.toml"


def _refused(*overrides: str) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        build_run(load_config(PAPER, list(overrides)))
    return info.value


@pytest.mark.parametrize(
    "override,key",
    [
        ("plant.masss=5", "plant.masss"),  # unknown key
        ("plant.mass_kg='heavy'", "plant.mass_kg"),  # wrong type
        ("plant.mass_kg=true", "plant.mass_kg"),  # a bool is not a number
        ("plant.mass_kg=-5.18", "plant.mass_kg"),  # out of range
        ("plant.mass_kg=nan", "plant.mass_kg"),
        ("plant.com_height_m=inf", "plant.com_height_m"),
        ("controller.name=lqr", "controller.name"),  # unknown controller
        ("estimator.filter=kalman", "estimator.filter"),  # unknown filter
        ("estimator.time_constant_s=[0.05]", "estimator.time_constant_s"),  # wrong length
        ("simulation.control_period_s=0.00025", "simulation.control_period_s"),  # not a multiple of the plant step
        ("simulation.transient_s=11.0", "simulation.transient_s"),  # beyond the run
        ("reference.c2_m=[0.0, 0.0]", "reference.c2_m"),  # e^{w t} growth
        ("support.kind=polygon", "support.vertices_m"),  # polygon without vertices
        ("support.vertices_m=[[0,0],[1,0],[1,1],[0,1],[0.5,0.9]]", "support.vertices_m"),  # non-convex
        ("plant.contact=sticky", "plant.contact"),
        ("controller.horizon=0", "controller.horizon"),  # an empty horizon
        ("controller.horizon=100.5", "controller.horizon"),  # not an integer
        ("controller.backend=gurobi", "controller.backend"),
    ],
)
def test_refusals_name_the_key(override, key):
    """Each bad value is refused before anything runs, and the message starts with the key."""
    if override.startswith("support.vertices_m"):
        exc = _refused("support.kind=polygon", override)
    else:
        exc = _refused(override)
    assert exc.name == key
    assert str(exc).startswith(key)


def test_unknown_section_is_refused():
    """A section the schema does not have is refused, listing the known ones."""
    with pytest.raises(ConfigError, match=r"\[plant\]"):
        validate({"plantt": {"mass_kg": 5.0}})


def test_message_says_what_was_expected():
    """The refusal gives the range and the unit of the key."""
    exc = _refused("plant.mass_kg=-1")
    assert "(0, 10000]" in str(exc) and "[kg]" in str(exc)


def test_overrides_parse_as_toml_or_bare_strings():
    """--set values are TOML (numbers, arrays) or, failing that, bare strings."""
    assert parse_override("controller.name=sfc") == ("controller", "name", "sfc")
    assert parse_override("disturbance.constant_mps2=[1, 2.5]") == ("disturbance", "constant_mps2", [1, 2.5])
    with pytest.raises(ConfigError):
        parse_override("no_equals_sign")


def test_full_config_round_trips_through_toml():
    """to_toml writes every key; reading it back gives the same configuration."""
    cfg = load_config(PAPER)
    again = validate(tomllib.loads(to_toml(cfg)))
    assert again.as_dict() == cfg.as_dict()


def test_paper_config_is_table_one():
    """configs/paper.toml holds Table I and the paper's disturbances."""
    cfg = load_config(PAPER)
    assert (cfg.plant.mass_kg, cfg.plant.com_height_m, cfg.plant.gravity_mps2) == (5.18, 0.32, 9.81)
    assert cfg.controller.settling_time_s == (0.1, 0.1) and cfg.controller.damping_ratio == (1.0, 1.0)
    assert cfg.estimator.time_constant_s == (0.05, 0.05) and cfg.reference.switch_time_s == 0.1
    assert cfg.disturbance.sine_amplitude_mps2 == (2.0, 2.0)
    assert cfg.controller.name == "sfc_ude"


def test_explain_lists_every_key():
    """config --explain is generated from the schema: every key appears with its unit."""
    text = explain()
    for sec, keys in SCHEMA.items():
        assert f"[{sec}]" in text
        for key in keys.values():
            assert f"  {key.name} = " in text and f"[{key.unit}]" in text


def test_cli_refusal_is_one_line_and_exit_code_2(tmp_path):
    """fri-mpc run with a bad key exits 2 with a single line naming it, and no traceback."""
    proc = subprocess.run(
        [sys.executable, "-m", "fri_mpc.cli", "run", str(PAPER), "--set", "plant.mass_kg=-1", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "plant.mass_kg" in lines[0] and "Traceback" not in proc.stderr
    assert not any(tmp_path.iterdir())  # nothing ran, nothing written


def test_cli_refuses_a_broken_toml_file(tmp_path):
    """A file that is not TOML is refused with exit code 2."""
    bad = tmp_path / "bad.toml"
    bad.write_text("[plant\nmass_kg = 1\n")
    proc = subprocess.run([sys.executable, "-m", "fri_mpc.cli", "run", str(bad)], capture_output=True, text=True)
    assert proc.returncode == 2 and "valid TOML" in proc.stderr


def test_a_start_outside_the_polygon_is_refused_before_the_run():
    """The initial DCM 0.2 m beyond the toe (0.110 m) is past the 0.10 m fall distance: the run would end at 0 s."""
    exc = _refused("plant.initial_com_m=[0.31, 0.0]")
    assert exc.name == "plant.initial_com_m" and "outside" in exc.expected and "0.2 m" in exc.expected


def test_origin_is_refused_where_it_would_be_ignored():
    """support.origin_m moves a NAO sole; with explicit vertices, or no sole at all, a non-zero one is refused."""
    exc = _refused("support.kind=polygon", "support.vertices_m=[[0,0],[0.1,0],[0.1,0.1],[0,0.1]]",
                   "support.origin_m=[0.05, 0.0]")
    assert exc.name == "support.origin_m" and "world coordinates" in exc.expected
    assert _refused("support.kind=unbounded", "support.origin_m=[0.05, 0.0]").name == "support.origin_m"


def test_explain_labels_a_min_max_pair_as_such():
    """random_push_force_N is [min, max], not [x, y]."""
    line = next(text for text in explain().splitlines() if text.strip().startswith("random_push_force_N"))
    assert "[min, max], each in" in line and "[x, y]" not in line
