"""The bench's stepping stage (fri_mpc/bench/stepping.py): its bounds, its table and its figure."""

from __future__ import annotations

import math
from pathlib import Path

from fri_mpc.bench import stepping as stage
from fri_mpc.stepping.bounds import koolen_distance_m, pulse_bound_mps2

SCENARIOS = Path(__file__).resolve().parents[2] / "benchmarks" / "scenarios"


def test_step_bounds_follow_koolen_for_each_step_length():
    """Forward, in line with the stance ankle's reach: d_0 = 0.12 m (the sole's front edge) and d_1 = 0.12 + L e^{-w 0.3}
    (Koolen, IJRR 2012, eq. 26), so the 0-step bound does not depend on L and the 1-step one is Koolen's."""
    path = SCENARIOS / "capability" / "g1_stepping.toml"
    w = math.sqrt(9.81 / 0.673)
    zero = pulse_bound_mps2(w, 0.12, stage.PUSH_S)
    for L in (0.1, 0.4):
        b = stage.step_bounds_mps2(path, L)
        assert math.isclose(b[0], zero, rel_tol=1e-9)
        assert math.isclose(b[1], pulse_bound_mps2(w, koolen_distance_m(0.12, L, w, 0.3, 1), stage.PUSH_S),
                            rel_tol=1e-9)
        assert b[2] >= b[1]


def test_stepping_markdown_and_figure(tmp_path):
    """Rows as the stage makes them: each controller's ratio to the 1-step bound in the table, the figure written."""
    rows = [{"step_length_m": L, "bounds_mps2": {"0": 5.0, "1": 5.0 + 10 * L, "2": 6.0 + 12 * L},
             "mpc_ude": {"amplitude_mps2": 0.9 * (5.0 + 10 * L), "runs": 5, "saturated": False},
             "oracle_step": {"amplitude_mps2": 5.0 + 10 * L, "runs": 5, "saturated": False}} for L in (0.2, 0.4)]
    md = stage.stepping_markdown(rows, 0.05)
    assert "| 0.40 m | 5.00 | 9.00 | 10.80 | 8.10 (0.90) | 9.00 (1.00) |" in md
    assert "5 %" in md
    stage.plot_stepping(rows, tmp_path / "stepping.png")
    assert (tmp_path / "stepping.png").stat().st_size > 1000
