"""The MPC in closed loop on the project's simulator (exact ZOH plant, paper's disturbance)."""

from __future__ import annotations

import numpy as np
import pytest
from mpc_helpers import MODEL, controller, fri_rms, simulate

from fri_mpc.disturbance import Disturbance
from fri_mpc.reference import PaperReference
from fri_mpc.support import nao_double_support, nao_sole

DS = nao_double_support()
FOOT = nao_sole("left")
W2 = MODEL.omega2


def _dcm_error(log):
    ref = PaperReference(MODEL).sample(log["time_s"])
    return np.abs(log["dcm_m"] - (ref.com_m + ref.com_velocity_mps / MODEL.omega))


@pytest.fixture(scope="module")
def paper_double_support():
    """10 s of the paper scenario in double support with mpc_ude and with mpc (DAQP)."""
    out = {}
    for name in ("mpc_ude", "mpc"):
        ctrl = controller(name, DS, backend="daqp")
        out[name] = (ctrl, simulate(ctrl, DS, Disturbance.paper(), 10.0))
    return out


@pytest.mark.slow
def test_mpc_ude_keeps_the_cop_inside_the_double_support(paper_double_support):
    """Over the whole 10 s run (no transient excluded) the demanded CoP is inside: it is the hard constraint."""
    ctrl, log = paper_double_support["mpc_ude"]
    assert not log.fell and log.n == 10001
    assert np.nanmax(log["cop_outside_m"]) <= 1e-6
    rep = ctrl.report()["mpc"]
    assert rep["fallback_steps"] == 0 and rep["slack_steps"] == 0


@pytest.mark.slow
def test_mpc_ude_keeps_the_dcm_bounded(paper_double_support):
    """The DCM stays within 0.04 m of the reference; in x it peaks where the heel forces it: |d|/w2 - 0.047 + reserve."""
    _, log = paper_double_support["mpc_ude"]
    # at d_x = -2 (t = 3 pi / 2) the capture point x + xdot/w - 2/w2 must stay `reserve` inside the heel at -0.047
    needed = 2.0 / W2 - 0.047 + 0.015
    assert log["dcm_m"][:, 0].max() == pytest.approx(needed, abs=0.002)
    assert _dcm_error(log).max() <= 0.04


@pytest.mark.slow
def test_mpc_without_estimate_tracks_the_fri_worse(paper_double_support):
    """Without dhat the FRI RMS error in y over [0.5, 4] s is more than 5x larger (measured 15x).

    Only y is compared: in x, ``2 sin t`` needs more than the heel holds, so
    both runs have their CoP on the polygon edge and their x error is set by
    the polygon, not by the estimate.
    """
    _, with_ude = paper_double_support["mpc_ude"]
    _, without = paper_double_support["mpc"]
    ratio = fri_rms(without, 0.5, 4.0) / fri_rms(with_ude, 0.5, 4.0)
    assert ratio[1] > 5.0, ratio


@pytest.mark.slow
def test_mpc_without_estimate_loses_the_heel(paper_double_support):
    """Without dhat the CoP must carry >= d/w2 = 0.065 m > 0.047 m heel margin, so it falls near d_x = -2 (t ~ 4.6 s)."""
    _, log = paper_double_support["mpc"]
    assert log.fell and 4.0 < log.fall_time_s < 5.0
    assert np.nanmax(log["cop_outside_m"]) <= 1e-6  # it falls with the CoP still inside


@pytest.mark.slow
def test_single_foot_paper_disturbance_reports_slack_without_raising():
    """On one NAO foot 2 cos t needs a CoP at 0.063 m > 0.050 m (docs/formulation.md, section 9 (Capture bounds)): slack, no exception."""
    ctrl = controller("mpc_ude", FOOT, backend="daqp")
    log = simulate(ctrl, FOOT, Disturbance.paper(), 2.0)
    rep = ctrl.report()
    assert "controller_exceptions" not in rep["faults"]
    assert np.nanmax(log["cop_outside_m"]) <= 1e-6
    assert rep["mpc"]["slack_steps"] > 0 and rep["mpc"]["slack_max_m"] > 0.005
    assert log.fell  # physically unavoidable


@pytest.mark.slow
@pytest.mark.parametrize("reserve,falls", [(0.015, False), (0.0, True)])
def test_cop_reserve_lets_one_foot_absorb_a_growing_push(reserve, falls):
    """1.4 cos t (below the 1.58 m/s^2 single-foot bound) is held with the 0.015 m reserve, lost without it."""
    ctrl = controller("mpc_ude", FOOT, backend="daqp", cop_reserve_m=reserve)
    log = simulate(ctrl, FOOT, Disturbance.paper(1.4), 10.0)
    assert log.fell == falls
    assert np.nanmax(log["cop_outside_m"]) <= 1e-6


@pytest.mark.slow
def test_osqp_backend_follows_the_same_closed_loop():
    """With the OSQP backend the 2 s closed loop matches the default DAQP backend's CoP to 1e-5 m."""
    logs = []
    for backend in ("osqp", "daqp"):
        ctrl = controller("mpc_ude", DS, backend=backend)
        logs.append(simulate(ctrl, DS, Disturbance.paper(), 2.0))
    np.testing.assert_allclose(logs[0]["cop_demanded_m"], logs[1]["cop_demanded_m"], atol=1e-5)
