"""CUDA (numba-cuda) backend: the time step of ``_cpu.advance`` as GPU kernels.

Imported only when a CUDA run is asked for (architecture §9.4): importing this module imports
``numba.cuda`` but never touches the driver; the driver is first used by :class:`CudaStepper`.

Single source for the physics. The contact law (``_cpu._contact``, with
``_cpu._rotate_keep_length``), the wall geometry (``_cpu._wall_closest``), the wall motion
(``_cpu.move_walls``) and the guard (``_cpu.check_state``) are the CPU engine's ``@njit``
functions, called from the kernels below: numba-cuda turns an njit dispatcher called from a
kernel into a CUDA device function of the same Python source
(``numba.cuda.target.CUDATypingContext.resolve_value_type``). Under the CUDA simulator kernels
run as Python on fake arrays that njit code cannot unbox, so there the kernels call the
functions' ``py_func`` -- still the same source. What is repeated here, line for line, is the
per-particle loop body of ``_cpu.pair_forces``, ``gather_forces``, ``kick_drift`` and ``kick``
(contact kinematics, sums, Verlet halves); tests/engine/test_cuda.py holds the two to the same
trajectories.

One step s on the device (one stream, so each kernel sees the previous one's writes):

    control(s)    1 thread: turn flags raised in step s-1 into a status; else move the walls
    kick_drift(s) per particle; raises REBUILD_FLAG if it moved more than half the skin
    pair_forces(s), gather_forces(s), kick(s)   per particle; kick raises GUARD_FLAG if the
                  particle would make ``check_state`` fail (NaN, overlap, outside the domain)

Every kernel returns at once when a status is set, so steps queued after the one that stopped
are no-ops and the state is exactly that of ``_cpu.advance`` at its return. The flags are the
"any" reductions of the per-particle tests; the step that raised GUARD_FLAG is then resolved
exactly by ``check_state`` in the control kernel (one thread, O(n), only on that step), so the
status, particle and value are the CPU's. The host queues ``check_every`` steps, then one
control launch and one read of the control words (the only per-chunk transfer, 48 bytes).
"""

from __future__ import annotations

import math

import numpy as np
from numba import config, cuda

from demcal.engine import _cpu

# control words (int64) on the device
C_STATUS = 0  # _cpu.STATUS_*
C_DONE = 1  # steps completed when the status was set
C_REBUILD = 2  # REBUILD_FLAG: a particle moved > skin/2 in the current step
C_GUARD = 3  # GUARD_FLAG: some particle fails a guard after the current step
C_IDX = 4  # particle of the status
N_CTL = 5

STATUS_OK = _cpu.STATUS_OK
STATUS_REBUILD = _cpu.STATUS_REBUILD

if config.ENABLE_CUDASIM:  # pragma: no cover - chosen at import
    _contact = _cpu._contact.py_func
    _wall_closest = _cpu._wall_closest.py_func
    _move_walls = _cpu.move_walls.py_func
    _check_state = _cpu.check_state.py_func
else:
    _contact = _cpu._contact
    _wall_closest = _cpu._wall_closest
    _move_walls = _cpu.move_walls
    _check_state = _cpu.check_state


# --------------------------------------------------------------------------- kernels
@cuda.jit
def k_control(step, move, t, dt, ictl, fctl, n, pos, bad, row_overlap, max_overlap, lo, hi,
              worigin, we1, we2, we3, wvel, wang, waxis, wpoint, wstart, wend, wactive):
    """One thread. ``step``: steps completed if the previous one finished. Resolves the flags
    of the previous step into a status; if none, moves the walls from t to t + dt (``move``)."""
    if cuda.grid(1) != 0 or ictl[C_STATUS] != STATUS_OK:
        return
    if ictl[C_GUARD] != 0:
        ictl[C_GUARD] = 0
        status, idx, val = _check_state(n, pos, bad, row_overlap, max_overlap, lo, hi)
        if status != STATUS_OK:
            ictl[C_STATUS] = status
            ictl[C_DONE] = step
            ictl[C_IDX] = idx
            fctl[0] = val
            return
    if ictl[C_REBUILD] != 0:
        # the drift of step-1 is done, its forces are not: that step stays pending
        ictl[C_REBUILD] = 0
        ictl[C_STATUS] = STATUS_REBUILD
        ictl[C_DONE] = step - 1
        ictl[C_IDX] = -1
        fctl[0] = 0.0
        return
    if move:
        _move_walls(t, dt, worigin, we1, we2, we3, wvel, wang, waxis, wpoint, wstart, wend, wactive)


