"""Speed and time-step convergence of the MuJoCo plant (issue 13).

Speed: 10 s at 1 kHz of the paper's double-support scenario (NAO soles,
``d = (sin t, cos t)`` m/s^2) under an SFC + UDE law written here
(paper eqs. (15)-(16) with a first-order UDE on the velocity increment), on
the MuJoCo plant (the ``[mujoco]`` defaults, without the no-slip pass
(:data:`NO_NOSLIP`) while the defaults have one, and with ``--with-05ms`` the
0.5 ms step :data:`STEP_05MS`) and on the exact LIPM map; then
the same through ``simulate()`` with the registered ``sfc_ude``
(:func:`fri_mpc.bench.engines.engine_speed`). Every engine runs in
alternation, ``--repeats`` times; the figures are medians (on a shared
machine the steadier figure), with the cost of one ``mj_step`` timed alone.

Convergence: the figures of the cross-validation tests at each setting's
step and at half of it, with the change against a tolerance of a tenth of
each test's bound (CoM RMS vs LIPM: 10 um; measured CoP error: 0.05 mm; tip
onset: 0.4 mm of the 4 mm window); and the closed-loop figures the engine
comparison reports (``fri_mpc.bench.engines``) for paper_double_support with
sfc, sfc_ude and mpc_ude, both ankle heights, against
:data:`CLOSED_LOOP_TOLERANCES`.

Run: ``python benchmarks/mujoco_speed.py [--quick] [--repeats N] [--speed-only] [--with-05ms]``
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from pathlib import Path

import mujoco
import numpy as np

from fri_mpc.arguments import OneLineParser, check_number
from fri_mpc.config import PlantSettings
from fri_mpc.config.settings import MujocoSettings
from fri_mpc.disturbance import Disturbance
from fri_mpc.errors import ConfigError
from fri_mpc.model import LIPMParameters, discretise, ground_cop_from_torque
from fri_mpc.plants.mujoco import MujocoPlant
from fri_mpc.support import nao_double_support, nao_sole

PARAMS = LIPMParameters.from_settings(PlantSettings())
T = 0.001
KP, KD = 1600.0, 80.0
UDE_TIME_CONSTANT_S = 0.01


class InlineSfcUde:
    """u = (-w2 x + v - dhat) / b; dhat first-order filtered from the velocity the exact map mispredicts."""

    def __init__(self, params: LIPMParameters, period_s: float, ref_m) -> None:
        self.p, self.T, self.ref = params, period_s, np.asarray(ref_m, dtype=float)
        self.lipm = discretise(params, period_s)
        self.dhat = np.zeros(2)
        self.v_pred = None
        self.alpha = period_s / (UDE_TIME_CONSTANT_S + period_s)

    def step(self, x, v):
        if self.v_pred is not None:
            d_meas = (v - self.v_pred) / (self.lipm.Ed[1])  # Ed[1] ~ T: velocity gain of a held d
            self.dhat += self.alpha * (d_meas - self.dhat)
        w = KP * (self.ref - x) - KD * v
        u = (-self.p.omega2 * x + w - self.dhat) / self.p.torque_gain
        self.v_pred = self.lipm.Ad[1, 0] * x + self.lipm.Ad[1, 1] * v + self.lipm.Bd[1] * u
        return u


#: no no-slip pass (about a fifth of an mj_step), the sole held by the friction impedance ratio alone
#: (mujoco.friction_impratio): the defaults since they passed every tolerance below; timed and checked
#: beside the defaults only if the defaults change back
NO_NOSLIP = {"noslip_iterations": 0}
#: a 0.5 ms physics step (two per 1 ms period instead of four): the contact keeps eight steps per time
#: constant (4 ms, the settings' rule) and its impedance 0.999 (default 0.99) cuts the rest penetration
#: tenfold; the leg correction keeps wn * h = 0.01 (20 rad/s). Measured, not adopted: while the foot
#: rolls on two heel corners before a fall, its FRI RMS moves by more than the tolerance when the step
#: is halved (``--with-05ms`` adds it to every table)
STEP_05MS = {"timestep_s": 0.0005, "contact_timeconst_s": 0.004, "leg_natural_frequency_radps": 20.0,
             "contact_impedance": 0.999}
WITH_05MS = False


def settings_variants() -> dict[str, MujocoSettings]:
    """The defaults; no no-slip pass unless the defaults have none; the 0.5 ms step if asked for."""
    out = {"defaults": MujocoSettings()}
    for name, changes, wanted in (("no noslip", NO_NOSLIP, True), ("0.5 ms step", STEP_05MS, WITH_05MS)):
        variant = MujocoSettings(**{**out["defaults"].model_dump(), **changes})
        if wanted and variant != out["defaults"]:
            out[name] = variant
    return out


def _overrides(settings: MujocoSettings) -> list[str]:
    """``mujoco.*`` config overrides that differ from the defaults."""
    base = MujocoSettings().model_dump()
    return [f"mujoco.{k}={v!r}" for k, v in settings.model_dump().items() if base[k] != v]


def _mujoco_loop(settings: MujocoSettings, dist, polygon, n: int):
    plant = MujocoPlant(PARAMS, polygon, dist, T, settings)
    plant.reset(np.zeros(2), np.zeros(2))
    law = InlineSfcUde(PARAMS, T, np.zeros(2))
    per_step = np.empty(n)
    tilt = 0.0
    t_start = time.perf_counter()
    for k in range(n):
        t0 = time.perf_counter()
        st = plant.state()
        step = plant.advance(k * T, law.step(st.com_m, st.com_velocity_mps))
        per_step[k] = time.perf_counter() - t0
        tilt = max(tilt, step.extra["foot_tilt_rad"])
    return time.perf_counter() - t_start, per_step, tilt, plant.fall_reason()


def _lipm_loop(dist, n: int):
    lipm = discretise(PARAMS, T)
    law = InlineSfcUde(PARAMS, T, np.zeros(2))
    s = np.zeros((2, 2))
    per_step = np.empty(n)
    t_start = time.perf_counter()
    for k in range(n):
        t0 = time.perf_counter()
        u = law.step(s[0], s[1])
        s = lipm.Ad @ s + np.outer(lipm.Bd, u) + np.outer(lipm.Ed, dist.value(k * T + T / 2))
        per_step[k] = time.perf_counter() - t0
    return time.perf_counter() - t_start, per_step


def mj_step_cost_us(settings: MujocoSettings, n: int = 4000) -> float:
    """Wall time of one ``mj_step`` on the settled double-support model, in [us] (one batched call of n steps)."""
    plant = MujocoPlant(PARAMS, nao_double_support(), Disturbance(), T, settings)
    d = mujoco.MjData(plant.model)
    d.qpos[:], d.qvel[:], d.ctrl[:] = plant.data.qpos, plant.data.qvel, plant.data.ctrl
    mujoco.mj_step(plant.model, d, 200)
    t0 = time.perf_counter()
    mujoco.mj_step(plant.model, d, n)
    return (time.perf_counter() - t0) / n * 1e6


def speed(duration_s: float, repeats: int) -> None:
    """Real-time factors of the plant loop and of fri_mpc's simulate(), MuJoCo against LIPM, medians of repeats."""
    # amplitude 1 m/s^2: the UDE-compensated CoP circles d / w2 = 33 mm about the ankle midpoint,
    # inside the hull; at the paper's 2 m/s^2 it would pass the heel (x = -47 mm) and tip the foot
    dist = Disturbance.paper(1.0)
    polygon = nao_double_support()
    n = int(round(duration_s / T))
    variants = settings_variants()
    walls = {name: [] for name in (*variants, "lipm")}
    periods = {name: [] for name in walls}
    tilts, falls, costs = {}, {}, {name: [] for name in variants}
    for _ in range(repeats):  # in alternation: every engine sees the same machine load
        for name, settings in variants.items():
            wall, per_step, tilts[name], falls[name] = _mujoco_loop(settings, dist, polygon, n)
            walls[name].append(wall)
            periods[name].append(np.median(per_step))
            costs[name].append(mj_step_cost_us(settings))
        wall, per_step = _lipm_loop(dist, n)
        walls["lipm"].append(wall)
        periods["lipm"].append(np.median(per_step))
    lipm_wall = float(np.median(walls["lipm"]))
    print(f"speed: {duration_s:g} s at 1 kHz, double support, d = (sin t, cos t) m/s^2, inline SFC+UDE, "
          f"median of {repeats} runs in alternation")
    for name in walls:
        wall = float(np.median(walls[name]))
        line = (f"  {name:12s} real-time factor {duration_s / wall:6.1f}x  per period p50 "
                f"{np.median(periods[name]) * 1e6:6.1f} us")
        if name != "lipm":
            steps = round(T / variants[name].timestep_s)
            cost = float(np.median(costs[name]))
            line += (f"  mj_step {cost:5.2f} us x {steps} = {cost * steps:5.1f} us  wall / lipm {wall / lipm_wall:5.2f}"
                     f"  max tilt {math.degrees(tilts[name]):.4f} deg  fall: {falls[name]}")
        print(line)

    from fri_mpc.bench.engines import engine_speed
    from fri_mpc.bench.runner import Scenario
    from fri_mpc.resources import scenario_paths

    scenario = Scenario.from_file(Path(scenario_paths()["paper_double_support"]))
    print(f"simulate(): sfc_ude, paper_double_support at 1 m/s^2, 10 s at 1 kHz (fri_mpc.bench.engines.engine_speed), "
          f"median of {repeats}")
    for name, settings in variants.items():
        sp = engine_speed(scenario, repeats, _overrides(settings))
        print(f"  {name:12s} mujoco {sp['mujoco']['real_time_factor']:6.1f}x (best {sp['mujoco']['best_real_time_factor']:.1f}x)"
              f"  lipm {sp['lipm']['real_time_factor']:6.1f}x (best {sp['lipm']['best_real_time_factor']:.1f}x)"
              f"  mujoco / lipm wall time {sp['mujoco_over_lipm_wall_time']:.2f}  fell: {sp['mujoco']['fell']}")


