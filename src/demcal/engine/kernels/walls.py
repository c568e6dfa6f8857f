"""Wall geometry and motion: closest points on planes, plates, frustums, discs and triangles
(Ericson, Real-Time Collision Detection §5.1.5 for triangles), the one-push rule of a mesh,
the exact rigid motion of moving walls, and wall overlaps for insertion.
"""

import math

import numpy as np
from numba import njit

from demcal.engine.kernels.contact import jkr_break
from demcal.engine.kernels.records import (
    C_E_STAR,
    C_GAMMA,
    TRI_EDGE,
    TRI_FACE,
    TRI_VERTEX,
    WALL_FRUSTUM,
    WALL_PLANE,
    WALL_PLATE,
    WALL_TRIANGLE,
)


@njit(cache=True)
def _triangle_closest(a, ab, ac, nrm, x, y, z):
    """Closest point of triangle (a, a + ab, a + ac) to (x, y, z) (Ericson, Real-Time Collision
    Detection §5.1.5): (cx, cy, cz, nx, ny, nz, distance, region) with region TRI_FACE,
    TRI_EDGE or TRI_VERTEX; the normal points from the closest point to the query point."""
    apx, apy, apz = x - a[0], y - a[1], z - a[2]
    d1 = ab[0] * apx + ab[1] * apy + ab[2] * apz
    d2 = ac[0] * apx + ac[1] * apy + ac[2] * apz
    region = TRI_FACE
    if d1 <= 0.0 and d2 <= 0.0:
        v, w, region = 0.0, 0.0, TRI_VERTEX
    else:
        bpx, bpy, bpz = apx - ab[0], apy - ab[1], apz - ab[2]
        d3 = ab[0] * bpx + ab[1] * bpy + ab[2] * bpz
        d4 = ac[0] * bpx + ac[1] * bpy + ac[2] * bpz
        cpx, cpy, cpz = apx - ac[0], apy - ac[1], apz - ac[2]
        d5 = ab[0] * cpx + ab[1] * cpy + ab[2] * cpz
        d6 = ac[0] * cpx + ac[1] * cpy + ac[2] * cpz
        vc = d1 * d4 - d3 * d2
        vb = d5 * d2 - d1 * d6
        va = d3 * d6 - d5 * d4
        if d3 >= 0.0 and d4 <= d3:
            v, w, region = 1.0, 0.0, TRI_VERTEX
        elif d6 >= 0.0 and d5 <= d6:
            v, w, region = 0.0, 1.0, TRI_VERTEX
        elif vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
            v, w, region = d1 / (d1 - d3), 0.0, TRI_EDGE
        elif vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
            v, w, region = 0.0, d2 / (d2 - d6), TRI_EDGE
        elif va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
            w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
            v, region = 1.0 - w, TRI_EDGE
        else:
            denom = 1.0 / (va + vb + vc)
            v, w = vb * denom, vc * denom
    cx = a[0] + v * ab[0] + w * ac[0]
    cy = a[1] + v * ab[1] + w * ac[1]
    cz = a[2] + v * ab[2] + w * ac[2]
    dx, dy, dz = x - cx, y - cy, z - cz
    dist = math.sqrt(dx * dx + dy * dy + dz * dz)
    if dist > 0.0:
        return cx, cy, cz, dx / dist, dy / dist, dz / dist, dist, region
    return cx, cy, cz, nrm[0], nrm[1], nrm[2], 0.0, region


