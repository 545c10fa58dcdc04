"""Closed-loop simulation: a sampled controller driving a plant.

Every control period (``simulation.control_period_s``, default 1 ms) the
simulator

1. reads the plant's true state and turns it into a measurement
   (:class:`~fri_mpc.sensing.Sensor`: delay and noise),
2. asks the controller for a torque and decides the torque applied: a
   controller exception holds the previous command (counted under
   ``faults.controller_exceptions``), a non-finite command becomes zero
   (``faults.nonfinite_commands``). This is the one place that rule lives; the
   controller is told the applied torque (:meth:`Controller.applied
   <fri_mpc.controllers.base.Controller.applied>`), and its estimator learns
   from that value,
3. has the plant advance one period under that torque held
   (:class:`~fri_mpc.plants.base.Plant`: the exact LIPM, or another engine),
4. records the sample (:class:`SignalRecorder`) and applies the fall test
   (:class:`~fri_mpc.falls.DCMFallTest`, plus any fall the plant itself
   reports, such as a tipped foot).

It never branches on the controller or the engine, and asks the plant only
what the :class:`~fri_mpc.plants.base.Plant` protocol declares. What depends on time
alone (the reference, the true disturbance at the samples) is computed for the
whole run before the loop.
"""

from __future__ import annotations

import contextlib
import gc
import math
import time
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from .config.settings import SensorSettings, SimulationSettings
from .controllers.base import Controller
from .disturbance import Disturbance
from .errors import FriMpcError
from .falls import DCMFallTest
from .model import LIPMParameters, dcm, fri_eq7, fri_eq9, ground_cop_from_torque
from .plants.base import Plant
from .reference import Reference
from .sensing import Sensor
from .support import SupportSchedule

#: names of the per-step signals of a :class:`SimulationLog` and their meaning;
#: 2-column signals are written as ``<name>_x``, ``<name>_y`` in the CSV
SIGNALS = {
    "time_s": "time",
    "com_m": "CoM position",
    "com_velocity_mps": "CoM velocity",
    "com_acceleration_mps2": "CoM acceleration (plant, with applied torque and d)",
    "torque_demanded_Nm": "ankle torque demanded by the controller (index 0 drives x)",
    "torque_applied_Nm": "ankle torque reaching the body",
    "cop_demanded_m": "demanded ground CoP of the torque at the true CoM (-u/(m g) with the ankle on the sole)",
    "cop_applied_m": "applied ground CoP (= demanded for ideal contact; MuJoCo: measured from the contact forces)",
    "fri_eq9_m": "FRI of eq. (9), x - xdd/w2: the tracking output",
    "fri_eq7_m": "FRI of eq. (7), identically -d/w2: disturbance read-out",
    "dcm_m": "divergent component of motion x + xdot/w",
    "disturbance_mps2": "true disturbance d (privileged: the world's, never the controller's)",
    "disturbance_estimate_mps2": "controller's estimate dhat (NaN without estimator)",
    "reference_com_m": "desired CoM",
    "reference_fri_m": "desired FRI (eq. (9) of the desired CoM)",
    "cop_outside_m": "distance of the demanded ground CoP outside the support polygon",
    "controller_step_us": "wall time of the controller step",
}

#: signals with one value per sample (the others have one per axis)
SCALAR_SIGNALS = ("time_s", "cop_outside_m", "controller_step_us")


@dataclass
class SimulationLog:
    """Per-control-step signals of one run (``SIGNALS`` names them), and the outcome."""

    signals: dict[str, np.ndarray]
    fell: bool
    fall_time_s: float | None
    controller_report: dict
    settings: SimulationSettings
    engine: str  # the plant's registry name
    contact: str  # the plant's contact_name
    fall_reason: str | None = None
    extra_signals: tuple[str, ...] = field(default_factory=tuple)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    @property
    def n(self) -> int:
        return len(self.signals["time_s"])


@contextlib.contextmanager
def _collector_frozen():
    """What exists before the loop (modules, the run's blocks) out of the cyclic collector's reach meanwhile.

    A full collection then walks only what the loop made (measured in benchmarks/soak.py: 35-68 ms pauses
    before, about 2 ms after). Undone at the end; left alone if the caller has frozen the collector itself.
    """
    froze = gc.get_freeze_count() == 0
    if froze:
        gc.freeze()
    try:
        yield
    finally:
        if froze:
            gc.unfreeze()


