"""Vertical seed-wheel meter (seed 002, rapeseed): parameters -> qualified / multiple / missed
rates and ISO 7256-1 spacing indices.

Device (z up; the wheel turns about the y axis through the origin, its top moving towards +x).
Seed 002 names the parts and their materials — hopper (aluminium alloy), seed wheel (acrylic),
seed protection board (HDPE) — but gives no drawing: every dimension is an ASSUMPTION for
1.96 mm rapeseed, documented so that a user replaces it with their own:

* wheel (``wheel_diameter`` 50 mm, ``wheel_width`` 10 mm) with ``holes`` radial blind holes of
  ``hole_diameter`` x ``hole_depth`` on the rim's mid-line. The rim is a generated mesh of the
  hole strip (holes as polygons, the strip wrapped on the cylinder) and two plain cylinders
  beside it; the holes (a 16-facet tube and a bottom
  fan each) are one binned mesh part; the wheel's sides are discs.
* hopper over the top of the wheel: side plates just outside the wheel's faces, a back wall
  whose lower edge follows the rim at ``wall_clearance``, and a front wall whose lower edge
  meets the protection board; ``hopper_length`` along x, ``hopper_height``. The opening is the
  fill zone: it spans +-asin(hopper_length / wheel_diameter) of the rim (``fill_half_angle``;
  24 mm over the 50 mm wheel: +-28.7 deg). ASSUMED so that the rim under the bed's ends is
  steeper than the seeds' angle of repose (rapeseed 20.4 deg, seed 002): there the seeds flow
  down onto the rising holes, as in a working seed wheel. The former 16 mm (+-18.7 deg, a rim
  flatter than the repose angle everywhere under the bed) held the bed still as a block sliding
  on the rim; a hole passing under it was filled only at the back wall's corner or not at all
  (measured: 45.8-70.8 % qualified at 20 r/min, empty holes in runs). 30 mm (+-36.9 deg) filled
  every hole too but its front wall met the rim at a 53 deg wedge where a seed riding a hole was
  squeezed against the seeds held by the wall (the run stopped at 3.2 s); 24 mm filled 17 of 17
  holes in 4.5 s without a stop (benchmarks/README.md, "Seed metering III").
* protection board: a cylindrical shell ``board_gap`` outside the rim from the hopper's front
  wall down to the release point ``release_angle`` (deg from the top, in the turn's direction).
  Its upper edge is the scraper: a seed not in a hole is held back by it (a rigid HDPE shell;
  a squeezed seed stops the run with a flag).
* release plane ``release_depth`` under the wheel: crossing it is a seed's landing time (a seed
  one diameter under the wheel is taken out and its free fall to the plane computed,
  :class:`.counting.ReleaseCatch`). ``skin_factor``: the neighbour-list skin over the largest
  seed radius (numerical only; None: :data:`._base.SKIN_FACTOR` under a softened profile, 0.2 at
  full stiffness).

Counting as the cell disc (:mod:`.counting`): each hole is counted just before the board
ends. Materials: ``hopper``, ``wheel``, ``board``, each with its seed pair. The wheel's driving
torque is reported as the cell disc's (``details["driving_torque_Nm"]``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from demcal.core.errors import bad_value
from demcal.experiments._common import Stopwatch, as_interaction, get_profile, interaction_fields, run_timings, soften
from demcal.experiments.metering._base import (
    Meter,
    check_counts,
    check_gaps,
    check_positive,
    check_seed_size,
    count_run,
    neighbour_skin,
    too_small_flag,
)
from demcal.experiments.metering.counting import CellCounter, ReleaseCatch
from demcal.experiments.metering.geometry import strip_with_holes
from demcal.experiments.result import Result, run_replicates

__all__ = ["SeedWheel", "run"]


@dataclass(frozen=True)
class SeedWheel(Meter):
    """Dimensions (m), angles (deg), speed (r/min) and run length of the seed-wheel meter.

    ``seed_count`` 450 (assumed; the paper gives none): ~10 mm of seeds in the hopper, so ~3
    layers still cover the wheel after 100 counted holes.
    """

    wheel_diameter: float = 0.050
    wheel_width: float = 0.010
    holes: int = 20
    hole_diameter: float = 2.6e-3
    hole_depth: float = 2.2e-3
    hopper_length: float = 0.024
    hopper_height: float = 0.020
    wall_clearance: float = 0.3e-3
    board_gap: float = 0.5e-3
    release_angle: float = 150.0
    release_depth: float = 0.020
    speed_rpm: float = 20.0
    seed_count: int = 450
    mean_diameter: float = 1.96e-3
    std_diameter: float = 0.12e-3
    cells_to_count: int = 100
    settle_time: float = 0.5
    time_max: float | None = None
    belt_spacing: float = 0.10
    hole_directions: int = 16
    board_segments: int = 16
    skin_factor: float | None = None

    def __post_init__(self):
        check_positive("SeedWheel", self, (
            "wheel_diameter", "wheel_width", "hole_diameter", "hole_depth", "hopper_length", "hopper_height",
            "wall_clearance", "board_gap", "release_depth", "speed_rpm", "mean_diameter", "settle_time",
            "belt_spacing"))
        check_counts("SeedWheel", self, ("holes", "seed_count", "cells_to_count", "hole_directions", "board_segments"))
        check_seed_size("SeedWheel", self)
        neighbour_skin("SeedWheel", self, 1.0, 1.0)  # checks skin_factor
        R = self.wheel_diameter / 2
        if self.hole_depth >= 0.5 * R:
            raise bad_value("SeedWheel.hole_depth", self.hole_depth, f"< half the wheel radius {R / 2:.4g} m")
        if math.pi * self.wheel_diameter / self.holes <= self.hole_diameter + 1e-3:
            raise bad_value("SeedWheel.holes", self.holes, "fewer holes: neighbouring holes overlap")
        if self.hole_diameter + 1e-3 >= self.wheel_width:
            raise bad_value("SeedWheel.hole_diameter", self.hole_diameter, "< wheel_width - 1 mm")
        if not self.hopper_length < 0.8 * self.wheel_diameter:
            raise bad_value("SeedWheel.hopper_length", self.hopper_length, f"< {0.8 * self.wheel_diameter:.4g} m")
        if not (90.0 < self.release_angle < 240.0) or math.radians(self.release_angle) <= self.board_start + 0.2:
            raise bad_value("SeedWheel.release_angle", self.release_angle,
                            "90 < release_angle < 240 deg and past the hopper")
        check_gaps("SeedWheel", self, "board_gap")
        fill = self._fill_height(self.hopper_length, self.wheel_width)
        if fill > self.hopper_height:
            raise bad_value("SeedWheel.seed_count", self.seed_count,
                            f"a hopper that does not overflow: {self.seed_count} seeds fill {fill * 1e3:.1f} mm of "
                            f"the {self.hopper_height * 1e3:.1f} mm hopper; fewer seeds or a larger hopper")

    # seed sizes, speed, period, belt speed, run time: Meter
    @property
    def radius(self) -> float:
        return self.wheel_diameter / 2

    @property
    def fill_half_angle(self) -> float:
        """Half the rim arc under the hopper's opening (deg): the fill zone."""
        return math.degrees(math.asin(0.5 * self.hopper_length / self.radius))

    @property
    def board_start(self) -> float:
        """Angle (rad from the top) where the hopper's front wall meets the board."""
        return math.asin(0.5 * self.hopper_length / self.radius)

    @property
    def _cells_per_turn(self) -> int:
        return self.holes

    @property
    def _travel_time(self) -> float:
        """Hopper entrance -> release, s."""
        return (math.radians(self.release_angle) + self.board_start) / self.omega


