"""Forces of one step: pair contacts per list entry, then per particle the pair sums, the
wall contacts and gravity (two passes, no write races, no atomics).

``pair_row``, ``pair_sums`` and ``wall_row`` are the per-particle bodies, one Python source
each: the CUDA kernels call them (one thread per particle), the CPU kernels ``pair_forces``
and ``gather_forces`` inline them into their prange loops (no hand-written copies).
"""

import math

from numba import literally, njit, prange, types
from numba.extending import overload

from demcal.engine.kernels.contact import contact, jkr_break
from demcal.engine.kernels.records import (
    C_E_STAR,
    C_GAMMA,
    HISTORY_COLUMNS,
    ROLLING_NONE,
    WALL_HISTORY_COLUMNS,
    WALL_TRIANGLE,
)
from demcal.engine.kernels.rolling import CODES as ROLLING_CODES
from demcal.engine.kernels.rolling import needs_inertia
from demcal.engine.kernels.walls import _mesh_duplicate, _wall_closest


def _pair_row(i, pos, vel, omega, rad, mass, mat, nbr_start, nbr_j, hist,
             coef, dt_hist, rolling_model, rolling_damping,
             clip_normal, coulomb_on_total, reduced_lever, pf, pti, ptj, row_overlap, row_contacts):
    """Contact forces of the listed pairs (i, j > i) of particle i, one result per pair entry.

    Shared by the CPU kernel (inlined in its prange loop) and the CUDA kernel (one thread).
    At most 30 arguments: CPython passes longer calls as *args, which Numba cannot inline."""
    xi, yi, zi, ri, mi = pos[i, 0], pos[i, 1], pos[i, 2], rad[i], mass[i]
    # row-invariant loads out of the entry loop (the compiler cannot: the result stores might alias)
    vix, viy, viz = vel[i, 0], vel[i, 1], vel[i, 2]
    wix, wiy, wiz = omega[i, 0], omega[i, 1], omega[i, 2]
    mati = mat[i]
    switches = (rolling_model, rolling_damping, clip_normal, coulomb_on_total, reduced_lever)
    epsd = needs_inertia(rolling_model)  # only some models (EPSD damping) use the rolling inertia
    worst = 0.0
    ncont = 0
    for k in range(nbr_start[i], nbr_start[i + 1]):
        j = nbr_j[k]
        dx = xi - pos[j, 0]
        dy = yi - pos[j, 1]
        dz = zi - pos[j, 2]
        rj = rad[j]
        rsum = ri + rj
        d2 = dx * dx + dy * dy + dz * dz
        matj = mat[j]
        gam = coef[mati, matj, C_GAMMA]
        reach = rsum
        if gam > 0.0 and d2 >= rsum * rsum:  # JKR: cohesion acts across a small gap
            reach = rsum - jkr_break(coef[mati, matj, C_E_STAR], ri * rj / rsum, gam)
        if d2 >= reach * reach:
            for c in range(HISTORY_COLUMNS):  # a constant count: stores, not a memset call per entry
                hist[k, c] = 0.0
            for c in range(3):
                pf[k, c] = 0.0
            for c in range(4):
                pti[k, c] = 0.0
                ptj[k, c] = 0.0
            continue
        d = math.sqrt(d2)
        delta = rsum - d
        nx, ny, nz = dx / d, dy / d, dz / d
        if reduced_lever:
            rci, rcj = ri - 0.5 * delta, rj - 0.5 * delta
        else:
            rci, rcj = ri, rj
        wjx, wjy, wjz = omega[j, 0], omega[j, 1], omega[j, 2]
        # rotational part of the contact-point velocity: (r_ci w_i + r_cj w_j) x n
        sx = rci * wix + rcj * wjx
        sy = rci * wiy + rcj * wjy
        sz = rci * wiz + rcj * wjz
        vrx = vix - vel[j, 0] - (sy * nz - sz * ny)
        vry = viy - vel[j, 1] - (sz * nx - sx * nz)
        vrz = viz - vel[j, 2] - (sx * ny - sy * nx)
        mj = mass[j]
        m_star = mi * mj / (mi + mj)
        r_star = ri * rj / rsum
        i_roll = 1.0 / (1.0 / (1.4 * mi * ri * ri) + 1.0 / (1.4 * mj * rj * rj)) if epsd else 0.0
        res = contact(delta, (nx, ny, nz), rci, rcj, (vrx, vry, vrz), (wix, wiy, wiz), (wjx, wjy, wjz),
                      r_star, m_star, i_roll, coef, mati, matj, hist, k, dt_hist, switches, False)
        pf[k, 0], pf[k, 1], pf[k, 2] = res[0], res[1], res[2]
        pti[k, 0], pti[k, 1], pti[k, 2], pti[k, 3] = res[3], res[4], res[5], res[10]
        ptj[k, 0], ptj[k, 1], ptj[k, 2], ptj[k, 3] = res[6], res[7], res[8], res[11]
        ncont += 1
        rmin = min(ri, rj)
        if delta > worst * rmin * 0.9999999:  # else delta / rmin cannot beat worst: no division
            ov = max(delta, 0.0) / rmin
            if ov > worst:
                worst = ov
    row_overlap[i] = worst
    row_contacts[i] = ncont