@cuda.jit
def k_kick_drift(n, pos, vel, omega, force, torque, inv_mass, inv_inertia, dt, pos_ref, disp2, half_skin2, ictl):
    """First half of velocity Verlet (as ``_cpu.kick_drift``); raises REBUILD_FLAG."""
    i = cuda.grid(1)
    if i >= n or ictl[C_STATUS] != STATUS_OK:
        return
    h = 0.5 * dt
    im, ii = inv_mass[i], inv_inertia[i]
    d2 = 0.0
    for c in range(3):
        vel[i, c] += h * force[i, c] * im
        omega[i, c] += h * torque[i, c] * ii
        pos[i, c] += dt * vel[i, c]
        dd = pos[i, c] - pos_ref[i, c]
        d2 += dd * dd
    disp2[i] = d2
    if d2 > half_skin2:  # same test as max(disp2) > half_skin2, NaN ignored alike
        ictl[C_REBUILD] = 1


@cuda.jit
def k_pair_forces(n, pos, vel, omega, rad, mass, mat, nbr_start, nbr_j, hist,
                  E_star, G_star, beta, mu_s, mu_r, dt_hist, rolling_model, rolling_damping,
                  clip_normal, coulomb_on_total, reduced_lever, pf, pti, ptj, row_overlap, row_contacts, ictl):
    """Contact forces of the listed pairs of particle i (one thread per row, as ``_cpu.pair_forces``)."""
    i = cuda.grid(1)
    if i >= n or ictl[C_STATUS] != STATUS_OK or ictl[C_REBUILD] != 0:
        return
    xi, yi, zi, ri, mi = pos[i, 0], pos[i, 1], pos[i, 2], rad[i], mass[i]
    mati = mat[i]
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
        if d2 >= rsum * rsum:
            for c in range(hist.shape[1]):
                hist[k, c] = 0.0
            for c in range(3):
                pf[k, c] = 0.0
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
        wix, wiy, wiz = omega[i, 0], omega[i, 1], omega[i, 2]
        wjx, wjy, wjz = omega[j, 0], omega[j, 1], omega[j, 2]
        sx = rci * wix + rcj * wjx
        sy = rci * wiy + rcj * wjy
        sz = rci * wiz + rcj * wjz
        vrx = vel[i, 0] - vel[j, 0] - (sy * nz - sz * ny)
        vry = vel[i, 1] - vel[j, 1] - (sz * nx - sx * nz)
        vrz = vel[i, 2] - vel[j, 2] - (sx * ny - sy * nx)
        mj = mass[j]
        m_star = mi * mj / (mi + mj)
        r_star = ri * rj / rsum
        i_roll = 1.0 / (1.0 / (1.4 * mi * ri * ri) + 1.0 / (1.4 * mj * rj * rj))
        matj = mat[j]
        res = _contact(delta, nx, ny, nz, rci, rcj, vrx, vry, vrz, wix, wiy, wiz, wjx, wjy, wjz,
                       r_star, m_star, i_roll, E_star[mati, matj], G_star[mati, matj],
                       beta[mati, matj], mu_s[mati, matj], mu_r[mati, matj], hist, k, dt_hist,
                       rolling_model, rolling_damping, clip_normal, coulomb_on_total, False)
        pf[k, 0], pf[k, 1], pf[k, 2] = res[0], res[1], res[2]
        pti[k, 0], pti[k, 1], pti[k, 2] = res[3], res[4], res[5]
        ptj[k, 0], ptj[k, 1], ptj[k, 2] = res[6], res[7], res[8]
        ncont += 1
        ov = delta / min(ri, rj)
        if ov > worst:
            worst = ov
    row_overlap[i] = worst
    row_contacts[i] = ncont