def _radial(psi: float) -> np.ndarray:
    return np.array([math.sin(psi), 0.0, math.cos(psi)])


def build_scene(p: SeedWheel, particle, hopper, wheel, board, pp, ph, pw, pb, seed: int, profile):
    """The scene of the seed wheel; returns (scene, handles)."""
    import demcal as dc
    from demcal.geometry.motion import Motion

    seedm = soften(particle, profile.stiffness_factor)
    R, W2, a = p.radius, p.wheel_width / 2, p.hole_diameter / 2
    radii = dc.NormalSize(p.mean_diameter, p.std_diameter).sample_radii(
        p.seed_count, np.random.default_rng(np.random.SeedSequence([int(seed), 21])))
    L2 = p.hopper_length / 2
    sp = 1.08 * 2 * float(radii.max())
    xs = np.arange(-L2 + 0.6 * sp, L2 - 0.6 * sp + 1e-12, sp)
    ys = np.arange(-W2 + 0.6 * sp, W2 - 0.6 * sp + 1e-12, sp)
    if not len(xs) or not len(ys):
        raise bad_value("SeedWheel.hopper_length", p.hopper_length, "a hopper at least two seeds long and wide")
    layers = -(-p.seed_count // (len(xs) * len(ys)))
    zs = R + p.wall_clearance + 0.6 * sp + sp * np.arange(layers)
    X, Y, Z = np.meshgrid(xs, ys, zs, indexing="ij")
    pos = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    pos = pos[np.argsort(pos[:, 2], kind="stable")][: p.seed_count]
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 22]))
    pos[:, :2] += rng.uniform(-0.02 * sp, 0.02 * sp, size=(len(pos), 2))
    top = max(R + p.hopper_height, float(pos[:, 2].max())) + 0.02
    scene = dc.Scene(gravity=(0.0, 0.0, -9.81), domain=[(-R - 0.03, -W2 - 0.01, -R - p.release_depth),
                                                         (R + 0.03, W2 + 0.01, top)])
    scene.interaction(seedm, seedm, **interaction_fields(pp))
    for m, it in ((hopper, ph), (wheel, pw), (board, pb)):
        scene.interaction(seedm, m, **interaction_fields(it))
    spin = Motion(angular_velocity=p.omega, axis=(0, 1, 0), axis_point=(0, 0, 0), start=p.settle_time)
    # wheel: the hole strip (mesh), plain rim beside it, sides, the holes
    hw = a + 0.5e-3
    strip = scene.add_mesh(strip_with_holes(R, hw, p.holes, a, p.hole_directions), wheel, motion=spin,
                           name="wheel.strip")
    for sgn in (-1, 1):
        y0 = sgn * hw
        scene.add_cylinder((0, y0, 0), (0, sgn, 0), R, W2 - hw, wheel, motion=spin, name="wheel.rim")
        scene.add_disc((0, sgn * W2, 0), (0, 1, 0), R, wheel, motion=spin, name="wheel.side")
    # the holes (side wall + bottom each): one binned mesh part, not 2 primitive walls a hole
    scene.add_mesh(_holes(R, a, p.hole_depth, p.holes, 16), wheel, motion=spin, name="wheel.holes")
    rest = np.asarray(scene.walls[strip.indices[0]].origin, float)
    psi = 2 * math.pi * np.arange(p.holes) / p.holes

    def cell_origins(sim):
        """The holes' bottom centres (m), from the wheel's pose in the engine."""
        o = sim.wall_origin(strip)
        q = psi + math.atan2(o[0], o[2]) - math.atan2(rest[0], rest[2])
        return (R - p.hole_depth) * np.column_stack([np.sin(q), np.zeros(p.holes), np.cos(q)])
    # hopper: sides just outside the wheel faces, back wall along the rim, front wall down to the board
    c = p.wall_clearance
    zb = math.sqrt(R * R - L2 * L2)
    zt = R + p.hopper_height
    zlo = zb - 3 * p.max_diameter
    for sgn in (-1, 1):
        scene.add_plate((0, sgn * (W2 + c), 0.5 * (zlo + zt)), (0, 1, 0), (L2, 0.5 * (zt - zlo)), hopper,
                        direction=(1, 0, 0), name="hopper.side")
    for sx, gap, name in ((-1, c, "hopper.back"), (1, p.board_gap, "hopper.front")):
        z0 = math.sqrt((R + gap) ** 2 - L2 * L2)
        scene.add_plate((sx * L2, 0, 0.5 * (z0 + zt)), (1, 0, 0), (W2 + c, 0.5 * (zt - z0)), hopper,
                        direction=(0, 1, 0), name=name)
    # protection board: a cylindrical shell from the front wall to the release point
    psi0, psi1 = math.asin(L2 / (R + p.board_gap)), math.radians(p.release_angle)
    scene.add_mesh(_board(R + p.board_gap, W2 + c, psi0, psi1, p.board_segments), board, name="board")
    scene.add_spheres(pos, radii, material=seedm)
    return scene, {"cell_origins": cell_origins}


