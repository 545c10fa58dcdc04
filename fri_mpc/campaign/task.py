"""One campaign task: a controller on one sample, simulated into one validated JSON record.

A task travels to its worker as plain data (:func:`task_input`: the base
configuration as a TOML mapping, the overrides, the ids), so a remote worker
needs fri-mpc installed but not the campaign's files. The worker returns the
record as a JSON *string*; the client parses it with :mod:`json` and
:func:`validate_record` checks every field's type and that the ids and
parameters are the ones it sent, before the record is appended. Results are
data: nothing a worker returns is imported, unpickled or executed.

Record fields (units in the names):

- ``task_id``: the first 16 hex digits of SHA-256 over the controller, the
  sample index, the sampled parameters and the base configuration's digest;
- ``controller``, ``sample``, ``params`` (``{"section.key": value}``),
  ``engine`` (the plant engine the task ran on: ``"lipm"`` or ``"mujoco"``);
- ``fell``, ``fall_time_s``, ``fri_rms_m`` (``{"x", "y"}``),
  ``cop_outside_max_m``, ``foot_rotation_time_s`` (``support.foot_rotation_time_s``
  of metrics.json; where a metrics record lacks it, ``support.cop_outside_time_s``,
  the time the demanded CoP spends outside the sole, which is when a flat
  foot rotates), ``push_impulse_Ns`` and ``peak_force_N`` (of the
  ``disturbance.push_*`` push and the ``pulse_*`` pulse: force x duration and
  the force; the base's random pushes are not counted), ``push_direction_rad``;
- ``simulated_time_s``; ``wall_time_s`` and ``cpu_time_s`` (the task's wall and
  process CPU time, the only fields that differ between two runs of a task; on a
  loaded machine the CPU time is the better measure of a task's cost);
- ``error``: ``None``, or the message of the exception that ended the task
  (then the metric fields are ``None``).
"""

from __future__ import annotations

import hashlib
import json
import math
import time
import traceback
from typing import Any, Mapping

from .spec import CampaignSpec, _thaw


def task_engine(task: Mapping[str, Any]) -> str:
    """The plant engine a task runs on: a sampled or fixed ``plant.engine``, else the base's, else the default."""
    over = task_overrides(task)
    if "plant.engine" in over:
        return str(over["plant.engine"])
    return str(task["base"].get("plant", {}).get("engine", "lipm"))

#: a worker's reply longer than this is refused unread, in characters
MAX_RECORD_CHARS = 100_000

#: fields that differ between two runs of the same task
TIMING_FIELDS = ("wall_time_s", "cpu_time_s")

_NUM = (int, float)
#: field -> (types, may be None)
RECORD_FIELDS: dict[str, tuple[tuple[type, ...], bool]] = {
    "task_id": ((str,), False),
    "controller": ((str,), False),
    "sample": ((int,), False),
    "engine": ((str,), False),
    "params": ((dict,), False),
    "fell": ((bool,), True),
    "fall_time_s": (_NUM, True),
    "fri_rms_m": ((dict,), True),
    "cop_outside_max_m": (_NUM, True),
    "foot_rotation_time_s": (_NUM, True),
    "push_impulse_Ns": (_NUM, True),
    "peak_force_N": (_NUM, True),
    "push_direction_rad": (_NUM, True),
    "simulated_time_s": (_NUM, True),
    "wall_time_s": (_NUM, True),
    "cpu_time_s": (_NUM, True),
    "error": ((str,), True),
}


class RecordError(ValueError):
    """A worker's reply that is not a valid record of the task it was sent."""