@cuda.jit
def k_gather_forces(n, pos, vel, omega, rad, mass, mat, force, torque, gravity,
                    nbr_start, rev_start, rev_k, pf, pti, ptj,
                    wkind, worigin, we1, we2, we3, wparams, wmat, wvel, wang, waxis, wpoint, wactive, whist,
                    E_star, G_star, beta, mu_s, mu_r, dt_hist, rolling_model, rolling_damping,
                    clip_normal, coulomb_on_total, reduced_lever, row_overlap, row_contacts, ictl):
    """Pair sums, wall contacts and gravity of particle i (as ``_cpu.gather_forces``, same order)."""
    i = cuda.grid(1)
    if i >= n or ictl[C_STATUS] != STATUS_OK or ictl[C_REBUILD] != 0:
        return
    nw = wkind.shape[0]
    mi = mass[i]
    fx, fy, fz = mi * gravity[0], mi * gravity[1], mi * gravity[2]
    tx, ty, tz = 0.0, 0.0, 0.0
    for k in range(nbr_start[i], nbr_start[i + 1]):
        fx += pf[k, 0]
        fy += pf[k, 1]
        fz += pf[k, 2]
        tx += pti[k, 0]
        ty += pti[k, 1]
        tz += pti[k, 2]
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
    ri = rad[i]
    x, y, z = pos[i, 0], pos[i, 1], pos[i, 2]
    worst = row_overlap[i]
    for w in range(nw):
        cx, cy, cz, nx, ny, nz, dist = _wall_closest(wkind[w], worigin[w], we1[w], we2[w], we3[w],
                                                     wparams[w], x, y, z)
        delta = ri - dist
        if delta <= 0.0:
            for c in range(whist.shape[2]):
                whist[i, w, c] = 0.0
            continue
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
        mw = wmat[w]
        res = _contact(delta, nx, ny, nz, rci, 0.0, vrx, vry, vrz, wix, wiy, wiz, 0.0, 0.0, 0.0,
                       ri, mi, 1.4 * mi * ri * ri, E_star[mat[i], mw], G_star[mat[i], mw],
                       beta[mat[i], mw], mu_s[mat[i], mw], mu_r[mat[i], mw], whist[i], w, dt_hist,
                       rolling_model, rolling_damping, clip_normal, coulomb_on_total, True)
        fx += res[0]
        fy += res[1]
        fz += res[2]
        tx += res[3]
        ty += res[4]
        tz += res[5]
        ncont += 1
        ov = delta / ri
        if ov > worst:
            worst = ov
    row_overlap[i] = worst
    row_contacts[i] = ncont
    force[i, 0], force[i, 1], force[i, 2] = fx, fy, fz
    torque[i, 0], torque[i, 1], torque[i, 2] = tx, ty, tz


@cuda.jit
def k_kick(n, pos, vel, omega, force, torque, inv_mass, inv_inertia, dt, bad, row_overlap, max_overlap,
           lo, hi, ictl):
    """Second half of velocity Verlet (as ``_cpu.kick``); raises GUARD_FLAG where
    ``check_state`` would fail because of particle i."""
    i = cuda.grid(1)
    if i >= n or ictl[C_STATUS] != STATUS_OK or ictl[C_REBUILD] != 0:
        return
    h = 0.5 * dt
    im, ii = inv_mass[i], inv_inertia[i]
    ok = True
    for c in range(3):
        vel[i, c] += h * force[i, c] * im
        omega[i, c] += h * torque[i, c] * ii
        if not (math.isfinite(vel[i, c]) and math.isfinite(omega[i, c])):
            ok = False
    bad[i] = 0 if ok else 1
    trip = not ok or row_overlap[i] > max_overlap
    for c in range(3):
        p = pos[i, c]
        if not math.isfinite(p) or p < lo[c] or p > hi[c]:
            trip = True
    if trip:
        ictl[C_GUARD] = 1


KERNELS = ("k_control", "k_kick_drift", "k_pair_forces", "k_gather_forces", "k_kick")


# --------------------------------------------------------------------------- host side
# Arrays of the Simulation that live on the device: (attribute, changes on the device).
_PARTICLE = (("_pos", True), ("_vel", True), ("_om", True), ("_force", True), ("_torque", True),
             ("_rad", False), ("_mass", False), ("_inv_mass", False), ("_inv_inertia", False),
             ("_mat", False), ("_pos_ref", False), ("_disp2", True), ("_bad", True),
             ("_row_overlap", True), ("_row_contacts", True), ("_whist", True),
             ("_wkind", False), ("_worigin", True), ("_we1", True), ("_we2", True), ("_we3", True),
             ("_wparams", False), ("_wmat", False), ("_wvel", False), ("_wang", False), ("_waxis", False),
             ("_wpoint", True), ("_wstart", False), ("_wend", False), ("_wactive", True),
             ("_gravity", False))
_NB = ("nbr_start", "nbr_j", "rev_start", "rev_k", "hist", "pf", "pti", "ptj")
_NB_MUTABLE = ("hist", "pf", "pti", "ptj")
_TABLES = ("E_star", "G_star", "beta", "mu_s", "mu_r")


