"""Triangle binning and per-particle candidate lists for mesh parts (Numba).

Hand-written: no library bins triangles for a DEM neighbour search in Numba. Each part's facets
are binned ONCE, in the part's own (body) frame, into a uniform grid of cell size ``h`` (the
particle cell size, 2 r_max + skin): a facet is registered in every cell its bounding box,
grown by ``margin`` = r_max + skin, touches. Only occupied cells are stored, as sorted
(key, facet) pairs, so a large scene costs memory for its facets, not for its empty space.

At a neighbour-list rebuild every particle is taken into each part's frame, looks up its one
cell (binary search) and keeps the facets closer than r_i + skin: its candidates. The list
stays valid while particles move less than skin/2 and parts less than skin/2 (the host
rebuilds when either is exceeded), so each step costs O(particles + candidates).
"""

import math

import numpy as np
from numba import njit, prange

from demcal.engine.kernels.contact import jkr_break
from demcal.engine.kernels.records import C_E_STAR, C_GAMMA
from demcal.engine.mesh.closest import triangle_closest


@njit(cache=True)
def _cell_range(lo, hi, glo, h, dims):
    """Index ranges (inclusive) of the cells that the box [lo, hi] touches, clipped to the grid."""
    out = np.empty((3, 2), dtype=np.int64)
    for d in range(3):
        a = int(math.floor((lo[d] - glo[d]) / h))
        b = int(math.floor((hi[d] - glo[d]) / h))
        out[d, 0] = min(max(a, 0), dims[d] - 1)
        out[d, 1] = min(max(b, 0), dims[d] - 1)
    return out


@njit(cache=True)
def bin_triangles(ta, tab, tac, tpart, glo, gdims, goff, h, margin, count_only, keys, tris):
    """Register every facet in the cells its margin-grown box touches; returns the pair count.

    With ``count_only`` the pairs are only counted (so the caller can size ``keys``/``tris``)."""
    m = 0
    lo = np.empty(3)
    hi = np.empty(3)
    for t in range(ta.shape[0]):
        p = tpart[t]
        for d in range(3):
            a, b, c = ta[t, d], ta[t, d] + tab[t, d], ta[t, d] + tac[t, d]
            lo[d] = min(a, min(b, c)) - margin
            hi[d] = max(a, max(b, c)) + margin
        r = _cell_range(lo, hi, glo[p], h, gdims[p])
        for i in range(r[0, 0], r[0, 1] + 1):
            for j in range(r[1, 0], r[1, 1] + 1):
                for k in range(r[2, 0], r[2, 1] + 1):
                    if not count_only:
                        keys[m] = goff[p] + (i * gdims[p, 1] + j) * gdims[p, 2] + k
                        tris[m] = t
                    m += 1
    return m


@njit(cache=True)
def _to_body(R, tr, x, y, z):
    """Body-frame coordinates R^T (x - t) of a world point."""
    dx, dy, dz = x - tr[0], y - tr[1], z - tr[2]
    return (R[0, 0] * dx + R[1, 0] * dy + R[2, 0] * dz,
            R[0, 1] * dx + R[1, 1] * dy + R[2, 1] * dz,
            R[0, 2] * dx + R[1, 2] * dy + R[2, 2] * dz)


@njit(cache=True)
def _cell_key(p, xb, yb, zb, glo, gdims, goff, h):
    """Key of the cell of body point (xb, yb, zb) in part p's grid, -1 outside the grid."""
    i = int(math.floor((xb - glo[p, 0]) / h))
    j = int(math.floor((yb - glo[p, 1]) / h))
    k = int(math.floor((zb - glo[p, 2]) / h))
    if i < 0 or j < 0 or k < 0 or i >= gdims[p, 0] or j >= gdims[p, 1] or k >= gdims[p, 2]:
        return -1
    return goff[p] + (i * gdims[p, 1] + j) * gdims[p, 2] + k


@njit(cache=True)
def _cell_facets(p, pR, pt, x, y, z, glo, gdims, goff, h, gkey):
    """World point (x, y, z) in part p's frame and the range [a, b) of ``gtri`` rows binned in its
    cell (a == b outside the grid): the look-up both the candidate build and the placement test make."""
    xb, yb, zb = _to_body(pR[p], pt[p], x, y, z)
    key = _cell_key(p, xb, yb, zb, glo, gdims, goff, h)
    if key < 0:
        return xb, yb, zb, 0, 0
    return xb, yb, zb, np.searchsorted(gkey, key, side="left"), np.searchsorted(gkey, key, side="right")


