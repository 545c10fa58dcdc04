"""The examples in examples/ run through the public API, briefly, and show what they claim.

Each example is loaded from its file (examples/ is not a package) and its
``main`` or its helpers are called with a short duration.
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

import fri_mpc

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def load(name: str):
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def quickstart():
    return load("quickstart")


@pytest.fixture(scope="module")
def own_robot():
    return load("own_robot")


@pytest.fixture(scope="module")
def compare():
    return load("compare_controllers")


# -- quickstart --------------------------------------------------------------


def test_quickstart_error_follows_the_closed_form_pointwise(quickstart):
    """After the 0.5 s transient the logged FRI error is the closed-form sinusoid to 5 % of its amplitude.

    The phasor is docs/formulation.md, section 6: the continuous CoM-error term
    (amplitude 6.45e-5 m) plus the sampled-data term d' T / (2 w2) (3.26e-5 m),
    9.69e-5 m in all. The transients are gone by 0.5 s (CoM poles at -40 1/s,
    filter pole at -20 1/s: e^(-10)); what remains (measured: about 2 % of the
    amplitude over [0.5, 1] s) is what the two-term closed form leaves out.
    """
    result = quickstart.run(1.0)
    t = result.log["time_s"]
    window = t >= 0.5
    error = result.log["reference_fri_m"][window] - result.log["fri_eq9_m"][window]
    predicted = quickstart.predicted_fri_error_m(t[window])
    amplitude = abs(quickstart.error_phasor()) * quickstart.PAPER["amplitude_mps2"]
    assert amplitude == pytest.approx(9.69e-5, rel=0.01)  # the sum above, by hand
    assert np.max(np.abs(error - predicted)) < 0.05 * amplitude


def test_quickstart_main_prints_a_ratio_near_one(quickstart, capsys):
    """main runs, prints both RMS values per axis, and their ratio is within 5 % of 1 (same closed form)."""
    assert quickstart.main(["--duration", "1.0"]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines() if line[:2] in ("x ", "y ")]
    assert len(rows) == 2
    for row in rows:
        assert float(row[-1]) == pytest.approx(1.0, abs=0.05)


@pytest.mark.parametrize("argv", [["--duration", "0"], ["--duration", "abc"], ["--duration", "0.5"], ["--nope"]])
def test_quickstart_refuses_bad_arguments(quickstart, argv):
    with pytest.raises(SystemExit) as exc:
        quickstart.main(argv)
    assert exc.value.code == 2


# -- own_robot ---------------------------------------------------------------


def test_own_robot_push_bound_matches_the_formula(own_robot):
    """58 kg, Zc = 0.814 m, edge 0.065 m, D = 0.2 s: m w2 edge / (1 - e^(-w D)) = 90.8 N (by hand)."""
    w2 = 9.81 / 0.814
    expected = 58.0 * w2 * 0.065 / (1.0 - math.exp(-math.sqrt(w2) * 0.2))
    assert own_robot.push_bound_N(own_robot.ROBOT, 0.2) == pytest.approx(expected, rel=1e-12)
    assert expected == pytest.approx(90.8, abs=0.1)


def test_own_robot_mpc_keeps_the_cop_on_the_sole_and_sfc_does_not(own_robot):
    """A push at 70 % of the bound: mpc_ude's demanded CoP stays on the sole, sfc_ude's leaves it.

    mpc_ude: the CoP is its decision variable, hard-constrained to the sole
    (docs/formulation.md, section 10), so it is on the sole to rounding.
    sfc_ude: its UDE cancels the push a = F / m, which by eq. (9) takes a CoP
    offset a / w2 (0.091 m here) once dhat has converged (1 - e^(-D / tau) = 98 %
    of a by the end of the 0.2 s push); the sole's edge is at 0.065 m, so it
    demands at least half of that excess, 0.5 (0.98 a / w2 - 0.065) = 0.012 m, outside.
    """
    out = own_robot.run(duration_s=1.0, push_fraction=0.7, push_duration_s=0.2, contact="ideal")
    robot = own_robot.ROBOT
    w2 = 9.81 / robot["com_height_m"]
    a = out["_push_N"] / robot["mass_kg"]
    excess_m = a / w2 * (1.0 - math.exp(-0.2 / 0.05)) - 0.065
    assert excess_m > 0.02
    assert out["mpc_ude"]["support"]["cop_outside_max_m"] <= 1e-9
    assert out["sfc_ude"]["support"]["cop_outside_max_m"] >= 0.5 * excess_m


def test_own_robot_main_runs(own_robot, capsys):
    assert own_robot.main(["--duration", "0.8", "--push-duration", "0.1"]) == 0
    out = capsys.readouterr().out
    assert "mpc_ude" in out and "keeps the CoP on the sole" in out


@pytest.mark.parametrize(
    "argv",
    [["--contact", "soft"], ["--push-fraction", "-1"], ["--duration", "0.4"], ["--push-duration", "x"]],
)
def test_own_robot_refuses_bad_arguments(own_robot, argv):
    with pytest.raises(SystemExit) as exc:
        own_robot.main(argv)
    assert exc.value.code == 2


# -- compare_controllers -----------------------------------------------------


def _window_rms(phasor: complex, phase_rad: float, t: np.ndarray) -> float:
    """RMS over ``t`` of ``Im(phasor 2 e^{j (t + phase)})``: a steady error to d = 2 sin(t + phase)."""
    return float(np.sqrt(np.mean(np.imag(phasor * 2.0 * np.exp(1j * (t + phase_rad))) ** 2)))


def test_compare_table_shows_what_the_ude_buys(compare):
    """paper_unbounded, 1 s: the ratio of sfc's FRI RMS to sfc_ude's matches the closed forms within 5 %.

    Closed forms at 1 rad/s (docs/formulation.md, sections 4 and 6), per unit of d:
    sfc ``-(1 + 1/w2) / (s^2 + Kd s + Kp)`` (1.29 mm for A = 2, nearly in phase
    with -d); sfc_ude ``-[(1 + 1/w2) (1 - Gf) / (s^2 + Kd s + Kp) + s T / (2 w2)]``
    (0.0969 mm, about 94 degrees behind). Over the short window [0.5, 1] s the RMS
    of each sinusoid depends on its phase, so the expected ratio is computed on that
    window: 11.1 on x (d = 2 sin t), 16.0 on y (d = 2 cos t), both far above 1.
    """
    rows = compare.run_table("paper_unbounded", ["sfc", "sfc_ude"], 1.0)
    m = {row["controller"]: row["metrics"] for row in rows}
    w2, T, tau, kp, kd, s = 9.81 / 0.32, 1e-3, 0.05, 1600.0, 80.0, 1j
    com_loop = 1.0 / (s * s + kd * s + kp)
    p_sfc = -(1.0 + 1.0 / w2) * com_loop
    p_ude = -((1.0 + 1.0 / w2) * com_loop * (1.0 - 1.0 / (1.0 + tau * s)) + s * T / (2.0 * w2))
    t = np.arange(500, 1001) * 1e-3  # the metrics window at the 1 ms control period
    for axis, phase in (("x", 0.0), ("y", math.pi / 2)):
        expected = _window_rms(p_sfc, phase, t) / _window_rms(p_ude, phase, t)
        ratio = m["sfc"]["axes"][axis]["fri_error_rms_m"] / m["sfc_ude"]["axes"][axis]["fri_error_rms_m"]
        assert expected > 10.0
        assert ratio == pytest.approx(expected, rel=0.05), (axis, ratio, expected)
    table = compare.format_table(rows)
    assert len(table.splitlines()) == 2 + len(rows)


def test_compare_main_writes_the_figure(compare, tmp_path, capsys):
    out = tmp_path / "compare.png"
    argv = ["--scenario", "paper_unbounded", "--controllers", "sfc,sfc_ude", "--duration", "0.6", "--plot", str(out)]
    assert compare.main(argv) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "sfc_ude" in capsys.readouterr().out


@pytest.mark.parametrize("argv", [["--controllers", "sfc,nope"], ["--controllers", ","], ["--duration", "-1"]])
def test_compare_refuses_bad_arguments(compare, argv):
    with pytest.raises(SystemExit) as exc:
        compare.main(argv)
    assert exc.value.code == 2


def test_compare_refuses_an_unknown_scenario_with_exit_code_2(compare, capsys):
    assert compare.main(["--scenario", "no_such_scenario", "--controllers", "sfc", "--duration", "0.6"]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "no_such_scenario" in err


# -- own_plant ---------------------------------------------------------------


@pytest.fixture(scope="module")
def own_plant():
    from fri_mpc.plants.registry import PLANTS

    module = load("own_plant")
    yield module
    PLANTS.pop(module.ENGINE, None)  # leave the registry as the other tests expect it


def test_own_plant_with_zero_lag_is_the_lipm_engine_bit_for_bit(own_plant):
    """A zero time constant makes the held torque the command itself (a = 0), so every state is the lipm engine's."""
    lagged = own_plant.run("sfc_ude", 0.0, 1.0)
    exact = own_plant.run("sfc_ude", 0.0, 1.0, engine="lipm")
    assert lagged.metrics["engine"] == own_plant.ENGINE and exact.metrics["engine"] == "lipm"
    assert np.array_equal(lagged.log["com_m"], exact.log["com_m"])
    assert np.array_equal(lagged.log["torque_applied_Nm"], exact.log["torque_applied_Nm"])
    assert np.max(np.abs(lagged.log["torque_lag_Nm"])) == 0.0