def host_arrays(sim) -> dict[str, np.ndarray]:
    """The Simulation's arrays by device name (C-contiguous views, no copies where possible)."""
    a = {name: getattr(sim, name) for name, _ in _PARTICLE}
    a.update(zip(_NB, sim._nb, strict=True))
    a.update(zip(_TABLES, sim._tables, strict=True))
    a["lo"] = np.ascontiguousarray(sim._domain[0], dtype=np.float64)
    a["hi"] = np.ascontiguousarray(sim._domain[1], dtype=np.float64)
    a["ictl"] = np.zeros(N_CTL, np.int64)
    a["fctl"] = np.zeros(1)
    return a


def kernel_args(a, sim, *, step=0, move=True, t=0.0):
    """Argument tuples of every kernel for arrays ``a`` (host or device) of ``sim``.

    Used by the stepper (device arrays) and by the PTX compile test (host arrays: same types).
    """
    dt = float(sim.time_step)
    n = int(sim._n)
    rm, rd, clip, cot, red = sim._opts
    opts = (int(rm), float(rd), bool(clip), bool(cot), bool(red))
    maxov = float(sim.max_overlap_fraction)
    tables = tuple(a[k] for k in _TABLES)
    walls_motion = (a["_worigin"], a["_we1"], a["_we2"], a["_we3"], a["_wvel"], a["_wang"], a["_waxis"],
                    a["_wpoint"], a["_wstart"], a["_wend"], a["_wactive"])
    return {
        "k_control": (int(step), bool(move), float(t), dt, a["ictl"], a["fctl"], n, a["_pos"], a["_bad"],
                      a["_row_overlap"], maxov, a["lo"], a["hi"]) + walls_motion,
        "k_kick_drift": (n, a["_pos"], a["_vel"], a["_om"], a["_force"], a["_torque"], a["_inv_mass"],
                         a["_inv_inertia"], dt, a["_pos_ref"], a["_disp2"], 0.25 * float(sim.skin) ** 2,
                         a["ictl"]),
        "k_pair_forces": (n, a["_pos"], a["_vel"], a["_om"], a["_rad"], a["_mass"], a["_mat"], a["nbr_start"],
                          a["nbr_j"], a["hist"]) + tables + (dt,) + opts
        + (a["pf"], a["pti"], a["ptj"], a["_row_overlap"], a["_row_contacts"], a["ictl"]),
        "k_gather_forces": (n, a["_pos"], a["_vel"], a["_om"], a["_rad"], a["_mass"], a["_mat"], a["_force"],
                            a["_torque"], a["_gravity"], a["nbr_start"], a["rev_start"], a["rev_k"], a["pf"],
                            a["pti"], a["ptj"], a["_wkind"], a["_worigin"], a["_we1"], a["_we2"], a["_we3"],
                            a["_wparams"], a["_wmat"], a["_wvel"], a["_wang"], a["_waxis"], a["_wpoint"],
                            a["_wactive"], a["_whist"]) + tables + (dt,) + opts
        + (a["_row_overlap"], a["_row_contacts"], a["ictl"]),
        "k_kick": (n, a["_pos"], a["_vel"], a["_om"], a["_force"], a["_torque"], a["_inv_mass"],
                   a["_inv_inertia"], dt, a["_bad"], a["_row_overlap"], maxov, a["lo"], a["hi"], a["ictl"]),
    }


