"""Horizontal cell-disc seed meter (seed 000, Pak Choi): parameters -> qualified / multiple /
missed rates and ISO 7256-1 spacing indices.

Device (z up, the disc turns counter-clockwise about z through the origin). Seed 000 gives no
drawing, only "12 cells, a brush at the exit of the seed box, PLA walls, nylon brush, 30 r/min";
every dimension below is an ASSUMPTION chosen for 1.63 mm seeds, documented so that a user
replaces it with their own:

* disc (``disc_diameter`` 80 mm, thickness = ``cell_depth``) with ``cells`` round through-holes
  of ``cell_diameter`` on ``pitch_radius``, each with a 45 deg ``chamfer`` at the top. Its top is
  two flat discs inside / outside the cell track and a generated mesh of the track with the
  holes (~40 facets a cell); the holes' walls (a cylinder plus a 45 deg chamfer cone each, ``cell_segments``
  facets round) are one mesh part (binned: the cost of 24 primitive walls was 2/3 of a step).
* base plate under the disc (stationary, top at z = 0): a mesh of the cell track with the
  drop port — a gap of ``port_width`` centred on the +x axis (the release point).
* seed box: four walls of plates over the track at ``box_angle`` (deg from the port, 180: opposite
  it; ``box_length`` along the track,
  ``box_width`` across it, ``box_height``), their lower edge ``wall_clearance`` above the disc
  (less than a seed radius, so no seed escapes under them); seeds are generated inside.
* brush at the box exit: ``brush_rows`` bristle rows ``brush_row_spacing`` apart in an opening of
  the exit wall over the track, their tips ``brush_gap`` above the disc top, of the ``brush``
  material (nylon). ``brush_model = "bristles"`` (default): each row is cut across the track
  into flaps of ``brush_segment`` width, hinged at the bristles' roots ``bristle_length`` above
  the tips, whose bending stiffness is the cantilever stiffness 3 E I / L^3 of the bristles they
  stand for (E: the brush material's Young's modulus, not softened by the profile: it is the
  bristles' bending, not a contact; ``bristle_diameter``, ``bristle_packing``,
  ``bristle_damping``) — :mod:`.brush` gives the model and its limits. A seed the cell drives
  into the brush bends the flaps out of its way (up to 60 deg) instead of being crushed.
  ``brush_model = "rigid"``: each row a rigid plate (a scraper; a seed held by the cell with its
  centre below the tips and its top above them is squeezed until the engine's overlap guard
  stops the run — flagged, the cells counted before kept; kept for comparison).
* release plane ``release_depth`` under the base (the end of the seed tube): a seed crossing it
  leaves the simulation; that time is its landing time on a virtual belt. A seed one diameter
  under the base has nothing left to touch: it is taken out there and its crossing time is that
  of its free fall to the plane (:class:`.counting.ReleaseCatch`; a falling seed otherwise made
  the neighbour list be rebuilt every few steps).

Counting (:mod:`.counting`): each cell is counted when it reaches the counting point just
before the port; the papers' rates come from those counts, the standard's indices from the
release times on a belt running at ``belt_spacing`` per cell period (10 cm: seed 000's bench,
0.5 m/s at 25 r/min with 12 cells).

Each part has its own material: ``wall`` for disc, base and box (PLA), ``brush`` for the brush
(nylon). The driving torque (``details["driving_torque_Nm"]``, mean and SD over the run after
the disc starts) is minus the seeds' torque on the disc's parts about the shaft, from the
engine's per-part wall loads recorded ten times a cell period.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from demcal.core.errors import ConfigError, bad_value
from demcal.experiments._common import Stopwatch, as_interaction, get_profile, interaction_fields, run_timings, soften
from demcal.experiments.metering._base import (
    BULK_PACKING_FRACTION,
    Meter,
    check_counts,
    check_gaps,
    check_positive,
    check_seed_size,
    count_run,
    neighbour_skin,
    too_small_flag,
)
from demcal.experiments.metering.counting import CellCounter, ReleaseCatch, step_hooks
from demcal.experiments.metering.geometry import annular_sector, band_with_holes, cell_walls
from demcal.experiments.result import Result, run_replicates

__all__ = ["BULK_PACKING_FRACTION", "CellDisc", "run"]


@dataclass(frozen=True)
class CellDisc(Meter):
    """Dimensions (m), speed (r/min) and run length of the horizontal cell-disc meter.

    Defaults: assumptions for seed 000's homemade meter (see the module notes). ``port_width``
    None: the cell's top diameter + 1 mm. ``time_max`` None: long enough for
    ``cells_to_count`` cells plus one revolution. ``belt_spacing``: theoretical spacing on the
    virtual belt (the belt speed follows the disc speed so that one cell period is that far).
    ``skin_factor``: the run's neighbour-list skin over the largest seed radius (numerical only;
    None: :data:`._base.SKIN_FACTOR` under a softened profile, 0.2 at full stiffness).
    """

    disc_diameter: float = 0.080
    cells: int = 12
    cell_diameter: float = 2.2e-3
    cell_depth: float = 2.0e-3
    chamfer: float = 0.4e-3
    pitch_radius: float = 0.030
    box_length: float = 0.024
    box_width: float = 0.016
    box_height: float = 0.020
    wall_clearance: float = 0.3e-3
    brush_rows: int = 2
    brush_row_spacing: float = 1.0e-3
    brush_gap: float = 0.5e-3
    port_width: float | None = None
    release_depth: float = 0.020
    speed_rpm: float = 30.0
    seed_count: int = 800
    mean_diameter: float = 1.63e-3
    std_diameter: float = 0.08e-3
    cells_to_count: int = 200
    settle_time: float = 0.5
    time_max: float | None = None
    belt_spacing: float = 0.10
    box_angle: float = 180.0
    hole_directions: int = 16
    cell_segments: int = 16
    base_segments: int = 24
    brush_model: str = "bristles"
    bristle_diameter: float = 0.2e-3
    bristle_length: float = 12e-3
    bristle_packing: float = 0.5
    bristle_damping: float = 0.2
    brush_segment: float = 0.5e-3
    skin_factor: float | None = None

    def __post_init__(self):
        check_positive("CellDisc", self, (
            "disc_diameter", "cell_diameter", "cell_depth", "pitch_radius", "box_length", "box_width", "box_height",
            "wall_clearance", "brush_row_spacing", "brush_gap", "release_depth", "speed_rpm", "mean_diameter",
            "settle_time", "belt_spacing", "bristle_diameter", "bristle_length", "brush_segment"))
        if self.brush_model not in ("bristles", "rigid"):
            raise bad_value("CellDisc.brush_model", self.brush_model, "'bristles' (compliant) or 'rigid'")
        self.bristles(None)  # checks packing and damping
        neighbour_skin("CellDisc", self, 1.0, 1.0)  # checks skin_factor
        check_counts("CellDisc", self,
                     ("cells", "seed_count", "cells_to_count", "brush_rows", "hole_directions", "base_segments",
                      "cell_segments"))
        if not 0 <= self.chamfer < self.cell_depth:
            raise bad_value("CellDisc.chamfer", self.chamfer, f"0 <= chamfer < cell_depth = {self.cell_depth} m")
        check_seed_size("CellDisc", self)
        b, bw = self.top_radius, self.band_half_width
        if self.pitch_radius + bw >= self.disc_diameter / 2 or self.pitch_radius - bw <= 0:
            raise bad_value("CellDisc.pitch_radius", self.pitch_radius,
                            f"cells inside the disc: {bw:.4g} m < pitch_radius < disc radius - {bw:.4g} m")
        if 2 * math.pi * self.pitch_radius / self.cells <= 2 * b + 0.5e-3:
            raise bad_value("CellDisc.cells", self.cells, f"fewer cells: {self.cells} cells of {2 * b * 1e3:.3g} mm "
                            f"(with chamfer) overlap on a {self.pitch_radius * 1e3:.3g} mm pitch radius")
        if self.box_length / 2 >= 0.8 * self.pitch_radius:
            raise bad_value("CellDisc.box_length", self.box_length, f"< {1.6 * self.pitch_radius:.4g} m")
        if self.pitch_radius + self.box_width / 2 >= self.disc_diameter / 2:
            raise bad_value("CellDisc.box_width", self.box_width, "a box that stays over the disc")
        if self.track_offset + b + 0.5e-3 >= self.box_width / 2:
            raise bad_value("CellDisc.box_width", self.box_width,
                            f"> {2 * (self.track_offset + b + 0.5e-3):.4g} m (the curved cell track must stay "
                            "inside the box)")
        check_gaps("CellDisc", self, "brush_gap", (" (seeds would escape)", " (seeds would pass under it)"))
        if not (30.0 <= self.box_angle <= 330.0):
            raise bad_value("CellDisc.box_angle", self.box_angle, "30 <= box_angle <= 330 deg (clear of the port)")
        if self.port_width is not None and self.port_width < 2 * b:
            raise bad_value("CellDisc.port_width", self.port_width, f">= the cell's top diameter {2 * b:.4g} m")
        fill = self.fill_height
        if fill > self.box_height:
            raise bad_value("CellDisc.seed_count", self.seed_count,
                            f"a seed box that does not overflow: {self.seed_count} seeds of "
                            f"{self.mean_diameter * 1e3:.3g} mm fill {fill * 1e3:.1f} mm of the "
                            f"{self.box_height * 1e3:.1f} mm box; fewer seeds or a larger box")

    def bristles(self, brush):
        """The :class:`~.brush.BristleBrush` of ``brush`` (a Material: its E and density; None:
        nylon defaults, for the checks)."""
        from demcal.experiments.metering.brush import BristleBrush

        extra = {} if brush is None else {"modulus": brush.youngs_modulus, "density": brush.density}
        return BristleBrush(bristle_diameter=self.bristle_diameter, free_length=self.bristle_length,
                            packing=self.bristle_packing, damping_ratio=self.bristle_damping,
                            segment_width=self.brush_segment, **extra)

    # derived geometry (seed sizes, speed, period, belt speed, run time: Meter) ----------
    @property
    def top_radius(self) -> float:
        """Radius of a cell at the disc top (cell radius + chamfer), m."""
        return self.cell_diameter / 2 + self.chamfer

    @property
    def band_half_width(self) -> float:
        return self.top_radius + 0.5e-3

    @property
    def track_offset(self) -> float:
        """How far (m) the curved track leaves the box centre line at the box ends."""
        h = self.box_length / 2
        return self.pitch_radius - math.sqrt(self.pitch_radius**2 - h * h)

    @property
    def _cells_per_turn(self) -> int:
        return self.cells

    @property
    def port_half_angle(self) -> float:
        w = self.port_width if self.port_width is not None else 2 * self.top_radius + 1e-3
        return 0.5 * w / self.pitch_radius

    @property
    def fill_height(self) -> float:
        """Estimated height (m) of the seeds at rest in the box."""
        return self._fill_height(self.box_length, self.box_width)

    @property
    def count_angle(self) -> float:
        """Track angle (rad) where a cell is counted: one top radius + 0.5 mm before the port opens."""
        return -(self.port_half_angle + (self.top_radius + 0.5e-3) / self.pitch_radius)

    @property
    def box_entrance(self) -> float:
        """Track angle (rad) where the cells enter the seed box."""
        return math.radians(self.box_angle) - math.asin(0.5 * self.box_length / self.pitch_radius)

    @property
    def _travel_time(self) -> float:
        """Box entrance -> counting point, s."""
        return (self.count_angle - self.box_entrance) % (2 * math.pi) / self.omega


def _seed_lattice(p: CellDisc, radii, rng) -> np.ndarray:
    """Jittered cubic lattice of start positions inside the box (above its top if needed)."""
    a = 1.08 * 2 * float(radii.max())
    h = p.cell_depth
    x0, y0 = -p.pitch_radius, 0.0
    mx = p.box_width / 2 - 0.6 * a
    my = p.box_length / 2 - 0.6 * a
    xs = np.arange(-mx, mx + 1e-12, a) + x0
    ys = np.arange(-my, my + 1e-12, a) + y0
    if not len(xs) or not len(ys):
        raise bad_value("CellDisc.box_width", p.box_width, "a box at least two seeds wide and long")
    per_layer = len(xs) * len(ys)
    layers = -(-len(radii) // per_layer)
    zs = h + p.wall_clearance + 0.6 * a + a * np.arange(layers)
    X, Y, Z = np.meshgrid(xs, ys, zs, indexing="ij")
    pts = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    pts = pts[np.argsort(pts[:, 2], kind="stable")][: len(radii)]
    pts[:, :2] += rng.uniform(-0.02 * a, 0.02 * a, size=(len(pts), 2))
    return pts @ _box_rotation(p).T


def _box_rotation(p: CellDisc) -> np.ndarray:
    """Rotation about z from the box's reference place (-x, 180 deg) to ``box_angle``."""
    f = math.radians(p.box_angle - 180.0)
    c, s = math.cos(f), math.sin(f)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def build_scene(p: CellDisc, particle, wall, brush, pp, pw, pb, seed: int, profile):
    """The scene of the meter; returns (scene, handles) with the cell walls and disc parts."""
    import demcal as dc
    from demcal.geometry.motion import Motion

    seedm = soften(particle, profile.stiffness_factor)
    R, h, rp = p.disc_diameter / 2, p.cell_depth, p.pitch_radius
    top_z = h + p.box_height
    radii = dc.NormalSize(p.mean_diameter, p.std_diameter).sample_radii(
        p.seed_count, np.random.default_rng(np.random.SeedSequence([int(seed), 11])))
    pos = _seed_lattice(p, radii, np.random.default_rng(np.random.SeedSequence([int(seed), 12])))
    z_hi = max(top_z, float(pos[:, 2].max())) + 0.02
    scene = dc.Scene(gravity=(0.0, 0.0, -9.81),
                     domain=[(-R - 0.01, -R - 0.01, -p.release_depth), (R + 0.01, R + 0.01, z_hi)])
    scene.interaction(seedm, seedm, **interaction_fields(pp))
    scene.interaction(seedm, wall, **interaction_fields(pw))
    if brush.name != wall.name:
        scene.interaction(seedm, brush, **interaction_fields(pb))
    spin = Motion(angular_velocity=p.omega, axis=(0, 0, 1), axis_point=(0, 0, 0), start=p.settle_time)
    b, bw = p.top_radius, p.band_half_width
    dth = 2 * math.pi / p.cells
    # disc: top surface (flat inner disc, flat outer ring, the track with holes), cell walls
    disc = [scene.add_disc((0, 0, h), (0, 0, 1), rp - bw, wall, motion=spin, name="disc.inner"),
            scene.add_disc((0, 0, h), (0, 0, 1), R, wall, inner_radius=rp + bw, motion=spin, name="disc.outer"),
            scene.add_mesh(band_with_holes(rp - bw, rp + bw, rp, p.cells, b, h, p.hole_directions), wall,
                           motion=spin, name="disc.track")]
    # the cells' walls (cylinder + chamfer cone each): one binned mesh part, not 2 primitives a cell
    a = p.cell_diameter / 2
    centres = [(rp * math.cos(k * dth), rp * math.sin(k * dth)) for k in range(p.cells)]
    prof = [(a, 0.0), (a, h - p.chamfer)] + ([(b, h)] if p.chamfer > 0 else [])
    disc.append(scene.add_mesh(cell_walls(centres, prof, p.cell_segments), wall, motion=spin, name="disc.cells"))
    track, rest = disc[2], np.asarray(scene.walls[disc[2].indices[0]].origin, float)
    phase = (np.arange(p.cells) * dth)

    def cell_origins(sim):
        """The cells' axis points at the base (m), from the disc's pose in the engine."""
        o = sim.wall_origin(track)
        turn = math.atan2(o[1], o[0]) - math.atan2(rest[1], rest[0])
        return np.column_stack([rp * np.cos(phase + turn), rp * np.sin(phase + turn), np.zeros(p.cells)])
    # base plate: the cell track with the drop port (a gap) at +x
    d = p.port_half_angle
    scene.add_mesh(annular_sector(rp - bw, rp + bw, d, 2 * math.pi - d, 0.0, p.base_segments), wall, name="base")
    # seed box over the track, built at -x (the track leaves it through the -y wall, CCW turn)
    # and turned to box_angle
    rot = _box_rotation(p)

    def plate(center, normal, half, material, direction, name):
        scene.add_plate(rot @ np.asarray(center, float), rot @ np.asarray(normal, float), half, material,
                        direction=rot @ np.asarray(direction, float), name=name)

    x0, L2, w2 = -rp, p.box_length / 2, p.box_width / 2
    z_lo, hz = h + p.wall_clearance, top_z
    zc, zh = 0.5 * (z_lo + hz), 0.5 * (hz - z_lo)
    for sx in (-1, 1):
        plate((x0 + sx * w2, 0, zc), (1, 0, 0), (L2, zh), wall, (0, 1, 0), name="box.side")
    plate((x0, L2, zc), (0, 1, 0), (w2, zh), wall, (1, 0, 0), name="box.entrance")
    xt = -math.sqrt(rp * rp - L2 * L2)
    o = b + 0.5e-3
    opening = h + 1.5 * p.max_diameter
    left, right = (x0 - w2, xt - o), (xt + o, x0 + w2)
    for lo, hi in (left, right):
        plate((0.5 * (lo + hi), -L2, zc), (0, 1, 0), (0.5 * (hi - lo), zh), wall, (1, 0, 0),
              name="box.exit")
    plate((xt, -L2, 0.5 * (opening + hz)), (0, 1, 0), (o, 0.5 * (hz - opening)), wall, (1, 0, 0),
          name="box.exit.top")
    zb = h + p.brush_gap
    flaps = None
    if p.brush_model == "rigid":
        for j in range(p.brush_rows):
            plate((xt, -L2 - j * p.brush_row_spacing, 0.5 * (zb + opening)), (0, 1, 0),
                  (o, 0.5 * (opening - zb)), brush, (1, 0, 0), name=f"brush.row{j}")
    else:
        flaps = _add_flaps(scene, p, brush, rot, xt, o, -L2, zb, opening)
    scene.add_spheres(pos, radii, material=seedm)
    return scene, {"cell_origins": cell_origins, "disc": disc, "radii": radii, "brush": flaps}