@njit(parallel=True, cache=True)
def _candidate_pass(n, pos, rad, skin, ta, tab, tac, tn, pR, pt, glo, gdims, goff, h, gkey, gtri,
                    count_only, cstart, ctri, counts, pos_ref, mat, pmat, coef, moving):
    for i in prange(n):
        c = 0
        base = cstart[i]
        # what particle i may still move before the next neighbour rebuild, seen from here: skin/2
        # from pos_ref, so skin/2 + |x - pos_ref| from x (<= skin)
        dx, dy, dz = pos[i, 0] - pos_ref[i, 0], pos[i, 1] - pos_ref[i, 1], pos[i, 2] - pos_ref[i, 2]
        free = 0.5 * skin + math.sqrt(dx * dx + dy * dy + dz * dz)
        for p in range(pR.shape[0]):
            if moving[p]:
                reach = rad[i] + skin
            else:  # a resting part: the particle's own travel and the JKR range, at most the skin
                gam = coef[mat[i], pmat[p], C_GAMMA]
                edge = jkr_break(coef[mat[i], pmat[p], C_E_STAR], rad[i], gam) if gam > 0.0 else 0.0
                reach = rad[i] + min(skin, free - edge)
            xb, yb, zb, a, b = _cell_facets(p, pR, pt, pos[i, 0], pos[i, 1], pos[i, 2], glo, gdims, goff, h, gkey)
            for q in range(a, b):
                t = gtri[q]
                # the plane is no farther than the facet: most binned facets stop here
                hp = tn[t, 0] * (xb - ta[t, 0]) + tn[t, 1] * (yb - ta[t, 1]) + tn[t, 2] * (zb - ta[t, 2])
                if abs(hp) >= reach:
                    continue
                r = triangle_closest((ta[t, 0], ta[t, 1], ta[t, 2]), (tab[t, 0], tab[t, 1], tab[t, 2]),
                                     (tac[t, 0], tac[t, 1], tac[t, 2]), (tn[t, 0], tn[t, 1], tn[t, 2]), xb, yb, zb)
                if r[6] < reach:
                    if not count_only:
                        ctri[base + c] = t
                    c += 1
        counts[i] = c


def build_candidates(n, pos, rad, skin, ta, tab, tac, tn, pR, pt, glo, gdims, goff, h, gkey, gtri,
                     pos_ref=None, mat=None, pmat=None, coef=None, moving=None):
    """Per-particle candidate facets (CSR ``cstart`` (n+1,), ``ctri`` (m,) int32, ascending per row).

    A facet is a candidate of particle i if it is closer than r_i + skin (a part that moves: both
    may travel skin/2 before a rebuild), or, on a part at rest (``moving[p] == 0``), closer than
    r_i + min(skin, skin/2 + |x_i - pos_ref_i| + JKR range): only the particle travels, at most
    skin/2 from ``pos_ref`` (its place at the neighbour-list build). Without ``moving`` every part
    counts as moving. Tighter lists change no force: a facet left out cannot touch before the
    next rebuild.

    >>> import numpy as np
    >>> from demcal.engine.mesh.parts import bin_parts
    >>> a = np.zeros((1, 3)); ab = np.array([[1.0, 0, 0]]); ac = np.array([[0, 1.0, 0]])
    >>> g = bin_parts(a, ab, ac, np.zeros(1, np.int64), 1, h=0.1, margin=0.05)
    >>> pos = np.array([[0.2, 0.2, 0.035], [0.2, 0.2, 0.5]])
    >>> s, t = build_candidates(2, pos, np.full(2, 0.03), 0.01, a, ab, ac, np.array([[0, 0, 1.0]]),
    ...                         np.eye(3)[None], np.zeros((1, 3)), *g)
    >>> s.tolist(), t.tolist()
    ([0, 1, 1], [0])
    """
    P = pR.shape[0]
    if moving is None:
        moving = np.ones(P, dtype=np.int64)
        pos_ref, mat, pmat = pos, np.zeros(n, np.int64), np.zeros(P, np.int64)
        coef = np.zeros((1, 1, max(C_E_STAR, C_GAMMA) + 1))
    counts = np.zeros(n, dtype=np.int64)
    cstart = np.zeros(n + 1, dtype=np.int64)
    dummy = np.zeros(0, dtype=np.int32)
    _candidate_pass(n, pos, rad, skin, ta, tab, tac, tn, pR, pt, glo, gdims, goff, h, gkey, gtri, True,
                    cstart, dummy, counts, pos_ref, mat, pmat, coef, moving)
    cstart[1:] = np.cumsum(counts)
    ctri = np.empty(int(cstart[-1]), dtype=np.int32)
    _candidate_pass(n, pos, rad, skin, ta, tab, tac, tn, pR, pt, glo, gdims, goff, h, gkey, gtri, False,
                    cstart, ctri, counts, pos_ref, mat, pmat, coef, moving)
    return cstart, ctri


@njit(parallel=True, cache=True)
def mesh_overlaps(pos, rad, ta, tab, tac, tn, pR, pt, glo, gdims, goff, h, gkey, gtri):
    """Largest overlap r - distance of each sphere with any facet (-inf if none is near); for
    placing new particles. Facets are found through the grid, so radii must be <= r_max."""
    n = pos.shape[0]
    out = np.full(n, -np.inf)
    for i in prange(n):
        for p in range(pR.shape[0]):
            xb, yb, zb, a, b = _cell_facets(p, pR, pt, pos[i, 0], pos[i, 1], pos[i, 2], glo, gdims, goff, h, gkey)
            for q in range(a, b):
                t = gtri[q]
                r = triangle_closest(ta[t], tab[t], tac[t], tn[t], xb, yb, zb)
                out[i] = max(out[i], rad[i] - r[6])
    return out
