"""Quickstart: the paper's scenario through the Python API, checked against a closed form.

What it shows
-------------
One call, ``fri_mpc.simulate("paper", overrides)``, runs the seed paper's
scenario (NAO on the LIPM, the robust SFC with a first-order UDE, ``d_x = 2 sin
t``, ``d_y = 2 cos t``; paper Table I) and returns the metrics (the dict that
``fri-mpc run`` writes to metrics.json) and the per-step log (signal name ->
numpy array). The script prints the RMS of the FRI tracking error on each axis
beside the value predicted in closed form (docs/formulation.md, section 6 (The
sampled-data FRI error)): in steady state the error is a sinusoid whose
phasor, for ``d = A e^{j om t}``, is

    P = -[(1 + om^2 / w2) (1 - Gf(j om)) / ((j om)^2 + Kd j om + Kp) + j om T / (2 w2)] A

with ``Gf = 1 / (1 + tau s)`` the UDE filter, ``Kp``, ``Kd`` the PD gains
from the settling time and damping, ``w2 = g / Zc`` and ``T`` the control
period. The first term is the continuous loop (the CoM error driven by the
estimation error, seen through eq. (9)); the second is the sampled-data term
of a held CoP.

Run it
------
::

    python examples/quickstart.py                 # the paper's 10 s
    python examples/quickstart.py --duration 2.0  # shorter

It exits with status 2 on a bad argument.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

import fri_mpc

#: the numbers of paper Table I that enter the closed form; they are also passed
#: to the simulation as overrides, so the two always describe the same run
PAPER = {
    "mass_kg": 5.18,
    "com_height_m": 0.32,
    "gravity_mps2": 9.81,
    "settling_time_s": 0.1,
    "damping_ratio": 1.0,
    "time_constant_s": 0.05,
    "control_period_s": 1e-3,
    "amplitude_mps2": 2.0,
    "frequency_radps": 1.0,
}
#: d_x = A sin(t), d_y = A sin(t + pi/2) = A cos(t)
PHASES_RAD = (0.0, math.pi / 2)


def overrides(duration_s: float) -> dict:
    """Dotted-key overrides that pin every number the closed form uses."""
    p = PAPER
    return {
        "simulation.duration_s": duration_s,
        "simulation.control_period_s": p["control_period_s"],
        "plant.mass_kg": p["mass_kg"],
        "plant.com_height_m": p["com_height_m"],
        "plant.gravity_mps2": p["gravity_mps2"],
        "plant.contact": "ideal",
        "controller.name": "sfc_ude",
        "controller.settling_time_s": [p["settling_time_s"]] * 2,
        "controller.damping_ratio": [p["damping_ratio"]] * 2,
        "estimator.filter": "first_order",
        "estimator.time_constant_s": [p["time_constant_s"]] * 2,
        "disturbance.sine_amplitude_mps2": [p["amplitude_mps2"]] * 2,
        "disturbance.sine_frequency_radps": [p["frequency_radps"]] * 2,
        "disturbance.sine_phase_rad": list(PHASES_RAD),
    }


def error_phasor() -> complex:
    """Steady FRI-error phasor per unit disturbance amplitude, in [m / (m/s^2)].

    The FRI error is ``Im(P A e^{j (om t + phase)})`` on each axis.
    """
    p = PAPER
    w2 = p["gravity_mps2"] / p["com_height_m"]
    zeta, ts = p["damping_ratio"], p["settling_time_s"]
    wn = 4.0 / (zeta * ts)  # docs/formulation.md, section 4 (The state-feedback controller)
    kp, kd = wn * wn, 2.0 * zeta * wn
    s = 1j * p["frequency_radps"]
    tau, T = p["time_constant_s"], p["control_period_s"]
    estimation_error = 1.0 - 1.0 / (1.0 + tau * s)  # (d - dhat) / d
    com_loop = 1.0 / (s * s + kd * s + kp)  # e / (dhat - d)
    continuous = (1.0 - s * s / w2) * com_loop * estimation_error  # e_f = e - edd / w2
    sampled = s * T / (2.0 * w2)  # d' T / (2 w2)
    return -(continuous + sampled)


def predicted_fri_error_m(time_s: np.ndarray) -> np.ndarray:
    """Closed-form steady FRI error ``fri_des - fri``, shape ``(n, 2)``, in [m]."""
    P = error_phasor() * PAPER["amplitude_mps2"]
    om = PAPER["frequency_radps"]
    t = np.asarray(time_s, dtype=float)
    return np.column_stack([np.imag(P * np.exp(1j * (om * t + ph))) for ph in PHASES_RAD])


def run(duration_s: float):
    """The paper's run through the public API; returns the SimulationResult."""
    return fri_mpc.simulate("paper", overrides(duration_s))


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return value


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--duration", type=_positive_float, default=10.0, help="simulated time in s (default 10)")
    args = parser.parse_args(argv)
    if args.duration <= 0.6:
        parser.error("--duration must exceed the 0.5 s transient of the metrics window (e.g. 1.0)")

    result = run(args.duration)
    metrics, log = result.metrics, result.log
    t = log["time_s"]
    start_s = metrics["window_s"][0]
    window = t >= start_s
    predicted = predicted_fri_error_m(t[window])
    amplitude = abs(error_phasor()) * PAPER["amplitude_mps2"]

    print(f"paper scenario, sfc_ude, {args.duration:g} s; error window from {start_s:g} s")
    print(f"closed-form amplitude of the FRI error: {1e3 * amplitude:.4f} mm")
    print(f"{'axis':<5} {'measured RMS [mm]':>18} {'closed-form RMS [mm]':>21} {'ratio':>7}")
    for i, axis in enumerate("xy"):
        measured = metrics["axes"][axis]["fri_error_rms_m"]
        expected = float(np.sqrt(np.mean(predicted[:, i] ** 2)))
        print(f"{axis:<5} {1e3 * measured:>18.4f} {1e3 * expected:>21.4f} {measured / expected:>7.3f}")
    print("fell" if metrics["fell"] else "did not fall", "| largest demanded CoP outside the NAO sole:",
          f"{1e3 * metrics['support']['cop_outside_max_m']:.1f} mm (ideal contact: the paper never looks at the foot)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
