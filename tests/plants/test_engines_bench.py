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