def _holes(R: float, a: float, depth: float, n: int, segments: int):
    """Radial blind holes of radius ``a`` and ``depth`` in a wheel of radius R about y: each a
    tube of ``segments`` facets and a bottom fan, as one mesh."""
    import trimesh

    th = np.linspace(0.0, 2 * math.pi, segments + 1)[:-1]
    verts, faces = [], []
    ey = np.array([0.0, 1.0, 0.0])
    for k in range(n):
        u = _radial(2 * math.pi * k / n)
        w = np.cross(u, ey)
        ring = [a * (math.cos(t) * ey + math.sin(t) * w) for t in th]
        base = len(verts)
        verts += [(R - depth) * u + r for r in ring] + [R * u + r for r in ring] + [(R - depth) * u]
        m = segments
        for j in range(m):
            i0, i1 = base + j, base + (j + 1) % m
            faces += [(i0, i1, i1 + m), (i0, i1 + m, i0 + m), (base + 2 * m, i1, i0)]
    return trimesh.Trimesh(np.array(verts), np.array(faces), process=False)


def _board(r: float, half_width: float, psi0: float, psi1: float, segments: int):
    import trimesh

    ps = np.linspace(psi0, psi1, segments + 1)
    v = [(r * math.sin(q), y, r * math.cos(q)) for q in ps for y in (-half_width, half_width)]
    f = []
    for k in range(segments):
        i = 2 * k
        f += [(i, i + 1, i + 3), (i, i + 3, i + 2)]
    return trimesh.Trimesh(np.array(v), np.array(f), process=False)


