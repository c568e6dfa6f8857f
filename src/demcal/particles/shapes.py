"""Multi-sphere (clump) templates: rigid bodies made of overlapping spheres.

A template holds sub-sphere centres (body frame, m) and radii. Its mass properties for a
density are integrated on a voxel grid over the *union* of the spheres (overlaps count once),
then the template is re-centred on its centre of mass and rotated to its principal axes, as
EDEM requires of multi-sphere templates (physics.md §5.1).

>>> t = ClumpTemplate([[0, 0, 0]], [1e-3])
>>> p = t.mass_properties(1000.0)
>>> abs(p.volume / (4 / 3 * 3.141592653589793 * 1e-9) - 1) < 5e-3   # voxels of R/20
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from demcal.core.errors import bad_value


@dataclass(frozen=True)
class MassProperties:
    """Volume (m^3), mass (kg), principal moments (kg m^2, ascending), and the template in
    its principal frame: offsets (k, 3) of the sub-spheres from the centre of mass."""

    volume: float
    mass: float
    principal_inertia: np.ndarray
    offsets: np.ndarray
    radii: np.ndarray
    rotation: np.ndarray  # columns: principal axes in the template's original frame
    com: np.ndarray  # centre of mass in the template's original frame


@dataclass(frozen=True, eq=False)
class ClumpTemplate:
    """Sub-spheres of one rigid particle: ``centres`` (k, 3) m and ``radii`` (k,) m."""

    centres: np.ndarray
    radii: np.ndarray
    name: str = "clump"

    def __post_init__(self):
        c = np.atleast_2d(np.asarray(self.centres, dtype=float))
        r = np.atleast_1d(np.asarray(self.radii, dtype=float))
        if c.ndim != 2 or c.shape[1] != 3 or not np.all(np.isfinite(c)):
            raise bad_value("ClumpTemplate.centres", f"array of shape {c.shape}", "finite (k, 3) centres in m")
        if r.shape != (len(c),):
            raise bad_value("ClumpTemplate.radii", f"array of shape {r.shape}", f"({len(c)},) radii, one per centre")
        bad = ~(np.isfinite(r) & (r > 0))
        if bad.any():
            k = int(np.argmax(bad))
            raise bad_value(f"ClumpTemplate.radii[{k}]", float(r[k]), "radius > 0 m")
        object.__setattr__(self, "centres", c)
        object.__setattr__(self, "radii", r)

    @property
    def count(self) -> int:
        return len(self.radii)

    def mass_properties(self, density: float, *, resolution: float | None = None) -> MassProperties:
        """Integrate volume, centre of mass and inertia of the union of the spheres.

        resolution: voxel edge (m); default R_min / 20 (volume error well below 0.5 %, tested).
        """
        if not (density > 0):
            raise bad_value("density", density, "density > 0 kg/m^3")
        h = float(resolution) if resolution is not None else float(self.radii.min()) / 20.0
        lo = (self.centres - self.radii[:, None]).min(axis=0)
        hi = (self.centres + self.radii[:, None]).max(axis=0)
        n = np.maximum(1, np.ceil((hi - lo) / h).astype(int))
        if int(np.prod(n)) > 60_000_000:
            raise bad_value("resolution", h, f"a voxel edge giving at most 6e7 voxels (not {int(np.prod(n))})")
        axes = [lo[d] + (np.arange(n[d]) + 0.5) * h for d in range(3)]
        # integrate slab by slab along x to bound memory
        vol = 0.0
        first = np.zeros(3)
        second = np.zeros((3, 3))
        Y, Z = np.meshgrid(axes[1], axes[2], indexing="ij")
        for x in axes[0]:
            inside = np.zeros(Y.shape, bool)
            for c, r in zip(self.centres, self.radii, strict=True):
                inside |= (x - c[0]) ** 2 + (Y - c[1]) ** 2 + (Z - c[2]) ** 2 <= r * r
            if not inside.any():
                continue
            ys, zs = Y[inside], Z[inside]
            k = len(ys)
            pts = np.column_stack([np.full(k, x), ys, zs])
            vol += k
            first += pts.sum(axis=0)
            second += pts.T @ pts
        dv = h**3
        volume = vol * dv
        com = first / vol
        cov = second / vol - np.outer(com, com)  # <r r^T> about the COM
        mass = density * volume
        inertia = mass * (np.trace(cov) * np.eye(3) - cov)
        moments, rot = np.linalg.eigh(inertia)
        if np.linalg.det(rot) < 0:
            rot[:, 0] = -rot[:, 0]
        offsets = (self.centres - com) @ rot
        return MassProperties(volume, mass, moments, offsets, self.radii.copy(), rot, com)

    @classmethod
    def along_axis(cls, length: float, width: float, count: int, *, name: str = "clump") -> ClumpTemplate:
        """``count`` equal spheres of diameter ``width`` on a line, spanning ``length`` overall
        (a simple elongated seed, e.g. alfalfa; m).

        >>> ClumpTemplate.along_axis(2.2e-3, 1.2e-3, 3).count
        3
        """
        if not (length >= width > 0):
            raise bad_value("length", length, f"length >= width = {width} m > 0")
        if int(count) < 1:
            raise bad_value("count", count, "count >= 1")
        span = length - width
        xs = np.linspace(-span / 2, span / 2, int(count)) if count > 1 else np.zeros(1)
        return cls(np.column_stack([xs, np.zeros(len(xs)), np.zeros(len(xs))]), np.full(len(xs), width / 2), name)


def quaternion_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (n, 3, 3) of unit quaternions (n, 4) as (w, x, y, z)."""
    q = np.atleast_2d(q)
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1),
    ], axis=1)


def random_orientations(n: int, rng: np.random.Generator) -> np.ndarray:
    """Uniformly random unit quaternions (n, 4) (Shoemake's method)."""
    u1, u2, u3 = rng.random((3, n))
    a, b = np.sqrt(1 - u1), np.sqrt(u1)
    return np.column_stack([a * np.sin(2 * math.pi * u2), a * np.cos(2 * math.pi * u2),
                            b * np.sin(2 * math.pi * u3), b * np.cos(2 * math.pi * u3)])
