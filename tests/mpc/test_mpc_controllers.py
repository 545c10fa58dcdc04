"""The MPC and preview controllers behind the shared interface and registry."""

from __future__ import annotations

import numpy as np
import pytest
from mpc_helpers import controller

from fri_mpc.controllers import CONTROLLERS, Measurement
from fri_mpc.errors import ParameterError, UnknownNameError
from fri_mpc.support import nao_double_support

DS = nao_double_support()


@pytest.mark.parametrize("name,uses", [("mpc", False), ("mpc_ude", True), ("preview", False), ("preview_ude", True)])
def test_registered_with_estimator_flag(name, uses):
    """Each controller is in the registry with the right uses_estimator flag and a summary."""
    entry = CONTROLLERS[name]
    assert entry.uses_estimator is uses and entry.summary


def test_report_has_the_documented_keys():
    """report() returns mpc.{fallback_steps, slack_steps, slack_max_m, solve_us{median,p95,p99,max}, ...} and faults."""
    ctrl = controller("mpc_ude", DS, backend="daqp")
    m = Measurement(0.0, np.zeros(2), np.zeros(2))
    ctrl.reset(m)
    for k in range(5):
        cmd = ctrl.step(Measurement(k * 1e-3, np.zeros(2), np.zeros(2)))
    assert cmd.disturbance_estimate_mps2 is not None
    rep = ctrl.report()
    mpc = rep["mpc"]
    for key in ("fallback_steps", "slack_steps", "slack_max_m", "solve_us", "backend", "solver", "fast_path_steps"):
        assert key in mpc
    assert set(mpc["solve_us"]) == {"median", "p95", "p99", "max"}
    assert (mpc["backend"], mpc["solver"]) == ("daqp", "daqp")
    assert mpc["fast_path_steps"] + mpc["backend_solves"] == 5
    assert "bad_measurement_steps" in rep["faults"]


def test_mpc_without_estimator_returns_no_estimate():
    """mpc reports dhat = None (the prediction uses zero)."""
    ctrl = controller("mpc", DS, backend="daqp")
    m = Measurement(0.0, np.zeros(2), np.zeros(2))
    ctrl.reset(m)
    assert ctrl.step(m).disturbance_estimate_mps2 is None


def test_reset_clears_the_counters():
    """reset() starts a new run: counters and histogram are zero again."""
    ctrl = controller("mpc", DS, backend="daqp")
    m = Measurement(0.0, np.zeros(2), np.array([0.0, 0.6]))
    ctrl.reset(m)
    ctrl.step(m)
    ctrl.reset(m)
    rep = ctrl.report()["mpc"]
    assert rep["fast_path_steps"] == 0 and rep["backend_solves"] == 0 and np.isnan(rep["solve_us"]["median"])


@pytest.mark.parametrize(
    "settings,error,key",
    [
        ({"backend": "nope"}, ParameterError, "controller.backend"),  # refused by the config's choices
        ({"solver": "nope"}, UnknownNameError, "controller.solver"),
        ({"horizon": 0}, ParameterError, "controller.horizon"),
        ({"fast_path": "yes"}, ParameterError, "controller.fast_path"),
        ({"solver_time_limit_s": -1.0}, ParameterError, "controller.solver_time_limit_s"),
        ({"deadline_s": -1e-3}, ParameterError, "controller.deadline_s"),
        ({"deadline_s": 2.0}, ParameterError, "controller.deadline_s"),
    ],
)
def test_bad_settings_are_refused_at_construction(settings, error, key):
    """Bad settings raise at construction (never in the loop), naming the configuration key."""
    with pytest.raises(error, match=key):
        controller("mpc", DS, **settings)


def test_nan_measurement_holds_the_previous_command():
    """A NaN measurement never reaches the QP: the base class holds the last command."""
    ctrl = controller("mpc", DS, backend="daqp")
    m = Measurement(0.0, np.zeros(2), np.array([0.0, 0.1]))
    ctrl.reset(m)
    first = ctrl.step(m)
    held = ctrl.step(Measurement(0.001, np.array([np.nan, 0.0]), np.zeros(2)))
    assert held is first and ctrl.report()["faults"]["bad_measurement_steps"] == 1
