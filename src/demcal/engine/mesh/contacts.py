"""Mesh-part contacts (Numba): one push per part where facets meet, sparse history, loads.

Hand-written: the contact law is the engine's (``_contact``); what is new here is deciding
which facets of a part touch a sphere and carrying the tangential spring between them.

Per particle and step, over its candidate facets (``grid``):

1. Closest point of each facet, in the part's frame (the particle is moved into it, so the
   facets never move in memory); touching if r - distance > 0 (JKR: > -delta_c).
2. One push per part where facets meet (physics.md §4.2, LIGGGHTS/Lethe rules): an edge or
   vertex contact is dropped when a facet sharing a vertex with it touches on its face, or
   touches at the same point (a shared edge or vertex: the lower facet index keeps it).
3. Smooth surface: of two remaining contacts of one part whose normals differ by less than
   ``SMOOTH_ANGLE_DEG`` (a finely tessellated curved or flat surface, concave side) only the
   deeper one pushes, so the force does not double near a facet edge. Contacts at larger
   angles (a V-groove, a cell of a metering disc) all push.
4. History: the contact list holds, per particle near a part, a slot (facet, tangential and
   rolling springs: 4 + 48 bytes) per contact plus ``SPARE_SLOTS`` free ones. A kept contact finds
   its facet's slot; a new one takes over the slot of a facet of the same part that stopped
   pushing this step and whose normal is within the smooth angle (the sphere rolled onto the
   neighbouring facet: the spring moves with it), else a free slot with zero springs. Slots
   of facets that no longer push are freed. A new contact that finds no free slot pushes with
   a fresh spring in that step and the step ends with MESH_SLOTS: the host then rebuilds the
   lists with a slot for it (its first step's tangential increment v_t dt is not kept).
5. Force and torque on the particle (as a primitive wall's) and, per thread, the load on the
   part: force -F and torque -((x_i - p) x F + T_i) about the part's reference point p.
"""

import math
from typing import NamedTuple

import numba
import numpy as np
from numba import njit, prange

from demcal.engine.kernels.contact import contact, jkr_break
from demcal.engine.kernels.records import C_E_STAR, C_GAMMA
from demcal.engine.kernels.walls import _rodrigues
from demcal.engine.mesh.closest import TRI_FACE, triangle_closest

SMOOTH_ANGLE_DEG = 10.0
COS_SMOOTH = math.cos(math.radians(SMOOTH_ANGLE_DEG))
SPARE_SLOTS = 1  # free history slots per particle near a part, beyond those in use
HIST = 6  # tangential displacement (3) + rolling spring moment (3)

MESH_REBUILD = 5  # advance's status when a part moved more than skin/2 since its lists were built
MESH_SLOTS = 6  # advance's status after a step in which a new contact found no free history slot


class MeshArrays(NamedTuple):
    """Every array the mesh kernels use (engine.mesh.parts.MeshParts builds it).

    cstart (n+1), ctri (m,) int32: candidate facets per particle; sstart (n+1), stri (s,),
    shist (s, 6): history slots (facet or -1, springs); scratch (threads, rows, 8), thist
    (threads, 1, 6): per-thread work space; ta, tab, tac, tn (T, 3): facets in the body frame;
    tpart (T,), tvid (T, 3): part and vertex ids; pmat (P,); pose pR (P, 3, 3), pt (P, 3);
    motion pvel, paxis, ppoint (P, 3), pang, pstart, pend, prho, pdisp (P,), pactive (P,);
    lacc (threads, P, 6), pload (P, 6): loads; overflow (threads,); cos_smooth.
    """

    cstart: np.ndarray
    ctri: np.ndarray
    sstart: np.ndarray
    stri: np.ndarray
    shist: np.ndarray
    scratch: np.ndarray
    thist: np.ndarray
    ta: np.ndarray
    tab: np.ndarray
    tac: np.ndarray
    tn: np.ndarray
    tpart: np.ndarray
    tvid: np.ndarray
    pmat: np.ndarray
    pR: np.ndarray
    pt: np.ndarray
    pvel: np.ndarray
    pang: np.ndarray
    paxis: np.ndarray
    ppoint: np.ndarray
    pactive: np.ndarray
    pstart: np.ndarray
    pend: np.ndarray
    prho: np.ndarray
    pdisp: np.ndarray
    lacc: np.ndarray
    pload: np.ndarray
    overflow: np.ndarray
    cos_smooth: float