class SignalRecorder:
    """Preallocated per-sample arrays; :meth:`finish` trims them to the samples run."""

    def __init__(self, n: int, extra_signals: Mapping[str, int]) -> None:
        """``extra_signals``: a plant's own signals, name -> width (1: one value per sample, 2: ``[x, y]``)."""
        self.n = n
        self.signals = {name: np.full(n if name in SCALAR_SIGNALS else (n, 2), np.nan) for name in SIGNALS}
        self.extra = {name: np.full(n if width == 1 else (n, width), np.nan) for name, width in extra_signals.items()}

    def record_extra(self, k: int, values: Mapping) -> None:
        extra = self.extra
        for name, v in values.items():
            try:
                extra[name][k] = v
            except KeyError:
                raise FriMpcError(f"the plant reported the signal {name!r}, which its extra_signals do not declare "
                                  f"({', '.join(extra) or 'none'})") from None

    def finish(self, keep: int) -> dict[str, np.ndarray]:
        out = {name: v[:keep] for name, v in self.signals.items()}
        out.update({name: v[:keep] for name, v in self.extra.items()})
        return out


class Simulator:
    """Runs one controller against one plant.

    Parameters
    ----------
    plant:
        The robot and its world (:class:`~fri_mpc.plants.base.Plant`), already
        holding the true disturbance.
    params:
        The plant's true LIPM parameters (for the FRI and DCM signals).
    controller:
        Any registered controller.
    reference, support:
        What to track and where the CoP may act.
    disturbance:
        The true disturbance, for the log only (the plant applies it).
    settings, sensor:
        Timing and termination; what the controller measures.
    initial_com_m, initial_com_velocity_mps:
        The initial CoM state.
    """

    def __init__(self, plant: Plant, params: LIPMParameters, controller: Controller, reference: Reference,
                 support: SupportSchedule, disturbance: Disturbance, settings: SimulationSettings,
                 sensor: SensorSettings, initial_com_m, initial_com_velocity_mps) -> None:
        self.plant = plant
        self.params = params
        self.controller = controller
        self.reference = reference
        self.support = support
        self.disturbance = disturbance
        self.settings = settings
        self.sensor_settings = sensor
        self.initial_com_m = np.asarray(initial_com_m, dtype=float)
        self.initial_com_velocity_mps = np.asarray(initial_com_velocity_mps, dtype=float)
        self._faults: dict[str, int] = {}

    def _control(self, meas):
        """The command and the torque applied: the rule of the loop, told to the controller.

        A controller exception holds the last command; a non-finite torque
        becomes zero. Each is counted under ``faults``.
        """
        ctrl = self.controller
        try:
            cmd = ctrl.step(meas)
        except (FriMpcError, FloatingPointError, np.linalg.LinAlgError):
            cmd = ctrl.last_command
            self._count_fault("controller_exceptions")
        u = cmd.torque_Nm
        if not (math.isfinite(u[0]) and math.isfinite(u[1])):
            self._count_fault("nonfinite_commands")
            u = np.zeros(2)
        ctrl.applied(u)
        return cmd, u

    def run(self, progress: Callable[[float], None] | None = None) -> SimulationLog:
        """Simulate ``settings.duration_s``; ``progress(fraction)`` is called about 100 times."""
        st, p = self.settings, self.params
        T = st.control_period_s
        n = st.n_steps + 1
        self._faults = {}
        t_grid = np.arange(n) * T
        ref = self.reference.sample(t_grid)
        d_true = self.disturbance.value(t_grid)
        support = self.support
        support.reset()  # a schedule that footstep commands extend forgets the last run's steps (else a no-op)
        falls = DCMFallTest(p.omega, support.fall_support, ref.com_m + ref.com_velocity_mps / p.omega,
                            st.fall_dcm_distance_m)
        rec = SignalRecorder(n, self.plant.extra_signals)
        sig = rec.signals
        sensor = Sensor(self.sensor_settings, n)
        self.plant.reset(self.initial_com_m, self.initial_com_velocity_mps)
        state = self.plant.state()
        sensor.reset(state)
        self.controller.reset(sensor.measure(0, 0.0, state))
        sensor.reset(state)  # the first sample is measured again, inside the loop
        fell, fall_time, reason, last = False, None, None, n - 1
        report_every = max(1, n // 100)
        # the recorded arrays, bound once (the loop's cost is per-call overhead, not arithmetic)
        com, vel, acc = sig["com_m"], sig["com_velocity_mps"], sig["com_acceleration_mps2"]
        u_dem_rec, u_app_rec, cop_app_rec = sig["torque_demanded_Nm"], sig["torque_applied_Nm"], sig["cop_applied_m"]
        dhat_rec, step_rec = sig["disturbance_estimate_mps2"], sig["controller_step_us"]
        measure, control, advance, check, plant_fall = (sensor.measure, self._control, self.plant.advance,
                                                        falls.check, self.plant.fall_reason)
        command_step = support.command_step
        with _collector_frozen():
            clock = time.perf_counter_ns
            for k in range(n):
                t = k * T
                meas = measure(k, t, state)
                t0 = clock()
                cmd, u_dem = control(meas)
                step_rec[k] = (clock() - t0) / 1e3
                if cmd.footstep is not None:  # a stepping controller's landing (a no-op on a fixed support)
                    command_step(t, cmd.footstep)
                out = advance(t, u_dem)
                com[k] = state.com_m
                vel[k] = state.com_velocity_mps
                acc[k] = out.com_acceleration_mps2
                u_dem_rec[k] = u_dem
                u_app_rec[k] = out.torque_applied_Nm
                cop_app_rec[k] = out.cop_applied_m
                if cmd.disturbance_estimate_mps2 is not None:
                    dhat_rec[k] = cmd.disturbance_estimate_mps2
                if out.extra:
                    rec.record_extra(k, out.extra)
                reason = "dcm" if check(k, t, state.com_m, state.com_velocity_mps) else plant_fall()
                if reason is not None:
                    fell, fall_time, last = True, t, k
                    break
                state = self.plant.state()
                if progress is not None and k % report_every == 0:
                    progress(k / (n - 1))
        if progress is not None:
            progress(1.0)
        return self._log(rec.finish(last + 1), t_grid, ref, d_true, fell, fall_time, reason, rec)

    def _log(self, sig, t_grid, ref, d_true, fell, fall_time, reason, rec) -> SimulationLog:
        """Derived signals, computed once over the whole run."""
        p = self.params
        keep = len(sig["com_m"])
        sig["time_s"] = t_grid[:keep]
        sig["disturbance_mps2"] = d_true[:keep]
        sig["cop_demanded_m"] = ground_cop_from_torque(p, sig["torque_demanded_Nm"], sig["com_m"])
        sig["cop_outside_m"] = self._cop_outside(sig["time_s"], sig["cop_demanded_m"])
        sig["fri_eq9_m"] = fri_eq9(p, sig["com_m"], sig["com_acceleration_mps2"])
        sig["fri_eq7_m"] = fri_eq7(p, sig["com_m"], sig["com_acceleration_mps2"], sig["torque_applied_Nm"])
        sig["dcm_m"] = dcm(p, sig["com_m"], sig["com_velocity_mps"])
        sig["reference_com_m"] = ref.com_m[:keep]
        sig["reference_fri_m"] = ref.fri_m[:keep]
        report = self.controller.report()
        for name, count in self._faults.items():
            report.setdefault("faults", {})[name] = count
        extra = tuple(rec.extra)
        if self.support.can_step:  # the steps taken, and the stance ankle over the run
            report.update(self.support.report())
            sig["stance_ankle_m"] = self.support.stance_ankles(sig["time_s"])
            extra += ("stance_ankle_m",)
        for key, value in self.plant.report().items():  # an engine's own figures (MuJoCo: its warnings)
            if key == "faults":
                report.setdefault("faults", {}).update(value)
            else:
                report.setdefault(key, value)
        return SimulationLog(sig, fell, fall_time, report, self.settings, self.plant.engine, self.plant.contact_name,
                             reason, extra)

    def _cop_outside(self, times_s: np.ndarray, cop_m: np.ndarray) -> np.ndarray:
        """Distance of each demanded CoP outside the polygon of its sample, in [m]."""
        out = np.zeros(len(times_s))
        if self.support.is_constant:
            return self.support.polygon_at(0.0).distance_outside(cop_m) if len(times_s) else out
        polygons = self.support.polygons_over(times_s)
        start = 0
        for i in range(1, len(polygons) + 1):  # runs of samples that share a polygon
            if i == len(polygons) or polygons[i] is not polygons[start]:
                out[start:i] = polygons[start].distance_outside(cop_m[start:i])
                start = i
        return out

    def _count_fault(self, name: str) -> None:
        self._faults[name] = self._faults.get(name, 0) + 1
