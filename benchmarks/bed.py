"""The benchmark bed: the shared settled 5 000-sphere bed, and taller columns built from it.

The shared bed (``settled_bed_5000.dump``: LAMMPS custom dump, columns id radius x y z
contacts) is 5 000 rapeseed spheres settled in a cylinder of radius 9.5 mm on a plate at
z = 0, about 129 mm tall.

Larger beds (e.g. 50 000) are built by **stacking copies vertically** in the same cylinder:

* It keeps what the benchmark is about -- a dense, polydisperse, wall-bounded bed whose
  contacts inside each copy are exactly those of the settled bed (Z ≈ 4.3, about 1 250
  cylinder contacts per copy) -- so the per-particle work stays comparable between 5 000
  and 50 000.
* Lateral tiling does not: copies of a cylinder cannot be tiled without gaps or overlaps,
  and one cylinder wall per copy would multiply the wall work.
* Each copy is lowered onto the one below until the first pair touches (the smallest
  offset with no overlap), so no pair overlaps and the column is as tight as possible.
  The flat bottom of a copy still meets the rough top of the one below with small gaps,
  so the stacked column is *not* at rest: :mod:`lammps_runner` settles it once (cached)
  before anything is timed, and both engines time that same settled state.

``n`` that is not a multiple of 5 000 takes the ``n`` lowest spheres of the stacked column
(the lower part of a settled column is itself settled).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

CYLINDER_RADIUS = 9.5e-3  # m, inner radius of the shared set-up's cylinder


@dataclass(frozen=True)
class Bed:
    """Sphere centres (n, 3) and radii (n,) in metres, plus where they came from."""

    positions: np.ndarray
    radii: np.ndarray
    source: str
    settled: bool

    @property
    def n(self) -> int:
        return len(self.radii)

    @property
    def top(self) -> float:
        return float(np.max(self.positions[:, 2] + self.radii)) if self.n else 0.0


def read_dump(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a LAMMPS custom dump with at least the columns id radius x y z (sorted by id)."""
    path = Path(path)
    lines = path.read_text().splitlines()
    try:
        head = next(i for i, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
        count = int(lines[lines.index("ITEM: NUMBER OF ATOMS") + 1])
    except (StopIteration, ValueError) as exc:
        raise ValueError(f"{path}: not a LAMMPS dump with an 'ITEM: ATOMS' section") from exc
    cols = lines[head].split()[2:]
    missing = {"id", "radius", "x", "y", "z"} - set(cols)
    if missing:
        raise ValueError(f"{path}: dump lacks the columns {sorted(missing)} (has {cols})")
    data = np.loadtxt(lines[head + 1 : head + 1 + count], ndmin=2)
    if len(data) != count:
        raise ValueError(f"{path}: {len(data)} atom rows, header says {count}")
    data = data[np.argsort(data[:, cols.index("id")])]
    pos = data[:, [cols.index("x"), cols.index("y"), cols.index("z")]].copy()
    return pos, data[:, cols.index("radius")].copy()


def write_dump(path: str | Path, positions: np.ndarray, radii: np.ndarray, step: int = 0) -> None:
    """Write sphere centres and radii as a LAMMPS custom dump (id radius x y z)."""
    n = len(radii)
    lo = np.min(positions - radii[:, None], axis=0) - 1e-3
    hi = np.max(positions + radii[:, None], axis=0) + 1e-3
    head = [
        "ITEM: TIMESTEP",
        str(step),
        "ITEM: NUMBER OF ATOMS",
        str(n),
        "ITEM: BOX BOUNDS ff ff ff",
        *(f"{a:.16e} {b:.16e}" for a, b in zip(lo, hi, strict=True)),
        "ITEM: ATOMS id radius x y z",
    ]
    table = np.column_stack([np.arange(1, n + 1), radii, positions])
    tmp = Path(path).with_suffix(".tmp")
    with open(tmp, "w") as fh:
        fh.write("\n".join(head) + "\n")
        np.savetxt(fh, table, fmt=["%d", "%.10e", "%.10e", "%.10e", "%.10e"])
    tmp.replace(path)


def contact_overlaps(positions: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Overlaps (m) of every touching particle pair (for statistics and sanity checks)."""
    from scipy.spatial import cKDTree

    pairs = cKDTree(positions).query_pairs(2.0 * radii.max(), output_type="ndarray")
    if len(pairs) == 0:
        return np.zeros(0)
    gap = np.linalg.norm(positions[pairs[:, 0]] - positions[pairs[:, 1]], axis=1)
    overlap = radii[pairs[:, 0]] + radii[pairs[:, 1]] - gap
    return overlap[overlap > 0]


def stacking_offset(positions: np.ndarray, radii: np.ndarray) -> float:
    """Smallest vertical shift at which a copy of the bed rests on the bed without overlap.

    For every pair (i below, j in the copy) closer than r_i + r_j laterally, the copy must be
    at least z_i - z_j + sqrt((r_i + r_j)^2 - d_xy^2) higher; the offset is the largest
    such bound. Only the top of the bed and the bottom of the copy can interact.
    """
    from scipy.spatial import cKDTree

    z, r = positions[:, 2], radii
    reach = 2.0 * r.max()
    top = np.flatnonzero(z + r > z.max() - 3 * reach)  # candidates below the interface
    bottom = np.flatnonzero(z - r < z.min() + 3 * reach)  # candidates in the copy above
    tree = cKDTree(positions[bottom, :2])
    best = float(np.max(z + r) - np.min(z - r))  # stacked by bounding boxes: always safe
    need = -np.inf
    for i in top:
        for k in tree.query_ball_point(positions[i, :2], reach):
            j = bottom[k]
            dxy2 = float(np.sum((positions[i, :2] - positions[j, :2]) ** 2))
            s2 = (r[i] + r[j]) ** 2 - dxy2
            if s2 > 0:
                need = max(need, z[i] - z[j] + math.sqrt(s2))
    # 10 nm clearance so that the tightest pair just does not overlap
    return min(best, need + 1e-8) if np.isfinite(need) else best


def build_bed(base: str | Path, n: int) -> Bed:
    """The ``n`` lowest spheres of the base bed stacked into as many copies as needed."""
    pos, rad = read_dump(base)
    if n <= 0:
        raise ValueError(f"n = {n} is not allowed: expected n >= 1")
    base_n = len(rad)
    copies = math.ceil(n / base_n)
    if copies > 1:
        dz = stacking_offset(pos, rad)
        pos = np.concatenate([pos + [0.0, 0.0, k * dz] for k in range(copies)])
        rad = np.tile(rad, copies)
    order = np.argsort(pos[:, 2], kind="stable")[:n]
    order.sort()  # keep the copies' id order; only drop the highest spheres
    desc = f"{Path(base).name}" + (f" stacked x{copies}" if copies > 1 else "")
    if n < copies * base_n:
        desc += f", lowest {n}"
    return Bed(pos[order], rad[order], source=desc, settled=copies == 1)


def bed_stats(bed: Bed) -> dict:
    """Numbers that characterise the bed (coordination, wall contacts, size spread)."""
    ov = contact_overlaps(bed.positions, bed.radii)
    rxy = np.hypot(bed.positions[:, 0], bed.positions[:, 1])
    return {
        "n": bed.n,
        "source": bed.source,
        "settled": bed.settled,
        "diameter_mean_mm": float(2e3 * bed.radii.mean()),
        "diameter_sd_mm": float(2e3 * bed.radii.std()),
        "diameter_min_mm": float(2e3 * bed.radii.min()),
        "diameter_max_mm": float(2e3 * bed.radii.max()),
        "height_mm": float(1e3 * bed.top),
        "pp_contacts": int(len(ov)),
        "z_pp": float(2.0 * len(ov) / bed.n),
        "median_overlap_m": float(np.median(ov)) if len(ov) else 0.0,
        "plate_contacts": int(np.sum(bed.radii > bed.positions[:, 2])),
        "cylinder_contacts": int(np.sum(bed.radii > CYLINDER_RADIUS - rxy)),
    }