# scratch columns per touching candidate (rows 0..nt-1; _CAND: its index in the particle's candidates)
_NX, _NY, _NZ, _DIST, _REGION, _STATE, _SLOT, _CAND = 0, 1, 2, 3, 4, 5, 6, 7
SCRATCH_COLS = 8
# states
_FAR, _DROPPED, _KEPT = 0.0, 1.0, 2.0


@njit(cache=True, inline="always")
def _connected(tvid, t, u):
    for a in range(3):
        for b in range(3):
            if tvid[t, a] == tvid[u, b]:
                return True
    return False


@njit(cache=True, inline="always")
def _body_point(p, pR, pt, x, y, z):
    """World point (x, y, z) in part p's frame: R^T (x - t)."""
    R = pR[p]
    dx, dy, dz = x - pt[p, 0], y - pt[p, 1], z - pt[p, 2]
    return (R[0, 0] * dx + R[1, 0] * dy + R[2, 0] * dz,
            R[0, 1] * dx + R[1, 1] * dy + R[2, 1] * dz,
            R[0, 2] * dx + R[1, 2] * dy + R[2, 2] * dz)


@njit(cache=True, inline="always")
def _facet_normal(t, xb, yb, zb, ri, edge, R, ta, tab, tac, tn):
    """Step 1 for facet t and the body point (xb, yb, zb): (world normal towards the particle,
    distance, region, reached). A facet whose plane is farther than the reach (r - edge) gets
    its face normal without the closest-point work: most candidates stop there."""
    nbx, nby, nbz = tn[t, 0], tn[t, 1], tn[t, 2]
    hp = nbx * (xb - ta[t, 0]) + nby * (yb - ta[t, 1]) + nbz * (zb - ta[t, 2])
    if ri - abs(hp) <= edge:  # the facet's plane is at least as far as the facet
        sg = 1.0 if hp >= 0.0 else -1.0  # the face normal towards the particle (for spring transfer)
        return (sg * (R[0, 0] * nbx + R[0, 1] * nby + R[0, 2] * nbz),
                sg * (R[1, 0] * nbx + R[1, 1] * nby + R[1, 2] * nbz),
                sg * (R[2, 0] * nbx + R[2, 1] * nby + R[2, 2] * nbz), abs(hp), TRI_FACE, False)
    # tuples, not row views: no array structs built per facet
    r = triangle_closest((ta[t, 0], ta[t, 1], ta[t, 2]), (tab[t, 0], tab[t, 1], tab[t, 2]),
                         (tac[t, 0], tac[t, 1], tac[t, 2]), (nbx, nby, nbz), xb, yb, zb)
    return (R[0, 0] * r[3] + R[0, 1] * r[4] + R[0, 2] * r[5],
            R[1, 0] * r[3] + R[1, 1] * r[4] + R[1, 2] * r[5],
            R[2, 0] * r[3] + R[2, 1] * r[4] + R[2, 2] * r[5], r[6], r[7], ri - r[6] > edge)


@njit(cache=True, inline="always")
def _edge(i, p, rad, mat, pmat, coef):
    """The reach margin of particle i on part p: 0, or the JKR break-off overlap (< 0)."""
    gam = coef[mat[i], pmat[p], C_GAMMA]
    return jkr_break(coef[mat[i], pmat[p], C_E_STAR], rad[i], gam) if gam > 0.0 else 0.0


