"""Host side of the mesh parts: arrays from a scene's TRIANGLE walls, rebuilds, loads.

One part is the set of facets of one ``Scene.add_mesh`` call (same mesh id): one material, one
motion, one pose (rotation R and translation t: world = R body + t; identity at t = 0, so the
body frame is the scene's frame). The facets are stored once in the body frame and binned once.
"""

from __future__ import annotations

import numba
import numpy as np

from demcal.core.errors import ConfigError
from demcal.engine.mesh import contacts, grid

MAX_GRID_PAIRS = 50_000_000  # (cell, facet) registrations: ~0.6 GB; beyond that the grid is unreasonable


def bin_parts(ta, tab, tac, tpart, nparts, *, h, margin):
    """Grid of every part in its body frame: (glo, gdims, goff, h, gkey, gtri)."""
    glo = np.zeros((nparts, 3))
    gdims = np.ones((nparts, 3), dtype=np.int64)
    goff = np.zeros(nparts, dtype=np.int64)
    off = 0
    for p in range(nparts):
        sel = tpart == p
        v = np.concatenate([ta[sel], ta[sel] + tab[sel], ta[sel] + tac[sel]])
        lo, hi = v.min(axis=0) - margin, v.max(axis=0) + margin
        glo[p] = lo
        gdims[p] = np.maximum(1, np.ceil((hi - lo) / h).astype(np.int64))
        goff[p] = off
        off += int(np.prod(gdims[p]))
        if off > 2**62:
            raise ConfigError(f"mesh part {p} is too large for its grid ({gdims[p].tolist()} cells of {h:.3g} m)")
    dummy_k, dummy_t = np.zeros(0, np.int64), np.zeros(0, np.int64)
    m = grid.bin_triangles(ta, tab, tac, tpart, glo, gdims, goff, h, margin, True, dummy_k, dummy_t)
    if m > MAX_GRID_PAIRS:
        raise ConfigError(f"the mesh parts' facets fill {m} grid cells (cell {h:.3g} m): facets much larger than the "
                          "particles; split large flat facets or use a primitive plane/plate for them")
    keys, tris = np.empty(m, np.int64), np.empty(m, np.int64)
    grid.bin_triangles(ta, tab, tac, tpart, glo, gdims, goff, h, margin, False, keys, tris)
    order = np.lexsort((tris, keys))
    return glo, gdims, goff, float(h), keys[order], tris[order]