def _one(particle, hopper, wheel, board, *, particle_particle, particle_hopper, particle_wheel, particle_board,
         params, profile, rolling_model, seed, threads, output_dir, time_step_fraction) -> Result:
    import demcal as dc

    p, prof = params, get_profile(profile)
    pp = as_interaction("particle_particle", particle_particle)
    ph = as_interaction("particle_hopper", particle_hopper)
    pw = as_interaction("particle_wheel", particle_wheel)
    pb = as_interaction("particle_board", particle_board)
    scene, parts = build_scene(p, particle, hopper, wheel, board, pp, ph, pw, pb, seed, prof)
    sim = dc.Simulation(scene, rolling_model=rolling_model, on_lost="remove", threads=threads,
                        time_step_fraction=time_step_fraction,
                        skin=neighbour_skin("SeedWheel", p, prof.stiffness_factor, 0.5 * p.max_diameter))
    watch, flags = Stopwatch(), too_small_flag("hole", p.hole_diameter, p.min_diameter)
    # nothing lies under the wheel's bottom (z = -R): a seed one diameter under it falls freely
    catch = ReleaseCatch(catch_z=-p.radius - p.max_diameter, plane_z=-p.radius - p.release_depth, every=1)
    hooks = {"callback": catch, "callback_interval": 10 * sim.time_step}
    sim.run(duration=p.settle_time)
    watch.lap("settle")
    R, a = p.radius, p.hole_diameter / 2
    counter = CellCounter(a, R)

    def inside(o, x, r):
        u = o / np.linalg.norm(o)
        s = x @ u
        d = np.linalg.norm(x - s[:, None] * u[None, :], axis=1)
        return (d < a) & (s > R - p.hole_depth) & (s < R + 0.5 * r)

    def jam_flag(crushed):
        return (f"run stopped at t = {sim.time:.3g} s: {str(crushed)[:160]}; with the rigid board edge this "
                "means a seed squeezed between a hole and the board - the holes counted before are kept")

    psi_c = math.radians(p.release_angle) - (a + 0.5e-3) / R
    resp, unc, details, more = count_run(
        sim, counter, p, watch, cell_walls=None, cell_origins=parts["cell_origins"],
        angle_of=lambda o: math.atan2(o[0], o[2]),
        count_angle=psi_c, fill_from=-p.board_start, inside=inside, jam_flag=jam_flag, drop=p.release_depth + R,
        part="hole", describe=lambda exc: str(exc)[:160],
        release_plane=f"{p.release_depth * 1e3:.3g} mm under the wheel", moving="wheel.", axis=(0, 1, 0),
        hooks=hooks, release_times=catch.times)
    flags += more
    st = sim.state()
    res = Result("seed_wheel", resp, unc, flags, run_timings(watch, sim),
                  {"params": asdict(p), "profile": asdict(prof), "rolling_model": rolling_model, "seed": seed,
                   "particle_particle": interaction_fields(pp), "particle_hopper": interaction_fields(ph),
                   "particle_wheel": interaction_fields(pw), "particle_board": interaction_fields(pb),
                   "particle": particle.name, "hopper": hopper.name, "wheel": wheel.name, "board": board.name},
                  details, st)
    if output_dir is not None:
        import os

        from demcal.experiments.metering.plots import plot_wheel

        os.makedirs(output_dir, exist_ok=True)
        res.pictures["device"] = plot_wheel(os.path.join(output_dir, f"seed_wheel_seed{seed}.png"), p, st, sim,
                                            parts, title=f"seed wheel, {p.speed_rpm:g} r/min")
    return res


