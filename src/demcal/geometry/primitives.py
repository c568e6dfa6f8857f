"""Primitive walls, each a thin surface described in a local frame (origin, e1, e2, e3).

Kinds (e3 is the normal or the axis):
- ``PLANE``: infinite, one-sided; particles live on the +e3 side.
- ``PLATE``: finite rectangle |x1| <= a, |x2| <= b, two-sided.
- ``FRUSTUM``: lateral surface of a cone frustum (a cylinder when r0 == r1), radius r0 at
  x3 = 0 and r1 at x3 = h, two-sided (inner and outer side).
- ``DISC``: annulus r_in <= rho <= r_out at x3 = 0, two-sided.
- ``TRIANGLE``: one facet of a mesh (origin = vertex a, e1 = b - a, e2 = c - a, e3 = unit
  normal, params[0] = the mesh's id), two-sided; see ``geometry.mesh``.

Contacts use the closest point on the surface, so rims and edges behave like rounded edges.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from demcal.core.errors import bad_value
from demcal.geometry.motion import Motion


class WallKind(IntEnum):
    PLANE = 0
    PLATE = 1
    FRUSTUM = 2
    DISC = 3
    TRIANGLE = 4


def _unit(name: str, v) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) == 0:
        raise bad_value(name, v, "a non-zero vector of three finite numbers")
    return a / np.linalg.norm(a)


def _point(name: str, v) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise bad_value(name, v, "three finite numbers (x, y, z) in m")
    return a


def _positive(name: str, v, allow_zero: bool = False) -> float:
    x = float(v)
    if not np.isfinite(x) or x < 0 or (x == 0 and not allow_zero):
        raise bad_value(name, v, f"a finite length {'>=' if allow_zero else '>'} 0 m")
    return x


def frame_from_axis(axis: np.ndarray, hint: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Right-handed orthonormal (e1, e2, e3) with e3 = axis; e1 along ``hint`` projected."""
    e3 = axis / np.linalg.norm(axis)
    if hint is None or abs(float(np.dot(hint, e3))) > 0.999 * np.linalg.norm(hint):
        hint = np.array([1.0, 0.0, 0.0]) if abs(e3[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = hint - np.dot(hint, e3) * e3
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(e3, e1)
    return e1, e2, e3


@dataclass(frozen=True, eq=False)
class Wall:
    """One wall surface: kind, local frame, shape parameters, material name, motion."""

    kind: WallKind
    origin: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    e3: np.ndarray
    params: tuple[float, float, float]
    material: object  # demcal.materials.Material (kept untyped to avoid a layer import cycle)
    motion: Motion | None = None
    name: str = ""
    tags: dict = field(default_factory=dict)

    def with_motion(self, motion: Motion | None) -> Wall:
        return Wall(self.kind, self.origin, self.e1, self.e2, self.e3, self.params, self.material,
                    motion, self.name, dict(self.tags))


def Plane(point, normal, material, motion=None, name="plane") -> Wall:
    """An infinite one-sided plane through ``point``; particles on the ``normal`` side.

    >>> Plane((0, 0, 0), (0, 0, 1), material=None).kind.name
    'PLANE'
    """
    e1, e2, e3 = frame_from_axis(_unit("normal", normal))
    return Wall(WallKind.PLANE, _point("point", point), e1, e2, e3, (0.0, 0.0, 0.0), material, motion, name)


def Plate(center, normal, half_size, material, *, direction=None, motion=None, name="plate") -> Wall:
    """A finite rectangle of half-sizes (a, b) along (e1, e2); ``direction`` sets e1."""
    hs = np.asarray(half_size, dtype=float)
    if hs.shape != (2,):
        raise bad_value("half_size", half_size, "two half-lengths (a, b) in m")
    a, b = (_positive("half_size", x) for x in hs)
    hint = None if direction is None else _unit("direction", direction)
    e1, e2, e3 = frame_from_axis(_unit("normal", normal), hint)
    return Wall(WallKind.PLATE, _point("center", center), e1, e2, e3, (a, b, 0.0), material, motion, name)


def Frustum(base, axis, radius_bottom, radius_top, height, material, *, motion=None, name="frustum") -> Wall:
    """Lateral surface of a cone frustum (cylinder if both radii are equal)."""
    r0 = _positive("radius_bottom", radius_bottom, allow_zero=True)
    r1 = _positive("radius_top", radius_top, allow_zero=True)
    if r0 == 0 and r1 == 0:
        raise bad_value("radius_top", radius_top, "radius_bottom or radius_top > 0")
    h = _positive("height", height)
    e1, e2, e3 = frame_from_axis(_unit("axis", axis))
    return Wall(WallKind.FRUSTUM, _point("base", base), e1, e2, e3, (r0, r1, h), material, motion, name)


def Disc(center, normal, radius, material, *, inner_radius=0.0, motion=None, name="disc") -> Wall:
    """An annulus inner_radius <= rho <= radius (a full disc by default), two-sided."""
    r = _positive("radius", radius)
    ri = _positive("inner_radius", inner_radius, allow_zero=True)
    if ri >= r:
        raise bad_value("inner_radius", inner_radius, f"inner_radius < radius = {r}")
    e1, e2, e3 = frame_from_axis(_unit("normal", normal))
    return Wall(WallKind.DISC, _point("center", center), e1, e2, e3, (ri, r, 0.0), material, motion, name)