class MeshParts:
    """Every mesh part of a scene as flat arrays, plus the per-particle candidate and history lists.

    walls: the scene's walls; ``rows``: their indices that are TRIANGLE walls.
    """

    # arrays that change during a run (saved in checkpoints)
    STATE = ("pR", "pt", "pvel", "pang", "paxis", "ppoint", "pstart", "pend", "pactive", "prho", "pdisp",
             "cstart", "ctri", "sstart", "stri", "shist", "pload", "overflow")

    def __init__(self, walls, rows, material_index, *, h: float, margin: float):
        rows = np.asarray(rows, dtype=np.int64)
        mesh_ids = np.array([walls[k].params[0] for k in rows])
        ids, tpart = np.unique(mesh_ids, return_inverse=True)
        order = np.argsort(tpart, kind="stable")  # facets of one part contiguous
        self.rows, tpart = rows[order], tpart[order].astype(np.int64)
        ws = [walls[k] for k in self.rows]
        self.ta = np.array([w.origin for w in ws], dtype=float).reshape(-1, 3)
        self.tab = np.array([w.e1 for w in ws], dtype=float).reshape(-1, 3)
        self.tac = np.array([w.e2 for w in ws], dtype=float).reshape(-1, 3)
        self.tn = np.array([w.e3 for w in ws], dtype=float).reshape(-1, 3)
        self.tpart = tpart
        # vertex ids from coincident coordinates (topology for the shared edge/vertex rules)
        verts = np.stack([self.ta, self.ta + self.tab, self.ta + self.tac], axis=1).reshape(-1, 3)
        _, inv = np.unique(verts, axis=0, return_inverse=True)
        self.tvid = inv.reshape(-1, 3).astype(np.int64)
        P = len(ids)
        self.nparts = P
        first = [int(np.flatnonzero(tpart == p)[0]) for p in range(P)]
        self.part_walls = [tuple(int(k) for k in self.rows[tpart == p]) for p in range(P)]
        self.pmat = np.array([material_index(ws[f].material) for f in first], dtype=np.int64)
        self.pR = np.tile(np.eye(3), (P, 1, 1))
        self.pt = np.zeros((P, 3))
        self.pvel, self.paxis, self.ppoint = np.zeros((P, 3)), np.zeros((P, 3)), np.zeros((P, 3))
        self.pang, self.pstart, self.pend = np.zeros(P), np.zeros(P), np.zeros(P)
        self.pactive, self.prho, self.pdisp = np.zeros(P, np.int64), np.zeros(P), np.zeros(P)
        self.centroid = np.array([verts.reshape(-1, 9)[tpart == p].reshape(-1, 3).mean(axis=0) for p in range(P)])
        self.glo, self.gdims, self.goff, self.h, self.gkey, self.gtri = bin_parts(
            self.ta, self.tab, self.tac, self.tpart, P, h=h, margin=margin)
        self.cstart = np.zeros(1, np.int64)
        self.ctri = np.zeros(0, np.int32)
        self.sstart = np.zeros(1, np.int64)
        self.stri = np.zeros(0, np.int32)
        self.shist = np.zeros((0, contacts.HIST))
        self.pload = np.zeros((P, 6))
        nth = numba.config.NUMBA_NUM_THREADS
        self.overflow = np.zeros(nth, np.int64)
        self.lacc = np.zeros((nth, P, 6))
        self.thist = np.zeros((nth, 1, contacts.HIST))
        self.scratch = np.zeros((nth, 1, contacts.SCRATCH_COLS))
        # parts that ever had a motion (their candidate lists allow for it; set_motion, set_spin)
        self.ever_moving = np.zeros(P, dtype=bool)
        self.listed_moving = np.ones(P, dtype=bool)  # how the current lists treat each part
        for p in range(P):
            self.set_motion(p, ws[first[p]].motion, 0.0)

    # ------------------------------------------------------------------ motion
    def world_vertices(self, p: int) -> np.ndarray:
        sel = self.tpart == p
        v = np.concatenate([self.ta[sel], self.ta[sel] + self.tab[sel], self.ta[sel] + self.tac[sel]])
        return v @ self.pR[p].T + self.pt[p]

    def reference_point(self, p: int) -> np.ndarray:
        """The part's load reference point now (its axis point; else its vertex centroid)."""
        return self.ppoint[p].copy()

    def set_motion(self, p: int, motion, time: float) -> None:
        from demcal.geometry.motion import Motion

        if motion is None:
            motion = Motion(start=0.0, end=1e-300)
        self.pvel[p] = motion.velocity
        self.pang[p] = motion.angular_velocity
        self.paxis[p] = motion.axis
        if motion.axis_point is not None:
            self.ppoint[p] = motion.axis_point
        else:
            self.ppoint[p] = self.pR[p] @ self.centroid[p] + self.pt[p]
        self.pstart[p], self.pend[p] = motion.start, motion.end
        self.pactive[p] = 1 if motion.start <= time < motion.end else 0
        self.ever_moving[p] |= bool(np.any(self.pvel[p] != 0.0) or self.pang[p] != 0.0)
        v = self.world_vertices(p) - self.ppoint[p]
        a = self.paxis[p]
        self.prho[p] = float(np.sqrt(np.max(np.sum(np.cross(v, a) ** 2, axis=1)))) if len(v) else 0.0

    # ------------------------------------------------------------------ lists
    def rebuild(self, n: int, pos, rad, skin: float, pos_ref=None, mat=None, coef=None) -> None:
        """New candidate lists (particles and parts where they are now); histories kept. With
        ``pos_ref`` (the particles at the neighbour-list build), ``mat`` and ``coef`` the lists of
        parts at rest are the tighter ones of grid.build_candidates."""
        moving = None
        self.listed_moving[:] = True
        if pos_ref is not None:
            self.ever_moving |= np.any(self.pvel != 0.0, axis=1) | (self.pang != 0.0)
            self.listed_moving[:] = self.ever_moving
            moving = self.ever_moving.astype(np.int64)
        self.cstart, self.ctri = grid.build_candidates(
            n, pos, rad, skin, self.ta, self.tab, self.tac, self.tn, self.pR, self.pt, self.glo, self.gdims,
            self.goff, self.h, self.gkey, self.gtri, pos_ref, mat, self.pmat, coef, moving)
        if len(self.sstart) != n + 1:
            raise RuntimeError("internal error: mesh history rows do not match the particles")
        self.sstart, self.stri, self.shist = contacts.resize_slots(
            n, self.cstart, self.sstart, self.stri, self.shist, contacts.SPARE_SLOTS)
        row = int(np.max(np.diff(self.cstart))) if n else 0
        if row > self.scratch.shape[1]:
            self.scratch = np.zeros((self.scratch.shape[0], row, contacts.SCRATCH_COLS))
        self.pdisp[:] = 0.0

    def lists_too_tight(self) -> bool:
        """True when a part now has a motion but its candidate lists were built for a part at rest
        (the host must rebuild them before the next step)."""
        self.ever_moving |= np.any(self.pvel != 0.0, axis=1) | (self.pang != 0.0)
        return bool(np.any(self.ever_moving & ~self.listed_moving))

    def keep_rows(self, keep: np.ndarray) -> None:
        """Drop the history rows of removed particles (before the next rebuild)."""
        counts = np.diff(self.sstart)
        row = np.repeat(np.arange(len(counts)), counts)
        sel = keep[row]
        self.stri, self.shist = self.stri[sel], self.shist[sel]
        self.sstart = np.concatenate([[0], np.cumsum(counts[keep])]).astype(np.int64)

    def add_rows(self, k: int) -> None:
        """Empty history rows for ``k`` new particles."""
        self.sstart = np.concatenate([self.sstart, np.full(k, self.sstart[-1])]).astype(np.int64)

    def reset_rows(self, n: int) -> None:
        self.sstart = np.zeros(n + 1, np.int64)
        self.stri = np.zeros(0, np.int32)
        self.shist = np.zeros((0, contacts.HIST))

    # ------------------------------------------------------------------ kernel arguments
    def force_args(self):
        return (self.cstart, self.ctri, self.sstart, self.stri, self.shist, self.scratch, self.thist,
                self.ta, self.tab, self.tac, self.tn, self.tpart, self.tvid, self.pmat, self.pR, self.pt,
                self.pvel, self.pang, self.paxis, self.ppoint, self.pactive)

    def record(self) -> contacts.MeshArrays:
        """The arrays as the kernels take them (build again after a rebuild: arrays are replaced)."""
        return contacts.MeshArrays(*self.force_args(), self.pstart, self.pend, self.prho, self.pdisp, self.lacc,
                                   self.pload, self.overflow, contacts.COS_SMOOTH)

    def overlaps(self, pos, rad) -> np.ndarray:
        """Largest facet overlap (m) of each sphere (-inf if none near)."""
        return grid.mesh_overlaps(np.ascontiguousarray(pos, dtype=float), np.ascontiguousarray(rad, dtype=float),
                                  self.ta, self.tab, self.tac, self.tn, self.pR, self.pt, self.glo, self.gdims,
                                  self.goff, self.h, self.gkey, self.gtri)

    def contact_count(self) -> int:
        """Wall contacts with history now (occupied slots)."""
        return int(np.count_nonzero(self.stri >= 0))

    def nbytes(self) -> int:
        return int(sum(v.nbytes for v in vars(self).values() if isinstance(v, np.ndarray)))

    def state(self) -> dict[str, np.ndarray]:
        return {k: getattr(self, k) for k in self.STATE}

    def load_state(self, arrays: dict[str, np.ndarray]) -> None:
        for k in self.STATE:
            setattr(self, k, np.ascontiguousarray(arrays[k]))
        row = int(np.max(np.diff(self.cstart))) if len(self.cstart) > 1 else 0
        if row > self.scratch.shape[1]:
            self.scratch = np.zeros((self.scratch.shape[0], row, contacts.SCRATCH_COLS))

