"""Contact models of the LIPM plant: how much of the demanded torque the ground can carry.

A contact model is a strategy object with one method, :meth:`Contact.applied_cop`:
the ground reaction's centre of pressure given the one the controller
demands and the support polygon of the moment.

- :class:`IdealContact` (``plant.contact = "ideal"``): any demanded torque is
  applied (the paper's assumption; the CoP may lie outside the sole).
- :class:`RigidFoot` (``"rigid_foot"``): the ground reaction cannot leave the
  sole, so the applied CoP is the demanded one projected onto the polygon: the
  foot rotates about the edge and only the torque that edge can carry reaches
  the body.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from ..errors import UnknownNameError
from ..support import SupportPolygon


class Contact(Protocol):
    name: str

    def applied_cop(self, cop_demanded_m: np.ndarray, polygon: SupportPolygon) -> np.ndarray:
        """The CoP that acts, in [m]."""
        ...


class IdealContact:
    """Every demanded torque reaches the body."""

    name = "ideal"

    def applied_cop(self, cop_demanded_m: np.ndarray, polygon: SupportPolygon) -> np.ndarray:
        return cop_demanded_m


class RigidFoot:
    """The CoP is confined to the support polygon (projection onto it)."""

    name = "rigid_foot"

    def applied_cop(self, cop_demanded_m: np.ndarray, polygon: SupportPolygon) -> np.ndarray:
        if not polygon.is_bounded or polygon.contains_xy(float(cop_demanded_m[0]), float(cop_demanded_m[1])):
            return cop_demanded_m
        return polygon.project(cop_demanded_m)


CONTACT_MODELS = {c.name: c for c in (IdealContact, RigidFoot)}


def make_contact(name: str) -> Contact:
    """The contact model called ``name`` (``plant.contact``)."""
    try:
        return CONTACT_MODELS[name]()
    except KeyError:
        raise UnknownNameError("plant.contact", name, sorted(CONTACT_MODELS)) from None