@njit(cache=True, inline="always")
def _row_contacts(i, k0, k1, s, ctri, pos, rad, mat, ta, tab, tac, tn, tpart, tvid, pmat, pR, pt,
                  coef, cos_smooth):
    """Steps 1-3 for particle i: scratch rows 0..nt-1 get, for each touching candidate in
    candidate order, normal (world), distance, region, state (_DROPPED, _KEPT) and its index in
    the candidates; returns nt. Candidates that do not touch leave no row (steps 2-4 never
    read them: the slot transfer recomputes the one normal it needs, _facet_normal)."""
    ri = rad[i]
    x, y, z = pos[i, 0], pos[i, 1], pos[i, 2]
    last = -1
    xb, yb, zb, edge = 0.0, 0.0, 0.0, 0.0
    nt = 0
    for q in range(k1 - k0):
        t = ctri[k0 + q]
        p = tpart[t]
        if p != last:
            xb, yb, zb = _body_point(p, pR, pt, x, y, z)
            edge = _edge(i, p, rad, mat, pmat, coef)
            last = p
        nx, ny, nz, dist, region, reached = _facet_normal(t, xb, yb, zb, ri, edge, pR[p], ta, tab, tac, tn)
        if not reached:
            continue
        s[nt, _NX], s[nt, _NY], s[nt, _NZ] = nx, ny, nz
        s[nt, _DIST] = dist
        s[nt, _REGION] = region
        s[nt, _STATE] = _KEPT
        s[nt, _SLOT] = -1.0
        s[nt, _CAND] = q
        nt += 1
    tol = 1e-9 * ri
    # 2. edge / vertex contacts that a connected facet already covers (decided on the touching
    # set only, so the result does not depend on the order of the candidates)
    for q in range(nt):
        if s[q, _REGION] == TRI_FACE:
            continue
        t = ctri[k0 + int(s[q, _CAND])]
        for u in range(nt):
            if u == q:
                continue
            tu = ctri[k0 + int(s[u, _CAND])]
            if tpart[tu] != tpart[t] or not _connected(tvid, t, tu):
                continue
            if s[u, _REGION] == TRI_FACE:
                s[q, _STATE] = -_DROPPED  # provisional: still counts as touching for the others
                break
            # same closest point: c = x - dist n
            same = True
            for c in range(3):
                if abs(s[u, _DIST] * s[u, c] - s[q, _DIST] * s[q, c]) > tol:
                    same = False
            if same and (s[u, _REGION] < s[q, _REGION] or (s[u, _REGION] == s[q, _REGION] and tu < t)):
                s[q, _STATE] = -_DROPPED
                break
    for q in range(nt):
        if s[q, _STATE] < 0.0:
            s[q, _STATE] = _DROPPED
    # 3. near-parallel contacts of one part: the deepest pushes
    for q in range(nt):
        if s[q, _STATE] != _KEPT:
            continue
        t = ctri[k0 + int(s[q, _CAND])]
        for u in range(nt):
            if u == q or abs(s[u, _STATE]) != _KEPT:
                continue
            tu = ctri[k0 + int(s[u, _CAND])]
            if tpart[tu] != tpart[t]:
                continue
            dot = s[q, _NX] * s[u, _NX] + s[q, _NY] * s[u, _NY] + s[q, _NZ] * s[u, _NZ]
            if dot > cos_smooth and (s[u, _DIST] < s[q, _DIST] or (s[u, _DIST] == s[q, _DIST] and tu < t)):
                s[q, _STATE] = -_KEPT  # dropped, but still a member of the set compared against
                break
    for q in range(nt):
        if s[q, _STATE] < 0.0:
            s[q, _STATE] = _DROPPED
    return nt