def task_id(controller: str, sample: int, params: Mapping[str, Any], base_digest: str) -> str:
    """A stable id of one task (hex digest; equal inputs give equal ids on every machine)."""
    text = json.dumps({"controller": controller, "sample": sample, "params": params, "base": base_digest}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def task_input(spec: CampaignSpec, controller: str, sample: int, params: Mapping[str, Any]) -> dict[str, Any]:
    """Everything a worker needs for one task, as plain data."""
    return {
        "task_id": task_id(controller, sample, params, spec.base_digest),
        "controller": controller,
        "sample": sample,
        "params": dict(params),
        "fixed": dict(spec.fixed),
        "base": _thaw(spec.base_raw),
        "base_name": spec.base_path.name,
    }


def task_overrides(task: Mapping[str, Any]) -> dict[str, Any]:
    """The overrides of one task, in the order they apply: fixed keys, the controller, the sample.

    Every MPC solve finishes (``controller.enforce_deadline`` defaults to false,
    unless the campaign fixes it), so a task's metrics do not depend on the load
    of the machine that ran it; late solves are still counted.
    """
    return {**task["fixed"], "controller.name": task["controller"], **task["params"]}


def resolve(base: Mapping[str, Any], source: str, overrides: Mapping[str, Any]):
    """The task's configuration: the base (travelling as plain data: a remote worker needs no file) with ``overrides``."""
    from ..config import validate

    return validate(base, overrides, source=source)


def simulate(cfg) -> dict[str, Any]:
    """The one call into the simulator core: the metrics.json dict of a resolved configuration."""
    from ..build import build_run

    _, metrics = build_run(cfg).simulate()
    return metrics


def _push_figures(cfg) -> tuple[float, float, float]:
    """(impulse [N s], peak force [N], direction [rad]) of the push and pulse of the resolved configuration."""
    d = cfg.disturbance
    impulse = peak = 0.0
    if d.push_force_N > 0:
        impulse += d.push_force_N * d.push_duration_s
        peak = d.push_force_N
    if d.pulse_duration_s > 0 and any(d.pulse_mps2):
        force = cfg.plant.mass_kg * math.hypot(*d.pulse_mps2)
        impulse += force * d.pulse_duration_s
        peak = max(peak, force)
    return float(impulse), float(peak), float(d.push_direction_rad)


def _finite_or_none(v: Any) -> float | None:
    return float(v) if isinstance(v, _NUM) and not isinstance(v, bool) and math.isfinite(v) else None


def run_task(task: Mapping[str, Any]) -> str:
    """Simulate one task; its record as a JSON string. Any exception becomes an ``error`` record."""
    overrides = task_overrides(task)
    rec: dict[str, Any] = {k: None for k in RECORD_FIELDS}
    rec.update(task_id=task["task_id"], controller=task["controller"], sample=task["sample"], engine=task_engine(task),
               params=task["params"])
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        cfg = resolve(task["base"], task["base_name"], overrides)
        impulse, peak, direction = _push_figures(cfg)
        m = simulate(cfg)
        sup = m["support"]
        rot = sup.get("foot_rotation_time_s", sup.get("cop_outside_time_s"))
        rec.update(
            fell=bool(m["fell"]),
            fall_time_s=_finite_or_none(m["fall_time_s"]),
            fri_rms_m={ax: _finite_or_none(m["axes"][ax]["fri_error_rms_m"]) for ax in ("x", "y")},
            cop_outside_max_m=_finite_or_none(sup["cop_outside_max_m"]),
            foot_rotation_time_s=_finite_or_none(rot),
            push_impulse_Ns=impulse,
            peak_force_N=peak,
            push_direction_rad=direction,
            simulated_time_s=_finite_or_none(m["simulated_time_s"]),
        )
    except Exception as exc:  # a task's failure is a record, never the campaign's end
        last = traceback.extract_tb(exc.__traceback__)[-1:] if exc.__traceback__ else []
        where = f" ({last[0].filename.rsplit('/', 1)[-1]}:{last[0].lineno})" if last else ""
        rec["error"] = f"{type(exc).__name__}: {exc}{where}".replace("\n", " ")[:2000]
    rec["wall_time_s"] = time.perf_counter() - t0
    rec["cpu_time_s"] = time.process_time() - c0
    return json.dumps(rec, allow_nan=False)


def _json_scalar_ok(v: Any) -> bool:
    if isinstance(v, (bool, int, str)) or v is None:
        return True
    if isinstance(v, float):
        return math.isfinite(v)
    if isinstance(v, list):
        return all(_json_scalar_ok(x) for x in v)
    return False


def validate_record(obj: Any, expected: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """A record checked field by field; ``expected`` (the task sent) must match its ids and parameters.

    ``obj`` is the JSON text a worker returned (or an already parsed dict, as
    read back from tasks.jsonl). Raises :class:`RecordError`.
    """
    if isinstance(obj, str):
        if len(obj) > MAX_RECORD_CHARS:
            raise RecordError(f"record of {len(obj)} characters (at most {MAX_RECORD_CHARS})")
        try:
            obj = json.loads(obj, parse_constant=lambda c: (_ for _ in ()).throw(RecordError(f"non-finite {c}")))
        except json.JSONDecodeError as exc:
            raise RecordError(f"not JSON: {exc}") from None
    if not isinstance(obj, dict):
        raise RecordError(f"a {type(obj).__name__}, not a JSON object")
    if set(obj) != set(RECORD_FIELDS):
        missing = sorted(set(RECORD_FIELDS) - set(obj))
        extra = sorted(set(obj) - set(RECORD_FIELDS))
        raise RecordError(f"fields: missing {missing}, unexpected {extra}")
    out: dict[str, Any] = {}
    for name, (types, nullable) in RECORD_FIELDS.items():
        v = obj[name]
        if v is None and nullable:
            out[name] = None
            continue
        if not isinstance(v, types) or (bool not in types and isinstance(v, bool)):
            raise RecordError(f"{name} = {v!r}: expected {'/'.join(t.__name__ for t in types)}")
        if isinstance(v, float) and not math.isfinite(v):
            raise RecordError(f"{name} = {v!r}: expected a finite number")
        out[name] = float(v) if types is _NUM else v
    if not all(isinstance(k, str) and _json_scalar_ok(v) for k, v in out["params"].items()):
        raise RecordError("params: expected section.key -> number, string, boolean or list")
    if out["fri_rms_m"] is not None:
        f = out["fri_rms_m"]
        if set(f) != {"x", "y"} or not all(v is None or (isinstance(v, _NUM) and not isinstance(v, bool)) for v in f.values()):
            raise RecordError(f"fri_rms_m = {f!r}: expected {{'x': number, 'y': number}}")
    if out["error"] is None and out["fell"] is None:
        raise RecordError("fell is null in a record without an error")
    if expected is not None:
        for k in ("task_id", "controller", "sample", "params"):
            if out[k] != expected[k]:
                raise RecordError(f"{k} = {out[k]!r}: expected the task's {expected[k]!r}")
        if out["engine"] != task_engine(expected):
            raise RecordError(f"engine = {out['engine']!r}: expected {task_engine(expected)!r}")
    return out


def error_record(task: Mapping[str, Any], message: str) -> dict[str, Any]:
    """The record of a task that could not be run or whose reply was refused."""
    rec: dict[str, Any] = {k: None for k in RECORD_FIELDS}
    rec.update(task_id=task["task_id"], controller=task["controller"], sample=task["sample"], engine=task_engine(task),
               params=dict(task["params"]), error=message.replace("\n", " ")[:2000])
    return rec