@njit(cache=True, inline="always")
def _wall_closest(w, kind, origin, e1, e2, e3, prm, x, y, z):
    """Closest point c on the surface of wall w to (x, y, z), the unit normal from c to the
    point, and the signed distance (for planes) or distance (others).

    Takes the wall arrays and the row w, not the rows as views: a view of a row costs a
    reference count per call, and inlined (``inline="always"``) into the per-particle loop
    this is a plain read of a few numbers (benchmarks/README.md, engine3)."""
    k = kind[w]
    if k == WALL_TRIANGLE:
        r = _triangle_closest(origin[w], e1[w], e2[w], e3[w], x, y, z)
        return r[0], r[1], r[2], r[3], r[4], r[5], r[6]
    ox, oy, oz = origin[w, 0], origin[w, 1], origin[w, 2]
    e3x, e3y, e3z = e3[w, 0], e3[w, 1], e3[w, 2]
    rx, ry, rz = x - ox, y - oy, z - oz
    l3 = rx * e3x + ry * e3y + rz * e3z
    if k == WALL_PLANE:
        return x - l3 * e3x, y - l3 * e3y, z - l3 * e3z, e3x, e3y, e3z, l3
    e1x, e1y, e1z = e1[w, 0], e1[w, 1], e1[w, 2]
    e2x, e2y, e2z = e2[w, 0], e2[w, 1], e2[w, 2]
    l1 = rx * e1x + ry * e1y + rz * e1z
    l2 = rx * e2x + ry * e2y + rz * e2z
    if k == WALL_PLATE:
        c1 = min(max(l1, -prm[w, 0]), prm[w, 0])
        c2 = min(max(l2, -prm[w, 1]), prm[w, 1])
        c3 = 0.0
    else:
        rho = math.sqrt(l1 * l1 + l2 * l2)
        if rho > 0.0:
            u1, u2 = l1 / rho, l2 / rho
        else:
            u1, u2 = 1.0, 0.0
        if k == WALL_FRUSTUM:
            r0, r1, h = prm[w, 0], prm[w, 1], prm[w, 2]
            sr, sz = r1 - r0, h
            t = ((rho - r0) * sr + l3 * sz) / (sr * sr + sz * sz)
            t = min(max(t, 0.0), 1.0)
            rc = r0 + t * sr
            c3 = t * sz
        else:  # disc / annulus
            rc = min(max(rho, prm[w, 0]), prm[w, 1])
            c3 = 0.0
        c1, c2 = rc * u1, rc * u2
    cx = ox + c1 * e1x + c2 * e2x + c3 * e3x
    cy = oy + c1 * e1y + c2 * e2y + c3 * e3y
    cz = oz + c1 * e1z + c2 * e2z + c3 * e3z
    dx, dy, dz = x - cx, y - cy, z - cz
    dist = math.sqrt(dx * dx + dy * dy + dz * dz)
    if dist > 0.0:
        return cx, cy, cz, dx / dist, dy / dist, dz / dist, dist
    return cx, cy, cz, e3x, e3y, e3z, 0.0


@njit(cache=True)
def wall_distances(kind, origin, e1, e2, e3, params, pos, rad):
    """Overlap R - distance of every particle with every wall, (n, n_walls) (for insertion)."""
    n, nw = pos.shape[0], kind.shape[0]
    out = np.empty((n, nw))
    for i in range(n):
        for w in range(nw):
            res = _wall_closest(w, kind, origin, e1, e2, e3, params, pos[i, 0], pos[i, 1], pos[i, 2])
            out[i, w] = rad[i] - res[6]
    return out


@njit(cache=True)
def wall_candidates(n, pos, rad, mat, kind, origin, e1, e2, e3, params, wmat, moving, coef, reach, whist):
    """The walls each particle can touch before the next neighbour rebuild, as CSR rows
    (start (n+1), wall indices in increasing order); the history of every other (particle,
    wall) pair is zeroed (it cannot be in contact, so the per-step pass would zero it too).

    A static wall is a candidate while its gap (distance - radius) is below ``reach`` (the
    engine passes skin/2: from ``pos`` = the list-build positions a particle moves at most
    skin/2 before a rebuild, and distance is 1-Lipschitz) plus the JKR reach; a wall with any
    motion (``moving``) is a candidate of every particle."""
    nw = kind.shape[0]
    counts = np.zeros(n, dtype=np.int64)
    flag = np.zeros((n, nw), dtype=np.bool_)
    for i in range(n):
        for w in range(nw):
            ok = moving[w] != 0
            if not ok:
                res = _wall_closest(w, kind, origin, e1, e2, e3, params, pos[i, 0], pos[i, 1], pos[i, 2])
                gam = coef[mat[i], wmat[w], C_GAMMA]
                edge = jkr_break(coef[mat[i], wmat[w], C_E_STAR], rad[i], gam) if gam > 0.0 else 0.0
                ok = res[6] - rad[i] < reach - edge  # edge: the negative JKR break-off overlap
            if ok:
                flag[i, w] = True
                counts[i] += 1
            else:
                for c in range(whist.shape[2]):
                    whist[i, w, c] = 0.0
    start = np.zeros(n + 1, dtype=np.int64)
    for i in range(n):
        start[i + 1] = start[i] + counts[i]
    cand = np.empty(start[n], dtype=np.int64)
    for i in range(n):
        k = start[i]
        for w in range(nw):
            if flag[i, w]:
                cand[k] = w
                k += 1
    return start, cand


