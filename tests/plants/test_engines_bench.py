"""fri_mpc.bench.engines: the engine comparison records, table and tilt figure (short runs)."""

from __future__ import annotations

import math
from pathlib import Path

from fri_mpc.bench import engines
from fri_mpc.bench.runner import Scenario
from fri_mpc.resources import scenario_paths


def _scenarios(*names):
    return [Scenario.from_file(Path(scenario_paths()[n])) for n in names]


def test_compare_engines_records_both_engines_of_standing_scenarios(tmp_path):
    scen = _scenarios("paper_double_support", "walk")
    res = engines.compare_engines(scen, ["sfc", "mpc_ude"], jobs=1, overrides=("simulation.duration_s=0.6",), speed=False)
    assert res["scenarios"] == ["paper_double_support"]  # the walk has no single sole to stand on
    keys = [(r["controller"], r["engine"]) for r in res["records"]]
    assert keys == [("sfc", "lipm"), ("sfc", "mujoco"), ("mpc_ude", "lipm"), ("mpc_ude", "mujoco")]
    for r in res["records"]:
        # the LIPM engine has no foot of its own: no tilt; MuJoCo measures one (the soft contact's,
        # about 0.01 deg at rest, issue 13) that stays under the 0.5 deg threshold in 0.6 s of this scenario
        if r["engine"] == "lipm":
            assert r["foot_tilt_max_rad"] is None
        else:
            assert 0.0 < r["foot_tilt_max_rad"] < math.radians(0.5)
        assert not r["fell"] and r["simulated_time_s"] == 0.6
    assert "| paper_double_support | mpc_ude |" in res["markdown"]
    assert engines.plot_tilt(res["records"], tmp_path / "tilt.png")  # sfc and mpc_ude carry a tilt series
    assert (tmp_path / "tilt.png").stat().st_size > 0


def test_capability_on_mujoco_brackets_the_closed_form_bound_for_the_oracle():
    """The DCM oracle (knows d) realises the capability bound; on MuJoCo the bracket must contain it.

    Closed form on the LIPM: A_max = y_edge (w2 + 1) = 1.583 m/s^2 (the NAO left sole, y_edge = 0.05 m).
    On MuJoCo the foot's weight lets the body's CoP pass the edge by m_f (y_edge - y_f) / m before
    the foot tips (0.1 kg at the sole's centroid y_f = 0.006 m: 0.85 mm, +1.7 %), so the true limit
    lies in [A_max, 1.017 A_max]; a bisection to 0.25 m/s^2 must bracket a point of that interval.
    Runs of 3 s: the binding instant of d_y = A cos t is t = 0.
    """
    cap = engines.capability_on_mujoco(["oracle_dcm"], tol=0.25, overrides=("simulation.duration_s=3.0",))
    row = cap["controllers"][0]
    bound = cap["bound_mps2"]
    assert abs(bound - 0.05 * (9.81 / 0.32 + 1.0)) < 1e-12
    assert row["upper_mps2"] - row["amplitude_mps2"] <= 0.25
    assert row["amplitude_mps2"] <= 1.017 * bound and row["upper_mps2"] >= bound


def test_engine_speed_reports_medians_of_alternating_runs():
    """Bookkeeping of the speed figure (no timing is asserted): medians, ratio and rates agree with each other.

    Overrides come after SPEED_OVERRIDES, so the 0.2 s duration here wins over its 10 s; the
    real-time factor is simulated time over the median wall time by definition, and the ratio is
    the two engines' median wall times divided.
    """
    (scen,) = _scenarios("paper_double_support")
    sp = engines.engine_speed(scen, repeats=3, overrides=("simulation.duration_s=0.2", "simulation.transient_s=0.0"))
    assert sp["repeats"] == 3 and sp["overrides"][-2] == "simulation.duration_s=0.2"
    for engine in engines.ENGINES:
        e = sp[engine]
        assert e["simulated_time_s"] == 0.2 and not e["fell"]
        assert 0.0 < e["best_wall_time_s"] <= e["wall_time_s"]
        assert math.isclose(e["real_time_factor"], 0.2 / e["wall_time_s"])
        assert math.isclose(e["best_real_time_factor"], 0.2 / e["best_wall_time_s"])
    assert math.isclose(sp["mujoco_over_lipm_wall_time"], sp["mujoco"]["wall_time_s"] / sp["lipm"]["wall_time_s"])
    assert "median of 3" in engines.markdown({"description": "", "scenarios": [], "controllers": [], "records": [],
                                              "speed": sp})
