"""A campaign file (TOML) read into a frozen, typed :class:`CampaignSpec`.

Everything a campaign can get wrong is refused here, before a cluster starts
or a task is submitted: unknown keys in ``[campaign]`` and its tables, a
sampled key the base configuration does not have, an empty range,
``samples <= 0``, an unknown controller, TLS files that do not exist, and a
distribution whose extreme values the base configuration cannot take (each
extreme is validated through the configuration loader and built, exactly as
a task would be). Each refusal is a :class:`~fri_mpc.errors.ConfigError`
whose one-line message names the key.

File layout::

    [campaign]
    base = "push"                  # a config file, or a name in configs/ or benchmarks/scenarios/
    controllers = ["sfc", "sfc_ude"]
    samples = 2000
    seed = 2026
    fresh_seeds = true             # optional: sensor.seed, disturbance.random_push_seed drawn per sample

    [campaign.fixed]               # optional: overrides applied to every task
    "plant.contact" = "rigid_foot"

    [campaign.sample]              # distributions, one per dotted config key
    "disturbance.push_force_N" = { uniform = [0.0, 40.0] }
    "model.mass_error_fraction" = { normal = [0.0, 0.1], bounds = [-0.2, 0.2] }
    "controller.settling_time_s" = { x = { loguniform = [0.05, 0.2] }, y = { choice = [0.1, 0.15] } }

    [campaign.tls]                 # optional: files for a TLS scheduler
    ca_file = "ca.pem"
    cert_file = "client.pem"
    key_file = "client.key"
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping, Sequence

from ..config import resolve_config
from ..errors import ConfigError, UnknownNameError
from ..paths import path_kind

#: the distribution kinds of [campaign.sample]
KINDS = ("uniform", "loguniform", "choice", "normal")

#: an unbounded normal is checked at mean +/- this many standard deviations
#: (probability 5.7e-7 per draw to fall beyond; such a draw becomes an error record)
NORMAL_CHECK_SIGMAS = 5.0

#: keys drawn afresh for every sample when ``fresh_seeds`` is on (unless sampled explicitly)
SEED_KEYS = ("sensor.seed", "disturbance.random_push_seed")

_CAMPAIGN_KEYS = ("base", "controllers", "samples", "seed", "fresh_seeds", "fixed", "sample", "tls")
_TLS_KEYS = ("ca_file", "cert_file", "key_file")
_AXES = ("x", "y")


@dataclass(frozen=True)
class Distribution:
    """One sampled quantity: ``key`` (``section.name``), one axis of it for per-axis keys.

    ``kind`` is one of :data:`KINDS`; ``args`` is ``(lo, hi)`` for uniform and
    loguniform, the choices for choice, ``(mean, std)`` for normal;
    ``bounds`` truncates a normal to ``[lo, hi]``; ``integer`` rounds draws for
    integer keys.
    """

    key: str
    kind: str
    args: tuple
    bounds: tuple[float, float] | None = None
    axis: int | None = None
    integer: bool = False

    @property
    def label(self) -> str:
        """The key with its axis (``controller.settling_time_s.x``)."""
        return self.key if self.axis is None else f"{self.key}.{_AXES[self.axis]}"

    def extremes(self) -> list[Any]:
        """The values at the edges of the distribution (checked against the base config)."""
        if self.kind == "choice":
            return list(self.args)
        if self.kind == "normal":
            if self.bounds is not None:
                lo, hi = self.bounds
            else:
                m, s = self.args
                lo, hi = m - NORMAL_CHECK_SIGMAS * s, m + NORMAL_CHECK_SIGMAS * s
        else:
            lo, hi = self.args
        if self.integer:
            return [int(math.ceil(lo)), int(math.floor(hi))]
        return [float(lo), float(hi)]


@dataclass(frozen=True)
class TlsFiles:
    """Certificate, key and CA files for a TLS connection to a Dask scheduler."""

    ca_file: str
    cert_file: str
    key_file: str


@dataclass(frozen=True)
class CampaignSpec:
    """A validated campaign: the base configuration, the task grid and the distributions."""

    path: Path
    name: str
    base_path: Path
    base_raw: Mapping[str, Any]
    base_digest: str
    controllers: tuple[str, ...]
    samples: int
    seed: int
    fresh_seeds: bool
    fixed: tuple[tuple[str, Any], ...]
    distributions: tuple[Distribution, ...]
    tls: TlsFiles | None = None

    @property
    def total_tasks(self) -> int:
        return self.samples * len(self.controllers)

    def base_value(self, key: str) -> Any:
        """The value of ``section.name`` in the base configuration with the fixed overrides."""
        from ..config import validate

        cfg = validate(_thaw(self.base_raw), override_lines(dict(self.fixed)))
        sec, name = key.split(".")
        value = getattr(cfg[sec], name)
        return list(value) if isinstance(value, tuple) else value


# ---------------------------------------------------------------------------
# helpers shared with the task and report modules
# ---------------------------------------------------------------------------


def toml_value(v: Any) -> str:
    """``v`` written as a TOML value (floats with repr, so they read back bit for bit)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            return "inf" if v > 0 else ("-inf" if v < 0 else "nan")
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise ConfigError("campaign value", v, "a number, string, boolean or list")


