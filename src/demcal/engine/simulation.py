"""Run a :class:`demcal.Scene` with the CPU engine.

>>> import numpy as np, demcal as dc
>>> seed = dc.Material("seed", density=1000.0, youngs_modulus=1e7, poisson_ratio=0.3)
>>> floor = dc.Material("steel", density=7800.0, youngs_modulus=2e11, poisson_ratio=0.3)
>>> scene = dc.Scene()
>>> scene.interaction(seed, floor, restitution=0.5, static_friction=0.3)
>>> _ = scene.add_plane(point=(0, 0, 0), normal=(0, 0, 1), material=floor)
>>> scene.add_spheres([[0.0, 0.0, 0.002]], [1e-3], material=seed)
>>> sim = dc.Simulation(scene)
>>> sim.run(duration=0.2)
>>> bool(abs(sim.state().positions[0, 2] - 1e-3) < 1e-5)   # resting on the floor
True
"""

from __future__ import annotations

import math
import time as _time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from demcal.contact.tables import build_pair_tables, stacked
from demcal.contact.timestep import rayleigh_time_step
from demcal.core.errors import ConfigError, SimulationDivergedError, TimeStepWarning, bad_value
from demcal.core.rng import as_generator
from demcal.engine import _hook, clump_factory, clump_output
from demcal.engine.kernels import records
from demcal.engine.kernels import rolling as rolling_registry
from demcal.engine.kernels.neighbours import build_neighbours, transfer_history
from demcal.engine.kernels.step import advance, compute_forces
from demcal.engine.kernels.walls import wall_distances
from demcal.engine.mesh.contacts import MESH_REBUILD, MESH_SLOTS
from demcal.engine.state import State
from demcal.engine.threads import SERIAL_BELOW, auto_threads  # noqa: F401  (SERIAL_BELOW re-exported)
from demcal.geometry.motion import Motion
from demcal.scene.scene import Scene, WallGroup

ROLLING_MODELS = {name: m.code for name, m in rolling_registry.ROLLING.items()}
TORQUE_COLS = records.TORQUE_COLS  # torque (3) + limited type-A rolling budget sum mu_r F_n r_c (N m)
ON_LOST = ("error", "remove")
BACKENDS = ("cpu", "cuda")
HIST_COLS = records.HISTORY_COLUMNS  # tangential displacement (3) + rolling spring moment (3)
WALL_HIST_COLS = records.WALL_HISTORY_COLUMNS  # HIST_COLS + the contact's force and torque on the particle


@dataclass(frozen=True)
class ContactOptions:
    """Switches where EDEM is silent (physics.md §1.3, §2); defaults emulate EDEM.

    clip_normal_force: clip the total normal force at 0 (changes restitution; default off).
    coulomb_on_total: Coulomb limit mu_s |F_n| on the total normal force incl. damping
        (open-code consensus, default) or on the elastic Hertz force only.
    reduced_lever_arm: lever arm R - delta/2 (default) or R.
    rolling_damping: EPSD viscous damping ratio eta_r (Ai et al. used 0.3).
    rolling_on_total: the rolling limit (type A torque or budget mu_r F_n r_c, epsd cap
        mu_r R* F_n) on the total normal force |F_n| incl. damping, as LAMMPS GRANULAR caps
        its rolling and twisting (``Fncrit = |F_ntot|``); default off: the elastic (repulsive)
        force, as EDEM. For cross-code comparisons (benchmarks/bench_pile_protocol.py).
    """

    clip_normal_force: bool = False
    coulomb_on_total: bool = True
    reduced_lever_arm: bool = True
    rolling_damping: float = 0.3
    rolling_on_total: bool = False


