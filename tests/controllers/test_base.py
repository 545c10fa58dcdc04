"""The controller base (:mod:`fri_mpc.controllers.base`): measurement guard, the estimator wiring, ``applied``."""

from __future__ import annotations

import numpy as np
import pytest
from sim_helpers import ConstantTorque, simulate

from fri_mpc.config import EstimatorSettings, PlantSettings
from fri_mpc.controllers import ControllerContext, Measurement
from fri_mpc.model import LIPMParameters, discretise
from fri_mpc.reference import PaperReference
from fri_mpc.support import SupportSchedule, nao_sole

NAO = LIPMParameters.from_settings(PlantSettings())
PERIOD_S = 1e-3


class ConstantTorqueWithUDE(ConstantTorque):
    uses_estimator = True


def _ctx(estimator=None):
    return ControllerContext(NAO, PaperReference(NAO), SupportSchedule(nao_sole("left")), PERIOD_S, None, estimator)


def _at_rest(t=0.0):
    return Measurement(t, np.zeros(2), np.zeros(2))


@pytest.mark.parametrize("fault", ["nan_every", "raise_every"])
def test_faults_of_a_control_law_with_an_estimator_are_recovered(fault):
    """A NaN command or a raising control law, with the UDE wired in: the run goes on and each event is counted.

    The estimator models the torque that is really applied (zero for a NaN command, the last command after an
    exception), so with d = 0 and a constant torque its estimate stays zero to rounding: every applied torque
    is the one it was told about (the NaN steps apply zero, and it is told zero).
    """
    ctrl = ConstantTorqueWithUDE(_ctx(EstimatorSettings()), [0.1, 0.1], **{fault: 10})
    log = simulate(ctrl, duration_s=0.1)  # Disturbance(): none
    name = "nonfinite_commands" if fault == "nan_every" else "controller_exceptions"
    assert log.controller_report["faults"][name] == 10  # steps 10, 20, ..., 100 of 101
    assert np.all(np.isfinite(log["com_m"]))
    assert np.max(np.abs(log["disturbance_estimate_mps2"])) < 1e-9


def test_nan_measurement_holds_the_last_command():
    """A sensor drop-out (NaN) makes the controller hold its last command and count it."""
    ctrl = ConstantTorque(_ctx(), [1.0, 2.0])
    ctrl.reset(_at_rest())
    first = ctrl.step(_at_rest())
    held = ctrl.step(Measurement(0.001, np.array([np.nan, 0.0]), np.zeros(2)))
    assert held is first and ctrl.bad_measurement_steps == 1 and ctrl.k == 1


def test_the_estimator_learns_the_applied_torque_not_the_command():
    """Told a torque other than its command, the UDE's model uses the told one.

    At rest (every measured velocity zero) the measured velocity increment is zero, so the estimate of d
    settles at minus the model's mean acceleration over a period, ``-Bd[1] / T * u`` per axis
    (:func:`fri_mpc.model.discretise`, torque form; the first-order filter has unit DC gain). With the
    command 0.1 N m but 0.3 N m applied, that is the applied torque's value; the command plays no part.
    """
    ctrl = ConstantTorqueWithUDE(_ctx(EstimatorSettings()), [0.1, 0.1])
    ctrl.reset(_at_rest())
    applied = np.array([0.3, -0.2])
    for k in range(2000):  # 2 s: 40 filter time constants of 0.05 s
        cmd = ctrl.step(_at_rest(k * PERIOD_S))
        ctrl.applied(applied)
    b_mean = float(discretise(NAO, PERIOD_S, form="torque").Bd[1]) / PERIOD_S
    np.testing.assert_allclose(cmd.disturbance_estimate_mps2, -b_mean * applied, rtol=1e-9)
    assert abs(cmd.disturbance_estimate_mps2[0] + b_mean * 0.1) > 1e-3  # the command's value would differ


def test_a_command_never_acknowledged_counts_as_applied():
    """A caller that never calls ``applied`` gets the estimates of one that acknowledges each command."""
    told = ConstantTorqueWithUDE(_ctx(EstimatorSettings()), [0.1, -0.05])
    untold = ConstantTorqueWithUDE(_ctx(EstimatorSettings()), [0.1, -0.05])
    rng = np.random.default_rng(3)
    for ctrl in (told, untold):
        ctrl.reset(_at_rest())
    for k in range(200):
        m = Measurement(k * PERIOD_S, rng.normal(0, 1e-3, 2), rng.normal(0, 1e-2, 2))
        a, b = told.step(m), untold.step(m)
        told.applied(a.torque_Nm)
        assert np.array_equal(a.disturbance_estimate_mps2, b.disturbance_estimate_mps2)


def test_applied_after_a_bad_measurement_changes_nothing():
    """A step that skipped the estimator (NaN measurement) has no torque to learn: ``applied`` is a no-op.

    Without that, the estimator would be held twice for one update and its next update would see the wrong
    model acceleration; here the next estimate equals that of a controller that never saw the drop-out.
    """
    ctrl = ConstantTorqueWithUDE(_ctx(EstimatorSettings()), [0.1, 0.1])
    clean = ConstantTorqueWithUDE(_ctx(EstimatorSettings()), [0.1, 0.1])
    for c in (ctrl, clean):
        c.reset(_at_rest())
        c.applied(np.zeros(2))  # before any step: nothing awaited either
    ctrl.applied(ctrl.step(_at_rest()).torque_Nm)
    clean.applied(clean.step(_at_rest()).torque_Nm)
    ctrl.step(Measurement(0.001, np.array([np.nan, 0.0]), np.zeros(2)))
    ctrl.applied(np.array([5.0, 5.0]))  # ignored: the drop-out step updated nothing
    v = np.array([1e-3, -2e-3])
    a = ctrl.step(Measurement(0.002, np.zeros(2), v)).disturbance_estimate_mps2
    b = clean.step(Measurement(0.001, np.zeros(2), v)).disturbance_estimate_mps2
    assert np.array_equal(a, b) and ctrl.bad_measurement_steps == 1