def run(particle, hopper, wheel, board, *, particle_particle, particle_hopper, particle_wheel, particle_board,
        params: SeedWheel | None = None, profile="full", rolling_model: str = "standard", seed: int = 0,
        replicates: int = 1, threads: int | None = None, output_dir: str | None = None,
        time_step_fraction: float = 0.2) -> Result:
    """Meter seeds through the seed wheel; the responses of :func:`demcal.experiments.metering.run`.

    hopper, wheel, board: :class:`demcal.Material` of each part (seed 002: aluminium alloy,
    acrylic, HDPE), each with its seed pair (Interaction or dict).

    Example (a few holes; minutes)::

        import demcal as dc
        from demcal.experiments.metering import wheel
        rs = dc.Material("rapeseed", density=1058, youngs_modulus=52e6, poisson_ratio=0.25)
        al = dc.Material("aluminium", density=2780, youngs_modulus=26e9, poisson_ratio=0.33)
        ac = dc.Material("acrylic", density=1385, youngs_modulus=160e6, poisson_ratio=0.4)
        pe = dc.Material("HDPE", density=945, youngs_modulus=7.2e9, poisson_ratio=0.46)
        pair = lambda e, mu, mr: dict(restitution=e, static_friction=mu, rolling_friction=mr)
        r = wheel.run(rs, al, ac, pe, particle_particle=pair(0.35, 0.377, 0.017),
                      particle_hopper=pair(0.35, 0.38, 0.016), particle_wheel=pair(0.39, 0.36, 0.011),
                      particle_board=pair(0.55, 0.43, 0.019),
                      params=wheel.SeedWheel(seed_count=60, cells_to_count=6), profile="quick")
    """
    params = SeedWheel() if params is None else params
    if not isinstance(params, SeedWheel):
        raise bad_value("params", params, "a SeedWheel")
    return run_replicates(_one, replicates, seed, particle=particle, hopper=hopper, wheel=wheel, board=board,
                          particle_particle=particle_particle, particle_hopper=particle_hopper,
                          particle_wheel=particle_wheel, particle_board=particle_board, params=params,
                          profile=profile, rolling_model=rolling_model, threads=threads, output_dir=output_dir,
                          time_step_fraction=time_step_fraction)