class CudaStepper:
    """Runs ``_cpu.advance``'s time loop on the GPU for one :class:`Simulation`.

    The state lives on the device between :meth:`advance` calls. Protocol for the Simulation:
    :meth:`sync_to_device` after any host-side change of its arrays (set-up, neighbour rebuild,
    particles added or removed, ``set_motion``); :meth:`sync_to_host` before the host reads or
    changes them (records, callbacks, snapshots, guards, rebuilds, factories).

    check_every: steps queued between reads of the control words (a stop is still exact: the
        steps queued after it do nothing). threads_per_block: CUDA block size.
    """

    def __init__(self, sim, *, check_every: int = 32, threads_per_block: int = 128):
        self.sim = sim
        self.check_every = max(1, int(check_every))
        self.threads_per_block = max(1, int(threads_per_block))
        self._dev: dict = {}
        self._host: dict = {}
        self._ictl = np.zeros(N_CTL, np.int64)
        self._fctl = np.zeros(1)
        self._k = {name: globals()[name] for name in KERNELS}
        self.sync_to_device()

    # ------------------------------------------------------------------ transfers
    def sync_to_device(self) -> None:
        """Copy every engine array of the Simulation to the device (reusing buffers that fit)."""
        host = host_arrays(self.sim)
        for name, h in host.items():
            d = self._dev.get(name)
            h = np.ascontiguousarray(h)
            if d is not None and d.shape == h.shape and d.dtype == h.dtype:
                if h.size:
                    d.copy_to_device(h)
            else:
                self._dev[name] = cuda.to_device(h)
        self._host = host
        n = int(self.sim._n)
        tpb = min(self.threads_per_block, max(n, 1))
        blocks = (n + tpb - 1) // tpb if n else 1
        self._dt = float(self.sim.time_step)
        self._args = kernel_args(self._dev, self.sim)
        self._ctl_tail = self._args["k_control"][4:]
        self._launch = {}
        for name in KERNELS:
            k = self._k[name]
            if not config.ENABLE_CUDASIM:
                # a specialised dispatcher launches without typing its ~40 arguments every call
                k = k.specialize(*self._args[name])
            self._launch[name] = k[1, 1] if name == "k_control" else k[blocks, tpb]

    def sync_to_host(self) -> None:
        """Copy the arrays the kernels change back into the Simulation's arrays, in place."""
        sim = self.sim
        cur = {name: getattr(sim, name) for name, _ in _PARTICLE}
        cur.update(zip(_NB, sim._nb, strict=True))
        for name, mutable in _PARTICLE + tuple((k, k in _NB_MUTABLE) for k in _NB):
            if not mutable:
                continue
            h = cur[name]
            if h is not self._host[name]:
                raise RuntimeError(f"Simulation.{name} was replaced since sync_to_device(); call "
                                   "sync_to_device() after changing the state on the host")
            if h.size:
                self._dev[name].copy_to_host(h)

    # ------------------------------------------------------------------ time loop
    def advance(self, nsteps: int, pending: bool, t: float):
        """Up to ``nsteps`` steps from time ``t``; returns (steps_done, t, status, particle, value)
        exactly as ``_cpu.advance`` (same status codes, same step of return)."""
        nsteps = int(nsteps)
        if nsteps <= 0 or self.sim._n == 0:
            return 0, t, STATUS_OK, -1, 0.0
        dt = self._dt  # the scalars (dt, skin, overlap limit, domain) are those of the last sync_to_device
        L = self._launch
        a_kd, a_pf = self._args["k_kick_drift"], self._args["k_pair_forces"]
        a_g, a_k = self._args["k_gather_forces"], self._args["k_kick"]
        tail = self._ctl_tail
        self._ictl[:] = 0
        self._ictl[C_IDX] = -1
        self._dev["ictl"].copy_to_device(self._ictl)
        start = 0
        while start < nsteps:
            end = min(nsteps, start + self.check_every)
            times = []  # times[s - start]: time after the drift of step s (as _cpu.advance's t)
            for s in range(start, end):
                if not (pending and s == 0):
                    L["k_control"](s, True, t, dt, *tail)
                    L["k_kick_drift"](*a_kd)
                    t += dt
                times.append(t)
                L["k_pair_forces"](*a_pf)
                L["k_gather_forces"](*a_g)
                L["k_kick"](*a_k)
            L["k_control"](end, False, t, dt, *tail)  # resolves the last step's flags
            self._dev["ictl"].copy_to_host(self._ictl)
            status = int(self._ictl[C_STATUS])
            if status != STATUS_OK:
                self._dev["fctl"].copy_to_host(self._fctl)
                done = int(self._ictl[C_DONE])
                # a rebuild stops inside step `done` (after its drift); a guard after step done-1
                s_stop = done if status == STATUS_REBUILD else done - 1
                return done, times[s_stop - start], status, int(self._ictl[C_IDX]), float(self._fctl[0])
            start = end
        return nsteps, t, STATUS_OK, -1, 0.0


def make_stepper(sim, **options) -> CudaStepper:
    """A :class:`CudaStepper` for ``sim`` (state copied to the device), or a clear error
    when no usable CUDA GPU is there."""
    from demcal.core.errors import ConfigError

    if not cuda.is_available():
        raise ConfigError("backend='cuda' needs an NVIDIA GPU with a working driver and numba-cuda "
                          "(pip install 'demcal[gpu]'); none was found: use backend='cpu'")
    return CudaStepper(sim, **options)