def _add_flaps(scene, p: CellDisc, brush, rot, xc, half, y0, z_tip, z_top):
    """The compliant brush: rows of hinged flaps (two-facet mesh parts) across the opening
    ``xc +- half`` (box frame), tips at ``z_tip``, up to ``z_top``; returns a FlapBrush."""
    from demcal.experiments.metering.brush import FlapBrush
    from demcal.geometry.motion import Motion

    b = p.bristles(brush)
    n = max(1, math.ceil(2 * half / p.brush_segment - 1e-9))
    w = 2 * half / n
    axis = rot @ np.array([1.0, 0.0, 0.0])
    flaps = []
    for j in range(p.brush_rows):
        y = y0 - j * p.brush_row_spacing
        hinge = rot @ np.array([xc, y, z_tip + p.bristle_length])
        for k in range(n):
            x0 = xc - half + k * w
            v = np.array([(x0, y, z_tip), (x0 + w, y, z_tip), (x0 + w, y, z_top), (x0, y, z_top)]) @ rot.T
            name = f"brush.r{j}s{k}"
            g = scene.add_mesh((v, [(0, 1, 2), (0, 2, 3)]), brush, name=name,
                               motion=Motion(angular_velocity=0.0, axis=tuple(axis), axis_point=tuple(hinge)))
            flaps.append({"name": name, "group": g, "axis": axis, "point": tuple(hinge)})
    return FlapBrush(b, flaps, w, p.brush_row_spacing)