def _pair_sums(i, mass, gravity, nbr_start, rev_start, rev_k, pf, pti, ptj, row_overlap, row_contacts):
    """Gravity plus the pair results of particle i, as (fx, fy, fz, tx, ty, tz, budget, worst
    overlap, contacts): its own entries (j > i), then minus the force / plus the j torque of the
    entries that list it as j."""
    mi = mass[i]
    fx, fy, fz = mi * gravity[0], mi * gravity[1], mi * gravity[2]
    tx, ty, tz, tb = 0.0, 0.0, 0.0, 0.0
    for k in range(nbr_start[i], nbr_start[i + 1]):
        fx += pf[k, 0]
        fy += pf[k, 1]
        fz += pf[k, 2]
        tx += pti[k, 0]
        ty += pti[k, 1]
        tz += pti[k, 2]
        tb += pti[k, 3]
    ncont = row_contacts[i]
    for q in range(rev_start[i], rev_start[i + 1]):
        k = rev_k[q]
        if pf[k, 0] != 0.0 or pf[k, 1] != 0.0 or pf[k, 2] != 0.0:
            ncont += 1
        fx -= pf[k, 0]
        fy -= pf[k, 1]
        fz -= pf[k, 2]
        tx += ptj[k, 0]
        ty += ptj[k, 1]
        tz += ptj[k, 2]
        tb += ptj[k, 3]
    return fx, fy, fz, tx, ty, tz, tb, row_overlap[i], ncont


def _wall_contact(i, w, pos, vel, omega, rad, mass, mat, wkind, worigin, we1, we2, we3, wparams, wmat, wvel, wang,
                  waxis, wpoint, wactive, whist, coef, switches, dt_hist, acc):
    """The contact of particle i with wall w added to ``acc`` (as returned by ``_pair_sums``);
    returns the new tuple. whist: (n * n_walls, columns), the history of (i, w) in row i * n_walls + w."""
    reduced_lever = switches[4]
    nw = wkind.shape[0]
    mi = mass[i]
    ri = rad[i]
    x, y, z = pos[i, 0], pos[i, 1], pos[i, 2]
    fx, fy, fz, tx, ty, tz, tb, worst, ncont = acc
    cx, cy, cz, nx, ny, nz, dist = _wall_closest(w, wkind, worigin, we1, we2, we3, wparams, x, y, z)
    delta = ri - dist
    mw = wmat[w]
    gam = coef[mat[i], mw, C_GAMMA]
    edge = jkr_break(coef[mat[i], mw, C_E_STAR], ri, gam) if gam > 0.0 else 0.0
    if delta <= edge or (wkind[w] == WALL_TRIANGLE and
                         _mesh_duplicate(w, ri, x, y, z, wkind, worigin, we1, we2, we3, wparams)):
        for c in range(WALL_HISTORY_COLUMNS):  # a constant count: stores, not a memset call
            whist[i * nw + w, c] = 0.0
        return acc
    # wall velocity at the contact point: V + Omega a x (c - p)
    vwx, vwy, vwz = 0.0, 0.0, 0.0
    if wactive[w]:
        om = wang[w]
        px, py, pz = cx - wpoint[w, 0], cy - wpoint[w, 1], cz - wpoint[w, 2]
        ax, ay, az = waxis[w, 0], waxis[w, 1], waxis[w, 2]
        vwx = wvel[w, 0] + om * (ay * pz - az * py)
        vwy = wvel[w, 1] + om * (az * px - ax * pz)
        vwz = wvel[w, 2] + om * (ax * py - ay * px)
    rci = (ri - delta) if reduced_lever else ri
    wix, wiy, wiz = omega[i, 0], omega[i, 1], omega[i, 2]
    vrx = vel[i, 0] - vwx - rci * (wiy * nz - wiz * ny)
    vry = vel[i, 1] - vwy - rci * (wiz * nx - wix * nz)
    vrz = vel[i, 2] - vwz - rci * (wix * ny - wiy * nx)
    res = contact(delta, (nx, ny, nz), rci, 0.0, (vrx, vry, vrz), (wix, wiy, wiz), (0.0, 0.0, 0.0),
                  ri, mi, 1.4 * mi * ri * ri, coef, mat[i], mw, whist, i * nw + w, dt_hist, switches, True)
    row, lc = i * nw + w, whist.shape[1] - 6  # the last 6 columns keep this contact's force and torque on i
    whist[row, lc], whist[row, lc + 1], whist[row, lc + 2] = res[0], res[1], res[2]  # (wall loads)
    whist[row, lc + 3], whist[row, lc + 4], whist[row, lc + 5] = res[3], res[4], res[5]
    fx += res[0]
    fy += res[1]
    fz += res[2]
    tx += res[3]
    ty += res[4]
    tz += res[5]
    tb += res[10]
    ncont += 1
    ov = max(delta, 0.0) / ri
    if ov > worst:
        worst = ov
    return fx, fy, fz, tx, ty, tz, tb, worst, ncont


