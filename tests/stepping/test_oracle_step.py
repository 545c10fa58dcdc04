"""oracle_step realises the N-step capture bound: it survives 0.98 of it and falls at 1.02 (the bound is exact).

The bound is fri_mpc.stepping.bounds' (docs/formulation.md, section 16): an independent route from the
oracle's linear program, which only plans one or two steps from the state at reset.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from fri_mpc.build import build_run
from fri_mpc.cli import main
from fri_mpc.config import load_config
from fri_mpc.errors import ConfigError
from fri_mpc.stepping.bounds import capture_distance_m, pulse_bound_mps2
from fri_mpc.stepping.region import step_sequence

SCENARIOS = Path(__file__).resolve().parents[2] / "benchmarks" / "scenarios" / "capability"
PUSH_S = 0.1


def _push(direction, amplitude):
    u = [v / math.hypot(*direction) for v in direction]
    a = [float(amplitude * v) for v in u]
    return [f"disturbance.pulse_mps2=[{a[0]!r}, {a[1]!r}]", "disturbance.pulse_start_s=0.0",
            f"disturbance.pulse_duration_s={PUSH_S!r}"]


def _bound(path, steps, direction):
    run = build_run(load_config(path, ["controller.name=oracle_step", f"stepping.max_steps={max(steps, 1)}"]))
    sup = run.support
    soles, regions = step_sequence(sup.region, sup.polygon_at(0.0), sup.first_swing_foot, steps)
    rho = capture_distance_m(run.params.omega, sup.min_swing_time_s, soles, regions, direction)
    return pulse_bound_mps2(run.params.omega, rho, PUSH_S)


def _metrics(path, steps, direction, amplitude, *extra):
    cfg = load_config(path, ["controller.name=oracle_step", f"stepping.max_steps={steps}", "simulation.duration_s=2.0",
                             *_push(direction, amplitude), *extra])
    return build_run(cfg).simulate()[1]


@pytest.mark.parametrize("scenario, steps, direction", [
    ("g1_stepping", 1, (1.0, 0.0)),
    ("g1_stepping", 1, (0.0, -1.0)),
    ("g1_stepping", 2, (1.0, 0.0)),
    ("nao_stepping", 1, (1.0, 0.0)),
    ("nao_stepping", 1, (1.0, -1.0)),
])
def test_oracle_survives_below_and_falls_above_the_bound(scenario, steps, direction):
    """0.98 of the bound: no fall and the demanded CoP on the polygon in force; 1.02: a fall."""
    path = SCENARIOS / f"{scenario}.toml"
    A = _bound(path, steps, direction)
    below = _metrics(path, steps, direction, 0.98 * A)
    assert not below["fell"] and below["support"]["cop_outside_max_m"] <= 1e-6
    assert len(below["steps"]["taken"]) >= 1
    above = _metrics(path, steps, direction, 1.02 * A)
    assert above["fell"]


def test_no_step_when_the_ankle_absorbs_the_push():
    """Half the 0-step bound: the capture point stays in the sole and no foot moves."""
    path = SCENARIOS / "g1_stepping.toml"
    m = _metrics(path, 1, (1.0, 0.0), 0.5 * _bound(path, 0, (1.0, 0.0)))
    assert not m["fell"] and m["steps"]["taken"] == []


def test_run_logs_the_steps_in_metrics_and_log_csv(tmp_path):
    """metrics.json lists the step; log.csv's stance ankle switches to the landing at touchdown; support.png exists."""
    path = SCENARIOS / "nao_stepping.toml"
    A = 0.9 * _bound(path, 1, (1.0, 0.0))
    rc = main(["run", str(path), "--set", "controller.name=oracle_step", "--set", "simulation.duration_s=1.0",
               *[x for o in _push((1.0, 0.0), A) for x in ("--set", o)], "--out", str(tmp_path), "--quiet"])
    assert rc == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    (step,) = m["steps"]["taken"]
    assert step["touchdown_s"] == pytest.approx(0.2) and step["foot"] == "right"
    with open(tmp_path / "log.csv") as fh:
        rows = list(csv.DictReader(fh))
    before = [r for r in rows if float(r["time_s"]) < 0.2 - 1e-9]
    after = [r for r in rows if float(r["time_s"]) >= 0.2 - 1e-9]
    assert all(float(r["stance_ankle_x_m"]) == 0.0 for r in before)
    assert all(float(r["stance_ankle_x_m"]) == pytest.approx(step["landing_m"][0]) for r in after)
    assert (tmp_path / "support.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize("override, key", [
    ("controller.name=sfc_ude", "stepping.enabled"),
    ("stepping.max_step_width_m=0.05", "stepping.max_step_width_m"),
    ("stepping.max_step_length_m=0.5", "stepping.max_step_length_m"),
    ("stepping.min_swing_time_s=0.01", "stepping.min_swing_time_s"),
    ("stepping.max_steps=3", "stepping.max_steps"),
    ("stepping.first_swing_foot=left", "stepping.first_swing_foot"),
    ("support.kind=nao_double", "support.kind"),
])
def test_bad_stepping_input_refused_before_anything_runs(override, key, capsys):
    """Each refusal is one line naming the key; on the CLI exit code 2."""
    path = SCENARIOS / "nao_stepping.toml"
    overrides = ["controller.name=oracle_step", override] if not override.startswith("controller") else [override]
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        build_run(load_config(path, overrides))
    assert main(["run", str(path), *[x for o in overrides for x in ("--set", o)], "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and key in err[0]


def test_a_controller_that_cannot_step_is_told_which_can():
    """The refusal lists the registered controllers whose class can step: the two MPCs and the oracle."""
    with pytest.raises(ConfigError, match=r"\(mpc, mpc_ude, oracle_step can\)"):
        build_run(load_config(SCENARIOS / "nao_stepping.toml", ["controller.name=sfc_ude"]))