def _sfc(x, v, ref, ref_v=0.0):
    return (-PARAMS.omega2 * x + KP * (ref - x) + KD * (ref_v - v)) / PARAMS.torque_gain


def figures(settings: MujocoSettings, ankle_height_m: float, duration_s: float) -> dict:
    """The three cross-validation figures at these settings and ankle height [m]."""
    out = {}
    params = dataclasses.replace(PARAMS, ankle_height_m=ankle_height_m)
    # (1) CoM RMS vs the exact LIPM, flat foot, paper disturbance at 0.5 m/s^2
    dist = Disturbance.paper(0.5)
    plant = MujocoPlant(params, nao_sole(), dist, T, settings)
    # the exact map of the torque form: with the ankle h_a up, xdd = g x / L + u / (m L) + d, L = Zc - h_a
    lipm = discretise(params, T, form="torque")
    x0 = np.array([0.02, 0.0])
    plant.reset(x0, np.zeros(2))
    s = np.array([x0, np.zeros(2)])
    err, cop_err, tilt = [], 0.0, 0.0
    m, m_f = PARAMS.mass_kg, settings.foot_mass_kg
    x_f = plant.foot_com_m
    for k in range(int(round(duration_s / T))):
        st = plant.state()
        u = _sfc(st.com_m, st.com_velocity_mps, x0)
        step = plant.advance(k * T, u)
        s = lipm.Ad @ s + np.outer(lipm.Bd, _sfc(s[0], s[1], x0)) + np.outer(lipm.Ed, dist.value(k * T + T / 2))
        err.append(plant.state().com_m - s[0])
        p_d = ground_cop_from_torque(params, u, st.com_m)
        cop_err = max(cop_err, float(np.max(np.abs(step.extra["cop_measured_m"] - (m * p_d + m_f * x_f) / (m + m_f)))))
        tilt = max(tilt, step.extra["foot_tilt_rad"])
    out["com_rms_vs_lipm_m"] = float(np.sqrt(np.mean(np.sum(np.square(err), axis=1))))
    out["cop_error_max_m"] = cop_err
    out["tilt_max_flat_rad"] = tilt
    # (3) tip onset: demanded CoP beyond the front edge when the tilt passes 0.5 deg
    plant = MujocoPlant(params, nao_sole(), Disturbance(), T, settings)
    edge, rate = 0.110, 0.005
    start = np.array([0.104, 0.0])
    plant.reset(start, np.zeros(2))
    onset = float("nan")
    for k in range(int(0.010 / rate / T)):
        st = plant.state()
        ref = start + np.array([rate * k * T, 0.0])
        u = _sfc(st.com_m, st.com_velocity_mps, ref, np.array([rate, 0.0]))
        step = plant.advance(k * T, u)
        if step.extra["foot_tilt_rad"] > math.radians(0.5):
            onset = float(ground_cop_from_torque(params, u, st.com_m)[0]) - edge
            break
    out["tip_onset_beyond_edge_m"] = onset
    # rest tilt: CoM above the ankle, 31.5 mm behind the sole centroid, zero torque
    plant = MujocoPlant(params, nao_sole(), Disturbance(), T, settings)
    for k in range(200):
        plant.advance(k * T, np.zeros(2))
    out["rest_tilt_rad"] = plant.foot_tilt_rad()
    return out


