"""Velocity-Verlet integration of the particle rows, and the per-step guard.

The limited type-A rolling budget (``torque[:, 3]``, N m) is applied implicitly in each half
kick (physics.md §2): it can stop a rotation but never reverse it.
"""

import math

from numba import njit, prange

from demcal.engine.kernels.records import STATUS_LOST, STATUS_NAN, STATUS_OK, STATUS_OVERLAP


@njit(cache=True, inline="always")  # a call per particle and half kick otherwise
def _spin_scale(wx, wy, wz, b):
    """Factor on w after the limited type-A budget b = h M / I (rad/s): the implicit Coulomb-like
    step shortens w by b and stops it rather than reverse it; 1 without a budget."""
    if b <= 0.0:
        return 1.0
    w = math.sqrt(wx * wx + wy * wy + wz * wz)
    return 0.0 if w <= b else 1.0 - b / w


def _kick_drift_row(i, pos, vel, omega, force, torque, inv_mass, inv_inertia, dt, pos_ref):
    """First Verlet half of particle i; returns its squared displacement since the list build."""
    h = 0.5 * dt
    im, ii = inv_mass[i], inv_inertia[i]
    d2 = 0.0
    for c in range(3):
        vel[i, c] += h * force[i, c] * im
        omega[i, c] += h * torque[i, c] * ii
    sc = _spin_scale(omega[i, 0], omega[i, 1], omega[i, 2], h * torque[i, 3] * ii)
    for c in range(3):
        omega[i, c] *= sc
    for c in range(3):
        pos[i, c] += dt * vel[i, c]
        dd = pos[i, c] - pos_ref[i, c]
        d2 += dd * dd
    return d2


def _kick_row(i, vel, omega, force, torque, inv_mass, inv_inertia, dt):
    """Second Verlet half of particle i; False if a velocity became non-finite."""
    h = 0.5 * dt
    im, ii = inv_mass[i], inv_inertia[i]
    ok = True
    for c in range(3):
        vel[i, c] += h * force[i, c] * im
        omega[i, c] += h * torque[i, c] * ii
    sc = _spin_scale(omega[i, 0], omega[i, 1], omega[i, 2], h * torque[i, 3] * ii)
    for c in range(3):
        omega[i, c] *= sc
    for c in range(3):
        if not (math.isfinite(vel[i, c]) and math.isfinite(omega[i, c])):
            ok = False
    return ok


# one source, two compilations (see kernels.forces): called by CUDA, inlined by the CPU loops
kick_drift_row = njit(cache=True)(_kick_drift_row)
kick_row = njit(cache=True)(_kick_row)
_kick_drift_row_inline = njit(cache=True, inline="always")(_kick_drift_row)
_kick_row_inline = njit(cache=True, inline="always")(_kick_row)


@njit(parallel=True, cache=True)
def kick_drift(n, pos, vel, omega, force, torque, inv_mass, inv_inertia, dt, pos_ref, disp2):
    """First half of velocity Verlet: v += dt/2 F/m, w += dt/2 T/I, x += dt v."""
    for i in prange(n):
        disp2[i] = _kick_drift_row_inline(i, pos, vel, omega, force, torque, inv_mass, inv_inertia, dt, pos_ref)


@njit(parallel=True, cache=True)
def kick(n, vel, omega, force, torque, inv_mass, inv_inertia, dt, bad):
    """Second half of velocity Verlet; marks non-finite velocities in ``bad``."""
    for i in prange(n):
        bad[i] = 0 if _kick_row_inline(i, vel, omega, force, torque, inv_mass, inv_inertia, dt) else 1


@njit(parallel=True, cache=True)
def kick_drift_max(n, pos, vel, omega, force, torque, inv_mass, inv_inertia, dt, pos_ref, disp2):
    """``kick_drift`` that also returns the largest squared displacement since the list build."""
    worst = 0.0
    for i in prange(n):
        d2 = _kick_drift_row_inline(i, pos, vel, omega, force, torque, inv_mass, inv_inertia, dt, pos_ref)
        disp2[i] = d2
        worst = max(worst, d2)
    return worst


@njit(parallel=True, cache=True)
def kick_checked(n, pos, vel, omega, force, torque, inv_mass, inv_inertia, dt, bad, row_overlap, lo, hi):
    """``kick`` that also screens what ``check_state`` looks at, in the same pass: (number of
    particles with a non-finite velocity or a position that is NaN or outside [lo, hi], largest
    row_overlap). Only when one of them trips does the caller run the serial ``check_state``
    (which names the first problem)."""
    flagged = 0
    worst = 0.0
    for i in prange(n):
        ok = _kick_row_inline(i, vel, omega, force, torque, inv_mass, inv_inertia, dt)
        bad[i] = 0 if ok else 1
        f = 0 if ok else 1
        for c in range(3):
            p = pos[i, c]
            if not (lo[c] <= p <= hi[c]):  # also true for NaN
                f = 1
        flagged += f
        worst = max(worst, row_overlap[i])
    return flagged, worst


@njit(cache=True)
def check_state(n, pos, bad, row_overlap, max_overlap, lo, hi):
    """First problem found: (status, particle, value); STATUS_OK when none."""
    for i in range(n):
        if bad[i]:
            return STATUS_NAN, i, 0.0
        for c in range(3):
            p = pos[i, c]
            if not math.isfinite(p):
                return STATUS_NAN, i, p
    worst = 0.0
    wi = -1
    for i in range(n):
        if row_overlap[i] > worst:
            worst = row_overlap[i]
            wi = i
    if worst > max_overlap:
        return STATUS_OVERLAP, wi, worst
    for i in range(n):
        for c in range(3):
            if pos[i, c] < lo[c] or pos[i, c] > hi[c]:
                return STATUS_LOST, i, pos[i, c]
    return STATUS_OK, -1, 0.0