@njit(cache=True, inline="always")
def _assign_slots(i, k0, k1, nt, s, ctri, tpart, s0, s1, stri, shist, cos_smooth, pos, rad, mat, ta, tab, tac,
                  tn, pmat, pR, pt, coef):
    """Step 4: scratch column _SLOT gets each kept contact's history slot (-1: none free)."""
    # a facet that keeps pushing keeps its slot
    for q in range(nt):
        if s[q, _STATE] != _KEPT:
            continue
        t = ctri[k0 + int(s[q, _CAND])]
        for j in range(s0, s1):
            if stri[j] == t:
                s[q, _SLOT] = j
                break
    # a new contact takes the spring of a neighbouring facet of the part that stopped pushing
    for q in range(nt):
        if s[q, _STATE] != _KEPT or s[q, _SLOT] >= 0.0:
            continue
        t = ctri[k0 + int(s[q, _CAND])]
        best, best_dot = -1, cos_smooth
        for j in range(s0, s1):
            tj = stri[j]
            if tj < 0 or tpart[tj] != tpart[t]:
                continue
            used = False
            for u in range(nt):
                if s[u, _SLOT] == j:
                    used = True
            if used:
                continue
            for u in range(k1 - k0):  # the old facet's current normal (if it is still a candidate)
                if ctri[k0 + u] == tj:
                    p = tpart[tj]
                    xb, yb, zb = _body_point(p, pR, pt, pos[i, 0], pos[i, 1], pos[i, 2])
                    r = _facet_normal(tj, xb, yb, zb, rad[i], _edge(i, p, rad, mat, pmat, coef), pR[p], ta, tab,
                                      tac, tn)
                    dot = s[q, _NX] * r[0] + s[q, _NY] * r[1] + s[q, _NZ] * r[2]
                    if dot > best_dot:
                        best, best_dot = j, dot
                    break
        if best >= 0:
            stri[best] = t
            s[q, _SLOT] = best
    # free slots of facets that stopped pushing, then give new contacts the free slots
    for j in range(s0, s1):
        if stri[j] < 0:
            continue
        used = False
        for u in range(nt):
            if s[u, _SLOT] == j:
                used = True
        if not used:
            stri[j] = -1
            for c in range(shist.shape[1]):
                shist[j, c] = 0.0
    for q in range(nt):
        if s[q, _STATE] != _KEPT or s[q, _SLOT] >= 0.0:
            continue
        for j in range(s0, s1):
            if stri[j] < 0:
                stri[j] = ctri[k0 + int(s[q, _CAND])]
                s[q, _SLOT] = j
                break