def test_own_plant_holds_the_first_order_lag_of_the_command(own_plant):
    """tau[k] = a tau[k-1] + (1 - a) u[k] with a = exp(-T / 0.02 s), from the logged command and applied torque."""
    res = own_plant.run("sfc_ude", 0.02, 1.0)
    u, tau = res.log["torque_demanded_Nm"], res.log["torque_applied_Nm"]
    a = math.exp(-1e-3 / 0.02)
    assert res.metrics["actuator_lag_pole"] == pytest.approx(a, rel=1e-15)
    assert res.config["actuator_lag"].time_constant_s == 0.02
    np.testing.assert_allclose(tau[0], (1 - a) * u[0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(tau[1:], a * tau[:-1] + (1 - a) * u[1:], rtol=0, atol=1e-12)
    np.testing.assert_allclose(res.log["torque_lag_Nm"], u - tau, rtol=0, atol=1e-15)
    assert np.max(np.abs(u - tau)) > 1e-3  # the lag is there to see


def test_own_plant_main_prints_both_controllers(own_plant, capsys):
    assert own_plant.main(["--duration", "0.8"]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines() if line.strip().startswith("sfc")]
    assert [r[0] for r in rows] == ["sfc", "sfc_ude"] and all(r[-2:] == ["stays", "up"] for r in rows)


def test_explain_lists_the_section_of_a_plant_registered_from_python(own_plant):
    """fri_mpc.explain() shows [actuator_lag] with its key, default, unit and range once the plant is registered."""
    from fri_mpc.plants.registry import PLANTS

    assert own_plant.ENGINE in PLANTS  # the fixture loaded the example, which registers its plant
    lines = fri_mpc.explain().splitlines()
    at = lines.index("[actuator_lag]")
    key = lines[at + 1]
    # the example's field: time_constant_s = 0.02 in [s], real in [0, 1]
    assert key.strip().startswith("time_constant_s = 0.02") and "[s]" in key and "first-order lag" in key
    assert lines.index("[mujoco]") < at  # after the built-in sections
    entry = PLANTS.pop(own_plant.ENGINE)
    try:
        assert "[actuator_lag]" not in fri_mpc.explain().splitlines()  # read from the registry, not remembered
    finally:
        PLANTS[own_plant.ENGINE] = entry


@pytest.mark.parametrize("argv", [["--lag", "-0.1"], ["--lag", "x"], ["--duration", "0.1"]])
def test_own_plant_refuses_bad_arguments(own_plant, argv):
    with pytest.raises(SystemExit) as exc:
        own_plant.main(argv)
    assert exc.value.code == 2