wall_contact = njit(cache=True)(_wall_contact)
_wall_contact_inline = njit(cache=True, inline="always")(_wall_contact)


def _wall_row(i, pos, vel, omega, rad, mass, mat, wkind, worigin, we1, we2, we3, wparams, wmat, wvel, wang, waxis,
              wpoint, wactive, whist, coef, switches, dt_hist, acc):
    """Every wall contact of particle i added to ``acc`` (the CUDA path: all walls each step).
    E* = 0 is "never touch": engine/ensemble.py packs scenes with zero pair coefficients between
    them, so a particle skips the walls of other scenes (the CPU candidate lists never hold them)."""
    e_row = mat[i]
    for w in range(wkind.shape[0]):
        if coef[e_row, wmat[w], C_E_STAR] == 0.0:
            continue
        acc = wall_contact(i, w, pos, vel, omega, rad, mass, mat, wkind, worigin, we1, we2, we3, wparams, wmat, wvel,
                           wang, waxis, wpoint, wactive, whist, coef, switches, dt_hist, acc)
    return acc


# One source, two compilations: device functions for CUDA, Numba-IR-inlined bodies for the CPU
# loops (inline="always": no call, so no reference counting of the array arguments per particle,
# which is what made a called row cost half the speed before).
pair_row = njit(cache=True)(_pair_row)
pair_sums = njit(cache=True)(_pair_sums)
wall_row = njit(cache=True)(_wall_row)
_pair_sums_inline = njit(cache=True, inline="always")(_pair_sums)


