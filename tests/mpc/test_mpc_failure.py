"""Solver failures never raise in the loop: the previous plan, shifted and projected, is applied."""

from __future__ import annotations

import numpy as np
import pytest
from mpc_helpers import controller, simulate

from fri_mpc.controllers import Measurement
from fri_mpc.disturbance import Disturbance
from fri_mpc.errors import SolverError
from fri_mpc.mpc.backends import BACKENDS, BackendResult, register_backend
from fri_mpc.mpc.backends.daqp_ import DAQPBackend
from fri_mpc.support import nao_double_support

DS = nao_double_support()


def flaky_backend(every: int, mode: str):
    """A DAQP backend that fails every ``every``-th solve, by raising or by a non-optimal status."""

    class Flaky(DAQPBackend):
        name = f"flaky_{mode}_{every}"
        injected = 0
        calls = 0

        def solve(self, update, warm_start=None):
            type(self).calls += 1
            if type(self).calls % every == 0:
                type(self).injected += 1
                if mode == "raise":
                    raise SolverError("injected failure")
                return BackendResult(None, "time_limit", 7)
            return super().solve(update, warm_start)

    return register_backend(Flaky)


@pytest.fixture
def flaky():
    made = []

    def make(every, mode):
        cls = flaky_backend(every, mode)
        made.append(cls.name)
        return cls

    yield make
    for name in made:
        BACKENDS.pop(name, None)


@pytest.mark.parametrize("mode", ["raise", "status"])
def test_fallback_count_equals_injected_failures(flaky, mode):
    """fallback_steps equals exactly the number of injected failures, and the robot stays up as with DAQP."""
    cls = flaky(3, mode)
    ctrl = controller("mpc_ude", DS, backend=cls.name, fast_path=False)
    log = simulate(ctrl, DS, Disturbance.paper(), 3.0)
    rep = ctrl.report()
    assert cls.injected == 1000  # every third of the 3001 solves
    assert rep["mpc"]["fallback_steps"] == cls.injected
    assert "controller_exceptions" not in rep["faults"]
    assert not log.fell and np.nanmax(log["cop_outside_m"]) <= 1e-6
    normal = controller("mpc_ude", DS, backend="daqp", fast_path=False)
    normal_log = simulate(normal, DS, Disturbance.paper(), 3.0)
    assert not normal_log.fell
    # one stale control period in three barely changes the motion
    assert np.abs(log["com_m"] - normal_log["com_m"]).max() < 1e-3


def test_fallback_applies_the_previous_plan_shifted_and_projected(flaky):
    """On a failure the command is the last good plan's CoP at the current time, projected onto the polygon."""
    cls = flaky(2, "raise")  # solve 1 succeeds, solve 2 fails
    ctrl = controller("mpc", DS, backend=cls.name, fast_path=False)
    m0 = Measurement(0.0, np.array([0.0, 0.0]), np.array([0.0, 0.3]))
    ctrl.reset(m0)
    ctrl.step(m0)
    plan = ctrl.plan
    # sample 0 lasts one control period (T_0 = 1 ms) and the others T, so sample 2 of the
    # old plan covers [T_0 + T, T_0 + 2 T): step in its middle
    T0, T = ctrl.problem.first_s, ctrl.problem.period_s
    assert T0 == 0.001
    t1 = T0 + 1.5 * T
    cmd = ctrl.step(Measurement(t1, np.array([0.0, 0.01]), np.array([0.0, 0.3])))
    expected = DS.project(plan.cop_at(t1))
    np.testing.assert_allclose(-cmd.torque_Nm / ctrl.model.weight_N, expected, atol=1e-12)
    assert np.array_equal(plan.cop_at(t1), plan.cops_m[2])
    assert np.array_equal(plan.cop_at(0.0009), plan.cops_m[0]) and np.array_equal(plan.cop_at(0.001), plan.cops_m[1])
    assert ctrl.report()["mpc"]["fallback_steps"] == 1


