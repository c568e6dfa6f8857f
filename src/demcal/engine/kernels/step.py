"""The time loop: forces of one state, and up to ``nsteps`` velocity-Verlet steps.

``advance`` runs up to ``nsteps`` steps and returns early when the neighbour list must be
rebuilt (a particle moved more than half the skin since the last build) or a guard trips. A
step interrupted for a rebuild is left pending: positions are at t + dt, forces are not; the
host rebuilds and calls ``advance`` again with ``pending=True``. Kernels never raise: they
return status codes (records.STATUS_*) that the host (engine.simulation) turns into errors
with the step, time and what to change.

Numba's on-disk cache only re-checks the file that defines a function, so demcal.engine keys
the whole cache by a hash of every kernel source (engine/__init__.py): the loop and the
kernels it calls may live in different files.
"""

from numba import njit

from demcal.engine.kernels.bodies import body_kick, body_kick_drift
from demcal.engine.kernels.forces import gather_forces, pair_forces_by_model
from demcal.engine.kernels.integrate import check_state, kick_checked, kick_drift_max
from demcal.engine.kernels.records import STATUS_OK, STATUS_REBUILD
from demcal.engine.kernels.walls import move_walls
from demcal.engine.mesh.contacts import MESH_REBUILD, MESH_SLOTS, mesh_overflow, mesh_step_forces, move_mesh


@njit(cache=True)
def _forces(n, pos, vel, omega, rad, mass, mat, force, torque, gravity, nb, walls, coef, opts, dt_hist,
            row_overlap, row_contacts, mesh):
    nbr_start, nbr_j, rev_start, rev_k, hist, pf, pti, ptj = nb
    wkind, worigin, we1, we2, we3, wparams, wmat, wvel, wang, waxis, wpoint, wstart, wend, wactive, whist = walls[:15]
    wc_start, wc = walls.cand_start, walls.cand
    rolling_model, rolling_damping, clip_normal, coulomb_on_total, reduced_lever = opts
    pair_forces_by_model(0, n, pos, vel, omega, rad, mass, mat, nbr_start, nbr_j, hist, coef, dt_hist, rolling_model,
                         rolling_damping, clip_normal, coulomb_on_total, reduced_lever, pf, pti, ptj, row_overlap,
                         row_contacts)
    gather_forces(n, pos, vel, omega, rad, mass, mat, force, torque, gravity, nbr_start, rev_start,
                       rev_k, pf, pti, ptj, wkind, worigin, we1, we2, we3, wparams, wmat, wvel, wang,
                       waxis, wpoint, wactive, whist, wc_start, wc, coef, dt_hist,
                       rolling_model, rolling_damping, clip_normal, coulomb_on_total, reduced_lever,
                       row_overlap, row_contacts)
    mesh_step_forces(n, pos, vel, omega, rad, mass, mat, force, torque, mesh, coef, opts, dt_hist, row_overlap,
                     row_contacts)


@njit(cache=True)
def compute_forces(n, pos, vel, omega, rad, mass, mat, force, torque, gravity, nb, walls, coef, opts,
                   dt_hist, row_overlap, row_contacts, mesh):
    """Forces at the current state (used once at set-up, with dt_hist = 0)."""
    _forces(n, pos, vel, omega, rad, mass, mat, force, torque, gravity, nb, walls, coef, opts, dt_hist,
            row_overlap, row_contacts, mesh)


@njit(cache=True)
def advance(nsteps, pending, t, dt, n, pos, vel, omega, rad, mass, inv_mass, inv_inertia, mat, force,
            torque, gravity, pos_ref, skin, nb, walls, coef, opts, lo, hi, max_overlap,
            disp2, bad, row_overlap, row_contacts, bodies, mesh):
    """Run up to ``nsteps`` steps; returns (steps_done, t, status, particle, value); status
    mesh.contacts.MESH_REBUILD asks the host to rebuild the mesh candidate lists only."""
    wkind, worigin, we1, we2, we3, wparams, wmat, wvel, wang, waxis, wpoint, wstart, wend, wactive, whist = walls[:15]
    bpos, bvel, bq, bL, bomega, bmass, binertia, bstart, bmembers, boffset = bodies
    n_bodies = bmass.shape[0]
    half_skin2 = 0.25 * skin * skin
    done = 0
    while done < nsteps:
        if not pending:
            worst = kick_drift_max(n, pos, vel, omega, force, torque, inv_mass, inv_inertia, dt, pos_ref, disp2)
            if n_bodies:
                body_kick_drift(n_bodies, bpos, bvel, bq, bL, bomega, bmass, binertia, bstart, bmembers, boffset,
                                pos, vel, omega, force, torque, mass, gravity, dt, pos_ref, disp2)
                worst = 0.0  # the clump members moved again
                for i in range(n):
                    if disp2[i] > worst:
                        worst = disp2[i]
            move_walls(t, dt, worigin, we1, we2, we3, wvel, wang, waxis, wpoint, wstart, wend, wactive)
            mesh_moved = move_mesh(t, dt, mesh)
            t += dt
            if worst > half_skin2:
                return done, t, STATUS_REBUILD, -1, 0.0
            if mesh_moved > 0.5 * skin:
                return done, t, MESH_REBUILD, -1, 0.0
        pending = False
        overflow = mesh_overflow(mesh)
        _forces(n, pos, vel, omega, rad, mass, mat, force, torque, gravity, nb, walls, coef, opts, dt,
                row_overlap, row_contacts, mesh)
        flagged, worst_overlap = kick_checked(n, pos, vel, omega, force, torque, inv_mass, inv_inertia, dt, bad,
                                              row_overlap, lo, hi)
        if n_bodies:
            body_kick(n_bodies, bpos, bvel, bq, bL, bomega, bmass, binertia, bstart, bmembers, boffset,
                      pos, vel, omega, force, torque, mass, gravity, dt)
        done += 1
        if flagged or worst_overlap > max_overlap:
            status, idx, val = check_state(n, pos, bad, row_overlap, max_overlap, lo, hi)
            if status != STATUS_OK:
                return done, t, status, idx, val
        if mesh_overflow(mesh) > overflow:
            return done, t, MESH_SLOTS, -1, 0.0
    return done, t, STATUS_OK, -1, 0.0