def override_lines(overrides: Mapping[str, Any]) -> list[str]:
    """``{"section.key": value}`` -> ``["section.key=value", ...]`` for the config loader."""
    return [f"{k}={toml_value(v)}" for k, v in overrides.items()]


def _thaw(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {k: _thaw(v) for k, v in obj.items()}
    if isinstance(obj, tuple):
        return [_thaw(v) for v in obj]
    return obj


def _freeze(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return MappingProxyType({k: _freeze(v) for k, v in obj.items()})
    if isinstance(obj, list):
        return tuple(_freeze(v) for v in obj)
    return obj


def campaign_names() -> list[str]:
    """The packaged campaign files, by name (``campaign_push``, ...)."""
    from ..resources import config_names

    return sorted(n for n in config_names() if n.startswith("campaign"))


def resolve_campaign_file(path_or_name: str | Path) -> Path:
    """An existing campaign file, or the packaged campaign of that name (``campaign_push``).

    Refuses (key ``campaign``) a directory, a missing file and an unknown
    name, listing the packaged campaigns.
    """
    from ..resources import resolve_file

    return resolve_file(path_or_name, "campaign", "campaign TOML file", "a packaged campaign", campaign_names)


def read_campaign_toml(p: Path) -> dict[str, Any]:
    """The TOML of a campaign file; unreadable or invalid is a :class:`ConfigError` on ``campaign``."""
    try:
        return tomllib.loads(p.read_text())
    except FileNotFoundError:
        raise ConfigError("campaign", str(p), "an existing campaign TOML file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ConfigError("campaign", str(p), f"valid TOML ({exc})") from None
    except OSError as exc:  # a directory, a file without read permission, ...
        raise ConfigError("campaign", str(p), f"a readable campaign TOML file ({exc.strerror or exc})") from None


def same_tasks(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
    """Whether two campaign files' TOML define the same tasks, up to ``samples`` and ``controllers``.

    Those two only add or leave out tasks (``--samples`` and ``--controllers``
    override them on the command line); every other key changes what a task
    is, or the sample it draws.
    """
    def core(raw):
        c = dict(raw.get("campaign", {}))
        c.pop("samples", None)
        c.pop("controllers", None)
        c.pop("tls", None)  # where the tasks run, not what they are
        return c

    return core(a) == core(b)


def _resolve_base(name_or_path: str, relative_to: Path) -> Path:
    """``campaign.base``: a path relative to the campaign file, any path, or a packaged configuration name."""
    if not isinstance(name_or_path, str) or not name_or_path:
        raise ConfigError("campaign.base", name_or_path, "a configuration file or a packaged name, e.g. 'push'")
    beside = relative_to / name_or_path
    if not Path(name_or_path).is_absolute() and path_kind(beside, "campaign.base") == "file":
        return beside
    try:
        return resolve_config(name_or_path)
    except ConfigError as exc:
        raise ConfigError("campaign.base", name_or_path, exc.expected) from None


# ---------------------------------------------------------------------------
# parsing
# ---------------------------------------------------------------------------


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(float(v))


def _pair(name: str, v: Any, what: str) -> tuple[float, float]:
    if not isinstance(v, list) or len(v) != 2 or not all(_is_number(x) for x in v):
        raise ConfigError(name, v, what)
    return float(v[0]), float(v[1])


def _parse_distribution(name: str, key: str, table: Mapping[str, Any], schema_key, axis: int | None) -> Distribution:
    kinds = [k for k in table if k in KINDS]
    if len(kinds) != 1:
        raise ConfigError(name, dict(table), "exactly one of " + ", ".join(KINDS))
    kind = kinds[0]
    extra = [k for k in table if k != kind and not (kind == "normal" and k == "bounds")]
    if extra:
        allowed = "'bounds'" if kind == "normal" else "nothing"
        raise ConfigError(f"{name}.{extra[0]}", table[extra[0]], f"{allowed} beside '{kind}'")
    value = table[kind]
    ktype = schema_key.type if axis is None else "float"
    numeric = ktype in ("float", "int")
    if kind != "choice" and not numeric:
        hint = " (a per-axis key: { x = {...}, y = {...} })" if ktype == "pair" else ""
        raise ConfigError(f"{name}.{kind}", value, f"'choice' for a key of type {ktype}{hint}")
    integer = ktype == "int"
    bounds = None
    if kind in ("uniform", "loguniform"):
        lo, hi = _pair(f"{name}.{kind}", value, "[lo, hi]: two finite numbers")
        if not lo < hi:
            raise ConfigError(f"{name}.{kind}", value, "a non-empty range [lo, hi] with lo < hi")
        if kind == "loguniform" and lo <= 0:
            raise ConfigError(f"{name}.{kind}", value, "[lo, hi] with 0 < lo < hi")
        if integer and math.floor(hi) < math.ceil(lo):
            raise ConfigError(f"{name}.{kind}", value, "a range holding at least one integer")
        args: tuple = (lo, hi)
    elif kind == "normal":
        mean, std = _pair(f"{name}.normal", value, "[mean, std]: two finite numbers")
        if not std > 0:
            raise ConfigError(f"{name}.normal", value, "[mean, std] with std > 0")
        args = (mean, std)
        if "bounds" in table:
            lo, hi = _pair(f"{name}.bounds", table["bounds"], "[lo, hi]: two finite numbers")
            if not lo < hi:
                raise ConfigError(f"{name}.bounds", table["bounds"], "a non-empty range [lo, hi] with lo < hi")
            bounds = (lo, hi)
    else:
        if not isinstance(value, list) or not value:
            raise ConfigError(f"{name}.choice", value, "a non-empty list of values")
        args = tuple(_freeze(v) for v in value)
    return Distribution(key, kind, args, bounds, axis, integer)


def _walk_samples(table: Mapping[str, Any], prefix: str = "") -> list[tuple[str, Mapping[str, Any]]]:
    """Flatten ``[campaign.sample]``: quoted dotted keys and nested TOML tables alike."""
    out = []
    for k, v in table.items():
        path = f"{prefix}.{k}" if prefix else k
        if not isinstance(v, dict):
            raise ConfigError(f"campaign.sample.{path}", v, "a distribution table such as { uniform = [lo, hi] }")
        if any(x in v for x in KINDS) or (v and set(v) <= set(_AXES) and path.count(".") == 1):
            out.append((path, v))
        elif path.count(".") >= 1:  # section.key reached without a distribution: a misspelt kind
            raise ConfigError(f"campaign.sample.{path}", v, "a distribution: one of " + ", ".join(KINDS)
                              + " (or x / y tables for an [x, y] key)")
        else:
            out += _walk_samples(v, path)
    return out


def _sample_distributions(table: Any) -> list[Distribution]:
    from ..config import SCHEMA

    if not isinstance(table, dict):
        raise ConfigError("campaign.sample", table, "a table of distributions")
    dists = []
    for path, body in _walk_samples(table):
        name = f"campaign.sample.{path}"
        parts = path.split(".")
        if len(parts) != 2 or parts[0] not in SCHEMA or parts[1] not in SCHEMA[parts[0]]:
            raise ConfigError(name, dict(body), "a key of the base configuration, as section.key (fri-mpc config --explain)")
        if path == "controller.name":
            raise ConfigError(name, dict(body), "controllers listed in campaign.controllers, not sampled")
        skey = SCHEMA[parts[0]][parts[1]]
        if not any(x in body for x in KINDS):  # per-axis
            if skey.type != "pair":
                raise ConfigError(name, dict(body), f"a distribution table (x/y tables only for [x, y] keys; this key is {skey.type})")
            for axis, ax in enumerate(_AXES):
                if ax in body:
                    if not isinstance(body[ax], dict):
                        raise ConfigError(f"{name}.{ax}", body[ax], "a distribution table such as { uniform = [lo, hi] }")
                    dists.append(_parse_distribution(f"{name}.{ax}", path, body[ax], skey, axis))
        else:
            dists.append(_parse_distribution(name, path, body, skey, None))
    if not dists:
        raise ConfigError("campaign.sample", table, "at least one distribution")
    return sorted(dists, key=lambda d: d.label)  # the draw order is part of the sample's definition


def _fixed(table: Any) -> tuple[tuple[str, Any], ...]:
    from ..config import SCHEMA

    if not isinstance(table, dict):
        raise ConfigError("campaign.fixed", table, "a table of section.key = value")
    flat: dict[str, Any] = {}
    for sec, body in table.items():
        if isinstance(body, dict):  # unquoted dotted keys arrive as nested tables
            for k, v in body.items():
                flat[f"{sec}.{k}"] = v
        else:
            flat[sec] = body
    for key in flat:
        parts = key.split(".")
        if len(parts) != 2 or parts[0] not in SCHEMA or parts[1] not in SCHEMA[parts[0]]:
            raise ConfigError(f"campaign.fixed.{key}", flat[key], "a key of the base configuration, as section.key")
        if key == "controller.name":
            raise ConfigError(f"campaign.fixed.{key}", flat[key], "controllers listed in campaign.controllers")
    return tuple(sorted(flat.items()))


def _int(name: str, v: Any, low: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < low:
        raise ConfigError(name, v, f"an integer >= {low}")
    return v


def _tls(table: Any, relative_to: Path) -> TlsFiles | None:
    if table is None:
        return None
    if not isinstance(table, dict):
        raise ConfigError("campaign.tls", table, "a table with ca_file, cert_file, key_file")
    for k in table:
        if k not in _TLS_KEYS:
            raise ConfigError(f"campaign.tls.{k}", table[k], "one of " + ", ".join(_TLS_KEYS))
    files = {}
    for k in _TLS_KEYS:
        if k not in table:
            raise ConfigError(f"campaign.tls.{k}", None, "a file path (all three of ca_file, cert_file, key_file)")
        files[k] = check_file(f"campaign.tls.{k}", table[k], relative_to)
    return TlsFiles(**files)


def check_file(name: str, value: Any, relative_to: Path | None = None) -> str:
    """``value`` as the path of an existing, readable file (relative paths tried against ``relative_to`` first)."""
    if not isinstance(value, str) or not value:
        raise ConfigError(name, value, "a file path")
    p = Path(value)
    if relative_to is not None and not p.is_absolute() and path_kind(relative_to / p, name) == "file":
        p = relative_to / p
    if path_kind(p, name) != "file":
        raise ConfigError(name, value, "an existing file")
    return str(p.resolve())


def check_controllers(name: str, controllers: Any) -> tuple[str, ...]:
    """A non-empty list of registered controller names, without repeats."""
    from ..controllers import controller_names

    known = controller_names()
    if not isinstance(controllers, (list, tuple)) or not controllers:
        raise ConfigError(name, controllers, "a non-empty list of controller names")
    for c in controllers:
        if c not in known:
            raise UnknownNameError(name, c, known)
    if len(set(controllers)) != len(controllers):
        raise ConfigError(name, list(controllers), "controller names without repeats")
    return tuple(controllers)


def load_spec(
    path: str | Path,
    *,
    samples: int | None = None,
    controllers: Sequence[str] | None = None,
) -> CampaignSpec:
    """Read and validate a campaign file; ``samples`` and ``controllers`` override the file's."""
    p = resolve_campaign_file(path)
    raw = read_campaign_toml(p)
    for k in raw:
        if k != "campaign":
            hint = (" (this is a run configuration: run it with fri-mpc run FILE, or name it as campaign.base)"
                    if "campaign" not in raw else "")
            raise ConfigError(k, "[section]", "only a [campaign] table (with [campaign.sample], [campaign.fixed], "
                              f"[campaign.tls]){hint}")
    c = raw.get("campaign")
    if not isinstance(c, dict):
        raise ConfigError("campaign", c, "a [campaign] table")
    for k in c:
        if k not in _CAMPAIGN_KEYS:
            raise ConfigError(f"campaign.{k}", c[k], "a key among " + ", ".join(_CAMPAIGN_KEYS))
    for k in ("base", "controllers", "samples", "seed"):
        if k not in c:
            raise ConfigError(f"campaign.{k}", None, "a value (required)")
    if not isinstance(c["base"], str):
        raise ConfigError("campaign.base", c["base"], "a configuration file or scenario name")
    here = p.resolve().parent
    base_path = _resolve_base(c["base"], here)
    ctrls = check_controllers("--controllers", controllers) if controllers is not None else check_controllers("campaign.controllers", c["controllers"])
    n = _int("--samples", samples, 1) if samples is not None else _int("campaign.samples", c["samples"], 1)
    seed = _int("campaign.seed", c["seed"], 0)
    fresh = c.get("fresh_seeds", True)
    if not isinstance(fresh, bool):
        raise ConfigError("campaign.fresh_seeds", fresh, "true or false")
    fixed = _fixed(c.get("fixed", {}))
    dists = _sample_distributions(c.get("sample"))
    tls_files = _tls(c.get("tls"), here)
    base_raw = tomllib.loads(base_path.read_text())
    digest = hashlib.sha256(json.dumps(base_raw, sort_keys=True).encode()).hexdigest()[:16]
    spec = CampaignSpec(
        path=p, name=p.stem, base_path=base_path, base_raw=_freeze(base_raw), base_digest=digest,
        controllers=ctrls, samples=n, seed=seed, fresh_seeds=fresh, fixed=fixed,
        distributions=tuple(dists), tls=tls_files,
    )
    check_against_base(spec)
    return spec


def check_against_base(spec: CampaignSpec) -> None:
    """Build the base (with the fixed keys) for every controller, and every distribution's extremes.

    A refusal names the campaign key and quotes the base configuration's own refusal.
    """
    from ..build import build_run
    from ..config import validate

    raw = _thaw(spec.base_raw)
    fixed = dict(spec.fixed)
    for ctrl in spec.controllers:
        try:
            build_run(validate(raw, override_lines({**fixed, "controller.name": ctrl}), source=str(spec.base_path)))
        except ConfigError as exc:
            where = "campaign.fixed" if exc.name in fixed else "campaign.base"
            raise ConfigError(where, f"{spec.base_path.name} with {ctrl}", f"a configuration that builds ({exc})") from None
    for d in spec.distributions:
        for value in d.extremes():
            v = _thaw(value)
            if d.axis is not None:
                pair = list(spec.base_value(d.key))
                pair[d.axis] = v
                v = pair
            over = {**fixed, "controller.name": spec.controllers[0], d.key: v}
            try:
                lines = override_lines(over)
                build_run(validate(raw, lines, source=str(spec.base_path)))
            except ConfigError as exc:
                raise ConfigError(
                    f"campaign.sample.{d.label}", f"{d.kind} {list(_thaw(d.args))}",
                    f"values the base config takes; at {v!r}: {exc.name} = {exc.value!r}: expected {exc.expected}",
                ) from None
