"""A plant of your own: the LIPM behind an ankle actuator that lags, registered from Python.

What it shows
-------------
How to give the simulator a physics it does not ship. A plant is any object
with the hooks of :class:`fri_mpc.Plant` (``reset``, ``state``, ``advance``,
``fall_reason``, ``report`` and four attributes); it is registered under an
engine name with :func:`fri_mpc.register_plant`, together with a small typed
settings class whose fields become a configuration section of their own.
After that, ``{"plant": {"engine": "lipm_lag"}, "actuator_lag": {...}}`` runs
through :func:`fri_mpc.simulate` like any packaged engine, with every
controller, metric and log column.

The plant here is the exact LIPM (the ``lipm`` engine's own
:class:`~fri_mpc.plants.lipm.LIPMPlant`, reused) whose ankle torque reaches
the body through a first-order actuator: per control period ``T`` the torque
held is

    tau[k] = a tau[k-1] + (1 - a) u[k],     a = exp(-T / time_constant_s),

the sampled first-order lag of the command ``u`` (``a = 0`` for a zero time
constant: the command itself, so the run is the ``lipm`` engine's to the
bit). The controllers do not know about the lag: their model applies ``u``
at once. To the UDE the difference ``b (tau - u)`` is one more disturbance,
estimated along with ``d``; the script prints the FRI error of ``sfc`` and
``sfc_ude`` on the lagged plant, so you can see what the lag costs each.

Run it
------
::

    python examples/own_plant.py                       # paper scenario, 3 s, lag 0.02 s
    python examples/own_plant.py --lag 0.05 --duration 5

It exits with status 2 on a bad argument.
"""

import argparse
import math
import sys
from types import MappingProxyType
from typing import ClassVar

import numpy as np
from pydantic import Field

import fri_mpc
from fri_mpc.config import Settings
from fri_mpc.config.settings import real
from fri_mpc.plants import PlantContext, PlantStep
from fri_mpc.plants.lipm import LIPMPlant

ENGINE = "lipm_lag"
CONTROLLERS = ("sfc", "sfc_ude")


# no ``from __future__ import annotations`` in this file: pydantic reads the field types below when the class
# is made, and a loader that runs the file without listing it in sys.modules leaves it nowhere to look them up
class ActuatorLagSettings(Settings):
    """``[actuator_lag]``: the ankle actuator of the ``lipm_lag`` plant."""

    section: ClassVar[str] = "actuator_lag"

    time_constant_s: real(0.0, 1.0, unit="s") = Field(
        0.02, description="first-order lag of the ankle torque (0: the command reaches the body at once)")


class LaggedLIPM:
    """The exact LIPM whose held ankle torque follows the command through a first-order lag."""

    engine = ENGINE
    can_walk = True  # the LIPM follows any support schedule
    #: the torque still to come, command minus held torque, per axis
    extra_signals = MappingProxyType({"torque_lag_Nm": 2})

    def __init__(self, ctx: PlantContext) -> None:
        self._lipm = LIPMPlant.from_context(ctx)  # the ``lipm`` engine, built from the same context
        self._a = math.exp(-ctx.control_period_s / ctx.settings.time_constant_s) if ctx.settings.time_constant_s else 0.0
        self._held = np.zeros(2)

    @property
    def contact_name(self) -> str:
        return self._lipm.contact_name

    def reset(self, com_m, com_velocity_mps) -> None:
        self._lipm.reset(com_m, com_velocity_mps)
        self._held = np.zeros(2)

    def state(self):
        return self._lipm.state()

    def advance(self, time_s: float, torque_Nm) -> PlantStep:
        u = np.asarray(torque_Nm, dtype=float)
        self._held = self._a * self._held + (1.0 - self._a) * u
        step = self._lipm.advance(time_s, self._held)
        return step._replace(extra={"torque_lag_Nm": u - step.torque_applied_Nm})

    def fall_reason(self) -> str | None:
        return self._lipm.fall_reason()

    def report(self) -> dict:
        return {"actuator_lag_pole": self._a}


def register() -> None:
    """Make ``plant.engine = "lipm_lag"`` and its ``[actuator_lag]`` section known (again: harmless)."""
    fri_mpc.register_plant(ENGINE, ActuatorLagSettings, LaggedLIPM,
                           summary="the exact LIPM behind a first-order ankle actuator lag ([actuator_lag])")


def run(controller: str, lag_s: float, duration_s: float, engine: str = ENGINE) -> "fri_mpc.SimulationResult":
    """The paper scenario with ``controller`` on the lagged plant (or on ``engine``, e.g. ``"lipm"``)."""
    register()
    config = {"plant": {"engine": engine}, "controller": {"name": controller},
              "simulation": {"duration_s": duration_s}}
    if engine == ENGINE:
        config["actuator_lag"] = {"time_constant_s": lag_s}
    return fri_mpc.simulate("paper", {f"{sec}.{key}": v for sec, body in config.items() for key, v in body.items()})


def _number(low: float, high: float):
    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
        if not low <= v <= high:
            raise argparse.ArgumentTypeError(f"{v:g} is outside [{low:g}, {high:g}]")
        return v

    return parse


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--duration", type=_number(0.6, 3600.0), default=3.0, help="simulated time in s (default 3)")
    parser.add_argument("--lag", type=_number(0.0, 1.0), default=0.02, help="actuator time constant in s (default 0.02)")
    args = parser.parse_args(argv)
    print(f"paper scenario, {args.duration:g} s, ankle actuator lag {args.lag:g} s (engine {ENGINE!r})")
    print(f"  {'controller':<10} {'FRI RMS x [mm]':>15} {'FRI RMS y [mm]':>15}  outcome")
    for name in CONTROLLERS:
        m = run(name, args.lag, args.duration).metrics
        rms = [1e3 * m["axes"][axis]["fri_error_rms_m"] for axis in ("x", "y")]
        outcome = f"fell at {m['fall_time_s']:.2f} s" if m["fell"] else "stays up"
        print(f"  {name:<10} {rms[0]:15.4f} {rms[1]:15.4f}  {outcome}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
