"""The time loop of the CPU engine, compiled as one function so steps cost no Python overhead.

``advance`` runs up to ``nsteps`` velocity-Verlet steps and returns early when the neighbour
list must be rebuilt (a particle moved more than half the skin since the last build) or when
a guard trips. A step interrupted for a rebuild is left *pending*: positions are at t + dt,
forces are not; the host rebuilds and calls ``advance`` again with ``pending=True``.
"""

import numpy as np
from numba import njit

from demcal.engine import _cpu


@njit(cache=True)
def _forces(n, pos, vel, omega, rad, mass, mat, force, torque, gravity, nb, walls, tables, opts, dt_hist,
            row_overlap, row_contacts):
    nbr_start, nbr_j, rev_start, rev_k, hist, pf, pti, ptj = nb
    wkind, worigin, we1, we2, we3, wparams, wmat, wvel, wang, waxis, wpoint, wstart, wend, wactive, whist = walls
    E_star, G_star, beta, mu_s, mu_r = tables
    rolling_model, rolling_damping, clip_normal, coulomb_on_total, reduced_lever = opts
    _cpu.pair_forces(n, pos, vel, omega, rad, mass, mat, nbr_start, nbr_j, hist, E_star, G_star, beta,
                     mu_s, mu_r, dt_hist, rolling_model, rolling_damping, clip_normal, coulomb_on_total,
                     reduced_lever, pf, pti, ptj, row_overlap, row_contacts)
    _cpu.gather_forces(n, pos, vel, omega, rad, mass, mat, force, torque, gravity, nbr_start, rev_start,
                       rev_k, pf, pti, ptj, wkind, worigin, we1, we2, we3, wparams, wmat, wvel, wang,
                       waxis, wpoint, wactive, whist, E_star, G_star, beta, mu_s, mu_r, dt_hist,
                       rolling_model, rolling_damping, clip_normal, coulomb_on_total, reduced_lever,
                       row_overlap, row_contacts)


@njit(cache=True)
def compute_forces(n, pos, vel, omega, rad, mass, mat, force, torque, gravity, nb, walls, tables, opts,
                   dt_hist, row_overlap, row_contacts):
    """Forces at the current state (used once at set-up, with dt_hist = 0)."""
    _forces(n, pos, vel, omega, rad, mass, mat, force, torque, gravity, nb, walls, tables, opts, dt_hist,
            row_overlap, row_contacts)


@njit(cache=True)
def advance(nsteps, pending, t, dt, n, pos, vel, omega, rad, mass, inv_mass, inv_inertia, mat, force,
            torque, gravity, pos_ref, skin, nb, walls, tables, opts, lo, hi, max_overlap,
            disp2, bad, row_overlap, row_contacts):
    """Run up to ``nsteps`` steps; returns (steps_done, t, status, particle, value)."""
    wkind, worigin, we1, we2, we3, wparams, wmat, wvel, wang, waxis, wpoint, wstart, wend, wactive, whist = walls
    half_skin2 = 0.25 * skin * skin
    done = 0
    while done < nsteps:
        if not pending:
            _cpu.kick_drift(n, pos, vel, omega, force, torque, inv_mass, inv_inertia, dt, pos_ref, disp2)
            _cpu.move_walls(t, dt, worigin, we1, we2, we3, wvel, wang, waxis, wpoint, wstart, wend, wactive)
            t += dt
            worst = 0.0
            for i in range(n):
                if disp2[i] > worst:
                    worst = disp2[i]
            if worst > half_skin2:
                return done, t, _cpu.STATUS_REBUILD, -1, 0.0
        pending = False
        _forces(n, pos, vel, omega, rad, mass, mat, force, torque, gravity, nb, walls, tables, opts, dt,
                row_overlap, row_contacts)
        _cpu.kick(n, vel, omega, force, torque, inv_mass, inv_inertia, dt, bad)
        done += 1
        status, idx, val = _cpu.check_state(n, pos, bad, row_overlap, max_overlap, lo, hi)
        if status != _cpu.STATUS_OK:
            return done, t, status, idx, val
    return done, t, _cpu.STATUS_OK, -1, 0.0


def empty_f(shape) -> np.ndarray:
    return np.zeros(shape, dtype=np.float64)