@njit(parallel=True, cache=True)
def pair_forces(n, pos, vel, omega, rad, mass, mat, nbr_start, nbr_j, hist,
                coef, dt_hist, rolling_model, rolling_damping,
                clip_normal, coulomb_on_total, reduced_lever, pf, pti, ptj, row_overlap, row_contacts):
    """Contact forces of every listed pair; results per pair entry (no write races).

    The loop body is ``pair_row``'s, written out: inlining it (``inline="always"``) measured
    12 % slower on the benchmark bed (0.97 vs 0.86 ms CPU per pass, benchmarks/README.md), so
    this one copy stays; tests/engine/test_kernels_source.py keeps the two texts identical.

    ``rolling_model`` is a compile-time constant here (one compiled pass per rolling model,
    picked by ``pair_forces_by_model``): the model dispatch of the contact law then folds to the
    one model, which measured 5 % of the pass on the benchmark bed (benchmarks/README.md, engine3)."""
    literally(rolling_model)
    for i in prange(n):
        xi, yi, zi, ri, mi = pos[i, 0], pos[i, 1], pos[i, 2], rad[i], mass[i]
        # row-invariant loads out of the entry loop (the compiler cannot: the result stores might alias)
        vix, viy, viz = vel[i, 0], vel[i, 1], vel[i, 2]
        wix, wiy, wiz = omega[i, 0], omega[i, 1], omega[i, 2]
        mati = mat[i]
        switches = (rolling_model, rolling_damping, clip_normal, coulomb_on_total, reduced_lever)
        epsd = needs_inertia(rolling_model)  # only some models (EPSD damping) use the rolling inertia
        worst = 0.0
        ncont = 0
        for k in range(nbr_start[i], nbr_start[i + 1]):
            j = nbr_j[k]
            dx = xi - pos[j, 0]
            dy = yi - pos[j, 1]
            dz = zi - pos[j, 2]
            rj = rad[j]
            rsum = ri + rj
            d2 = dx * dx + dy * dy + dz * dz
            matj = mat[j]
            gam = coef[mati, matj, C_GAMMA]
            reach = rsum
            if gam > 0.0 and d2 >= rsum * rsum:  # JKR: cohesion acts across a small gap
                reach = rsum - jkr_break(coef[mati, matj, C_E_STAR], ri * rj / rsum, gam)
            if d2 >= reach * reach:
                for c in range(HISTORY_COLUMNS):  # a constant count: stores, not a memset call per entry
                    hist[k, c] = 0.0
                for c in range(3):
                    pf[k, c] = 0.0
                for c in range(4):
                    pti[k, c] = 0.0
                    ptj[k, c] = 0.0
                continue
            d = math.sqrt(d2)
            delta = rsum - d
            nx, ny, nz = dx / d, dy / d, dz / d
            if reduced_lever:
                rci, rcj = ri - 0.5 * delta, rj - 0.5 * delta
            else:
                rci, rcj = ri, rj
            wjx, wjy, wjz = omega[j, 0], omega[j, 1], omega[j, 2]
            # rotational part of the contact-point velocity: (r_ci w_i + r_cj w_j) x n
            sx = rci * wix + rcj * wjx
            sy = rci * wiy + rcj * wjy
            sz = rci * wiz + rcj * wjz
            vrx = vix - vel[j, 0] - (sy * nz - sz * ny)
            vry = viy - vel[j, 1] - (sz * nx - sx * nz)
            vrz = viz - vel[j, 2] - (sx * ny - sy * nx)
            mj = mass[j]
            m_star = mi * mj / (mi + mj)
            r_star = ri * rj / rsum
            i_roll = 1.0 / (1.0 / (1.4 * mi * ri * ri) + 1.0 / (1.4 * mj * rj * rj)) if epsd else 0.0
            res = contact(delta, (nx, ny, nz), rci, rcj, (vrx, vry, vrz), (wix, wiy, wiz), (wjx, wjy, wjz),
                          r_star, m_star, i_roll, coef, mati, matj, hist, k, dt_hist, switches, False)
            pf[k, 0], pf[k, 1], pf[k, 2] = res[0], res[1], res[2]
            pti[k, 0], pti[k, 1], pti[k, 2], pti[k, 3] = res[3], res[4], res[5], res[10]
            ptj[k, 0], ptj[k, 1], ptj[k, 2], ptj[k, 3] = res[6], res[7], res[8], res[11]
            ncont += 1
            rmin = min(ri, rj)
            if delta > worst * rmin * 0.9999999:  # else delta / rmin cannot beat worst: no division
                ov = max(delta, 0.0) / rmin
                if ov > worst:
                    worst = ov
        row_overlap[i] = worst
        row_contacts[i] = ncont


def pair_forces_by_model(start, n, pos, vel, omega, rad, mass, mat, nbr_start, nbr_j, hist, coef, dt_hist,
                         rolling_model, rolling_damping, clip_normal, coulomb_on_total, reduced_lever, pf, pti, ptj,
                         row_overlap, row_contacts):
    """``pair_forces`` compiled for the run's rolling model (start: 0); in compiled code a chain of
    branches over the registered codes (engine.kernels.rolling), each calling the pass compiled for
    that code; an unknown code runs as ``none`` (adds nothing, as the contact law's dispatch)."""
    pair_forces(n, pos, vel, omega, rad, mass, mat, nbr_start, nbr_j, hist, coef, dt_hist, rolling_model,
                rolling_damping, clip_normal, coulomb_on_total, reduced_lever, pf, pti, ptj, row_overlap, row_contacts)


