"""The plant registry: engine names -> factories, the built-ins loaded only when asked for.

``[plant] engine`` names a registered plant. Each entry holds

- its **factory**, called with a :class:`~fri_mpc.plants.base.PlantContext`
  (the true LIPM parameters, the disturbance, the support schedule, the
  control period, the ``[plant]`` and ``[simulation]`` settings and the
  plant's own section) and returning a :class:`~fri_mpc.plants.base.Plant`;
- its **settings class**, the typed model of its own configuration section
  (``[mujoco]`` for ``mujoco``), or ``None`` for a plant that reads only
  ``[plant]`` and ``[simulation]`` (``lipm``). The section's name is the
  class's ``section`` attribute; the configuration loader accepts the section
  of every registered plant;
- whether it **can walk** (follow a moving support); a plant that cannot
  says why, and the build refuses a walk on it before anything is built.

The built-in plants are known by name without importing them (so that
validating a configuration does not load MuJoCo); :func:`plant_entry` imports
a built-in's module the first time it is needed, and importing the module
runs its :func:`register_plant` call. A user's own plant registers the same
way, from Python::

    class LagSettings(Settings):
        section: ClassVar[str] = "lag"
        time_constant_s: real(0.0, 1.0, unit="s") = Field(0.01, description="actuator lag")

    register_plant("lag", LagSettings, lambda ctx: LaggedLIPM(ctx), summary="LIPM with an actuator lag")

after which ``{"plant": {"engine": "lag"}, "lag": {"time_constant_s": 0.02}}``
runs through :func:`fri_mpc.simulate` (``examples/own_plant.py``).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any, Callable

from ..errors import ParameterError, UnknownNameError

#: built-in engine name -> the module (in this package) that registers it
BUILTIN_MODULES = {
    "lipm": "lipm",
    "mujoco": "mujoco",
    "humanoid": "humanoid",
}


@dataclass(frozen=True)
class PlantEntry:
    """One registered plant: its factory and what the registry says of it."""

    name: str
    settings_cls: type | None
    factory: Callable[[Any], Any]
    can_walk: bool
    cannot_walk_reason: str
    summary: str

    @property
    def section(self) -> str | None:
        """The configuration section of its own settings (``None``: it has none)."""
        return None if self.settings_cls is None else self.settings_cls.section


PLANTS: dict[str, PlantEntry] = {}


def register_plant(name: str, settings_cls: type | None, factory: Callable[[Any], Any], *, can_walk: bool = True,
                   cannot_walk_reason: str = "", summary: str = "") -> PlantEntry:
    """Make a plant constructible as ``[plant] engine = name``.

    ``settings_cls``: a :class:`fri_mpc.config.Settings` subclass whose
    ``section`` names its configuration section (every key with a default),
    or ``None``. ``factory(context)`` builds the plant from a
    :class:`~fri_mpc.plants.base.PlantContext`; it refuses what it cannot do
    with a :class:`~fri_mpc.errors.ParameterError`. ``can_walk = False``
    needs ``cannot_walk_reason``, the clause that ends the refusal of a walk.
    Registering a name again replaces its entry.
    """
    if not isinstance(name, str) or not name.isidentifier():
        raise ParameterError("register_plant.name", name, "an identifier such as 'my_plant'")
    if not callable(factory):
        raise ParameterError("register_plant.factory", factory, "a callable: factory(PlantContext) -> Plant")
    if settings_cls is not None and not (isinstance(getattr(settings_cls, "section", None), str)
                                         and settings_cls.section.isidentifier()):
        raise ParameterError("register_plant.settings_cls", settings_cls,
                             "None or a Settings subclass whose 'section' names its configuration section")
    if not can_walk and not cannot_walk_reason:
        raise ParameterError("register_plant.cannot_walk_reason", cannot_walk_reason,
                             "why the plant cannot walk (it ends the refusal of a walking configuration)")
    entry = PlantEntry(name, settings_cls, factory, bool(can_walk), cannot_walk_reason, summary)
    PLANTS[name] = entry
    return entry


def plant_names() -> list[str]:
    """Every engine name: the built-ins and those registered since."""
    return sorted(set(BUILTIN_MODULES) | set(PLANTS))


def plant_entry(name: str) -> PlantEntry:
    """The entry of ``name`` (importing a built-in's module if needed)."""
    if name not in PLANTS and name in BUILTIN_MODULES:
        importlib.import_module(f"{__package__}.{BUILTIN_MODULES[name]}")
    try:
        return PLANTS[name]
    except KeyError:
        raise UnknownNameError("plant.engine", name, plant_names()) from None


def registered_sections() -> dict[str, type]:
    """Section name -> settings class of every plant registered so far (built-ins not yet imported are absent)."""
    return {e.section: e.settings_cls for e in PLANTS.values() if e.settings_cls is not None}
