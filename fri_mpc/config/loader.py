"""Reading and validating a configuration: a TOML file, a packaged name, a dict.

Everything is checked before anything runs. :func:`validate` refuses unknown
sections and keys, wrong types, values out of range and unknown names (the
typed models of :mod:`.settings` do the checking);
:func:`fri_mpc.build.build_run` then refuses what only a combination of keys
can get wrong (a control period that is no multiple of the plant step, a
reference that leaves the room within the run, a polygon that is not convex,
a solver that is not installed). Each refusal is a
:class:`~fri_mpc.errors.ConfigError` (a ``ValueError``) whose message is one
line naming the key, the value and what was expected.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping

from ..errors import ConfigError
from ..plants.registry import PLANTS, registered_sections
from ..resources import config_names, resolve_file
from .settings import (
    SECTIONS,
    ControllerSettings,
    DisturbanceSettings,
    EstimatorSettings,
    HumanoidSettings,
    ModelErrorSettings,
    MujocoSettings,
    PlantSettings,
    ReferenceSettings,
    SensorSettings,
    Settings,
    SimulationSettings,
    SteppingSettings,
    SupportSettings,
)


@dataclass(frozen=True)
class Config:
    """A validated configuration: one typed settings object per section.

    Sections are read by attribute (``cfg.plant.mass_kg``) or by name
    (``cfg["plant"]``). ``source`` is the file it came from (or a description
    such as ``"<dict>"``); :attr:`name` is what results are filed under.
    """

    plant: PlantSettings = field(default_factory=PlantSettings)
    model: ModelErrorSettings = field(default_factory=ModelErrorSettings)
    sensor: SensorSettings = field(default_factory=SensorSettings)
    simulation: SimulationSettings = field(default_factory=SimulationSettings)
    reference: ReferenceSettings = field(default_factory=ReferenceSettings)
    disturbance: DisturbanceSettings = field(default_factory=DisturbanceSettings)
    support: SupportSettings = field(default_factory=SupportSettings)
    controller: ControllerSettings = field(default_factory=ControllerSettings)
    estimator: EstimatorSettings = field(default_factory=EstimatorSettings)
    mujoco: MujocoSettings = field(default_factory=MujocoSettings)
    humanoid: HumanoidSettings = field(default_factory=HumanoidSettings)
    stepping: SteppingSettings = field(default_factory=SteppingSettings)
    source: str = "<defaults>"
    #: sections of plants registered from Python (:func:`fri_mpc.register_plant`): name -> settings
    plant_sections: Mapping[str, Settings] = field(default_factory=dict, hash=False)

    def __getitem__(self, section: str) -> Settings:
        if section in self.plant_sections:
            return self.plant_sections[section]
        if section not in SECTIONS:
            raise KeyError(section)
        return getattr(self, section)

    def as_dict(self) -> dict[str, dict[str, Any]]:
        """Every section and key, values as TOML would hold them (lists for pairs)."""
        out = {name: _plain(getattr(self, name).model_dump()) for name in SECTIONS}
        out.update({name: _plain(s.model_dump()) for name, s in self.plant_sections.items()})
        return out

    @property
    def name(self) -> str:
        if self.source.startswith("<"):
            return "defaults" if self.source == "<defaults>" else self.source.strip("<>")
        return Path(self.source).stem

    def with_overrides(self, overrides: Mapping[str, Any] | Iterable[str]) -> "Config":
        """A new configuration with ``overrides`` (dotted keys) applied and validated."""
        return validate(self.as_dict(), overrides, source=self.source)


def _plain(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v


# ---------------------------------------------------------------------------
# overrides
# ---------------------------------------------------------------------------


def _split_key(dotted: Any, shown: Any) -> tuple[str, str]:
    parts = dotted.strip().split(".") if isinstance(dotted, str) else []
    if len(parts) != 2 or not all(parts):
        raise ConfigError("--set" if isinstance(shown, str) and "=" in shown else "overrides", shown,
                          "section.key=value" if isinstance(shown, str) and "=" in shown else "a dotted key 'section.key'")
    return parts[0], parts[1]


def parse_override(text: str) -> tuple[str, str, Any]:
    """``"section.key=value"`` -> (section, key, value); value read as TOML, else a bare string."""
    if not isinstance(text, str) or "=" not in text:
        raise ConfigError("--set", text, "section.key=value")
    lhs, rhs = text.split("=", 1)
    sec, key = _split_key(lhs, text)
    rhs = rhs.strip()
    try:
        value = tomllib.loads(f"v = {rhs}")["v"]
    except tomllib.TOMLDecodeError:
        value = rhs
    return sec, key, value


def _override_items(overrides: Mapping[str, Any] | Iterable[str] | None) -> list[tuple[str, str, Any]]:
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        return [(*_split_key(k, k), v) for k, v in overrides.items()]
    if isinstance(overrides, str):
        return [parse_override(overrides)]
    return [parse_override(t) for t in overrides]


# ---------------------------------------------------------------------------
# validation
# ---------------------------------------------------------------------------


def _user_sections() -> dict[str, type[Settings]]:
    """The sections of plants registered from Python (the built-in ones are in ``SECTIONS``)."""
    return {name: cls for name, cls in registered_sections().items() if name not in SECTIONS}


def _sections_text(user: Mapping[str, type[Settings]]) -> str:
    return "a section among " + ", ".join(f"[{s}]" for s in (*SECTIONS, *user))


def _section(model: type[Settings], body: Mapping[str, Any]) -> Settings:
    return model(**{str(k): v for k, v in body.items()})


def validate(raw: Mapping[str, Any] | None = None, overrides: Mapping[str, Any] | Iterable[str] | None = (),
             source: str = "<defaults>") -> Config:
    """Check a configuration mapping (a parsed TOML file, or a dict from Python) plus overrides.

    ``raw`` maps section names to tables of keys; ``overrides`` is either
    ``"section.key=value"`` strings (as ``--set`` gives them; the value is read
    as TOML) or a mapping of dotted keys to values. Missing keys take their
    defaults. The section of a plant registered from Python is accepted like
    a built-in one; it is kept when given, or when ``plant.engine`` names that
    plant (then with its defaults). Raises :class:`~fri_mpc.errors.ConfigError`
    naming the first bad key.
    """
    raw = {} if raw is None else raw
    if not isinstance(raw, Mapping):
        raise ConfigError("config", type(raw).__name__, "a mapping of sections, e.g. {'plant': {'mass_kg': 5.18}}")
    user = _user_sections()
    merged: dict[str, dict[str, Any]] = {}
    for sec, body in raw.items():
        if sec == "campaign":
            raise ConfigError("campaign", "[section]", "a simulation configuration (this is a campaign file: "
                              "run it with fri-mpc campaign FILE)")
        if sec not in SECTIONS and sec not in user:
            raise ConfigError(str(sec), "[section]", _sections_text(user))
        if not isinstance(body, Mapping):
            raise ConfigError(str(sec), body, "a table of keys")
        merged[sec] = dict(body)
    for sec, key, value in _override_items(overrides):
        if sec not in SECTIONS and sec not in user:
            raise ConfigError(f"{sec}.{key}", value, _sections_text(user))
        merged.setdefault(sec, {})[key] = value
    values = {sec: _section(SECTIONS[sec], merged.get(sec, {})) for sec in SECTIONS}
    engine = PLANTS.get(values["plant"].engine)
    wanted = {sec for sec in merged if sec in user} | ({engine.section} & set(user) if engine is not None else set())
    plant_sections = {sec: _section(user[sec], merged.get(sec, {})) for sec in user if sec in wanted}
    return Config(**values, source=source, plant_sections=plant_sections)


# ---------------------------------------------------------------------------
# loading
# ---------------------------------------------------------------------------


def resolve_config(path_or_name: str | Path) -> Path:
    """A configuration file: an existing path, or the name of a packaged one (``"paper"``, ``"walk"``).

    Refuses (:class:`ConfigError` on key ``config``) a missing file, a
    directory, and a name that is not packaged, listing the packaged names.
    """
    if not isinstance(path_or_name, (str, Path)):
        raise ConfigError("config", path_or_name, "a TOML file path, a packaged name, a dict of sections or a Config")
    return resolve_file(path_or_name, "config", "TOML file", "a packaged name", config_names)


def read_toml(p: Path, key: str = "config") -> dict[str, Any]:
    """Parse a TOML file; every way it can be unreadable is a :class:`ConfigError` on ``key``."""
    try:
        with open(p, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(key, str(p), "an existing TOML file") from None
    except IsADirectoryError:
        raise ConfigError(key, str(p), "a TOML file, not a directory") from None
    except PermissionError:
        raise ConfigError(key, str(p), "a readable file (permission denied)") from None
    except UnicodeDecodeError:
        raise ConfigError(key, str(p), "a UTF-8 TOML text file (this one is binary)") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(key, str(p), f"valid TOML ({exc})") from None
    except OSError as exc:
        raise ConfigError(key, str(p), f"a readable file ({exc.strerror})") from None
    if not data:  # most often a write that failed; the defaults alone are `fri-mpc config` without a file
        raise ConfigError(key, str(p), "a TOML file with at least one [section] (this one has none)")
    return data


def load_config(path_or_name: str | Path | Mapping[str, Any] | Config,
                overrides: Mapping[str, Any] | Iterable[str] | None = ()) -> Config:
    """A validated configuration from a file, a packaged name, a dict or a :class:`Config`.

    ``overrides``: ``"section.key=value"`` strings or a mapping of dotted keys.
    """
    if isinstance(path_or_name, Config):
        return path_or_name.with_overrides(overrides or ())
    if isinstance(path_or_name, Mapping):
        return validate(path_or_name, overrides, source="<dict>")
    p = resolve_config(path_or_name)
    return validate(read_toml(p), overrides, source=str(p))


def to_toml(cfg: Config) -> str:
    """The complete configuration as TOML text (written beside the results)."""

    def fmt(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(fmt(x) for x in v) + "]"
        if isinstance(v, dict):  # an inline table (humanoid.joint_angles_rad), its keys quoted
            return "{" + ", ".join(f"{fmt(str(k))} = {fmt(x)}" for k, x in v.items()) + "}"
        if isinstance(v, float):
            return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf")
        return str(v)

    out = []
    for sec, body in cfg.as_dict().items():
        out.append(f"[{sec}]")
        out += [f"{k} = {fmt(v)}" for k, v in body.items()]
        out.append("")
    return "\n".join(out)


__all__ = ["Config", "load_config", "parse_override", "read_toml", "resolve_config", "to_toml", "validate"]