def test_solver_time_out_is_a_counted_fallback():
    """An OSQP time limit far below one iteration makes every backend solve a counted fallback, never a raise."""
    ctrl = controller("mpc_ude", DS, backend="osqp", fast_path=False, solver_time_limit_s=1e-9)
    simulate(ctrl, DS, Disturbance.paper(), 0.05)
    rep = ctrl.report()["mpc"]
    assert rep["fallback_steps"] == rep["backend_solves"] == 51
    assert set(rep["statuses"]) == {"time_limit"}


def test_a_late_answer_is_abandoned_counted_and_replaced_by_the_previous_plan(monkeypatch):
    """A solve that ends after ``deadline_s`` is dropped: the step applies the previous plan and counts a miss.

    The clock is faked (no timing in tests): every fourth backend solve
    advances it by 2 ms, past the 1 ms deadline; the others take no time. So
    exactly those steps are misses, and on each the CoP applied is the
    previous successful plan's sample at that time (the fallback).
    """
    import time

    from fri_mpc.model import torque_from_cop

    clock = [0]
    monkeypatch.setattr(time, "perf_counter_ns", lambda: clock[0])

    class Late(DAQPBackend):
        name = "late_every_4"
        calls = late = 0

        def solve(self, update, warm_start=None):
            res = super().solve(update, warm_start)
            type(self).calls += 1
            if type(self).calls % 4 == 0:
                type(self).late += 1
                clock[0] += 2_000_000
            return res

    register_backend(Late)
    try:
        ctrl = controller("mpc_ude", DS, backend=Late.name, fast_path=False, deadline_s=1e-3, enforce_deadline=True)
        m = Measurement(0.0, np.zeros(2), np.zeros(2))
        ctrl.reset(m)
        for k in range(12):
            before = ctrl.plan
            t = k * 1e-3
            cmd = ctrl.step(Measurement(t, np.array([0.002, 0.001]), np.array([0.01, -0.02])))
            if Late.calls % 4 == 0:  # this step's answer came late: the previous plan's sample at t applies
                expected = DS.project(before.cop_at(t))
                np.testing.assert_allclose(cmd.torque_Nm, torque_from_cop(ctrl.model, expected), rtol=0, atol=1e-12)
                assert ctrl.plan is before
        rep = ctrl.report()["mpc"]
        assert Late.late == 3 and rep["deadline_misses"] == 3 and rep["fallback_steps"] == 0  # failures only
        assert rep["statuses"]["deadline"] == 3 and rep["deadline_s"] == 1e-3
    finally:
        BACKENDS.pop(Late.name, None)


def test_a_late_solve_is_kept_and_counted_when_the_deadline_is_not_enforced(monkeypatch):
    """The default (``enforce_deadline = false``): the same late solves are applied and counted as overruns.

    Same fake clock as above (every fourth solve takes 2 ms against a 1 ms
    deadline): the plan of each late solve is the one applied (``ctrl.plan``
    is the new plan), nothing counts as a miss, three solves as overruns.
    """
    import time

    clock = [0]
    monkeypatch.setattr(time, "perf_counter_ns", lambda: clock[0])

    class Late(DAQPBackend):
        name = "late_every_4_kept"
        calls = 0

        def solve(self, update, warm_start=None):
            res = super().solve(update, warm_start)
            type(self).calls += 1
            if type(self).calls % 4 == 0:
                clock[0] += 2_000_000
            return res

    register_backend(Late)
    try:
        ctrl = controller("mpc_ude", DS, backend=Late.name, fast_path=False, deadline_s=1e-3)
        ctrl.reset(Measurement(0.0, np.zeros(2), np.zeros(2)))
        for k in range(12):
            before = ctrl.plan
            ctrl.step(Measurement(k * 1e-3, np.array([0.002, 0.001]), np.array([0.01, -0.02])))
            assert ctrl.plan is not before  # every step applies its own plan, late or not
        rep = ctrl.report()["mpc"]
        assert rep["deadline_enforced"] is False and rep["deadline_misses"] == 0 and rep["deadline_overruns"] == 3
        assert "deadline" not in rep["statuses"]
    finally:
        BACKENDS.pop(Late.name, None)


def test_deadline_defaults_to_the_control_period():
    """``deadline_s = 0`` in the settings means the control period (1 ms in these tests)."""
    ctrl = controller("mpc", DS, deadline_s=0.0)
    assert ctrl.deadline_s == 1e-3
