"""The benchmark's humanoid section (fri_mpc/bench/humanoid.py): the hull's push bound, the survival test, the report."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fri_mpc.bench import humanoid as g1
from fri_mpc.bench.report import humanoid_section
from fri_mpc.model import LIPMParameters

#: a G1-like LIPM (33.34 kg, 0.6816 m) and a 0.17 x 0.29 m rectangle about the origin
PARAMS = LIPMParameters(33.34, 0.6816, 9.81, 0.0)
HULL = np.array([[0.085, 0.145], [-0.085, 0.145], [-0.085, -0.145], [0.085, -0.145]])


def test_edge_distance_is_the_ray_to_the_rectangle_from_an_off_centre_point():
    """From (0.01, -0.02): 0.075 forward, 0.095 backward, 0.165 to the +y side, and along 45 deg the ray meets
    x = 0.085 first (0.075 sqrt 2 < 0.165 sqrt 2)."""
    p = (0.01, -0.02)
    assert g1.edge_distance_m(HULL, p, 0.0) == pytest.approx(0.075)
    assert g1.edge_distance_m(HULL, p, math.pi) == pytest.approx(0.095)
    assert g1.edge_distance_m(HULL, p, 0.5 * math.pi) == pytest.approx(0.165)
    assert g1.edge_distance_m(HULL, p, 0.25 * math.pi) == pytest.approx(0.075 * math.sqrt(2))


def test_the_push_bound_is_the_closed_form_and_leaves_the_dcm_on_the_edge():
    """F_max = m w2 e / (1 - e^{-w T}); an independent route: integrate the LIPM with the CoP held at the edge e
    from rest under F_max for T, and the DCM x + v / w ends the push exactly on the edge (so it stays there:
    captured), while 1 % more leaves it beyond."""
    T, e = 0.1, 0.085
    w, w2, m = PARAMS.omega, PARAMS.omega2, PARAMS.mass_kg
    bound = g1.hull_push_bound_N(PARAMS, HULL, (0.0, 0.0), 0.0, T)
    assert bound == pytest.approx(m * w2 * e / (1.0 - math.exp(-w * T)), rel=1e-12)
    assert 125.0 < bound < 135.0  # the G1's forward figure of issue 19 (about 130 N)

    def dcm_after_push(force):
        sol = solve_ivp(lambda t, s: [s[1], w2 * (s[0] - e) + force / m], (0.0, T), [0.0, 0.0], rtol=1e-11,
                        atol=1e-13)
        x, v = sol.y[:, -1]
        return x + v / w

    assert dcm_after_push(bound) == pytest.approx(e, abs=1e-8)
    assert dcm_after_push(1.01 * bound) > e + 1e-5
    # sideways: the same law with the hull's half-width
    side = g1.hull_push_bound_N(PARAMS, HULL, (0.0, 0.0), 0.5 * math.pi, T)
    assert side == pytest.approx(bound * 0.145 / 0.085, rel=1e-12)


def test_the_overrides_set_one_pelvis_push_and_nothing_else():
    ov = dict(s.split("=", 1) for s in g1.push_overrides(90.0, math.pi, 1.2))
    assert float(ov["disturbance.push_force_N"]) == 90.0
    assert float(ov["disturbance.push_direction_rad"]) == math.pi
    assert float(ov["disturbance.push_duration_s"]) == g1.PUSH_DURATION_S
    assert ov["disturbance.pulse_mps2"] == "[0.0, 0.0]" and float(ov["simulation.duration_s"]) == 1.2


def test_the_g1_survives_a_small_push_flat_footed_and_not_twice_its_bound():
    """sfc_ude: 30 N forward (0.23 of the bound) survived flat-footed; 2 x the bound is beyond the LIPM's reach,
    so it is not."""
    params, hull, com = g1.g1_model()
    bound = g1.hull_push_bound_N(params, hull, com, 0.0)
    assert 120.0 < bound < 140.0
    assert g1.survives_push("sfc_ude", 30.0, 0.0, run_s=1.0)
    assert not g1.survives_push("sfc_ude", 2.0 * bound, 0.0, run_s=1.0)


def test_the_payload_ratio_reads_without_over_with():
    rows = [{"config": "g1_payload", "controller": "sfc", "com_error_m": 0.012, "fri_error_m": 0.006},
            {"config": "g1_payload", "controller": "sfc_ude", "com_error_m": 0.002, "fri_error_m": 0.001},
            {"config": "g1_push", "controller": "sfc", "com_error_m": 1.0, "fri_error_m": 1.0}]
    r = g1.payload_ratio(rows)
    assert r["com_ratio"] == pytest.approx(6.0) and r["fri_ratio"] == pytest.approx(6.0)
    assert g1.payload_ratio(rows[1:2]) is None


def test_the_report_section_has_a_cell_per_controller_and_direction():
    bounds = {"forward": 129.3, "backward": 129.3, "sideways": 218.0}
    recs = [{"controller": c, "direction": d, "force_N": 0.9 * b, "upper_N": 0.95 * b, "bound_N": b,
             "ratio_to_bound": 0.9, "runs": 5, "saturated": False}
            for c in ("sfc_ude", "mpc_ude") for d, b in bounds.items()]
    cap = {"bounds_N": bounds, "records": recs, "push_duration_s": 0.1, "flat_tilt_rad": g1.FLAT_TILT_RAD,
           "tolerance_N": 8.0, "run_s": 1.5, "mass_kg": 33.34, "com_height_m": 0.6816}
    rows = [{"config": "g1_payload", "controller": c, "fell": False, "residual_rms_mps2": 0.2,
             "residual_max_mps2": 0.5, "ude_error_rms_mps2": 0.1 if c != "sfc" else None, "ude_error_max_mps2": None,
             "com_error_m": e, "fri_error_m": e} for c, e in (("sfc", 0.01), ("sfc_ude", 0.001))]
    step = {"file": g1.STEP_CLIP.file, "config": "g1_push_step", "controller": "mpc_ude", "fell": True,
            "fall_time_s": 1.3}
    text = "\n".join(humanoid_section({"capability": cap, "residuals": rows, "payload": g1.payload_ratio(rows),
                                       "clips": ["humanoid_push_sfc_ude.mp4"], "step_clip": step}))
    assert "`configs/g1_push_step.toml` as shipped" in text and "fell at 1.30 s" in text
    assert f"[{g1.STEP_CLIP.file}]({g1.STEP_CLIP.file})" in text
    assert "| mpc_ude | 116 (0.90) | 116 (0.90) | 196 (0.90) |" in text
    assert "10.0x" in text and "humanoid_push_sfc_ude.mp4" in text
    assert "| g1_payload | sfc | 0.200 / 0.500 | - / - | 10.00 |" in text


def test_the_least_point_force_keeps_a_sideways_pushed_foot_flat():
    """mpc_ude, 120 N sideways (0.54 of the bound): the unloading foot stays flat while each of its points must press
    with at least [humanoid] min_point_force_N (4 N; it cannot pivot about an edge, which needs the far points at 0),
    and it rocks past 0.5 deg without that minimum (humanoid.min_point_force_N = 0, the earlier WBC). Both runs stand:
    the difference is the tilt alone, which the flat-footed capability counts."""
    side = g1.DIRECTIONS["sideways"]
    assert g1.survives_push("mpc_ude", 120.0, side)
    assert not g1.survives_push("mpc_ude", 120.0, side, overrides=("humanoid.min_point_force_N=0",))


def test_a_least_point_force_above_the_robots_weight_share_is_refused():
    """8 contact points carry the G1's 327 N: a 45 N minimum each (360 N) cannot be met, so it is refused by name."""
    from fri_mpc.build import build_run
    from fri_mpc.config import load_config
    from fri_mpc.errors import ConfigError

    with pytest.raises(ConfigError) as err:
        build_run(load_config(g1.g1_config("g1_push"), ["humanoid.min_point_force_N=45"]))
    assert err.value.name == "humanoid.min_point_force_N" and "40.9 N" in str(err.value)
