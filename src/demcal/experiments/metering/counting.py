"""Counting a metering run: the seeds each cell carries past the release point, release times.

A :class:`CellCounter` is called at the moments a cell reaches the counting point (just
upstream of the drop port). A seed is *carried* by the cell when its centre lies within the
cell's top radius of the cell axis and below the disc top plus half its radius (a seed
perched in the chamfer counts; one rolling on the disc beside the cell does not). Each seed
is counted at most once: a seed already counted that comes round again (it did not fall) is
not counted again, and is reported as recirculated.

Release: a :class:`ReleaseCatch` takes a seed out of the simulation as soon as it has fallen
clear of every part (nothing lies between there and the release plane, so the rest of its fall
is free fall) and gives its crossing time of the release plane from its height and speed then;
a seed that reaches the domain floor (the release plane) first is removed by the engine, its
removal time the crossing time to one time step. Why: a seed falling at up to 0.6 m/s made the
neighbour list be rebuilt every 4-6 steps while it fell (41 % of all rebuilds of an 800-seed
disc run); caught 1 diameter under the base it costs a rebuild every ~26 steps like the rest.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["CellCounter", "CellPass", "ReleaseCatch", "count_cells", "driving_torque", "step_hooks"]


@dataclass(frozen=True)
class CellPass:
    """One cell passing the counting point: time (s), cell index, the seeds it carried."""

    time: float
    cell: int
    seeds: int
    ids: tuple[int, ...]


@dataclass
class CellCounter:
    """Counts the seeds of each passing cell; never counts a seed twice."""

    top_radius: float
    disc_top: float
    passes: list[CellPass] = field(default_factory=list)
    counted: set = field(default_factory=set)
    recirculated: set = field(default_factory=set)

    def count(self, time: float, cell: int, axis_xy, positions, radii, ids, inside=None) -> CellPass:
        """Count the seeds in the cell whose axis is at ``axis_xy`` (m) at ``time`` (s) (a vertical
        cell of a horizontal disc), or those of the boolean mask ``inside`` (any device)."""
        if inside is None:
            d = np.hypot(positions[:, 0] - axis_xy[0], positions[:, 1] - axis_xy[1])
            inside = (d < self.top_radius) & (positions[:, 2] < self.disc_top + 0.5 * radii)
        found = [int(i) for i in ids[inside]]
        new = tuple(i for i in found if i not in self.counted)
        self.recirculated.update(i for i in found if i in self.counted)
        self.counted.update(new)
        p = CellPass(float(time), int(cell), len(new), new)
        self.passes.append(p)
        return p

    @property
    def counts(self) -> np.ndarray:
        return np.array([p.seeds for p in self.passes], dtype=np.int64)


class ReleaseCatch:
    """A ``Simulation.run`` callback: removes the seeds whose centre is under ``catch_z`` (m)
    and records when each crosses the release plane at ``plane_z`` (m) in free fall, in
    :attr:`times` (id -> s). ``every``: check every that many calls (a seed falls less than
    a millimetre between checks; the crossing time is exact whatever height it is caught at).

    >>> c = ReleaseCatch(catch_z=-0.002, plane_z=-0.020)
    >>> round(c.crossing_time(1.0, z=-0.002, vz=0.0, g=9.81), 4)     # 18 mm from rest
    1.0606
    """

    def __init__(self, catch_z: float, plane_z: float, every: int = 10):
        if not plane_z < catch_z:
            raise ValueError(f"release plane z = {plane_z} m must lie under the catch height {catch_z} m")
        self.catch_z, self.plane_z, self.every = float(catch_z), float(plane_z), max(1, int(every))
        self.times: dict[int, float] = {}
        self._calls = 0

    def crossing_time(self, t: float, z: float, vz: float, g: float) -> float:
        """Time (s) a seed at height ``z`` (m) moving up at ``vz`` (m/s) at time ``t`` reaches the
        plane under gravity ``g`` (m/s^2, downwards)."""
        d, u = z - self.plane_z, -vz  # distance still to fall, speed downwards
        if d <= 0:
            return t
        return t + (math.sqrt(u * u + 2 * g * d) - u) / g

    def __call__(self, sim) -> None:
        self._calls += 1
        if self._calls % self.every:
            return
        st = sim.state()
        below = st.positions[:, 2] < self.catch_z
        if not below.any():
            return
        g = -float(sim.gravity[2])
        # the same free fall as crossing_time, for every caught seed at once
        d = st.positions[below, 2] - self.plane_z
        u = -st.velocities[below, 2]
        fall = (np.sqrt(u * u + 2 * g * np.maximum(d, 0.0)) - u) / g
        t = sim.time + np.where(d > 0, fall, 0.0)
        self.times.update(zip(st.ids[below].tolist(), t.tolist(), strict=True))
        sim.remove_particles(st.ids[below], reason="released: fell clear of the device to the release plane")


def step_hooks(sim, *callbacks) -> dict:
    """``sim.run`` keyword arguments calling every callback (None skipped) every time step."""
    cbs = [c for c in callbacks if c is not None]
    if not cbs:
        return {}
    if len(cbs) == 1:
        return {"callback": cbs[0], "callback_interval": sim.time_step}

    def every_step(s):
        for c in cbs:
            c(s)
    return {"callback": every_step, "callback_interval": sim.time_step}


def count_cells(sim, counter: CellCounter, *, cell_walls, angle_of, count_angle: float, fill_from: float, inside,
                start: float, period: float, omega: float, t_end: float, cells_to_count: int, n_seeds: int,
                hooks=None, cell_origins=None):
    """Run ``sim`` from cell pass to cell pass and count each cell at ``count_angle`` (rad).

    cell_walls: one wall group per cell whose origin lies on the cell's axis; angle_of(origin)
    gives that cell's angle in the device's turn (rad); inside(origin, positions, radii) the
    mask of seeds the cell carries. Cells are evenly spaced, so passes follow every ``period``
    (s). Only cells that entered the seed box (at angle ``fill_from``, rad) after the turn began
    at ``start`` are counted: a cell between the box and the counting point at the start never
    had its chance to fill, and counting it would add misses that no running meter makes. Returns
    (flags, last_seen, error): last_seen[id] = a seed's position at the last count, error the
    SimulationDivergedError that stopped the run early (None when it did not). hooks: keyword
    arguments of every ``sim.run`` (a compliant part's callback). cell_origins(sim): the cells'
    axis points now, (cells, 3) m, for a device whose cells are not wall groups (a user's CAD
    rotor); None: each group's ``sim.wall_origin``.
    """
    from demcal.core.errors import SimulationDivergedError

    if cell_origins is None:
        def cell_origins(s):
            return np.array([s.wall_origin(c) for c in cell_walls])
    angs0 = np.array([angle_of(o) for o in cell_origins(sim)])  # the turn starts at ``start`` = now
    travel = (count_angle - fill_from) % (2 * math.pi) / omega  # box entrance -> counting point, s
    first = float(np.min((count_angle - angs0) % (2 * math.pi))) / omega
    first += math.ceil(max(travel - first, 0.0) / period - 1e-9) * period
    flags, error = [], None
    last_seen = np.full((n_seeds, 3), np.nan)
    m = 0
    while len(counter.passes) < cells_to_count:
        t = start + first + m * period
        if t > t_end:
            break
        steps = int(round(t / sim.time_step)) - sim.step_count
        if steps > 0:
            try:  # loads recorded ten times a cell period: the driving torque's time series
                sim.run(steps=steps, record_interval=period / 10, **(hooks or {}))
            except SimulationDivergedError as exc:
                error = exc
                break
        st = sim.state()
        if st.count == 0:
            flags.append(f"no seeds left after {sim.time:.3g} s")
            break
        last_seen[st.ids[st.ids < n_seeds]] = st.positions[st.ids < n_seeds]
        origins = cell_origins(sim)
        angs = np.array([angle_of(o) for o in origins])
        k = int(np.argmin(np.abs((angs - count_angle + math.pi) % (2 * math.pi) - math.pi)))
        o = origins[k]
        counter.count(sim.time, k, o[:2], st.positions, st.radii, st.ids, inside=inside(o, st.positions, st.radii))
        m += 1
    return flags, last_seen, error


def driving_torque(sim, prefix: str, axis, start: float) -> dict:
    """Mean and SD (N m) of the torque a motor must give the parts named ``prefix...`` (the
    rotor) to turn them about ``axis`` against the seeds, from the recorded wall loads after
    ``start`` (s): minus the seeds' torque on the rotor about its shaft, along the axis.
    Empty when the engine records no wall loads.
    """
    if not hasattr(sim, "wall_load_history"):
        return {}
    h = sim.wall_load_history()
    t = h["time"]
    keep = t > start
    ax = np.asarray(axis, float) / np.linalg.norm(axis)
    tq = np.zeros(int(keep.sum()))
    for name, loads in h.items():
        if name != "time" and name.startswith(prefix):
            tq -= loads[keep, 3:6] @ ax
    if not tq.size:
        return {}
    return {"driving_torque_Nm": float(tq.mean()), "driving_torque_sd_Nm": float(tq.std(ddof=1)) if tq.size > 1
            else float("nan"), "driving_torque_samples": int(tq.size),
            "driving_torque_peak_Nm": float(np.abs(tq).max())}