class Simulation:
    """The CPU (Numba) DEM engine running one scene.

    time_step: seconds; ``None`` picks ``time_step_fraction`` (default 0.2) of the Rayleigh
        time step of the smallest particle of the softest particle material.
    impact_speed: the fastest expected impact (m/s); bounds the automatic step to the Hertz
        contact time / ``steps_per_contact`` (physics.md §6.1), so impacts are resolved.
    rolling_model: "standard" (EDEM type A constant torque, as documented), "standard_limited"
        (the same torque with the moment limiter of physics.md §2: applied implicitly, it can
        stop a rotation but never reverse it, so a particle at rest feels a static rolling
        resistance up to mu_r F_n r_c instead of a torque flipping sign every step),
        "epsd" (type C), or "none".
    skin: neighbour-list skin (m); default 0.1 of the largest diameter.
    max_overlap_fraction: stop when an overlap exceeds this fraction of the smaller radius.
    on_lost: "error" or "remove" for particles that leave ``scene.domain``.
    threads: Numba threads (default: one below 1500 particles, else as many as there are idle
        cores now, see engine.threads; ``threads_used`` says what the last run used).
    backend: "cpu" (Numba) or "cuda" (numba-cuda on an NVIDIA GPU, same physics and results).
    """

    def __init__(self, scene: Scene, time_step: float | None = None, *, time_step_fraction: float = 0.2,
                 rolling_model: str = "standard", skin: float | None = None,
                 max_overlap_fraction: float = 0.25, on_lost: str = "error", threads: int | None = None,
                 contact: ContactOptions | None = None, impact_speed: float | None = None,
                 steps_per_contact: int = 20, backend: str = "cpu"):
        if not isinstance(scene, Scene):
            raise bad_value("scene", scene, "a demcal.Scene")
        rolling_registry.rolling_model(rolling_model)  # unknown names are answered with the choices
        if backend not in BACKENDS:
            raise bad_value("backend", backend, f"one of {BACKENDS}")
        if on_lost not in ON_LOST:
            raise bad_value("on_lost", on_lost, f"one of {ON_LOST}")
        if not (0 < max_overlap_fraction <= 1):
            raise bad_value("max_overlap_fraction", max_overlap_fraction, "0 < max_overlap_fraction <= 1")
        if not (0 < time_step_fraction <= 1):
            raise bad_value("time_step_fraction", time_step_fraction, "0 < time_step_fraction <= 1")
        self.scene = scene
        self.rolling_model = rolling_model
        self.contact = contact or ContactOptions()
        self.max_overlap_fraction = float(max_overlap_fraction)
        self.on_lost = on_lost
        self.threads = threads
        self.threads_used: int | None = None
        self.time = 0.0
        self.step_count = 0
        self.rebuild_count = 0
        self.removed: list[tuple[float, int, str]] = []
        self._wall_s = 0.0
        self._particle_steps = 0
        self._records: list[tuple] = []
        self._snapshots: list[tuple[float, str]] = []

        pairs = scene.resolved_pairs()
        self._tables = build_pair_tables(scene.materials, pairs)
        self._coef = stacked(self._tables)  # what the kernels read: coef[a, b, column]
        self._opts = records.ContactSwitches(ROLLING_MODELS[rolling_model], float(self.contact.rolling_damping),
                                             bool(self.contact.clip_normal_force),
                                             int(bool(self.contact.coulomb_on_total))
                                             | (2 if self.contact.rolling_on_total else 0),
                                             bool(self.contact.reduced_lever_arm))
        self._gravity = scene.gravity.astype(np.float64).copy()

        pos, rad, mat, vel, om = scene.particle_arrays()
        body = np.full(len(rad), -1, dtype=np.int64)
        cl = scene.clump_arrays()
        self._setup_bodies(cl, first_row=len(rad))
        if len(cl["rad"]):
            pos, rad = np.concatenate([pos, cl["pos"]]), np.concatenate([rad, cl["rad"]])
            mat, vel = np.concatenate([mat, cl["mat"].astype(mat.dtype)]), np.concatenate([vel, cl["vel"]])
            om, body = np.concatenate([om, cl["om"]]), np.concatenate([body, cl["body"].astype(np.int64)])
        self._factories = [_FactoryRun(f, scene) for f in scene.factories]
        radii_all = [rad] + [fr.radii for fr in self._factories]
        rad_all = np.concatenate(radii_all) if radii_all else rad
        if rad_all.size == 0:
            raise ConfigError("the scene has no particles: add spheres or a particle factory")
        self._r_max = float(rad_all.max())
        self.skin = float(skin) if skin is not None else 0.2 * self._r_max
        if not (self.skin > 0):
            raise bad_value("skin", skin, "skin > 0 m")
        self._cell = 2.0 * self._r_max + self.skin

        self.rayleigh_time_step = self._rayleigh(rad, mat)
        self.hertz_time = None
        if impact_speed is not None:
            if not (impact_speed > 0 and math.isfinite(impact_speed)):
                raise bad_value("impact_speed", impact_speed, "impact_speed > 0 m/s (the fastest expected impact)")
            if int(steps_per_contact) < 1:
                raise bad_value("steps_per_contact", steps_per_contact, "an integer >= 1")
            self.hertz_time = self._hertz_time(rad, mat, float(impact_speed))
        if time_step is None:
            # physics.md §6.1: dt = min(f_R T_R, T_H / 20); T_H only when an impact speed is given,
            # since a dense slow flow is bound by T_R and a fast impact by T_H
            self.time_step = time_step_fraction * self.rayleigh_time_step
            if self.hertz_time is not None:
                self.time_step = min(self.time_step, self.hertz_time / int(steps_per_contact))
        else:
            if not (time_step > 0 and math.isfinite(time_step)):
                raise bad_value("time_step", time_step, "time_step > 0 s")
            self.time_step = float(time_step)
        frac = self.time_step / self.rayleigh_time_step
        if frac > 0.4:
            warnings.warn(f"time_step = {self.time_step:.3g} s is {100 * frac:.0f} % of the Rayleigh time "
                          f"step {self.rayleigh_time_step:.3g} s; above 40 % contacts may be unstable — "
                          "use a smaller time_step or time_step_fraction", TimeStepWarning, stacklevel=2)

        # the CUDA backend keeps mesh facets as walls (one loop over all facets per particle)
        self._setup_walls(binned=backend == "cpu")
        self._load_records: list[np.ndarray] = []
        self._set_particles(pos, rad, mat, vel, om, np.arange(len(rad), dtype=np.int64), body)
        self._next_id = len(rad)
        self._domain = self._auto_domain() if scene.domain is None else np.asarray(scene.domain, float)
        self.backend = backend
        self._stepper = None
        self._device_stale = True
        self._rebuild(None)
        self._setup_forces()
        self._check_initial_overlap()
        if backend == "cuda":
            from demcal.engine import _cuda  # imported only here: importing demcal never loads CUDA

            self._stepper = _cuda.make_stepper(self)
            self._device_stale = False

    # ------------------------------------------------------------------ set-up helpers
    def _rayleigh(self, rad, mat) -> float:
        best = math.inf
        mats = [(mat, rad)] + [(np.full(len(fr.radii), fr.mat_id), fr.radii) for fr in self._factories]
        for mids, radii in mats:
            for m in np.unique(mids):
                r = float(radii[mids == m].min())
                for fr in self._factories:  # a factory's hard lower bound, even if not sampled
                    if fr.mat_id == m and hasattr(fr.factory.size, "min_radius"):
                        r = min(r, float(fr.factory.size.min_radius))
                mm = self.scene.materials[int(m)]
                best = min(best, rayleigh_time_step(r, mm.density, mm.shear_modulus, mm.poisson_ratio))
        return best

    def _hertz_time(self, rad, mat, speed: float) -> float:
        """Shortest Hertz contact duration at ``speed`` over every pair that can meet (s):
        the smallest particle of each material against each particle material and wall."""
        from demcal.contact import laws

        t = self._tables
        radii = {int(m): float(rad[mat == m].min()) for m in np.unique(mat)}
        for fr in self._factories:
            radii[fr.mat_id] = min(radii.get(fr.mat_id, math.inf), float(fr.radii.min()))
        walls = {int(m) for m in (self.scene.material_index(w.material) for w in self.scene.walls)}
        best = math.inf
        for a, ra in radii.items():
            ma = self.scene.materials[a].density * 4 / 3 * math.pi * ra**3
            for b, rb in radii.items():
                mb = self.scene.materials[b].density * 4 / 3 * math.pi * rb**3
                if t[0][a, b] > 0:
                    best = min(best, laws.hertz_contact_time(t[0][a, b], ra * rb / (ra + rb), ma * mb / (ma + mb),
                                                             speed))
            for w in walls:
                best = min(best, laws.hertz_contact_time(t[0][a, w], ra, ma, speed))
        return best

    def _setup_walls(self, binned: bool = True) -> None:
        """Primitive walls as rows of arrays (dense history, one loop); on the CPU the TRIANGLE
        walls of each mesh part go to ``engine.mesh`` instead (binned facets, sparse history).
        ``_wslot[k]``: row of scene wall k, or -1 for a facet of a part ``_wpart[k]``."""
        from demcal.engine.mesh.parts import MeshParts
        from demcal.geometry.primitives import WallKind

        allw = self.scene.walls
        tri = [k for k, w in enumerate(allw) if binned and w.kind == WallKind.TRIANGLE]
        facets = set(tri)
        prim = [k for k in range(len(allw)) if k not in facets]
        self._wslot = np.full(len(allw), -1, dtype=np.int64)
        self._wslot[prim] = np.arange(len(prim))
        self._mesh = MeshParts(allw, tri, self.scene.material_index, h=self._cell, margin=self._r_max + self.skin)
        self._wpart = np.full(len(allw), -1, dtype=np.int64)
        for p, rows in enumerate(self._mesh.part_walls):
            self._wpart[list(rows)] = p
        walls = [allw[k] for k in prim]
        nw = len(walls)
        f = np.zeros
        self._wkind = np.array([int(w.kind) for w in walls], dtype=np.int64)
        self._worigin = np.array([w.origin for w in walls], dtype=float).reshape(nw, 3)
        self._we1 = np.array([w.e1 for w in walls], dtype=float).reshape(nw, 3)
        self._we2 = np.array([w.e2 for w in walls], dtype=float).reshape(nw, 3)
        self._we3 = np.array([w.e3 for w in walls], dtype=float).reshape(nw, 3)
        self._wparams = np.array([w.params for w in walls], dtype=float).reshape(nw, 3)
        self._wmat = np.array([self.scene.material_index(w.material) for w in walls], dtype=np.int64)
        self._wvel, self._waxis, self._wpoint = f((nw, 3)), f((nw, 3)), f((nw, 3))
        self._wang, self._wstart, self._wend = f(nw), f(nw), f(nw)
        self._wactive = np.zeros(nw, dtype=np.int64)
        for k, w in enumerate(walls):
            self._apply_motion(k, w.motion)

    def _apply_motion(self, k: int, motion: Motion | None) -> None:
        """Motion of primitive wall row k."""
        if motion is None:
            motion = Motion(start=0.0, end=1e-300)
        self._wvel[k] = motion.velocity
        self._wang[k] = motion.angular_velocity
        self._waxis[k] = motion.axis
        self._wpoint[k] = self._worigin[k] if motion.axis_point is None else motion.axis_point
        self._wstart[k] = motion.start
        self._wend[k] = motion.end
        self._wactive[k] = 1 if motion.start <= self.time < motion.end else 0

    def set_motion(self, walls: WallGroup | int, motion: Motion | None) -> None:
        """Replace the motion of a wall group from now on (times in ``motion`` are absolute)."""
        idx = walls.indices if isinstance(walls, WallGroup) else (int(walls),)
        parts = set()
        for k in idx:
            if not 0 <= k < len(self.scene.walls):
                raise bad_value("walls", k, f"a wall index 0..{len(self.scene.walls) - 1}")
            if self._wslot[k] >= 0:
                self._apply_motion(int(self._wslot[k]), motion)
            else:
                parts.add(int(self._wpart[k]))
        for p in sorted(parts):  # a part moves as one body
            self._mesh.set_motion(p, motion, self.time)
        if parts and self._mesh.lists_too_tight():
            self._rebuild_mesh()
        self._update_wall_candidates()
        self._device_stale = True

    def part_index(self, groups) -> np.ndarray:
        """Mesh-part numbers of wall groups (``Scene.add_mesh``), for :meth:`part_loads` and
        :meth:`set_spin` (look them up once; both are then cheap enough for every step)."""
        rows = []
        for g in groups:
            k = g.indices[0] if isinstance(g, WallGroup) else int(g)
            if self._wslot[k] >= 0:
                raise bad_value("groups", getattr(g, "name", k), "mesh-part wall groups (Scene.add_mesh)")
            rows.append(int(self._wpart[k]))
        return np.array(rows, dtype=np.int64)

    def part_loads(self, parts: np.ndarray) -> np.ndarray:
        """(k, 6) force (N) and torque (N m, about each part's reference point: its motion's axis
        point) that the particles exert on the mesh ``parts`` (:meth:`part_index`) at the last
        force evaluation: the cheap per-step subset of :meth:`wall_loads`."""
        return self._mesh.pload[parts].copy()

    def set_spin(self, parts: np.ndarray, rates) -> None:
        """Set only the rotation rate (rad/s) of mesh ``parts`` (:meth:`part_index`) from now on,
        their axis, axis point and time window kept: for a compliant part whose motion a model
        integrates step by step (e.g. a brush's hinged flaps)."""
        self._mesh.pang[parts] = np.asarray(rates, dtype=float)
        if self._mesh.lists_too_tight():  # a part at rest starts turning: lists with room for it
            self._rebuild_mesh()
        self._device_stale = True

    def wall_origin(self, walls: WallGroup | int) -> np.ndarray:
        """Current reference point of the (first) wall of a group (m)."""
        k = walls.indices[0] if isinstance(walls, WallGroup) else int(walls)
        if self._wslot[k] >= 0:
            return self._worigin[self._wslot[k]].copy()
        p = int(self._wpart[k])
        a = self.scene.walls[k].origin  # the facet's first vertex, carried by the part's pose
        return self._mesh.pR[p] @ a + self._mesh.pt[p]

    def _setup_bodies(self, cl: dict, first_row: int) -> None:
        """Rigid-body arrays of the clumps; their rows follow the ``first_row`` free spheres."""
        from demcal.particles.shapes import quaternion_to_matrix

        nb = len(cl["bmass"])
        counts = cl["bcount"].astype(np.int64)
        self._bpos = np.ascontiguousarray(cl["bpos"], dtype=float).reshape(nb, 3)
        self._bvel = np.ascontiguousarray(cl["bvel"], dtype=float).reshape(nb, 3)
        self._bq = np.ascontiguousarray(cl["bq"], dtype=float).reshape(nb, 4)
        self._bomega = np.ascontiguousarray(cl["bomega"], dtype=float).reshape(nb, 3)
        self._bmass = np.ascontiguousarray(cl["bmass"], dtype=float)
        self._binertia = np.ascontiguousarray(cl["binertia"], dtype=float).reshape(nb, 3)
        self._bstart = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        self._bmembers = np.arange(first_row, first_row + int(counts.sum()), dtype=np.int64)
        self._boffset = np.ascontiguousarray(cl["boffset"], dtype=float).reshape(-1, 3)
        # L = R diag(I) R^T w in the space frame
        rot = quaternion_to_matrix(self._bq) if nb else np.zeros((0, 3, 3))
        wb = np.einsum("nji,nj->ni", rot, self._bomega)
        self._bL = np.ascontiguousarray(np.einsum("nij,nj->ni", rot, wb * self._binertia)).reshape(nb, 3)

    def _bodies_tuple(self):
        return records.Bodies(self._bpos, self._bvel, self._bq, self._bL, self._bomega, self._bmass,
                              self._binertia, self._bstart, self._bmembers, self._boffset)

    def _set_particles(self, pos, rad, mat, vel, om, ids, body=None) -> None:
        self._n = len(rad)
        self._body = (np.full(self._n, -1, dtype=np.int64) if body is None
                      else np.ascontiguousarray(body, dtype=np.int64))
        self._pos = np.ascontiguousarray(pos, dtype=np.float64)
        self._vel = np.ascontiguousarray(vel, dtype=np.float64)
        self._om = np.ascontiguousarray(om, dtype=np.float64)
        self._rad = np.ascontiguousarray(rad, dtype=np.float64)
        self._mat = np.ascontiguousarray(mat, dtype=np.int64)
        self._ids = np.ascontiguousarray(ids, dtype=np.int64)
        dens = np.array([m.density for m in self.scene.materials])[self._mat] if self._n else np.zeros(0)
        self._mass = dens * (4.0 / 3.0) * np.pi * self._rad**3
        self._inv_mass = 1.0 / self._mass
        self._inv_inertia = 1.0 / (0.4 * self._mass * self._rad**2)
        member = self._body >= 0
        if member.any():
            # clump rows: the body's mass in contacts (m*), integrated by the body kernels
            self._mass[member] = self._bmass[self._body[member]]
            self._inv_mass[member] = 0.0
            self._inv_inertia[member] = 0.0
        n, nw = self._n, len(self._wkind)
        if not hasattr(self, "_force") or len(self._force) != n:
            self._force = np.zeros((n, 3))
            self._torque = np.zeros((n, TORQUE_COLS))
        self._whist = np.zeros((n, nw, WALL_HIST_COLS)) if not hasattr(self, "_whist") else self._whist
        if len(self._mesh.sstart) != n + 1:
            self._mesh.reset_rows(n)
        self._disp2 = np.zeros(n)
        self._bad = np.zeros(n, dtype=np.int64)
        self._row_overlap = np.zeros(n)
        self._row_contacts = np.zeros(n, dtype=np.int64)

    def _auto_domain(self) -> np.ndarray:
        pts = [self._pos] if self._n else []
        for fr in self._factories:
            pts.append(np.array(_region_box(fr.factory.region)))
        for w in self.scene.walls:
            ext = max(w.params) + 1e-9  # 0 for a plane: its reference point counts
            pts.append(w.origin + np.array([[-ext] * 3, [ext] * 3]))
        allp = np.concatenate(pts)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        # generous: the guard is for escaping particles, not for ordinary run-out on a floor
        size = np.maximum(hi - lo, max(0.25, 100 * self._r_max))
        return np.array([lo - size, hi + size])

    # ------------------------------------------------------------------ neighbour list
    def _rebuild(self, old) -> None:
        nb = build_neighbours(self._pos, self._rad, self._body, self._n, self.skin, self._cell)
        start, nj, rs, rk = nb
        m = len(nj)
        hist = np.zeros((m, HIST_COLS))
        if old is not None and len(old[1]):
            transfer_history(self._n, old[0], old[1], old[2], start, nj, hist)
        self._nb = records.Neighbours(start, nj, rs, rk, hist, np.zeros((m, 3)), np.zeros((m, TORQUE_COLS)),
                                      np.zeros((m, TORQUE_COLS)))
        self._pos_ref = self._pos.copy()
        self.rebuild_count += 1
        self._device_stale = True
        self._rebuild_mesh()
        self._update_wall_candidates()

    def _update_wall_candidates(self) -> None:
        """The walls each particle can reach before the next rebuild (the CPU kernels visit only
        these); a wall with any motion stays a candidate of every particle."""
        from demcal.engine.kernels.walls import wall_candidates

        moving = (np.any(self._wvel != 0.0, axis=1) | (self._wang != 0.0)).astype(np.int64)
        # from pos_ref a particle travels at most skin/2 before the next rebuild: a resting wall
        # farther than that (plus the JKR range) cannot be touched
        self._wc_start, self._wc = wall_candidates(self._n, self._pos_ref, self._rad, self._mat, self._wkind,
                                                   self._worigin, self._we1, self._we2, self._we3, self._wparams,
                                                   self._wmat, moving, self._coef, 0.5 * self.skin, self._whist)

    def _rebuild_mesh(self) -> None:
        if self._mesh.nparts:
            self._mesh.rebuild(self._n, self._pos, self._rad, self.skin, self._pos_ref, self._mat, self._coef)

    def _old_list(self):
        return self._nb[0], self._nb[1], self._nb[4]

    def _walls_tuple(self):
        return records.Walls(self._wkind, self._worigin, self._we1, self._we2, self._we3, self._wparams,
                             self._wmat, self._wvel, self._wang, self._waxis, self._wpoint, self._wstart,
                             self._wend, self._wactive, self._whist, self._wc_start, self._wc)

    def _setup_forces(self) -> None:
        self._device_stale = True
        if self._n == 0:
            return
        compute_forces(self._n, self._pos, self._vel, self._om, self._rad, self._mass, self._mat,
                                self._force, self._torque, self._gravity, self._nb, self._walls_tuple(),
                                self._coef, self._opts, 0.0, self._row_overlap, self._row_contacts,
                                self._mesh.record())

    def _check_initial_overlap(self) -> None:
        """Stop at set-up when the placement given already overlaps by more than
        ``max_overlap_fraction`` (otherwise the first step's guard would blame the time step)."""
        limit = self.max_overlap_fraction
        if self._n == 0 or not self._row_overlap.max() > limit:
            return
        start, nj = self._nb[0], self._nb[1]
        ii = np.repeat(np.arange(self._n), np.diff(start))
        jj = nj.astype(np.int64)
        ov = self._rad[ii] + self._rad[jj] - np.linalg.norm(self._pos[ii] - self._pos[jj], axis=1)
        frac = ov / np.minimum(self._rad[ii], self._rad[jj])
        found = [(frac[k], f"particles {self._ids[ii[k]]} and {self._ids[jj[k]]} overlap by {ov[k] * 1e3:.4g} mm "
                  f"({100 * frac[k]:.0f} % of the smaller radius)") for k in np.flatnonzero(frac > limit)]
        if len(self.scene.walls):
            wov = wall_distances(self._wkind, self._worigin, self._we1, self._we2, self._we3, self._wparams,
                                 self._pos, self._rad)
            wfrac = wov / self._rad[:, None]
            for i, w in zip(*np.nonzero(wfrac > limit), strict=True):
                found.append((wfrac[i, w], f"particle {self._ids[i]} overlaps wall element {w} by "
                              f"{wov[i, w] * 1e3:.4g} mm ({100 * wfrac[i, w]:.0f} % of its radius)"))
        found.sort(key=lambda f: -f[0])
        shown = "; ".join(f[1] for f in found[:3]) + (f"; and {len(found) - 3} more" if len(found) > 3 else "")
        raise ConfigError(f"the initial placement overlaps: {shown}, above max_overlap_fraction = {limit}. "
                          "Place the particles apart (a ParticleFactory places without overlaps) or raise "
                          "max_overlap_fraction; the time step is not the cause")

    # ------------------------------------------------------------------ particle changes
    def _remove(self, keep: np.ndarray) -> None:
        """Drop particles where ``keep`` is False (a clump goes whole), keeping every other
        contact history."""
        keep = keep.copy()
        if len(self._bmass):
            member = self._body >= 0
            lost_bodies = np.unique(self._body[member & ~keep])
            keep &= ~np.isin(self._body, lost_bodies)
            self._drop_bodies(lost_bodies, keep)
        start, nj, hist = self._old_list()
        n = self._n
        newidx = np.cumsum(keep) - 1
        row = np.repeat(np.arange(n), np.diff(start))
        ek = keep[row] & keep[nj]
        new_rows = newidx[row[ek]]
        new_j = newidx[nj[ek]].astype(np.int32)
        counts = np.bincount(new_rows, minlength=int(keep.sum()))
        new_start = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
        old = (new_start, new_j, hist[ek])
        self._whist = self._whist[keep]
        self._mesh.keep_rows(keep)
        f, t = self._force[keep], self._torque[keep]
        body = self._body[keep]
        if len(self._bmass):
            self._bmembers = newidx[self._bmembers].astype(np.int64)
            alive = body >= 0
            body[alive] = np.searchsorted(self._body_ids_kept, body[alive])
        self._set_particles(self._pos[keep], self._rad[keep], self._mat[keep], self._vel[keep],
                            self._om[keep], self._ids[keep], body)
        self._force, self._torque = f, t
        self._rebuild(old)

    def _drop_bodies(self, lost: np.ndarray, keep_rows: np.ndarray) -> None:
        nb = len(self._bmass)
        alive = ~np.isin(np.arange(nb), lost)
        counts = np.diff(self._bstart)
        member_alive = np.repeat(alive, counts)
        self._body_ids_kept = np.flatnonzero(alive)
        for name in ("_bpos", "_bvel", "_bq", "_bL", "_bomega", "_bmass", "_binertia"):
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[alive]))
        self._bmembers = self._bmembers[member_alive]
        self._boffset = np.ascontiguousarray(self._boffset[member_alive])
        self._bstart = np.concatenate([[0], np.cumsum(counts[alive])]).astype(np.int64)

    def _append(self, pos, rad, mat, vel, body=None) -> None:
        start, nj, hist = self._old_list()
        k = len(rad)
        old = (np.concatenate([start, np.full(k, start[-1])]), nj, hist)
        nw = len(self._wkind)
        self._whist = np.concatenate([self._whist, np.zeros((k, nw, WALL_HIST_COLS))])
        self._mesh.add_rows(k)
        ids = np.arange(self._next_id, self._next_id + k, dtype=np.int64)
        self._next_id += k
        f = np.concatenate([self._force, np.zeros((k, 3))])
        t = np.concatenate([self._torque, np.zeros((k, TORQUE_COLS))])
        self._set_particles(np.concatenate([self._pos, pos]), np.concatenate([self._rad, rad]),
                            np.concatenate([self._mat, mat]), np.concatenate([self._vel, vel]),
                            np.concatenate([self._om, np.zeros((k, 3))]), np.concatenate([self._ids, ids]),
                            np.concatenate([self._body, np.full(k, -1, dtype=np.int64) if body is None else body]))
        self._force, self._torque = f, t
        self._rebuild(old)
        # new particles need their forces before the next half-kick
        self._setup_forces_keep_history()

    def remove_particles(self, ids, reason: str = "removed by the user") -> int:
        """Remove the particles with these persistent ``ids`` (see ``State.ids``); returns how
        many were removed. Contact histories of all other pairs are kept."""
        ids = np.atleast_1d(np.asarray(ids, dtype=np.int64))
        keep = ~np.isin(self._ids, ids)
        removed = int((~keep).sum())
        if removed:
            for k in np.flatnonzero(~keep):
                self.removed.append((self.time, int(self._ids[k]), reason))
            self._remove(keep)
            self._setup_forces_keep_history()
        return removed

    def _setup_forces_keep_history(self) -> None:
        # forces of the new particle set at the current (full-step) state, histories unchanged
        if self._n == 0:
            return
        saved = self._nb[4].copy(), self._whist.copy(), self._mesh.stri.copy(), self._mesh.shist.copy()
        self._setup_forces()
        np.copyto(self._nb[4], saved[0])
        np.copyto(self._whist, saved[1])
        np.copyto(self._mesh.stri, saved[2])
        np.copyto(self._mesh.shist, saved[3])

    @property
    def gravity(self) -> np.ndarray:
        """Gravitational acceleration (m/s^2); assign a new vector to tilt or switch it."""
        return self._gravity.copy()

    @gravity.setter
    def gravity(self, value) -> None:
        g = np.asarray(value, dtype=float)
        if g.shape != (3,) or not np.all(np.isfinite(g)):
            raise bad_value("gravity", value, "three finite numbers (m/s^2)")
        self._gravity[:] = g
        self._setup_forces_keep_history()

    def _wall_overlaps(self, pos, rad) -> np.ndarray:
        best = np.full(len(rad), -np.inf)
        if len(self._wkind):
            ov = wall_distances(self._wkind, self._worigin, self._we1, self._we2, self._we3,
                                     self._wparams, pos, rad)
            best = ov.max(axis=1)
        if self._mesh.nparts:
            best = np.maximum(best, self._mesh.overlaps(pos, rad))
        return best

    # ------------------------------------------------------------------ running
    def run(self, duration: float | None = None, *, steps: int | None = None,
            callback: Callable[[Simulation], bool | None] | None = None,
            callback_interval: float | None = None, record_interval: float | None = None,
            output_dir=None, output_interval: float | None = None, output_times=None) -> None:
        """Advance by ``duration`` seconds or ``steps`` steps; a later call continues.

        callback(sim) is called every ``callback_interval`` seconds of simulated time (and at
        the end); if it returns True the run stops there. ``record_interval`` (s) sets how
        often energy and coordination number are recorded (see :meth:`history`).
        ``output_dir`` with ``output_interval`` (s) writes snapshots (:meth:`save_snapshot`)
        during the run and a ParaView series ``particles.pvd`` that opens them as one;
        ``output_times`` (s, absolute) adds snapshots at chosen times (the step nearest each).

        The clock moves in whole steps: ``duration`` runs round(duration / time_step) steps and
        at least one for any duration > 0, so a loop of runs shorter than a step still advances
        (by one step each: read :attr:`time` for where the clock is); ``duration=0`` runs none.
        ``steps`` must be a whole number (2.5 is an error, not 3 steps).
        """
        batch = _hook.coordinator()
        if batch is not None and batch.accepts(self):  # engine/ensemble.py: advanced with other scenes
            return batch.run(self, duration=duration, steps=steps, callback=callback,
                             callback_interval=callback_interval, record_interval=record_interval,
                             output_dir=output_dir, output_interval=output_interval, output_times=output_times)
        steps, cb_every, rec_every, out_every, out_steps = self._run_plan(
            duration, steps, callback_interval, record_interval, output_dir, output_interval, output_times)
        dt = self.time_step
        self._set_threads()
        target = self.step_count + steps
        pending = False
        if not self._records:
            self._record()
        t0 = _time.perf_counter()
        while self.step_count < target:
            self._run_factories()
            chunk = target - self.step_count
            for every in (cb_every, rec_every, out_every):
                if every:
                    chunk = min(chunk, every - self.step_count % every)
            nxt = self._next_factory_step()
            if nxt is not None and nxt > self.step_count:
                chunk = min(chunk, nxt - self.step_count)
            while out_steps and out_steps[0] <= self.step_count:
                out_steps.pop(0)
            if out_steps:
                chunk = min(chunk, out_steps[0] - self.step_count)
            if self._n == 0:
                self.step_count += chunk
                self.time += chunk * dt
                continue
            if self._stepper is not None:
                if self._device_stale:
                    self._stepper.sync_to_device()
                    self._device_stale = False
                # neighbour rebuilds happen on the device (engine/_cuda_neighbours.py), inside the chunk
                done, t_new, status, idx, val, rebuilt = self._stepper.advance_rebuilding(
                    chunk, pending, self.time, self._body)
                self.rebuild_count += rebuilt
                self._stepper.sync_to_host()  # records, callbacks, guards and factories read host arrays
            else:
                done, t_new, status, idx, val = advance(
                    chunk, pending, self.time, dt, self._n, self._pos, self._vel, self._om, self._rad,
                    self._mass, self._inv_mass, self._inv_inertia, self._mat, self._force, self._torque,
                    self._gravity, self._pos_ref, self.skin, self._nb, self._walls_tuple(), self._coef,
                    self._opts, self._domain[0], self._domain[1], self.max_overlap_fraction, self._disp2,
                    self._bad, self._row_overlap, self._row_contacts, self._bodies_tuple(), self._mesh.record())
            self._particle_steps += done * self._n
            self.step_count += done
            self.time = self.step_count * dt
            pending = False
            if status == records.STATUS_REBUILD:
                self._rebuild(self._old_list())
                pending = True
                continue
            if status == MESH_REBUILD:  # a mesh part moved skin/2: its candidate lists only
                self._rebuild_mesh()
                pending = True
                continue
            if status == MESH_SLOTS:  # a new mesh contact needs a history slot: the step is done
                self._rebuild_mesh()
                status = records.STATUS_OK
            if status != records.STATUS_OK:
                self._handle_guard(status, idx, val)
                continue
            if rec_every and self.step_count % rec_every == 0:
                self._record()
            if (out_every and self.step_count % out_every == 0) or (out_steps and out_steps[0] == self.step_count):
                self.save_snapshot(output_dir)
            if cb_every and self.step_count % cb_every == 0 and callback(self):
                break
        self._wall_s += _time.perf_counter() - t0
        if pending:  # never leave a half step behind (cannot happen: rebuild always resumes)
            raise RuntimeError("internal error: run ended with a pending step")
        if callback is not None and (cb_every is None or self.step_count % cb_every):
            callback(self)
        self._record()

    def _run_plan(self, duration, steps, callback_interval, record_interval, output_dir, output_interval,
                  output_times):
        """The arguments of :meth:`run` checked and in steps: (steps, callback, record and output
        intervals or None, output steps); writes the first snapshot of an output folder."""
        if (duration is None) == (steps is None):
            raise bad_value("duration", duration, "exactly one of duration (s) or steps")
        if steps is None:
            if not (duration >= 0 and math.isfinite(duration)):
                raise bad_value("duration", duration, "duration >= 0 s")
            steps = int(round(duration / self.time_step))
            if duration > 0 and steps == 0:
                steps = 1  # shorter than half a step: one step, never silently none
        else:
            steps = _whole_steps(steps)
        if steps < 0:
            raise bad_value("steps", steps, "steps >= 0")
        dt = self.time_step
        cb_every = None if callback_interval is None else max(1, int(round(callback_interval / dt)))
        rec_every = max(1, int(round(record_interval / dt))) if record_interval else None
        out_every = None
        out_steps: list[int] = []
        if output_times is not None:
            if output_dir is None:
                raise bad_value("output_dir", None, "a folder when output_times are given")
            times = np.atleast_1d(np.asarray(output_times, dtype=float))
            if not np.all(np.isfinite(times)) or np.any(times < 0):
                raise bad_value("output_times", output_times, "finite times >= 0 s")
            out_steps = sorted({int(round(t / dt)) for t in times if int(round(t / dt)) > self.step_count})
        if output_dir is not None:
            if output_interval is not None or not out_steps:
                out_every = max(1, int(round(output_interval / dt))) if output_interval else steps or 1
            if not self._snapshots:
                self.save_snapshot(output_dir)
        return steps, cb_every, rec_every, out_every, out_steps

    def _set_threads(self) -> None:
        """Numba threads for this run: as given, else 1 below SERIAL_BELOW particles (a parallel
        region costs tens of microseconds to launch, more than a small scene's whole step), else
        as many as there are idle cores (engine.threads: two threads on two cores of which one
        is busy run slower than one)."""
        import numba

        if self.threads is not None:
            n = int(self.threads)
            if not 1 <= n <= numba.config.NUMBA_NUM_THREADS:
                raise bad_value("threads", self.threads, f"1 <= threads <= {numba.config.NUMBA_NUM_THREADS}")
        else:
            n = auto_threads(self._n, numba.config.NUMBA_NUM_THREADS)
        self.threads_used = n
        numba.set_num_threads(n)

    def _handle_guard(self, status, idx, val) -> None:
        pid = int(self._ids[idx]) if idx >= 0 else -1
        where = f"at t = {self.time:.6g} s (step {self.step_count})"
        if status == records.STATUS_NAN:
            raise SimulationDivergedError(
                f"particle {pid} got a non-finite position or velocity {where}: the run blew up; "
                f"use a smaller time_step (now {self.time_step:.3g} s, "
                f"{100 * self.time_step / self.rayleigh_time_step:.0f} % of the Rayleigh step)")
        if status == records.STATUS_OVERLAP:
            raise SimulationDivergedError(
                f"particle {pid} overlaps by {100 * val:.1f} % of its radius {where}, above the limit "
                f"max_overlap_fraction = {self.max_overlap_fraction}: particles are interpenetrating — "
                "use a smaller time_step, a stiffer material, lower impact speeds, or raise "
                "max_overlap_fraction")
        if status == records.STATUS_LOST:
            if self.on_lost == "error":
                lo, hi = self._domain
                raise SimulationDivergedError(
                    f"particle {pid} left the domain {lo.round(4).tolist()}..{hi.round(4).tolist()} {where} "
                    f"(position {self._pos[idx].round(5).tolist()}): close the geometry, enlarge "
                    "Scene(domain=...), or use on_lost='remove'")
            lo, hi = self._domain
            keep = np.all((self._pos >= lo) & (self._pos <= hi), axis=1)
            for k in np.flatnonzero(~keep):
                self.removed.append((self.time, int(self._ids[k]), "left the domain"))
            self._remove(keep)

    # ------------------------------------------------------------------ factories
    def _next_factory_step(self) -> int | None:
        steps = [fr.next_step(self.time_step) for fr in self._factories if not fr.done]
        return min(steps) if steps else None

    def _run_factories(self) -> None:
        for fr in self._factories:
            if fr.done or fr.next_step(self.time_step) > self.step_count:
                continue
            due = fr.due(self.time)
            if fr.factory.is_clump:  # rigid clumps: engine/clump_factory.py
                if due:
                    com, q, ok = clump_factory.place(self, fr, due)
                    if ok.any():
                        clump_factory.append(self, fr, com[ok], q[ok])
                        fr.inserted += int(ok.sum())
                fr.events += 1
                fr.catch_up(self.step_count, self.time_step)
                continue
            radii = fr.radii[fr.inserted:fr.inserted + due]
            if len(radii):
                pos, ok = self._place(fr, radii)
                if ok.any():
                    k = int(ok.sum())
                    # insert in planned order: the first accepted keep their planned radii
                    r_ok = radii[ok]
                    vel = np.tile(fr.factory.velocity, (k, 1))
                    self._append(pos[ok], r_ok, np.full(k, fr.mat_id, dtype=np.int64), vel)
                    # rejected radii move to the back of the queue of this factory
                    rest = fr.radii[fr.inserted:]
                    placed = np.zeros(len(rest), bool)
                    placed[:len(radii)] = ok
                    fr.radii = np.concatenate([fr.radii[:fr.inserted], rest[placed], rest[~placed]])
                    fr.inserted += k
            fr.events += 1
            fr.catch_up(self.step_count, self.time_step)

    def _place(self, fr, radii):
        rng = fr.rng
        reg = fr.factory.region
        pos = np.zeros((len(radii), 3))
        ok = np.zeros(len(radii), bool)
        lo_box, hi_box = _region_box(reg)
        lo_box, hi_box = lo_box - 2 * self._r_max, hi_box + 2 * self._r_max
        near = np.all((self._pos >= lo_box) & (self._pos <= hi_box), axis=1) if self._n else np.zeros(0, bool)
        for _ in range(fr.factory.max_attempts):
            todo = np.flatnonzero(~ok)
            if len(todo) == 0:
                break
            cand = reg.sample(radii[todo], rng)
            good = self._wall_overlaps(cand, radii[todo]) < 0
            fixed_pos = np.concatenate([self._pos[near], pos[ok]])
            fixed_rad = np.concatenate([self._rad[near], radii[ok]])
            acc = _accept(cand, radii[todo], good, fixed_pos, fixed_rad)
            pos[todo[acc]] = cand[acc]
            ok[todo[acc]] = True
        return pos, ok

    @property
    def factories_done(self) -> bool:
        """True when every factory has created all its particles."""
        return all(fr.done for fr in self._factories)

    # ------------------------------------------------------------------ results
    def _record(self) -> None:
        s = self.state()
        ke_t, ke_r = s.kinetic_energy_parts() if s.count else (0.0, 0.0)
        z = float(np.mean(self._row_contacts)) if s.count else 0.0
        ov = float(self._row_overlap.max()) if s.count else 0.0
        rec = (self.time, s.count, ke_t, ke_r, z, ov)
        loads = np.concatenate([[self.time], self._wall_group_loads()[:, :6].ravel()])
        if self._records and self._records[-1][0] == self.time:
            self._records[-1] = rec
            self._load_records[-1] = loads
        else:
            self._records.append(rec)
            self._load_records.append(loads)

    def _wall_group_names(self) -> list[str]:
        names, seen = [], {}
        for g in self.scene.wall_groups:
            seen[g.name] = seen.get(g.name, 0) + 1
            names.append(g.name if seen[g.name] == 1 else f"{g.name}#{seen[g.name]}")
        return names

    def _wall_group_loads(self) -> np.ndarray:
        """(groups, 9): force (N) and torque (N m) that the particles exert on each wall group
        (one ``Scene.add_*`` call) at the last force evaluation, the torque about the group's
        reference point (its motion's axis point; else a primitive's origin or a mesh part's
        vertex centroid), and that point (m). Per contact: F_wall = -F_i, torque
        -((x_i - p) x F_i + T_i) with T_i the contact's torque on particle i."""
        groups = self.scene.wall_groups
        out = np.zeros((len(groups), 9))
        lc = WALL_HIST_COLS - 6
        for g, grp in enumerate(groups):
            k0 = grp.indices[0]
            if self._wslot[k0] >= 0:
                slots = self._wslot[list(grp.indices)]
                point = self._wpoint[slots[0]]
                if self._n:
                    F = self._whist[:, slots, lc:lc + 3]
                    T = self._whist[:, slots, lc + 3:lc + 6]
                    r = np.broadcast_to((self._pos - point)[:, None, :], F.shape)
                    out[g, :3] = -F.sum(axis=(0, 1))
                    out[g, 3:6] = -(np.cross(r, F) + T).sum(axis=(0, 1))
                out[g, 6:] = point
            else:
                p = int(self._wpart[k0])
                out[g, :6] = self._mesh.pload[p]
                out[g, 6:] = self._mesh.ppoint[p]
        return out

    def wall_loads(self) -> dict[str, dict[str, np.ndarray]]:
        """Load on every wall group now (one entry per ``Scene.add_*`` call, by its name):
        force (N), torque (N m) about point (m), the group's reference point (its motion's
        axis point, e.g. a metering disc's shaft; else a primitive's origin or a mesh part's
        vertex centroid). Moments of the rolling resistance are included; the limited type-A
        rolling model's static moment is applied in the integrator and is not.

        >>> # sim.wall_loads()["disc"]["torque"] @ axis  -> the disc's driving torque (N m)
        """
        a = self._wall_group_loads()
        return {name: {"force": a[g, :3].copy(), "torque": a[g, 3:6].copy(), "point": a[g, 6:].copy()}
                for g, name in enumerate(self._wall_group_names())}

    def wall_load_history(self) -> dict[str, np.ndarray]:
        """Recorded wall loads (at the ``record_interval`` of :meth:`run`): time (s) and, per
        wall group name, an (k, 6) array of force (N) and torque (N m) about its reference point."""
        names = self._wall_group_names()
        a = np.array(self._load_records, dtype=float).reshape(-1, 1 + 6 * len(names))
        out = {"time": a[:, 0]}
        for g, name in enumerate(names):
            out[name] = a[:, 1 + 6 * g:7 + 6 * g]
        return out

    def write_wall_loads(self, path) -> Path:
        """Write :meth:`wall_load_history` atomically: ``.csv`` (one row per time and wall group:
        time_s, wall, force_x_N ... torque_z_Nm) or ``.npz`` (time, walls, loads (k, groups, 6))."""
        from demcal.core.io import atomic_write

        path = Path(path)
        h = self.wall_load_history()
        names = [k for k in h if k != "time"]
        if path.suffix not in (".csv", ".npz"):
            raise bad_value("path", str(path), "a file name ending in .csv or .npz")

        def write(tmp):
            if path.suffix == ".npz":
                with open(tmp, "wb") as fh:
                    loads = np.stack([h[k] for k in names], axis=1) if names else np.zeros((len(h["time"]), 0, 6))
                    np.savez(fh, time=h["time"], walls=np.array(names), loads=loads)
                return
            cols = ("force_x_N", "force_y_N", "force_z_N", "torque_x_Nm", "torque_y_Nm", "torque_z_Nm")
            lines = ["time_s,wall," + ",".join(cols)]
            for r, t in enumerate(h["time"]):
                for k in names:
                    lines.append(f"{t:.9g},{k}," + ",".join(f"{v:.9g}" for v in h[k][r]))
            tmp.write_text("\n".join(lines) + "\n")

        return atomic_write(path, write)

    def mesh_stats(self) -> dict:
        """Mesh parts now: parts, triangles, candidate facets, history slots, wall contacts
        (occupied slots), contacts that found no free slot so far, and bytes: candidate facets
        and history slots per wall contact (the history alone too), their row offsets per
        particle, and the facets with their grid."""
        m = self._mesh
        per_contact = m.ctri.nbytes + m.stri.nbytes + m.shist.nbytes  # candidates and history slots
        per_particle = m.cstart.nbytes + m.sstart.nbytes  # their row offsets
        grid = sum(a.nbytes for a in (m.gkey, m.gtri, m.ta, m.tab, m.tac, m.tn, m.tpart, m.tvid))
        nc = m.contact_count()
        return {"parts": m.nparts, "triangles": len(m.tpart), "candidates": int(len(m.ctri)),
                "slots": int(len(m.stri)), "wall_contacts": nc, "overflow": int(m.overflow.sum()),
                "list_bytes": int(per_contact + per_particle), "facet_bytes": int(grid),
                "grid_pairs": int(len(m.gkey)),
                "bytes_per_wall_contact": per_contact / nc if nc else 0.0,
                "history_bytes_per_wall_contact": (m.stri.nbytes + m.shist.nbytes) / nc if nc else 0.0,
                "list_bytes_per_particle": per_particle / max(self._n, 1)}

    def history(self) -> dict[str, np.ndarray]:
        """Recorded time series: time, particles, kinetic_energy_translational,
        kinetic_energy_rotational (J), coordination_number (contacts per particle, walls
        included), max_overlap_fraction; and per wall group ``<name>.force_x`` ... ``.torque_z``
        (N, N m about its reference point, see :meth:`wall_loads`)."""
        a = np.array(self._records, dtype=float).reshape(-1, 6)
        keys = ("time", "particles", "kinetic_energy_translational", "kinetic_energy_rotational",
                "coordination_number", "max_overlap_fraction")
        out = {k: a[:, i] for i, k in enumerate(keys)}
        loads = self.wall_load_history()
        comps = ("force_x", "force_y", "force_z", "torque_x", "torque_y", "torque_z")
        for name, arr in loads.items():
            if name != "time":
                out.update({f"{name}.{c}": arr[:, i] for i, c in enumerate(comps)})
        return out

    def state(self) -> State:
        """A copy of the current state."""
        return State(time=self.time, positions=self._pos.copy(), velocities=self._vel.copy(),
                     angular_velocities=self._om.copy(), radii=self._rad.copy(), masses=self._mass.copy(),
                     material_ids=self._mat.copy(), ids=self._ids.copy(), forces=self._force.copy(),
                     torques=self._torque[:, :3].copy(), contacts=self._row_contacts.copy(), body_ids=self._body.copy(),
                     bodies=self.bodies())

    def bodies(self) -> dict[str, np.ndarray]:
        """Rigid clumps now: positions (COM, m), orientations (unit quaternions w, x, y, z),
        velocities, angular_velocities (space frame), masses, principal_inertia."""
        return {"positions": self._bpos.copy(), "orientations": self._bq.copy(), "velocities": self._bvel.copy(),
                "angular_velocities": self._bomega.copy(), "masses": self._bmass.copy(),
                "principal_inertia": self._binertia.copy()}

    def save_snapshot(self, folder, *, vtk: bool = True, npz: bool = True) -> dict[str, Path]:
        """Write the current state to ``folder``: particles (.vtp, radius/velocity/omega/
        material/force arrays for ParaView), the contact network (.vtp lines with forces) and
        a compact .npz of every state array. Files are named by step and written atomically.
        """
        from demcal.engine import output

        folder = Path(folder)
        tag = f"{self.step_count:09d}"
        st = self.state()
        paths: dict[str, Path] = {}
        if vtk:
            clumps = bool(self.scene.clumps) or any(f.is_clump for f in self.scene.factories)
            rows = clump_output.row_arrays(st.body_ids, st.bodies["orientations"]) if clumps else {}
            paths["particles"] = output.write_vtk(
                folder / f"particles_{tag}.vtp", positions=st.positions, radii=st.radii,
                velocities=st.velocities, angular_velocities=st.angular_velocities,
                material_ids=st.material_ids, forces=st.forces, time=st.time,
                point_data={"id": st.ids, "contacts": st.contacts, **rows})
            if clumps:  # engine/clump_output.py: body-level points with orientation vectors
                paths["clumps"] = clump_output.write_bodies(folder / f"clumps_{tag}.vtp", self, st.time)
            c = self.contact_forces()
            paths["contacts"] = output.write_contacts_vtk(
                folder / f"contacts_{tag}.vtp", points_i=st.positions[c["i"]], points_j=st.positions[c["j"]],
                forces=c["force"], time=st.time)
            if not self._snapshots or self._snapshots[-1][0] != st.time:
                self._snapshots.append((st.time, paths["particles"].name))
            output.write_series_pvd(folder / "particles.pvd", self._snapshots)
            if clumps:
                output.write_series_pvd(folder / "clumps.pvd", [(t, name.replace("particles_", "clumps_", 1))
                                                                for t, name in self._snapshots])
        if npz:
            c = self.contact_forces()
            paths["arrays"] = output.write_npz(
                folder / f"state_{tag}.npz", time=np.array(st.time), positions=st.positions,
                velocities=st.velocities, angular_velocities=st.angular_velocities, radii=st.radii,
                material_ids=st.material_ids, ids=st.ids, forces=st.forces, torques=st.torques,
                contact_i=c["i"], contact_j=c["j"], contact_force=c["force"])
        return paths

    _CHECKPOINT_ARRAYS = ("_pos", "_vel", "_om", "_rad", "_mat", "_ids", "_force", "_torque", "_pos_ref",
                          "_whist", "_worigin", "_we1", "_we2", "_we3", "_wvel", "_wang", "_waxis", "_wpoint",
                          "_wstart", "_wend", "_wactive", "_row_overlap", "_row_contacts", "_body",
                          "_bpos", "_bvel", "_bq", "_bL", "_bomega", "_bmass", "_binertia", "_bstart", "_bmembers",
                          "_boffset")

    def save_checkpoint(self, path) -> Path:
        """Write everything needed to continue this run exactly (state, contact histories, wall
        poses and motions, factory progress, records) to one .npz, atomically.

        Restore with :meth:`load_checkpoint` on a Simulation built from the same scene.
        """
        import json

        from demcal.core.io import atomic_write

        data = {name: getattr(self, name) for name in self._CHECKPOINT_ARRAYS}
        for k, a in enumerate(self._nb):
            data[f"_nb{k}"] = a
        data["_records"] = np.array(self._records, dtype=float).reshape(-1, 6)
        data["_load_records"] = np.array(self._load_records, dtype=float).reshape(
            -1, 1 + 6 * len(self.scene.wall_groups))
        data.update({f"_mesh_{k}": v for k, v in self._mesh.state().items()})
        meta = {"time": self.time, "step_count": self.step_count, "next_id": self._next_id,
                "time_step": self.time_step, "n_walls": len(self.scene.walls),
                "materials": [m.name for m in self.scene.materials], "wall_s": self._wall_s,
                "particle_steps": self._particle_steps, "rebuilds": self.rebuild_count,
                "factories": [{"radii": fr.radii.tolist(), "inserted": fr.inserted, "events": fr.events,
                               "rng": fr.rng.bit_generator.state} for fr in self._factories]}
        data["_meta"] = np.array(json.dumps(meta))

        def write(tmp):
            with open(tmp, "wb") as fh:
                np.savez(fh, **data)

        return atomic_write(path, write)

    def load_checkpoint(self, path) -> None:
        """Continue from a checkpoint written by :meth:`save_checkpoint` for the same scene."""
        import json

        with np.load(path, allow_pickle=False) as z:
            meta = json.loads(str(z["_meta"]))
            if meta["n_walls"] != len(self.scene.walls) or meta["materials"] != [m.name for m in self.scene.materials]:
                raise ConfigError(f"checkpoint {path} was written for another scene (walls or materials differ)")
            if len(meta["factories"]) != len(self._factories):
                raise ConfigError(f"checkpoint {path} has {len(meta['factories'])} factories, the scene "
                                  f"{len(self._factories)}")
            arrays = {k: z[k] for k in z.files}
        self._whist = arrays["_whist"]
        for name in ("_bpos", "_bvel", "_bq", "_bL", "_bomega", "_bmass", "_binertia", "_bstart", "_bmembers",
                     "_boffset"):
            setattr(self, name, np.ascontiguousarray(arrays[name]))
        self._set_particles(arrays["_pos"], arrays["_rad"], arrays["_mat"], arrays["_vel"], arrays["_om"],
                            arrays["_ids"], arrays["_body"])
        for name in self._CHECKPOINT_ARRAYS:
            setattr(self, name, np.ascontiguousarray(arrays[name]))
        self._nb = records.Neighbours(*(np.ascontiguousarray(arrays[f"_nb{k}"]) for k in range(8)))
        self._records = [tuple(r) for r in arrays["_records"]]
        if "_load_records" in arrays:
            self._load_records = list(arrays["_load_records"])
        if "_mesh_cstart" in arrays:
            self._mesh.load_state({k[6:]: v for k, v in arrays.items() if k.startswith("_mesh_")})
        self.time, self.step_count = meta["time"], meta["step_count"]
        self._next_id, self.time_step = meta["next_id"], meta["time_step"]
        self._wall_s, self._particle_steps = meta["wall_s"], meta["particle_steps"]
        self.rebuild_count = meta["rebuilds"]
        for fr, fm in zip(self._factories, meta["factories"], strict=True):
            fr.radii = np.array(fm["radii"], dtype=float)
            fr.inserted, fr.events = fm["inserted"], fm["events"]
            fr.rng.bit_generator.state = fm["rng"]
        self._update_wall_candidates()
        self._device_stale = True

    def contact_forces(self) -> dict[str, np.ndarray]:
        """Particle-particle contacts now: i, j (indices into state arrays), force on i (N)."""
        start, nj = self._nb[0], self._nb[1]
        pf = self._nb[5]
        row = np.repeat(np.arange(self._n), np.diff(start))
        active = np.any(pf != 0.0, axis=1)
        return {"i": row[active], "j": nj[active].astype(np.int64), "force": pf[active].copy()}

    def memory_bytes(self) -> int:
        """Bytes held in the engine's particle, wall and contact arrays (excludes Python objects)."""
        arrays = [v for v in vars(self).values() if isinstance(v, np.ndarray)]
        arrays += [a for a in self._nb if isinstance(a, np.ndarray)]
        return int(sum(a.nbytes for a in arrays)) + self._mesh.nbytes()

    @property
    def stats(self) -> dict:
        """Work done so far: steps, wall time (s), particle-steps per second, rebuilds."""
        return {"steps": self.step_count, "wall_time_s": self._wall_s, "particle_steps": self._particle_steps,
                "particle_steps_per_s": self._particle_steps / self._wall_s if self._wall_s > 0 else 0.0,
                "rebuilds": self.rebuild_count, "particles": self._n, "time_step_s": self.time_step,
                "memory_bytes_per_particle": self.memory_bytes() / max(self._n, 1), "threads": self.threads_used}


