"""The contact law of one pair or particle-wall contact (physics.md §1, §2, §3, §9), as small
jitted functions in the order they are evaluated: geometry (by the caller) -> normal (Hertz or
JKR cohesion) -> tangential (Mindlin, Coulomb cap) -> rolling (by model code).

  delta = R_i + R_j - |x_i - x_j|, n = (x_i - x_j)/|x_i - x_j|, r_c = R - delta/2
  v_rel = v_i - v_j - (r_ci w_i + r_cj w_j) x n
  F_n = 4/3 E* sqrt(R*) delta^1.5 + c_n (-v_n),  c_n = -2 sqrt(5/6) beta sqrt(S_n m*)
  delta_t += v_t dt (rotated onto the tangent plane, magnitude kept)
  F_t = -S_t delta_t - c_t v_t, capped at mu_s |F_n| with the spring truncated
  rolling: engine.kernels.rolling, one module per model (standard = EDEM type A, epsd = type C, ...).

Hand-written because no library offers DEM contact kernels in Numba; the closed forms are
those of demcal.contact.laws (the JKR radius and break-off overlap are compiled from there).
"""

import math

from numba import njit

from demcal.contact import laws
from demcal.engine.kernels.records import (
    C_BETA,
    C_E_STAR,
    C_G_STAR,
    C_GAMMA,
    C_MU_R,
    C_MU_S,
)
from demcal.engine.kernels.rolling import rolling_dispatch
from demcal.engine.kernels.vectors import rotate_keep_length

_DP = laws.DAMPING_PREFACTOR
jkr_radius = njit(cache=True)(laws.jkr_contact_radius)
jkr_break = njit(cache=True)(laws.jkr_critical_overlap)


@njit(cache=True, inline="always")
def hertz(E_star, r_star, delta):
    """(contact radius a = sqrt(R* delta), elastic force 4/3 E* a delta, its repulsive part)."""
    a = math.sqrt(r_star * delta)
    fn_el = (4.0 / 3.0) * E_star * a * delta
    return a, fn_el, fn_el


@njit(cache=True, inline="always")
def jkr_cohesion(E_star, r_star, gamma, delta):
    """EDEM's JKR law (physics.md §3): (a, elastic force with the cohesive pull, repulsive
    part 4 E* a^3 / (3 R*)); valid down to the negative overlap -delta_c."""
    a = jkr_radius(E_star, r_star, gamma, delta)
    f_rep = 4.0 * E_star * a * a * a / (3.0 * r_star)
    fn_el = f_rep - 4.0 * math.sqrt(math.pi * gamma * E_star) * a * math.sqrt(a)
    return a, fn_el, f_rep


@njit(cache=True, inline="always")
def normal_force(delta, vn, r_star, m_star, E_star, beta, gamma, clip_normal):
    """(a, F_n, elastic F_n, repulsive F_n): Hertz, or JKR where gamma > 0, plus the damping
    of the normal stiffness S_n = 2 E* a; clipped at 0 when asked."""
    if gamma > 0.0:
        a, fn_el, f_rep = jkr_cohesion(E_star, r_star, gamma, delta)
    else:
        a, fn_el, f_rep = hertz(E_star, r_star, delta)
    s_n = 2.0 * E_star * a
    c_n = -_DP * beta * math.sqrt(s_n * m_star)
    fn = fn_el - c_n * vn
    if clip_normal and fn < 0.0:
        fn = 0.0
    return a, fn, fn_el, f_rep


@njit(cache=True, inline="always")
def tangential_force(hist, k, n, vt, a, G_star, beta, m_star, f_lim, dt_hist):
    """Mindlin no-slip spring S_t = 8 G* a on hist[k, 0:3] with damping, capped at f_lim with
    the spring truncated to the cap; updates hist[k, 0:3], returns F_t."""
    nx, ny, nz = n
    vtx, vty, vtz = vt
    hx, hy, hz = rotate_keep_length(hist[k, 0], hist[k, 1], hist[k, 2], nx, ny, nz)
    hx += vtx * dt_hist
    hy += vty * dt_hist
    hz += vtz * dt_hist
    s_t = 8.0 * G_star * a
    c_t = -_DP * beta * math.sqrt(s_t * m_star)
    ftx = -s_t * hx - c_t * vtx
    fty = -s_t * hy - c_t * vty
    ftz = -s_t * hz - c_t * vtz
    ft2 = ftx * ftx + fty * fty + ftz * ftz
    if ft2 > f_lim * f_lim:
        sc = f_lim / math.sqrt(ft2)
        ftx *= sc
        fty *= sc
        ftz *= sc
        hx = -(ftx + c_t * vtx) / s_t
        hy = -(fty + c_t * vty) / s_t
        hz = -(ftz + c_t * vtz) / s_t
    hist[k, 0] = hx
    hist[k, 1] = hy
    hist[k, 2] = hz
    return ftx, fty, ftz