@njit(parallel=True, cache=True)
def mesh_forces(n, pos, vel, omega, rad, mass, mat, force, torque, cstart, ctri, sstart, stri, shist,
                scratch, thist, ta, tab, tac, tn, tpart, tvid, pmat, pR, pt, pvel, pang, paxis, ppoint,
                pactive, coef, dt_hist, rolling_model, rolling_damping,
                clip_normal, coulomb_on_total, reduced_lever, cos_smooth, row_overlap, row_contacts, lacc,
                overflow):
    """Add every mesh-part contact to force/torque (after the particle and primitive-wall sums)
    and the parts' loads to ``lacc`` (threads, parts, 6); counts contacts without a free slot
    in ``overflow`` (they push, with zero springs)."""
    lacc[:] = 0.0
    switches = (rolling_model, rolling_damping, clip_normal, coulomb_on_total, reduced_lever)
    for i in prange(n):
        k0, k1 = cstart[i], cstart[i + 1]
        if k0 == k1:
            continue
        tid = numba.get_thread_id()
        s = scratch[tid]
        nt = _row_contacts(i, k0, k1, s, ctri, pos, rad, mat, ta, tab, tac, tn, tpart, tvid, pmat, pR, pt,
                           coef, cos_smooth)
        _assign_slots(i, k0, k1, nt, s, ctri, tpart, sstart[i], sstart[i + 1], stri, shist, cos_smooth, pos, rad,
                      mat, ta, tab, tac, tn, pmat, pR, pt, coef)
        ri, mi = rad[i], mass[i]
        x, y, z = pos[i, 0], pos[i, 1], pos[i, 2]
        wix, wiy, wiz = omega[i, 0], omega[i, 1], omega[i, 2]
        fx, fy, fz, tx, ty, tz, tb = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        worst = row_overlap[i]
        ncont = 0
        for q in range(nt):
            if s[q, _STATE] != _KEPT:
                continue
            t = ctri[k0 + int(s[q, _CAND])]
            p = tpart[t]
            mw = pmat[p]
            nx, ny, nz, dist = s[q, _NX], s[q, _NY], s[q, _NZ], s[q, _DIST]
            delta = ri - dist
            cx, cy, cz = x - dist * nx, y - dist * ny, z - dist * nz
            vwx, vwy, vwz = 0.0, 0.0, 0.0
            if pactive[p]:
                om = pang[p]
                px, py, pz = cx - ppoint[p, 0], cy - ppoint[p, 1], cz - ppoint[p, 2]
                ax, ay, az = paxis[p, 0], paxis[p, 1], paxis[p, 2]
                vwx = pvel[p, 0] + om * (ay * pz - az * py)
                vwy = pvel[p, 1] + om * (az * px - ax * pz)
                vwz = pvel[p, 2] + om * (ax * py - ay * px)
            rci = (ri - delta) if reduced_lever else ri
            vrx = vel[i, 0] - vwx - rci * (wiy * nz - wiz * ny)
            vry = vel[i, 1] - vwy - rci * (wiz * nx - wix * nz)
            vrz = vel[i, 2] - vwz - rci * (wix * ny - wiy * nx)
            j = int(s[q, _SLOT])
            if j >= 0:
                hist, k = shist, j
            else:
                overflow[tid] += 1
                hist, k = thist[tid], 0
                for c in range(HIST):
                    hist[0, c] = 0.0
            res = contact(delta, (nx, ny, nz), rci, 0.0, (vrx, vry, vrz), (wix, wiy, wiz), (0.0, 0.0, 0.0),
                          ri, mi, 1.4 * mi * ri * ri, coef, mat[i], mw, hist, k, dt_hist, switches, True)
            fx += res[0]
            fy += res[1]
            fz += res[2]
            tx += res[3]
            ty += res[4]
            tz += res[5]
            tb += res[10]
            # load on the part about its reference point: -((x - p) x F + T)
            rx, ry, rz = x - ppoint[p, 0], y - ppoint[p, 1], z - ppoint[p, 2]
            lacc[tid, p, 0] -= res[0]
            lacc[tid, p, 1] -= res[1]
            lacc[tid, p, 2] -= res[2]
            lacc[tid, p, 3] -= ry * res[2] - rz * res[1] + res[3]
            lacc[tid, p, 4] -= rz * res[0] - rx * res[2] + res[4]
            lacc[tid, p, 5] -= rx * res[1] - ry * res[0] + res[5]
            ncont += 1
            ov = max(delta, 0.0) / ri
            if ov > worst:
                worst = ov
        force[i, 0] += fx
        force[i, 1] += fy
        force[i, 2] += fz
        torque[i, 0] += tx
        torque[i, 1] += ty
        torque[i, 2] += tz
        torque[i, 3] += tb
        row_overlap[i] = worst
        row_contacts[i] += ncont


@njit(cache=True)
def sum_loads(lacc, pload):
    """Per-part loads (parts, 6): force (N) and torque (N m) summed over the threads."""
    for p in range(pload.shape[0]):
        for c in range(6):
            v = 0.0
            for th in range(lacc.shape[0]):
                v += lacc[th, p, c]
            pload[p, c] = v