def _whole_steps(steps) -> int:
    """``steps`` as an int; a fractional or non-numeric count is an error naming it."""
    if isinstance(steps, bool) or not isinstance(steps, (int, float, np.integer, np.floating)):
        raise bad_value("steps", steps, "a whole number of time steps >= 0")
    if isinstance(steps, (float, np.floating)) and not (math.isfinite(steps) and float(steps).is_integer()):
        raise bad_value("steps", steps, "a whole number of time steps >= 0 (use duration= for seconds)")
    return int(steps)


def _region_box(reg) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned bounds of a factory region."""
    if hasattr(reg, "lower"):
        return np.asarray(reg.lower, float), np.asarray(reg.upper, float)
    ends = np.array([reg.base, reg.base + reg.axis * reg.height])
    return ends.min(axis=0) - reg.radius, ends.max(axis=0) + reg.radius


def _accept(cand, crad, good, fixed_pos, fixed_rad):
    """Greedy overlap-free acceptance of candidate spheres: a sphere is a one-sphere clump."""
    return accept_clumps(np.ascontiguousarray(cand), np.ascontiguousarray(crad), 1, good.astype(np.int64),
                         np.ascontiguousarray(fixed_pos), np.ascontiguousarray(fixed_rad))


from demcal.particles.placement import accept_clumps  # noqa: E402


class _FactoryRun:
    """Bookkeeping of one factory during a run."""

    def __init__(self, factory, scene: Scene):
        self.factory = factory
        self.mat_id = scene.material_index(factory.material)
        density = scene.materials[self.mat_id].density
        if factory.is_clump:
            # radii: the template's sub-spheres (cell size, time step); total: clumps planned
            self.props = factory.template.mass_properties(density)
            self.radii = self.props.radii.copy()
            self.total = factory.planned_clumps(self.props.mass)
            mass = self.total * self.props.mass
        else:
            self.radii = factory.planned_radii(density)
            self.total = len(self.radii)
            mass = float(np.sum(density * 4 / 3 * np.pi * self.radii**3))
        self.fill = factory.fill_time(density, self.total, mass)
        self.interval = factory.interval or (self.fill / 100.0 if self.fill > 0 else math.inf)
        self.rng = as_generator(np.random.SeedSequence([factory.seed, 7919]))
        self.inserted = 0
        self.events = 0

    @property
    def done(self) -> bool:
        return self.inserted >= self.total

    def event_time(self, k: int) -> float:
        return self.factory.start + (k * self.interval if math.isfinite(self.interval) else 0.0)

    def next_step(self, dt: float) -> int:
        if self.events > 0 and not math.isfinite(self.interval):
            # all-at-once factory that could not place everything: retry every 1000 steps
            return int(math.ceil(self.factory.start / dt)) + 1000 * self.events
        return int(math.ceil(self.event_time(self.events) / dt - 1e-9))

    def catch_up(self, step: int, dt: float) -> None:
        """Skip the events whose step has passed (an interval shorter than a time step): what
        they would insert is due now anyway (``due`` follows the time), and the next event is
        then the first after ``step``, so the loop stops for it on schedule and not only when
        something else (a neighbour rebuild) happens to stop it."""
        if math.isfinite(self.interval) and self.interval > 0:
            while not self.done and self.next_step(dt) <= step:
                self.events += 1

    def due(self, t: float) -> int:
        n = self.total
        if self.fill <= 0:
            target = n
        else:
            target = int(math.ceil(n * min(1.0, (t - self.factory.start + self.interval) / self.fill)))
        return max(0, min(n, target) - self.inserted)
