"""The paper's SFC: gains, closed-loop poles, the unstable FRI-error PD, tracking."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.optimize import brentq

from fri_mpc.config import ControllerSettings, EstimatorSettings, PlantSettings
from fri_mpc.controllers import ControllerContext, Measurement, make_controller
from fri_mpc.controllers.sfc import PDGains, fri_error_pd_polynomial, settling_time_2pct
from fri_mpc.model import LIPMParameters, continuous_matrices
from fri_mpc.reference import PaperReference
from fri_mpc.support import SupportSchedule, nao_sole

NAO = LIPMParameters.from_settings(PlantSettings())


def test_table_one_gains():
    """ts = 0.1 s, zeta = 1: wn = 4 / (zeta ts) = 40 rad/s, Kp = 1600, Kd = 80."""
    g = PDGains.from_settling_time(0.1, 1.0)
    assert (g.kp, g.kd, g.natural_frequency_radps) == pytest.approx((1600.0, 80.0, 40.0))


def test_true_settling_time_of_critically_damped_pair():
    """2 % settling of (1 + wn t) e^{-wn t}: the root of (1 + z) e^{-z} = 0.02, z = 5.834, so 0.146 s."""
    z = brentq(lambda z: (1 + z) * np.exp(-z) - 0.02, 1.0, 20.0)
    assert z == pytest.approx(5.834, abs=1e-3)
    assert settling_time_2pct(40.0, 1.0) == pytest.approx(z / 40.0, rel=1e-9)


def test_underdamped_settling_time_is_a_last_crossing():
    """zeta = 0.5: the response has left the 2 % band for the last time at the computed time."""
    ts = settling_time_2pct(10.0, 0.5)
    from fri_mpc.controllers.sfc import _step_response

    after = np.linspace(ts + 1e-6, ts + 5.0, 20001)
    assert np.all(np.abs(_step_response(after, 10.0, 0.5) - 1) <= 0.02 + 1e-12)
    assert abs(_step_response(ts, 10.0, 0.5) - 1) == pytest.approx(0.02, abs=1e-9)


def _zero_reference_controller(name: str):
    ref = PaperReference(NAO, (0.0, 0.0), (0.0, 0.0), 0.0)
    settings = ControllerSettings(settling_time_s=[0.1, 0.1], damping_ratio=[1.0, 1.0])
    ctx = ControllerContext(NAO, ref, SupportSchedule(nao_sole("left")), 1e-3, settings, EstimatorSettings())
    return make_controller(name, ctx)


def test_com_error_loop_has_the_designed_double_pole():
    """The sfc torque is linear in (x, xdot); A + B K has eigenvalues -wn, -wn = -40 (double)."""
    ctrl = _zero_reference_controller("sfc")
    ctrl.reset(Measurement(0.0, np.zeros(2), np.zeros(2)))
    K = np.zeros((2, 2))
    for j in range(2):
        s = np.zeros(2)
        s[j] = 1e-3
        m = Measurement(0.0, np.array([s[0], 0.0]), np.array([s[1], 0.0]))
        K[0, j] = ctrl.step(m).torque_Nm[0] / 1e-3
    A, B, _ = continuous_matrices(NAO)
    eig = np.linalg.eigvals(A + np.outer(B, K[0]))
    np.testing.assert_allclose(eig.real, [-40.0, -40.0], atol=1e-3)
    np.testing.assert_allclose(eig.imag, 0.0, atol=0.1)  # a double root is sensitive: sqrt(eps) scale


def test_fri_error_pd_polynomial_matches_an_independent_derivation():
    """s^2 E = -(Kd s + Kp)(1 - s^2 / w2) E, expanded with numpy, equals the documented cubic."""
    g = PDGains.from_settling_time(0.1, 1.0)
    w2 = NAO.omega2
    lhs = np.polyadd([1.0, 0.0, 0.0], np.polymul([g.kd, g.kp], [-1.0 / w2, 0.0, 1.0]))
    np.testing.assert_allclose(-w2 * lhs, fri_error_pd_polynomial(g, w2), rtol=1e-12)


@given(kp=st.floats(1e-2, 1e5), kd=st.floats(1e-2, 1e3))
def test_fri_error_pd_is_unstable_for_every_positive_gain(kp, kd):
    """Negative constant term -w2 Kp: the FRI-error PD loop always has a right-half-plane root."""
    poly = fri_error_pd_polynomial(PDGains(kp, kd, 1.0, 1.0), NAO.omega2)
    assert np.max(np.roots(poly).real) > 0


def test_table_one_gains_give_a_stable_com_loop_but_unstable_fri_loop():
    """With Kp = 1600, Kd = 80 the CoM loop is Hurwitz and the FRI-error loop is not."""
    g = PDGains.from_settling_time(0.1, 1.0)
    assert np.all(g.closed_loop_poles().real < 0)
    assert np.max(np.roots(fri_error_pd_polynomial(g, NAO.omega2)).real) > 1.0


def test_sfc_ude_tracks_fri_ten_times_better(paper_runs):
    """configs/paper.toml: FRI RMS error of sfc over sfc_ude >= 10 on both axes (numbers from the runs)."""
    m_ude, m_sfc = paper_runs["sfc_ude"][1], paper_runs["sfc"][1]
    for axis in "xy":
        ratio = m_sfc["axes"][axis]["fri_error_rms_m"] / m_ude["axes"][axis]["fri_error_rms_m"]
        assert ratio >= 10.0, (axis, ratio)


def test_sfc_com_error_matches_static_gain(paper_runs):
    """Without estimator edd + Kd ed + Kp e = -d: |e| ~ 2 / 1600 = 1.25 mm at 1 rad/s (|G(j1)| A)."""
    m = paper_runs["sfc"][1]
    g = 2.0 / abs(complex(1600 - 1.0, 80.0))
    for axis in "xy":
        assert m["axes"][axis]["com_error_max_m"] == pytest.approx(g, rel=0.03)


def test_sfc_demands_a_cop_outside_the_nao_sole(paper_runs):
    """The paper's SFC never looks at the foot: its demanded CoP leaves the left sole (docs/formulation.md, section 9 (Capture bounds))."""
    for name in ("sfc", "sfc_ude"):
        s = paper_runs[name][1]["support"]
        assert s["cop_outside_max_m"] > 0.01 and 0.3 < s["cop_outside_fraction"] < 0.8
