"""The table of every key, derived from the typed settings, and ``--explain``.

:data:`SCHEMA` maps each section to its keys (:class:`Key`: kind, default,
unit, range or choices, meaning), read off the models of :mod:`.settings`;
nothing here is defined twice. :func:`explain` lists it, followed by the
section of every plant registered from Python since
(:func:`fri_mpc.register_plant`); ``fri-mpc config --explain`` prints it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..plants.registry import registered_sections
from .settings import SECTIONS, Settings, Spec, field_spec


@dataclass(frozen=True)
class Key:
    """One configuration key, as ``--explain`` shows it."""

    section: str
    name: str
    default: Any
    doc: str
    spec: Spec

    @property
    def type(self) -> str:
        return self.spec.kind

    @property
    def unit(self) -> str:
        return self.spec.unit

    def range_text(self) -> str:
        return self.spec.range_text()


def _keys(section: str, model: type[Settings] | None = None) -> dict[str, Key]:
    model = SECTIONS[section] if model is None else model
    out = {}
    for name, info in model.model_fields.items():
        default = info.default
        if isinstance(default, tuple):
            default = [list(v) if isinstance(v, tuple) else v for v in default]
        out[name] = Key(section, name, default, info.description or "", field_spec(model, name))
    return out


SCHEMA: dict[str, dict[str, Key]] = {section: _keys(section) for section in SECTIONS}


def _toml_value(v: Any) -> str:
    if isinstance(v, str):
        return '"' + v + '"'
    if isinstance(v, bool):
        return str(v).lower()
    return str(v)


def registered_schema() -> dict[str, dict[str, Key]]:
    """:data:`SCHEMA` and, after it, the keys of every plant section registered from Python so far."""
    user = {sec: _keys(sec, cls) for sec, cls in registered_sections().items() if sec not in SCHEMA}
    return {**SCHEMA, **user}


def explain() -> str:
    """Plain-text listing of every key: default, unit, range, meaning (registered plants' sections included)."""
    lines = []
    for sec, keys in registered_schema().items():
        lines.append(f"[{sec}]")
        for k in keys.values():
            lines.append(f"  {k.name} = {_toml_value(k.default)}    # [{k.unit}] {k.range_text()}; {k.doc}")
        lines.append("")
    return "\n".join(lines)