@overload(pair_forces_by_model)
def _pair_forces_by_model(start, n, pos, vel, omega, rad, mass, mat, nbr_start, nbr_j, hist, coef, dt_hist,
                          rolling_model, rolling_damping, clip_normal, coulomb_on_total, reduced_lever, pf, pti, ptj,
                          row_overlap, row_contacts):
    if not isinstance(start, types.IntegerLiteral):
        return (lambda start, n, pos, vel, omega, rad, mass, mat, nbr_start, nbr_j, hist, coef, dt_hist, rolling_model,
                rolling_damping, clip_normal, coulomb_on_total, reduced_lever, pf, pti, ptj, row_overlap,
                row_contacts: literally(start))
    s = start.literal_value
    if s >= len(ROLLING_CODES):
        code = ROLLING_NONE

        def impl(start, n, pos, vel, omega, rad, mass, mat, nbr_start, nbr_j, hist, coef, dt_hist, rolling_model,
                 rolling_damping, clip_normal, coulomb_on_total, reduced_lever, pf, pti, ptj, row_overlap,
                 row_contacts):
            pair_forces(n, pos, vel, omega, rad, mass, mat, nbr_start, nbr_j, hist, coef, dt_hist, code,
                        rolling_damping, clip_normal, coulomb_on_total, reduced_lever, pf, pti, ptj, row_overlap,
                        row_contacts)
        return impl
    code, nxt = ROLLING_CODES[s], s + 1

    def impl(start, n, pos, vel, omega, rad, mass, mat, nbr_start, nbr_j, hist, coef, dt_hist, rolling_model,
             rolling_damping, clip_normal, coulomb_on_total, reduced_lever, pf, pti, ptj, row_overlap, row_contacts):
        if rolling_model == code:
            pair_forces(n, pos, vel, omega, rad, mass, mat, nbr_start, nbr_j, hist, coef, dt_hist, code,
                        rolling_damping, clip_normal, coulomb_on_total, reduced_lever, pf, pti, ptj, row_overlap,
                        row_contacts)
        else:
            pair_forces_by_model(nxt, n, pos, vel, omega, rad, mass, mat, nbr_start, nbr_j, hist, coef, dt_hist,
                                 rolling_model, rolling_damping, clip_normal, coulomb_on_total, reduced_lever, pf,
                                 pti, ptj, row_overlap, row_contacts)
    return impl


@njit(parallel=True, cache=True)
def gather_forces(n, pos, vel, omega, rad, mass, mat, force, torque, gravity,
                  nbr_start, rev_start, rev_k, pf, pti, ptj,
                  wkind, worigin, we1, we2, we3, wparams, wmat, wvel, wang, waxis, wpoint, wactive, whist,
                  wc_start, wc, coef, dt_hist, rolling_model, rolling_damping,
                  clip_normal, coulomb_on_total, reduced_lever, row_overlap, row_contacts):
    """Sum pair forces onto particles, add wall contacts and gravity (one iteration per particle).

    Only the walls a particle can reach before the next rebuild (wc_start, wc: CSR rows of
    kernels.walls.wall_candidates) are visited, in increasing order as the CUDA path visits all."""
    switches = (rolling_model, rolling_damping, clip_normal, coulomb_on_total, reduced_lever)
    wh = whist.reshape((whist.shape[0] * whist.shape[1], whist.shape[2]))
    for i in prange(n):
        acc = _pair_sums_inline(i, mass, gravity, nbr_start, rev_start, rev_k, pf, pti, ptj, row_overlap,
                                row_contacts)
        for q in range(wc_start[i], wc_start[i + 1]):
            acc = _wall_contact_inline(i, wc[q], pos, vel, omega, rad, mass, mat, wkind, worigin, we1, we2, we3,
                                       wparams, wmat, wvel, wang, waxis, wpoint, wactive, wh, coef, switches,
                                       dt_hist, acc)
        force[i, 0], force[i, 1], force[i, 2] = acc[0], acc[1], acc[2]
        torque[i, 0], torque[i, 1], torque[i, 2], torque[i, 3] = acc[3], acc[4], acc[5], acc[6]
        row_overlap[i], row_contacts[i] = acc[7], acc[8]

