"""fri_mpc.bench.engines reuses the matrix's LIPM runs: the record from the matrix equals the one it would run."""

from __future__ import annotations

from pathlib import Path

from fri_mpc.bench import engines
from fri_mpc.bench.runner import Cell, Scenario, run_cell
from fri_mpc.resources import scenario_paths

OVERRIDES = ("simulation.duration_s=0.6", "controller.enforce_deadline=false")
COMPARED = ("fell", "fall_time_s", "fall_reason", "fri_error_rms_m", "foot_rotation_time_s", "foot_tilt_max_rad",
            "cop_outside_max_m", "simulated_time_s")


def test_lipm_records_from_the_matrix_equal_fresh_runs(monkeypatch):
    """The same configuration gives the same run (the simulation is deterministic): a LIPM record built from the
    matrix's metrics equals the record of running it again, field by field, and no LIPM run is made."""
    (scen,) = [Scenario.from_file(Path(scenario_paths()[n])) for n in ("paper_double_support",)]
    ctrls = ["sfc", "sfc_ude"]
    fresh = engines.compare_engines([scen], ctrls, overrides=OVERRIDES, speed=False)
    done = {(scen.name, c): run_cell(Cell(scen, c, OVERRIDES))["metrics"] for c in ctrls}
    ran = []
    real_run = engines._run
    monkeypatch.setattr(engines, "_run", lambda job: ran.append(job.engine) or real_run(job))
    reused = engines.compare_engines([scen], ctrls, overrides=OVERRIDES, speed=False, done=done)
    assert ran == ["mujoco", "mujoco"]
    assert [(r["controller"], r["engine"]) for r in reused["records"]] == \
        [(r["controller"], r["engine"]) for r in fresh["records"]]
    for a, b in zip(fresh["records"], reused["records"]):
        assert {k: a[k] for k in COMPARED} == {k: b[k] for k in COMPARED}