@njit(cache=True)
def _mesh_duplicate(w, r, x, y, z, wkind, worigin, we1, we2, we3, wparams):
    """True if the touching triangle w must be skipped so a mesh pushes a sphere once: its
    closest point is on an edge or vertex and another triangle of the same mesh has a face
    contact, or an earlier triangle touches at the same point (a shared edge or vertex).
    Face contacts always count (a sphere in a concave groove touches two faces). physics.md §4.2."""
    res = _triangle_closest(worigin[w], we1[w], we2[w], we3[w], x, y, z)
    if res[7] == TRI_FACE:
        return False
    mesh = wparams[w, 0]
    tol = 1e-9 * r
    for u in range(wkind.shape[0]):
        if u == w or wkind[u] != WALL_TRIANGLE or wparams[u, 0] != mesh:
            continue
        o = _triangle_closest(worigin[u], we1[u], we2[u], we3[u], x, y, z)
        if o[6] >= r:
            continue
        if o[7] == TRI_FACE:
            return True
        if u < w and abs(o[0] - res[0]) <= tol and abs(o[1] - res[1]) <= tol and abs(o[2] - res[2]) <= tol:
            return True
    return False


@njit(cache=True)
def _rodrigues(vx, vy, vz, ax, ay, az, ang):
    c, s = math.cos(ang), math.sin(ang)
    d = ax * vx + ay * vy + az * vz
    cx, cy, cz = ay * vz - az * vy, az * vx - ax * vz, ax * vy - ay * vx
    return (vx * c + cx * s + ax * d * (1 - c), vy * c + cy * s + ay * d * (1 - c),
            vz * c + cz * s + az * d * (1 - c))


@njit(cache=True)
def move_walls(t, dt, worigin, we1, we2, we3, wvel, wang, waxis, wpoint, wstart, wend, wactive):
    """Advance every wall from t to t + dt by its exact rigid motion; set wactive for t + dt."""
    for w in range(worigin.shape[0]):
        # the part of [t, t+dt] inside the motion window
        a = max(t, wstart[w])
        b = min(t + dt, wend[w])
        tau = b - a
        if tau > 0.0:
            for c in range(3):
                wpoint[w, c] += wvel[w, c] * tau
                worigin[w, c] += wvel[w, c] * tau
            ang = wang[w] * tau
            if ang != 0.0:
                ax, ay, az = waxis[w, 0], waxis[w, 1], waxis[w, 2]
                r = _rodrigues(worigin[w, 0] - wpoint[w, 0], worigin[w, 1] - wpoint[w, 1],
                               worigin[w, 2] - wpoint[w, 2], ax, ay, az, ang)
                for c in range(3):
                    worigin[w, c] = wpoint[w, c] + r[c]
                for e in (we1, we2, we3):
                    r = _rodrigues(e[w, 0], e[w, 1], e[w, 2], ax, ay, az, ang)
                    for c in range(3):
                        e[w, c] = r[c]
        tn = t + dt
        wactive[w] = 1 if (tn >= wstart[w] and tn < wend[w]) else 0