@njit(cache=True, inline="always")
def rolling(model, hist, k, dt_hist, n, wi, wj, rci, rcj, r_star, i_roll, coef, ma, mb, a, mu_r, f_rep,
            damping, wall, ti, tj):
    """The rolling sub-model with code ``model`` (engine.kernels.rolling registry); none where mu_r = 0."""
    if mu_r > 0.0:
        return rolling_dispatch(model, 0, hist, k, dt_hist, n, wi, wj, rci, rcj, r_star, i_roll, coef, ma, mb, a,
                                mu_r, f_rep, damping, wall, ti, tj)
    return ti, tj, 0.0, 0.0


@njit(cache=True, inline="always")
def contact(delta, n, rci, rcj, vr, wi, wj, r_star, m_star, i_roll, coef, ma, mb, hist, k, dt_hist, switches,
            wall):
    """Force on i and torques on i and j of one contact; updates hist[k] in place.

    n: unit normal (3-tuple); vr: relative contact-point velocity; wi, wj: angular velocities;
    coef[ma, mb, :]: the pair's coefficients (contact.tables.stacked; columns records.C_*);
    switches: (rolling_model, rolling_damping, clip_normal, coulomb_on_total, reduced_lever)
    (records.ContactSwitches order; coulomb_on_total bit 0: the Coulomb limit on |F_n| incl.
    damping, bit 1: the rolling limit too, as LAMMPS). hist[k, 0:3] tangential displacement, hist[k, 3:6] the
    EPSD spring moment. With surface energy gamma > 0 friction and rolling resistance scale
    with the repulsive part of the JKR force (EDEM). Returns (fx, fy, fz, tix, tiy, tiz, tjx,
    tjy, tjz, f_repulsive, budget_i, budget_j).
    """
    E_star, G_star, beta = coef[ma, mb, C_E_STAR], coef[ma, mb, C_G_STAR], coef[ma, mb, C_BETA]
    mu_s, mu_r, gamma = coef[ma, mb, C_MU_S], coef[ma, mb, C_MU_R], coef[ma, mb, C_GAMMA]
    rolling_model, rolling_damping, clip_normal, coulomb_on_total, _ = switches
    nx, ny, nz = n
    vrx, vry, vrz = vr
    vn = vrx * nx + vry * ny + vrz * nz
    vt = (vrx - vn * nx, vry - vn * ny, vrz - vn * nz)
    a, fn, fn_el, f_rep = normal_force(delta, vn, r_star, m_star, E_star, beta, gamma, clip_normal)
    if gamma > 0.0:
        f_lim = mu_s * f_rep  # EDEM: "the positive repulsive part of the JKR normal force"
    else:
        f_lim = mu_s * (abs(fn) if coulomb_on_total & 1 else fn_el)
    ftx, fty, ftz = tangential_force(hist, k, n, vt, a, G_star, beta, m_star, f_lim, dt_hist)
    # torque of the tangential force: T_i = -r_ci n x F_t, T_j = -r_cj n x F_t
    cx = ny * ftz - nz * fty
    cy = nz * ftx - nx * ftz
    cz = nx * fty - ny * ftx
    ti = (-rci * cx, -rci * cy, -rci * cz)
    tj = (-rcj * cx, -rcj * cy, -rcj * cz)
    f_roll = abs(fn) if (coulomb_on_total & 2) and gamma <= 0.0 else f_rep  # ContactOptions.rolling_on_total
    ti, tj, bud_i, bud_j = rolling(rolling_model, hist, k, dt_hist, n, wi, wj, rci, rcj, r_star, i_roll, coef, ma,
                                   mb, a, mu_r, f_roll, rolling_damping, wall, ti, tj)
    return (fn * nx + ftx, fn * ny + fty, fn * nz + ftz, ti[0], ti[1], ti[2], tj[0], tj[1], tj[2], f_rep,
            bud_i, bud_j)