def exc_line(exc: Exception) -> str:
    return str(exc).split(":")[0] if len(str(exc)) > 160 else str(exc)


def _one(particle, wall, brush, *, particle_particle, particle_wall, particle_brush, params, profile,
         rolling_model, seed, threads, output_dir, time_step_fraction) -> Result:
    import demcal as dc

    p, prof = params, get_profile(profile)
    pp = as_interaction("particle_particle", particle_particle)
    pw = as_interaction("particle_wall", particle_wall)
    pb = as_interaction("particle_brush", particle_brush)
    scene, parts = build_scene(p, particle, wall, brush, pp, pw, pb, seed, prof)
    sim = dc.Simulation(scene, rolling_model=rolling_model, on_lost="remove", threads=threads,
                        time_step_fraction=time_step_fraction,
                        skin=neighbour_skin("CellDisc", p, prof.stiffness_factor, float(parts["radii"].max())))
    watch, flags = Stopwatch(), too_small_flag("cell", p.cell_diameter, p.min_diameter)
    # nothing lies under the base (z = 0): a seed one diameter under it falls freely to the plane
    catch = ReleaseCatch(catch_z=-p.max_diameter, plane_z=-p.release_depth)
    hooks = step_hooks(sim, parts["brush"], catch)
    sim.run(duration=p.settle_time, **hooks)
    watch.lap("settle")
    counter = CellCounter(p.top_radius, p.cell_depth)

    def jam_flag(crushed):
        hint = (f" (chamfer + brush_gap = {(p.chamfer + p.brush_gap) * 1e3:.3g} mm is below the largest seed "
                f"radius {p.max_diameter * 500:.3g} mm: a seed held by a cell wall can reach above the rows)"
                if p.chamfer + p.brush_gap < p.max_diameter / 2 else "")
        if p.brush_model != "rigid":
            return (f"run stopped at t = {sim.time:.3g} s: {exc_line(crushed)}; a seed was squeezed (between a "
                    "cell and a box wall, or against the brush's flaps) - the cells counted before are kept")
        return (f"run stopped at t = {sim.time:.3g} s: {exc_line(crushed)}; with the rigid brush this "
                f"most likely means a seed jammed between a cell and the brush or a box wall{hint} "
                "- the cells counted before are kept")

    # without a jam the last counted cell empties through the port onto the belt
    resp, unc, details, more = count_run(
        sim, counter, p, watch, cell_walls=None, cell_origins=parts["cell_origins"],
        angle_of=lambda o: math.atan2(o[1], o[0]),
        count_angle=p.count_angle, fill_from=p.box_entrance, inside=lambda o, x, r: None, jam_flag=jam_flag,
        drop=p.release_depth + p.cell_depth, part="cell", describe=exc_line,
        release_plane=f"{p.release_depth * 1e3:.3g} mm under the base", moving="disc.", axis=(0, 0, 1),
        hooks=hooks, release_times=catch.times)
    flags += more
    if parts["brush"] is not None:
        details["brush"] = parts["brush"].summary()
        details["brush"]["flap_to_seed_mass"] = parts["brush"].mass_ratio(
            particle.density * math.pi / 6 * p.mean_diameter**3)
    st = sim.state()
    res = Result("cell_disc", resp, unc, flags, run_timings(watch, sim),
                 {"params": asdict(p), "profile": asdict(prof), "rolling_model": rolling_model, "seed": seed,
                  "particle_particle": interaction_fields(pp), "particle_wall": interaction_fields(pw),
                  "particle_brush": interaction_fields(pb), "particle": particle.name, "wall": wall.name,
                  "brush": brush.name},
                 details, st)
    if output_dir is not None:
        import os

        from demcal.experiments.metering.plots import plot_device

        os.makedirs(output_dir, exist_ok=True)
        res.pictures["device"] = plot_device(os.path.join(output_dir, f"cell_disc_seed{seed}.png"), p, st,
                                             sim, parts, title=f"cell disc, {p.speed_rpm:g} r/min")
    return res