TOLERANCES = {"com_rms_vs_lipm_m": 10e-6, "cop_error_max_m": 0.05e-3, "tip_onset_beyond_edge_m": 0.4e-3}


def convergence(duration_s: float) -> None:
    for name, base in settings_variants().items():
        half = MujocoSettings(**{**base.model_dump(), "timestep_s": base.timestep_s / 2})
        for h_a in (0.0, 0.045):
            a, b = figures(base, h_a, duration_s), figures(half, h_a, duration_s)
            print(f"convergence ({name}), ankle height {h_a:g} m: timestep {base.timestep_s * 1e3:g} ms vs "
                  f"{half.timestep_s * 1e3:g} ms (flat-foot run {duration_s:g} s)")
            print(f"  {'figure':32s} {'default':>10s} {'half step':>10s} {'change':>10s} {'tolerance':>10s}  ok")
            for key in ("com_rms_vs_lipm_m", "cop_error_max_m", "tip_onset_beyond_edge_m", "tilt_max_flat_rad",
                        "rest_tilt_rad"):
                unit, scale = ("um", 1e6) if key.endswith("_m") else ("mdeg", 1e3 * 180 / math.pi)
                change = abs(a[key] - b[key])
                tol = TOLERANCES.get(key)
                ok = "-" if tol is None else ("yes" if change <= tol else "NO")
                tol_s = "-" if tol is None else f"{tol * scale:.2f}"
                print(f"  {key + ' [' + unit + ']':32s} {a[key] * scale:10.3f} {b[key] * scale:10.3f} "
                      f"{change * scale:10.3f} {tol_s:>10s}  {ok}")