@njit(cache=True)
def move_parts(t, dt, pR, pt, pvel, pang, paxis, ppoint, pstart, pend, pactive, prho, pdisp):
    """Advance each part from t to t + dt by its exact rigid motion (translate, then rotate about
    the moved axis point, as primitive walls do); returns the largest displacement bound of
    any part's vertices since the last candidate build (|V| + |Omega| rho_max) tau summed."""
    worst = 0.0
    for p in range(pR.shape[0]):
        a = max(t, pstart[p])
        b = min(t + dt, pend[p])
        tau = b - a
        if tau > 0.0:
            for c in range(3):
                ppoint[p, c] += pvel[p, c] * tau
                pt[p, c] += pvel[p, c] * tau
            ang = pang[p] * tau
            if ang != 0.0:
                ax, ay, az = paxis[p, 0], paxis[p, 1], paxis[p, 2]
                r = _rodrigues(pt[p, 0] - ppoint[p, 0], pt[p, 1] - ppoint[p, 1], pt[p, 2] - ppoint[p, 2],
                                    ax, ay, az, ang)
                for c in range(3):
                    pt[p, c] = ppoint[p, c] + r[c]
                for col in range(3):  # R <- Rot R, column by column
                    r = _rodrigues(pR[p, 0, col], pR[p, 1, col], pR[p, 2, col], ax, ay, az, ang)
                    for c in range(3):
                        pR[p, c, col] = r[c]
            v = math.sqrt(pvel[p, 0] ** 2 + pvel[p, 1] ** 2 + pvel[p, 2] ** 2)
            pdisp[p] += (v + abs(pang[p]) * prho[p]) * tau
        tn = t + dt
        pactive[p] = 1 if (tn >= pstart[p] and tn < pend[p]) else 0
        if pdisp[p] > worst:
            worst = pdisp[p]
    return worst


@njit(cache=True)
def resize_slots(n, cstart, old_start, old_tri, old_hist, spare):
    """History slots for the new candidate lists: the occupied ones (kept, same particle rows)
    plus ``spare`` free ones for each particle that has more candidates than contacts."""
    counts = np.empty(n, dtype=np.int64)
    for i in range(n):
        occ = 0
        for j in range(old_start[i], old_start[i + 1]):
            if old_tri[j] >= 0:
                occ += 1
        counts[i] = occ + min(max(cstart[i + 1] - cstart[i] - occ, 0), spare)
    start = np.zeros(n + 1, dtype=np.int64)
    for i in range(n):
        start[i + 1] = start[i] + counts[i]
    tri = np.full(start[n], -1, dtype=np.int32)
    hist = np.zeros((start[n], old_hist.shape[1]))
    for i in range(n):
        k = start[i]
        for j in range(old_start[i], old_start[i + 1]):
            if old_tri[j] >= 0:
                tri[k] = old_tri[j]
                for c in range(old_hist.shape[1]):
                    hist[k, c] = old_hist[j, c]
                k += 1
    return start, tri, hist


@njit(cache=True)
def mesh_step_forces(n, pos, vel, omega, rad, mass, mat, force, torque, mesh, coef, opts, dt_hist, row_overlap,
                     row_contacts):
    """The mesh parts' share of one force evaluation (after the pair and primitive-wall pass)."""
    if mesh.tpart.shape[0] == 0:
        return
    rolling_model, rolling_damping, clip_normal, coulomb_on_total, reduced_lever = opts
    m = mesh
    mesh_forces(n, pos, vel, omega, rad, mass, mat, force, torque, m.cstart, m.ctri, m.sstart, m.stri, m.shist,
                m.scratch, m.thist, m.ta, m.tab, m.tac, m.tn, m.tpart, m.tvid, m.pmat, m.pR, m.pt, m.pvel, m.pang,
                m.paxis, m.ppoint, m.pactive, coef, dt_hist, rolling_model,
                rolling_damping, clip_normal, coulomb_on_total, reduced_lever, m.cos_smooth, row_overlap,
                row_contacts, m.lacc, m.overflow)
    sum_loads(m.lacc, m.pload)


@njit(cache=True)
def move_mesh(t, dt, mesh):
    """Move every part from t to t + dt; the largest displacement bound since the last build (m)."""
    m = mesh
    if m.pR.shape[0] == 0:
        return 0.0
    return move_parts(t, dt, m.pR, m.pt, m.pvel, m.pang, m.paxis, m.ppoint, m.pstart, m.pend, m.pactive, m.prho,
                      m.pdisp)


@njit(cache=True)
def mesh_overflow(mesh):
    """Contacts so far that found no free history slot (all threads)."""
    return mesh.overflow.sum()