def run(particle, wall, *, particle_particle, particle_wall, brush=None, particle_brush=None,
        params: CellDisc | None = None, profile="full", rolling_model: str = "standard", seed: int = 0,
        replicates: int = 1, threads: int | None = None, output_dir: str | None = None,
        time_step_fraction: float = 0.2) -> Result:
    """Meter seeds through the cell disc; responses ``qualified_rate``, ``multiple_rate``,
    ``missed_rate`` (cell counts, %) and ``quality_of_feed_index``, ``multiple_index``,
    ``miss_index``, ``precision_cv`` (ISO 7256-1 on the virtual belt, %).

    particle, wall, brush: :class:`demcal.Material` (brush None: the wall material).
    particle_particle, particle_wall, particle_brush: Interaction or dict (particle_brush
    None: particle_wall). replicates: seeds ``seed..seed+n-1``, the mean of each rate.

    Example (a few cells; about a minute)::

        import demcal as dc
        from demcal.experiments import metering
        seed = dc.Material("Pak Choi", density=1082, youngs_modulus=45.6e6, poisson_ratio=0.342)
        pla = dc.Material("PLA", density=1240, youngs_modulus=3.5e9, poisson_ratio=0.35)
        r = metering.run(seed, pla, particle_particle=dict(restitution=0.297, static_friction=0.486,
                         rolling_friction=0.104), particle_wall=dict(restitution=0.473,
                         static_friction=0.46, rolling_friction=0.163),
                         params=metering.CellDisc(seed_count=100, cells_to_count=12, box_length=0.012,
                         box_width=0.012), profile="quick")
        r.responses["qualified_rate"], r.details["cell_rates"]["intervals_95"]
    """
    params = CellDisc() if params is None else params
    if not isinstance(params, CellDisc):
        raise bad_value("params", params, "a CellDisc")
    brush = wall if brush is None else brush
    particle_brush = particle_wall if particle_brush is None else particle_brush
    if brush.name == wall.name and brush != wall:
        raise ConfigError(f"brush material name {brush.name!r} is the wall's: give the brush its own name")
    return run_replicates(_one, replicates, seed, particle=particle, wall=wall, brush=brush,
                          particle_particle=particle_particle, particle_wall=particle_wall,
                          particle_brush=particle_brush, params=params, profile=profile,
                          rolling_model=rolling_model, threads=threads, output_dir=output_dir,
                          time_step_fraction=time_step_fraction)