#: closed-loop figures of the engine comparison and their convergence tolerances (half step vs default):
#: FRI RMS as the flat-foot CoM check (10 um), tilt 0.01 deg (1/50 of the rotation threshold), times 5 ms
CLOSED_LOOP_TOLERANCES = {"fri_error_rms_x_m": 10e-6, "fri_error_rms_y_m": 10e-6, "foot_tilt_max_deg": 0.01,
                          "foot_rotation_time_s": 0.005, "fall_time_s": 0.005}


def closed_loop_convergence(duration_s: float) -> None:
    """The engine-comparison figures of paper_double_support (sfc, sfc_ude, mpc_ude) at each setting and half its step."""
    from fri_mpc.build import build_run
    from fri_mpc.config import load_config
    from fri_mpc.resources import scenario_paths

    path = scenario_paths()["paper_double_support"]
    for name, settings in settings_variants().items():
        step = settings.timestep_s
        for h_a in (0.0, 0.045):
            print(f"closed-loop convergence ({name}), paper_double_support on MuJoCo, ankle height {h_a:g} m, "
                  f"{duration_s:g} s: timestep {step * 1e3:g} ms vs {step * 1e3 / 2:g} ms")
            print(f"  {'controller':10s} {'figure':24s} {'default':>10s} {'half step':>10s} {'change':>10s} "
                  f"{'tolerance':>10s}  ok")
            for ctl in ("sfc", "sfc_ude", "mpc_ude"):
                figs = []
                for h in (step, step / 2):
                    # enforce_deadline=false: every MPC solve finishes, so the figures do not depend on the
                    # machine's load (with the deadline, a late solve on a busy machine changes the run)
                    cfg = load_config(path, [f"controller.name={ctl}", "controller.enforce_deadline=false",
                                             "plant.engine=mujoco", *_overrides(settings),
                                             f"mujoco.timestep_s={h!r}", f"plant.ankle_height_m={h_a!r}",
                                             f"simulation.duration_s={duration_s!r}"])
                    _, m = build_run(cfg).simulate()
                    figs.append({
                        "fri_error_rms_x_m": m["axes"]["x"]["fri_error_rms_m"],
                        "fri_error_rms_y_m": m["axes"]["y"]["fri_error_rms_m"],
                        "foot_tilt_max_deg": math.degrees(m["support"]["foot_tilt_max_rad"]),
                        "foot_rotation_time_s": m["support"]["foot_rotation_time_s"],
                        "fall_time_s": m["fall_time_s"] if m["fell"] else float("nan"),
                    })
                for key, tol in CLOSED_LOOP_TOLERANCES.items():
                    a, b = figs[0][key], figs[1][key]
                    if math.isnan(a) and math.isnan(b):
                        continue
                    change = abs(a - b)
                    ok = "yes" if change <= tol else "NO"
                    if key.endswith("tilt_max_deg") and not math.isnan(figs[0]["fall_time_s"]):
                        ok = "- (fell: the tilt at the fall sample)"
                    print(f"  {ctl:10s} {key:24s} {a:10.5g} {b:10.5g} {change:10.3g} {tol:10.3g}  {ok}")


def main(argv: list[str] | None = None) -> int:
    ap = OneLineParser(prog="mujoco_speed.py", description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="2 s runs instead of 10 s")
    ap.add_argument("--repeats", type=int, default=5, help="speed runs per engine (medians are reported)")
    ap.add_argument("--speed-only", action="store_true", help="the speed figures, not the convergence tables")
    ap.add_argument("--with-05ms", action="store_true", help="also the 0.5 ms physics step (STEP_05MS)")
    args = ap.parse_args(argv)
    try:
        check_number("--repeats", args.repeats, 1, 100, "an integer")
    except ConfigError as exc:
        print(f"mujoco_speed: {exc}", file=sys.stderr)
        return 2
    global WITH_05MS
    WITH_05MS = args.with_05ms
    duration = 2.0 if args.quick else 10.0
    speed(duration, args.repeats)
    if args.speed_only:
        return 0
    convergence(duration)
    closed_loop_convergence(duration)
    return 0


if __name__ == "__main__":
    sys.exit(main())
