"""The paper's eq.-(10) reference, integrated from rest."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fri_mpc.config import PlantSettings
from fri_mpc.model import LIPMParameters
from fri_mpc.reference import PaperReference

NAO = LIPMParameters.from_settings(PlantSettings())


def _eq10_acceleration(ref, t):
    w, td = ref.params.omega, ref.switch_time_s
    c1, c2 = np.asarray(ref.c1_m), np.asarray(ref.c2_m)
    s = np.asarray(t)[..., None] - td
    return ref.params.omega2 * (c1 * np.cosh(w * s) + c2 * np.sinh(w * s))


@pytest.mark.parametrize("c1,c2", [((3e-4, 1e-4), (-3e-4, -1e-4)), ((2e-4, -1e-4), (1e-4, 5e-5))])
def test_acceleration_is_eq_10_and_motion_starts_at_rest(c1, c2):
    """The acceleration equals eq. (10) in its cosh/sinh form; x(0) = xdot(0) = 0."""
    ref = PaperReference(NAO, c1, c2, 0.1)
    t = np.linspace(0, 1.0, 101)
    np.testing.assert_allclose(ref.sample(t).com_acceleration_mps2, _eq10_acceleration(ref, t), rtol=1e-12, atol=1e-15)
    s0 = ref.sample(0.0)
    np.testing.assert_allclose([s0.com_m, s0.com_velocity_mps], 0.0, atol=1e-18)


def test_position_and_velocity_integrate_the_acceleration():
    """Integrating eq. (10) twice with solve_ivp (an independent route) gives the same CoM."""
    ref = PaperReference(NAO, (3e-4, 2e-4), (-3e-4, -2e-4), 0.1)
    f = lambda t, s: np.concatenate([s[2:], _eq10_acceleration(ref, t)])  # noqa: E731
    sol = solve_ivp(f, (0, 10), np.zeros(4), rtol=1e-12, atol=1e-15, dense_output=True)
    t = np.linspace(0, 10, 41)
    smp = ref.sample(t)
    np.testing.assert_allclose(smp.com_m, sol.sol(t)[:2].T, rtol=1e-8, atol=1e-13)
    np.testing.assert_allclose(smp.com_velocity_mps, sol.sol(t)[2:].T, rtol=1e-8, atol=1e-13)


def test_desired_fri_is_eq_9_and_a_ramp():
    """fri_des = x_des - xdd_des / w2 (eq. 9) = alpha + beta t with the closed-form alpha, beta."""
    ref = PaperReference(NAO)
    t = np.linspace(0, 10, 1001)
    smp = ref.sample(t)
    np.testing.assert_allclose(smp.fri_m, smp.com_m - smp.com_acceleration_mps2 / NAO.omega2, atol=1e-15)
    alpha, beta = ref.fri_ramp()
    np.testing.assert_allclose(smp.fri_m, alpha + beta * t[:, None], rtol=1e-12, atol=1e-16)
    # C2 = -C1: P = 0, M = C1, so alpha = -C1 e^{w td}, beta = w C1 e^{w td}
    m = 3e-4 * np.exp(NAO.omega * 0.1)
    np.testing.assert_allclose(alpha, -m, rtol=1e-14)
    np.testing.assert_allclose(beta, NAO.omega * m, rtol=1e-14)


def test_default_profile_is_a_slow_bounded_shift():
    """Defaults C1 = -C2 = 3e-4 m: a CoM shift of about 3 cm over 10 s, no e^{w t} growth."""
    ref = PaperReference(NAO)
    x10 = ref.sample(10.0).com_m
    # x(t) = M e^{w td} (expm1(-w t) + w t): at 10 s essentially M e^{w td} (w t - 1)
    m = 3e-4 * np.exp(NAO.omega * 0.1)
    np.testing.assert_allclose(x10, m * (NAO.omega * 10 - 1), rtol=1e-12)
    assert 0.025 < x10[0] < 0.035
    assert ref.max_abs_com_m(10.0) == pytest.approx(x10[0], rel=1e-9)


def test_exponential_form_avoids_cancellation():
    """Near t = 0 the CoM ~ (M e^{w td}) (w t)^2 / 2 to full relative precision."""
    ref = PaperReference(NAO)
    t = 1e-6
    m = 3e-4 * np.exp(NAO.omega * 0.1)
    expected = m * (NAO.omega * t) ** 2 / 2 * (1 - NAO.omega * t / 3)  # Taylor of expm1(-wt) + wt
    np.testing.assert_allclose(ref.sample(t).com_m, expected, rtol=1e-8)


def test_unbounded_profile_is_detected():
    """C1 + C2 != 0 grows like e^{w t}: the reach over 10 s is astronomically large."""
    ref = PaperReference(NAO, (3e-4, 3e-4), (0.0, 0.0))
    assert ref.max_abs_com_m(10.0) > 1e10


@pytest.mark.parametrize("duration_s", [129.0, 300.0])
def test_a_long_bounded_profile_stays_finite(duration_s):
    """C2 = -C1 (P = 0): past w t = 709 (128 s) e^{w t} overflows, yet the profile is the closed-form ramp.

    With P = 0, x_des = M e^{w td} (expm1(-w t) + w t) and fri_des = -M e^{w td} (1 - w t): finite at any t.
    """
    ref = PaperReference(NAO)
    m = 3e-4 * np.exp(NAO.omega * 0.1)
    t = np.array([duration_s])
    smp = ref.sample(t)
    wt = NAO.omega * duration_s
    np.testing.assert_allclose(smp.com_m, m * (np.expm1(-wt) + wt), rtol=1e-12)
    np.testing.assert_allclose(smp.com_velocity_mps, NAO.omega * m * (-np.expm1(-wt)), rtol=1e-12)
    np.testing.assert_allclose(smp.fri_m, -m * (1.0 - wt), rtol=1e-12)
    assert ref.max_abs_com_m(duration_s) == pytest.approx(m * (np.expm1(-wt) + wt), rel=1e-12)


def test_long_runs_build_and_a_drift_beyond_max_com_names_it():
    """`--set simulation.duration_s=129` builds; 3600 s with the default C1 drifts about 10 m (M w t), beyond
    reference.max_com_m = 1 m: refused naming max_com_m, not the C2 = -C1 that already holds."""
    from fri_mpc.build import build_reference
    from fri_mpc.config import load_config
    from fri_mpc.errors import ConfigError

    cfg = load_config("paper", {"simulation.duration_s": 129.0})
    ref = build_reference(cfg, NAO)
    assert np.isfinite(ref.max_abs_com_m(129.0))
    # C1 = 2e-5: M w t = 2e-5 e^{0.1 w} 5.537 * 3600 = 0.69 m < 1 m
    cfg = load_config("paper", {"simulation.duration_s": 3600.0, "reference.c1_m": [2e-5, 2e-5],
                                "reference.c2_m": [-2e-5, -2e-5]})
    assert build_reference(cfg, NAO).max_abs_com_m(3600.0) < 1.0
    cfg = load_config("paper", {"simulation.duration_s": 3600.0})
    with pytest.raises(ConfigError, match=r"reference\.max_com_m = 1\.0: .*linear drift") as err:
        build_reference(cfg, NAO)
    assert "use c2_m" not in str(err.value)
