"""A robot of your own: mass, CoM height and sole polygon from a dict, pushed sideways.

What it shows
-------------
How to describe a robot that is not the NAO: its mass, its CoM height and the
polygon of its sole (in the ankle frame, counter-clockwise or not, convex)
go into an ordinary dict that ``fri_mpc.simulate`` validates exactly like a
TOML file. The script pushes the robot sideways with a rectangular force
sized as a fraction of the closed-form capture bound of that sole
(docs/formulation.md, section 9 (Capture bounds)),

    F_max = m w2 edge / (1 - e^{-w D}),     w2 = g / Zc,  w = sqrt(w2),

``edge`` the sole's extent in the push direction and ``D`` the push
duration, then runs the paper's robust SFC (``sfc_ude``, which never looks at
the foot) and the constrained MPC (``mpc_ude``) and prints, for each, whether
the demanded centre of pressure stayed on the sole (the foot stayed flat),
how far it left it, and whether the robot fell.

The default robot is adult-sized, with HRP-2's published mass and CoM height:
58 kg (K. Kaneko et al., "Humanoid robot HRP-2", ICRA 2004) and a constant
CoM height of 0.814 m (S. Kajita et al., "Biped walking pattern generation by
using preview control of zero-moment point", ICRA 2003, the paper's ref. [5]).
The sole is an illustrative adult-sized rectangle, 0.24 m by 0.13 m with the
ankle 0.10 m from the heel; it is not a published HRP-2 dimension: replace
all three with your robot's numbers.

Run it
------
::

    python examples/own_robot.py                       # 3 s, push at 70 % of the bound, rigid sole
    python examples/own_robot.py --push-fraction 1.2   # beyond what ankle torque can absorb
    python examples/own_robot.py --contact ideal --duration 1.0

It exits with status 2 on a bad argument.
"""

from __future__ import annotations

import argparse
import math
import sys

import fri_mpc

#: the robot: mass in kg, constant CoM height in m, sole vertices in m (ankle frame)
ROBOT = {
    "name": "adult-sized humanoid (HRP-2 mass and CoM height)",
    "mass_kg": 58.0,
    "com_height_m": 0.814,
    "sole_vertices_m": [[-0.10, -0.065], [0.14, -0.065], [0.14, 0.065], [-0.10, 0.065]],
}
GRAVITY_MPS2 = 9.81
CONTROLLERS = ("sfc_ude", "mpc_ude")
PUSH_START_S = 0.3
PUSH_DIRECTION_RAD = math.pi / 2  # +y: sideways, towards the sole's lateral edge
#: a demanded CoP closer to the sole than this counts as on it, in [m]
ON_SOLE_TOL_M = 1e-9


def push_bound_N(robot: dict, duration_s: float) -> float:
    """Largest sideways push of ``duration_s`` the sole can absorb from rest, in [N] (section 9)."""
    w2 = GRAVITY_MPS2 / robot["com_height_m"]
    edge_m = max(v[1] for v in robot["sole_vertices_m"])  # the +y extent from the ankle
    return robot["mass_kg"] * w2 * edge_m / (-math.expm1(-math.sqrt(w2) * duration_s))


def config(robot: dict, push_N: float, push_duration_s: float, duration_s: float, contact: str) -> dict:
    """The whole scenario as a dict, keyed like a TOML configuration."""
    return {
        "plant": {
            "mass_kg": robot["mass_kg"],
            "com_height_m": robot["com_height_m"],
            "gravity_mps2": GRAVITY_MPS2,
            "contact": contact,
        },
        "simulation": {"duration_s": duration_s},
        # stand still: the eq.-(10) reference with C1 = C2 = 0 is the origin
        "reference": {"kind": "paper", "c1_m": [0.0, 0.0], "c2_m": [0.0, 0.0]},
        "disturbance": {
            "push_force_N": push_N,
            "push_direction_rad": PUSH_DIRECTION_RAD,
            "push_start_s": PUSH_START_S,
            "push_duration_s": push_duration_s,
        },
        "support": {"kind": "polygon", "vertices_m": robot["sole_vertices_m"]},
        "controller": {"name": CONTROLLERS[0]},
    }


def run(robot: dict = ROBOT, push_fraction: float = 0.7, push_duration_s: float = 0.2, duration_s: float = 3.0,
        contact: str = "rigid_foot", controllers=CONTROLLERS) -> dict:
    """Simulate each controller; returns ``{name: metrics}`` plus the push under ``"_push_N"``."""
    push_N = push_fraction * push_bound_N(robot, push_duration_s)
    cfg = config(robot, push_N, push_duration_s, duration_s, contact)
    out = {"_push_N": push_N}
    for name in controllers:
        out[name] = fri_mpc.simulate(cfg, {"controller.name": name}).metrics
    return out


def _number(low: float, high: float):
    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not (math.isfinite(value) and low < value <= high):
            raise argparse.ArgumentTypeError(f"expected a number in ({low:g}, {high:g}], got {text!r}")
        return value

    return parse


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--duration", type=_number(0.0, 3600.0), default=3.0, help="simulated time in s (default 3)")
    parser.add_argument("--push-fraction", type=_number(0.0, 10.0), default=0.7,
                        help="push force as a fraction of the closed-form bound (default 0.7)")
    parser.add_argument("--push-duration", type=_number(0.0, 10.0), default=0.2, help="push duration in s (default 0.2)")
    parser.add_argument("--contact", choices=("rigid_foot", "ideal"), default="rigid_foot",
                        help="rigid_foot: the sole limits the CoP (default); ideal: any CoP is applied")
    args = parser.parse_args(argv)
    if args.duration <= PUSH_START_S + args.push_duration:
        parser.error(f"--duration must exceed the end of the push ({PUSH_START_S + args.push_duration:g} s)")

    r = ROBOT
    bound = push_bound_N(r, args.push_duration)
    print(f"{r['name']}: m = {r['mass_kg']:g} kg, Zc = {r['com_height_m']:g} m, sole {r['sole_vertices_m']}")
    print(f"capture bound for a {args.push_duration:g} s sideways push: {bound:.1f} N; "
          f"pushing with {args.push_fraction * bound:.1f} N at {PUSH_START_S:g} s, contact = {args.contact}")
    results = run(r, args.push_fraction, args.push_duration, args.duration, args.contact)
    for name in CONTROLLERS:
        m = results[name]
        outside_m = m["support"]["cop_outside_max_m"]
        on_sole = outside_m <= ON_SOLE_TOL_M
        verdict = "keeps the CoP on the sole" if on_sole else f"demands a CoP up to {outside_m:.3f} m off the sole"
        fell = f"fell at {m['fall_time_s']:.2f} s" if m["fell"] else "stays up"
        print(f"  {name:<8} {verdict}; {fell}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
