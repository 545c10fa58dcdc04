"""The table of every key, derived from the typed settings, and ``--explain``.

:data:`SCHEMA` maps each section to its keys (:class:`Key`: kind, default,
unit, range or choices, meaning), read off the models of :mod:`.settings`;
nothing here is defined twice. ``fri-mpc config --explain`` prints it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .settings import SECTIONS, Spec, field_spec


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


def _keys(section: str) -> dict[str, Key]:
    model = SECTIONS[section]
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


def explain() -> str:
    """Plain-text listing of every key: default, unit, range, meaning."""
    lines = []
    for sec, keys in SCHEMA.items():
        lines.append(f"[{sec}]")
        for k in keys.values():
            lines.append(f"  {k.name} = {_toml_value(k.default)}    # [{k.unit}] {k.range_text()}; {k.doc}")
        lines.append("")
    return "\n".join(lines)
