"""Seed-on-powder tests (seed 001 Tables 8-10): a multi-sphere seed against a layer of powder.

The seed is a rigid clump (:class:`~demcal.particles.shapes.ClumpTemplate`, e.g. fitted by
:func:`demcal.particles.seed_shape.fit_seed_template`; ``None`` = a sphere of
``seed_diameter``); the powder grains are spheres of the (scaled) powder diameter with their
JKR surface energy. Pair values: ``seed_powder`` (the pair these tests calibrate),
``powder_powder``, ``powder_wall`` and ``seed_wall`` (seed on the ramp / steel).

* :func:`run_bed_drop` (Table 8): a bed of ``layers`` powder layers settles in a square box;
  the seed then falls from ``height`` (its lowest point above the bed's highest grain) and
  bounces. ``rebound_height`` is the apex of the seed's centre of mass above its level at
  first contact (free flight: z + vz^2 / 2 g once it rises out of contact), so a rough bed
  gives heights from one reference; ``restitution`` = sqrt(rebound / fall to that level).
* :func:`run_layer_slide` (Table 9): seeds lie on a powder layer on a plate that is tilted by
  turning gravity (as :func:`demcal.experiments.incline.run_slide`); the response is the tilt
  at which a seed's centre of mass has moved ``slip_distance`` down the slope
  (``sliding_angle_deg``, mean over ``count`` seeds, each in its own run: a seed that has slid
  leaves its layer). The layer is the lab's powder spread on the inclinometer plate and
  held there: "plate" (default), a face of the powder material, or "grains", the scaled grains
  in one rigid monolayer (a clump of jittered hexagonal rows) kept in a low tray, so the layer
  itself cannot flow or slide and the seed rubs on powder grains.
* :func:`run_layer_rollout` (Table 10): a seed released on a ramp runs onto a horizontal
  powder layer and stops; ``roll_distance_m`` is from the ramp's foot to where its centre of
  mass rests. Layer "plate" (default): ramp and flat faced with the powder material, the
  seed-powder pair on both; "grains": a steel ramp and rigid tiles of powder grains. The paper
  gives no ramp: seed 000's roll-out set-up (75 mm at 30 deg, Hou et al.'s method) is the default.

Honest limits: the layers of the slide and roll tests are rigid (grains do not move under the
seed) or a smooth face; only the bed of the drop test is free. Rates in deg/s.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from demcal.core.errors import SimulationError, bad_value
from demcal.experiments._common import (
    RestMonitor,
    Stopwatch,
    as_interaction,
    clump_reach,
    get_profile,
    interaction_fields,
    run_timings,
    soften,
)
from demcal.experiments.result import Result, run_replicates

LAYERS = ("plate", "grains")
ORIENTATIONS = ("along", "across")  # the seed's long axis against the slope of the inclinometer

__all__ = ["LAYERS", "BedDrop", "LayerRollout", "LayerSlide", "powder_carpet", "run_bed_drop", "run_layer_rollout",
           "run_layer_slide"]


def _positive(cls: str, obj, names):
    for name in names:
        v = getattr(obj, name)
        if not (isinstance(v, int | float) and v > 0 and math.isfinite(v)):
            raise bad_value(f"{cls}.{name}", v, f"{name} > 0 (SI units, angles in deg)")


def _seed_template(template, seed_diameter):
    from demcal.particles.shapes import ClumpTemplate

    if template is None:
        return ClumpTemplate([[0.0, 0.0, 0.0]], [seed_diameter / 2], name="sphere seed")
    if not isinstance(template, ClumpTemplate):
        raise bad_value("template", template, "a ClumpTemplate or None (a sphere of seed_diameter)")
    return template


def _pairs(scene, seed_m, powder_m, wall, sp, pp, pw, sw):
    scene.interaction(seed_m, powder_m, **interaction_fields(sp))
    scene.interaction(powder_m, powder_m, **interaction_fields(pp))
    scene.interaction(powder_m, wall, **interaction_fields(pw))
    scene.interaction(seed_m, wall, **interaction_fields(sw))
    scene.interaction(seed_m, seed_m, **interaction_fields(sw))  # seeds never touch each other here


def powder_carpet(nx: int, ny: int, diameter: float, std_diameter: float, rng) -> tuple[np.ndarray, np.ndarray]:
    """Centres (k, 3) and radii (k,) of a monolayer of powder grains: ``ny`` hexagonal rows of
    ``nx`` grains at 1.02 diameters, jittered by up to 0.9 % of a diameter in the plane, centres at
    z = r (resting on z = 0), centred on x = y = 0.

    >>> c, r = powder_carpet(4, 3, 1e-3, 0.0, np.random.default_rng(0))
    >>> c.shape, bool(np.allclose(c[:, 2], r))
    ((12, 3), True)
    """
    a = 1.02 * (diameter + 3 * std_diameter)
    j, i = np.meshgrid(np.arange(ny), np.arange(nx), indexing="ij")
    x = (i + 0.5 * (j % 2)) * a
    y = j * a * math.sqrt(3) / 2
    x, y = x.ravel() - x.mean(), y.ravel() - y.mean()
    # jitter below half the 2 % gap: no two grains overlap
    x = x + rng.uniform(-0.009, 0.009, x.size) * diameter
    y = y + rng.uniform(-0.009, 0.009, y.size) * diameter
    if std_diameter > 0:
        r = np.clip(rng.normal(diameter / 2, std_diameter / 2, x.size), 0.5 * diameter / 2, a / 2 / 1.02)
    else:
        r = np.full(x.size, diameter / 2)
    return np.column_stack([x, y, r]), r


def _principal_quaternion(props) -> np.ndarray:
    """(1, 4) quaternion (w, x, y, z) that puts a template's principal frame back where the
    template's own frame was (so a template built in world coordinates is placed as built)."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(props.rotation).as_quat()
    return np.array([[w, x, y, z]])


def _carpet_template(nx, ny, d, std, rng):
    from demcal.particles.shapes import ClumpTemplate

    c, r = powder_carpet(nx, ny, d, std, rng)
    return ClumpTemplate(c, r, name=f"powder layer {nx} x {ny}"), c, r


# ------------------------------------------------------------------------------ drop on a bed
@dataclass(frozen=True)
class BedDrop:
    """Seed dropped on a powder bed (SI). height: fall of the seed's lowest point to the bed top
    (the paper gives none: 0.1 m assumed); powder_diameter, powder_std: the (scaled) powder;
    layers: bed depth in grain layers; width: side of the square box (None: 8 seed lengths);
    seed_diameter: the seed when no template is given; settle_time_max, rest_speed: bed settling."""

    height: float = 0.10
    powder_diameter: float = 1.5e-3
    powder_std: float = 0.0
    layers: float = 3.0
    width: float | None = None
    seed_diameter: float = 1.4e-3
    settle_time_max: float = 0.3
    rest_speed: float = 5e-3
    gravity: float = 9.81

    def __post_init__(self):
        _positive("BedDrop", self, ("height", "powder_diameter", "layers", "seed_diameter", "settle_time_max",
                                    "rest_speed", "gravity"))
        if self.width is not None:
            _positive("BedDrop", self, ("width",))
        if not (0 <= self.powder_std < self.powder_diameter / 3):
            raise bad_value("BedDrop.powder_std", self.powder_std, f"0 <= std < {self.powder_diameter / 3:.4g} m")


def _lattice_bed(half, d, layers, rng):
    a = 1.05 * d
    k = max(1, int((2 * half - a) // a))
    g = (np.arange(k) - (k - 1) / 2) * a
    X, Y = np.meshgrid(g, g)
    n_layers = int(math.ceil(layers * 1.3))  # square layers compact on settling
    pos = np.concatenate([np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, a / 2 + i * a)])
                          for i in range(n_layers)])
    pos[:, :2] += rng.uniform(-0.02 * a, 0.02 * a, size=(len(pos), 2))
    return pos


def _bed_drop_one(seed_material, powder, wall, *, seed_powder, powder_powder, powder_wall, seed_wall, params,
                  profile, template, rolling_model, seed, threads, time_step_fraction) -> Result:
    import demcal as dc

    p, prof = params, get_profile(profile)
    sp, pp = as_interaction("seed_powder", seed_powder), as_interaction("powder_powder", powder_powder)
    pw, sw = as_interaction("powder_wall", powder_wall), as_interaction("seed_wall", seed_wall)
    tpl = _seed_template(template, p.seed_diameter)
    reach = clump_reach(tpl)
    ms, mp = soften(seed_material, prof.stiffness_factor), soften(powder, prof.stiffness_factor)
    width = p.width if p.width is not None else max(16 * reach, 10 * p.powder_diameter)
    half = width / 2
    d_max = p.powder_diameter + 3 * p.powder_std
    top_box = p.layers * d_max * 1.5 + 4 * d_max
    domain = [(-half - 0.01, -half - 0.01, -0.01), (half + 0.01, half + 0.01, top_box + 0.05)]
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 31]))
    scene = dc.Scene(gravity=(0, 0, -p.gravity), domain=domain)
    _pairs(scene, ms, mp, wall, sp, pp, pw, sw)
    scene.add_box((-half, -half, 0.0), (half, half, top_box), wall, open_faces=("+z",))
    pos = _lattice_bed(half, d_max, p.layers, rng)
    radii = dc.NormalSize(p.powder_diameter, p.powder_std).sample_radii(len(pos), rng)
    scene.add_spheres(pos, radii, material=mp)
    sim = dc.Simulation(scene, threads=threads, time_step_fraction=time_step_fraction, rolling_model=rolling_model)
    watch, flags = Stopwatch(), []
    mon = RestMonitor(p.rest_speed)
    sim.run(duration=p.settle_time_max, callback=mon, callback_interval=0.005)
    if not mon.at_rest:
        flags.append(f"powder bed not at rest after {p.settle_time_max} s (rms speed {mon.last:.3g} m/s); "
                     "dropped anyway")
    st = sim.state()
    settle = sim.stats
    watch.lap("settle")
    z_top = float(np.max(st.positions[:, 2] + st.radii))
    # a second run from the settled bed with the seed just above it, at the speed of a fall
    # from ``height`` (free fall is ballistic: no need to integrate it)
    gap = 0.05 * reach
    z0 = z_top + gap + reach
    v0 = math.sqrt(2 * p.gravity * max(p.height - gap, 0.0))
    scene2 = dc.Scene(gravity=(0, 0, -p.gravity), domain=[domain[0], (domain[1][0], domain[1][1],
                                                                       z0 + 2 * p.height + 0.05)])
    _pairs(scene2, ms, mp, wall, sp, pp, pw, sw)
    scene2.add_box((-half, -half, 0.0), (half, half, top_box), wall, open_faces=("+z",))
    scene2.add_spheres(st.positions, st.radii, material=mp)
    from demcal.particles.shapes import random_orientations

    q = random_orientations(1, rng) if tpl.count > 1 else None
    scene2.add_clumps(tpl, [[0.0, 0.0, z0]], ms, orientations=q, velocities=[[0.0, 0.0, -v0]])
    sim = dc.Simulation(scene2, threads=threads, time_step_fraction=time_step_fraction, rolling_model=rolling_model)
    state = {"z_touch": None, "up": 0}

    def seed_contacts(q) -> int:
        return int(np.sum(q.contacts[q.body_ids == 0]))

    def touched(s) -> bool:
        q = s.state()
        if seed_contacts(q) > 0:
            state["z_touch"] = float(q.bodies["positions"][0, 2])
            return True
        return False

    def bounced(s) -> bool:
        q = s.state()
        free_up = q.bodies["velocities"][0, 2] > 0 and seed_contacts(q) == 0
        state["up"] = state["up"] + 1 if free_up else 0
        return state["up"] >= 3

    sim.run(duration=0.02, callback=touched, callback_interval=sim.time_step)
    if state["z_touch"] is None:
        raise SimulationError("drop onto the powder bed: the seed did not reach the bed in 20 ms")
    sim.run(duration=0.2, callback=bounced, callback_interval=5 * sim.time_step)
    q = sim.state()
    zc, vz = float(q.bodies["positions"][0, 2]), float(q.bodies["velocities"][0, 2])
    fall = (z0 - state["z_touch"]) + v0 * v0 / (2 * p.gravity)
    if state["up"] >= 3:
        h = zc - state["z_touch"] + vz * vz / (2 * p.gravity)
    else:
        h = 0.0
        flags.append("the seed did not rise out of the bed (no rebound): rebound height reported as 0")
    watch.lap("run")
    timings = run_timings(watch, sim)
    timings["settle_wall_time_s"] = settle["wall_time_s"]
    return Result("bed_drop", {"rebound_height": h, "restitution": math.sqrt(max(h, 0.0) / fall)}, {}, flags,
                  timings, {"params": asdict(p), "profile": asdict(prof), "seed": seed,
                            "seed_powder": interaction_fields(sp), "powder_powder": interaction_fields(pp),
                            "template_spheres": tpl.count},
                  {"bed_particles": st.count, "bed_top_m": z_top, "fall_to_touch_m": fall, "bed_settled": mon.at_rest},
                  q)


def run_bed_drop(seed_material, powder, wall, *, seed_powder, powder_powder, powder_wall, seed_wall=None,
                 params: BedDrop | None = None, profile="full", template=None, rolling_model: str = "standard",
                 seed: int = 0, replicates: int = 1, threads: int | None = None,
                 time_step_fraction: float = 0.1) -> Result:
    """Drop a seed onto a settled powder bed; responses ``rebound_height`` (m) and ``restitution``.

    Example (a small bed; about a minute)::

        import demcal as dc
        from demcal.experiments import Profile, seed_powder as spw
        seedm = dc.Material("alfalfa", density=1200, youngs_modulus=2.8e7, poisson_ratio=0.4)
        powder = dc.Material("powder", density=1500, youngs_modulus=4.7e8, poisson_ratio=0.296)
        steel = dc.Material("steel", density=7850, youngs_modulus=2.1e11, poisson_ratio=0.3)
        r = spw.run_bed_drop(seedm, powder, steel, seed_powder=dict(restitution=0.3, static_friction=0.5),
                             powder_powder=dict(restitution=0.1, static_friction=0.5, surface_energy=0.16),
                             powder_wall=dict(restitution=0.1, static_friction=0.7),
                             params=spw.BedDrop(layers=2), profile=Profile("t", stiffness_factor=0.01))
        r.responses["rebound_height"]
    """
    params = BedDrop() if params is None else params
    if not isinstance(params, BedDrop):
        raise bad_value("params", params, "a BedDrop")
    return run_replicates(_bed_drop_one, replicates, seed, seed_material=seed_material, powder=powder, wall=wall,
                          seed_powder=seed_powder, powder_powder=powder_powder, powder_wall=powder_wall,
                          seed_wall=seed_wall if seed_wall is not None else powder_wall, params=params,
                          profile=profile, template=template, rolling_model=rolling_model, threads=threads,
                          time_step_fraction=time_step_fraction)


# ------------------------------------------------------------------------------ slide on a layer
@dataclass(frozen=True)
class LayerSlide:
    """Inclinometer with a powder layer (SI; angles in deg, tilt_rate in deg/s). count: seeds
    (independent, mean +- SD); powder_diameter, powder_std: the layer's grains; start_angle,
    max_angle, tilt_rate: the tilt; slip_distance: seed travel (m) that counts as sliding
    (None: 5 % of the seed's bounding diameter); settle_time: rest before tilting (s).
    orientation: the seed's long axis "along" the slope (default: it can only slide, or tip
    over its tip at a far steeper tilt) or "across" it (it can roll about its long axis: with
    the seed-powder rolling friction at 0, as seed 001 sets it for this test, a flat-lying
    multi-sphere seed then tips over at a tilt set by its shape, not by its static friction).
    layer: "plate" (default) — the seed slides on a face of the powder material (a fine powder
    under a seed many times its grain size; the angle is then atan(mu_s) until the seed tips),
    or "grains" — a rigid monolayer of the scaled grains in a tray. Measured for the alfalfa
    seed (examples/alfalfa/README.md): on 1.5 and 0.75 mm grains with seed-powder rolling
    friction 0 the seed tips over the grains at an angle its shape sets (12-14 deg and 38.6 deg
    along, 31 deg across on 0.75 mm, whatever mu_s from 0.5 to 1.1): such a layer measures the
    seed's tipping, not its friction."""

    count: int = 3
    powder_diameter: float = 1.5e-3
    powder_std: float = 0.0
    seed_diameter: float = 1.4e-3
    start_angle: float = 15.0
    max_angle: float = 60.0
    tilt_rate: float = 5.0
    slip_distance: float | None = None
    settle_time: float = 0.05
    gravity: float = 9.81
    orientation: str = "along"
    layer: str = "plate"

    def __post_init__(self):
        if self.orientation not in ORIENTATIONS:
            raise bad_value("LayerSlide.orientation", self.orientation, f"one of {ORIENTATIONS}")
        if self.layer not in LAYERS:
            raise bad_value("LayerSlide.layer", self.layer, f"one of {LAYERS}")
        _positive("LayerSlide", self, ("powder_diameter", "seed_diameter", "max_angle", "tilt_rate", "settle_time",
                                       "gravity"))
        if int(self.count) != self.count or self.count < 1:
            raise bad_value("LayerSlide.count", self.count, "an integer >= 1")
        if not (0 <= self.start_angle < self.max_angle < 90):
            raise bad_value("LayerSlide.start_angle", self.start_angle,
                            f"0 <= start_angle < max_angle = {self.max_angle} < 90 deg")
        if self.slip_distance is not None:
            _positive("LayerSlide", self, ("slip_distance",))


def _gravity(g, deg):
    a = math.radians(deg)
    return (g * math.sin(a), 0.0, -g * math.cos(a))


def _layer_scene(p, wall, mp, length, width, rng):
    """A plate (z = 0) with a rigid powder layer held by a tray lower than its grains."""
    d = p.powder_diameter + 3 * p.powder_std
    nx = max(3, int(math.ceil(length / (1.02 * d))))
    ny = max(3, int(math.ceil(width / (1.02 * d * math.sqrt(3) / 2))))
    tpl, c, r = _carpet_template(nx, ny, p.powder_diameter, p.powder_std, rng)
    lo, hi = (c - r[:, None]).min(axis=0), (c + r[:, None]).max(axis=0)
    return tpl, lo, hi, d


def _slide_seed(k, tpl, reach, ms, mp, wall, sp, pw, sw, p, rng, threads, time_step_fraction, rolling_model):
    """One seed on its own layer (a seed that has slid leaves the layer and falls: alone, its run
    ends there): the tilt (deg) at which it has slid ``slip_distance``, NaN if not by max_angle."""
    import demcal as dc

    grains = p.layer == "grains"
    if grains:
        ctpl, lo, hi, d = _layer_scene(p, wall, mp, 5 * 2 * reach, 3 * 2 * reach, rng)
    else:  # a face of the powder material at z = 0
        d, hi = p.powder_diameter, np.array([5 * reach, 3 * reach, 0.0])
        lo = -hi
    scene = dc.Scene(gravity=_gravity(p.gravity, 0.0), domain=[tuple(lo - 0.02), tuple(hi + [0.02, 0.02, 0.03])])
    _pairs(scene, ms, mp, wall, sp, as_interaction("powder_powder", pw), pw, sw)
    if grains:
        props = ctpl.mass_properties(mp.density, resolution=d / 6)
        margin = 0.02 * d
        # the tray: a box as low as half a grain, so the seed rubs on grains, never on its walls
        scene.add_box(tuple(lo[:2] - margin) + (0.0,), tuple(hi[:2] + margin) + (0.5 * d,), wall,
                      open_faces=("+z",))
        scene.add_clumps(ctpl, [props.com + [0, 0, 1e-6]], mp, orientations=_principal_quaternion(props))
    else:
        scene.add_plane(point=(0, 0, 0), normal=(0, 0, 1), material=mp, name="powder face")
    sb = 1 if grains else 0  # the seed's body index (body 0 is the layer, if any)
    # lying flat (thickness along z), long axis along (x, down the slope) or across it, yaw +-15 deg
    yaw = math.radians((0 if p.orientation == "along" else 90) + rng.uniform(-15, 15))
    q = np.array([[math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]])
    pr = tpl.mass_properties(1.0)
    half_t = float(np.max(np.abs(pr.offsets[:, 2]) + pr.radii))
    if tpl.count == 1:
        from demcal.particles.shapes import random_orientations

        q = random_orientations(1, rng)
    scene.add_clumps(tpl, [[0.0, 0.0, hi[2] + half_t + 0.05 * d]], ms, orientations=q)
    sim = dc.Simulation(scene, threads=threads, time_step_fraction=time_step_fraction, rolling_model=rolling_model,
                        on_lost="remove")
    sim.run(duration=p.settle_time)
    n_pre = int(math.ceil(p.start_angle))
    for i in range(1, n_pre + 1):
        sim.gravity = _gravity(p.gravity, p.start_angle * i / n_pre)
        sim.run(duration=0.01)
    x0 = float(sim.bodies()["positions"][sb, 0])
    layer0 = sim.bodies()["positions"][0].copy() if grains else None
    t0, step_deg = sim.time, 0.05
    interval = step_deg / p.tilt_rate
    slip = p.slip_distance if p.slip_distance is not None else 0.05 * 2 * reach
    out = {"angle": math.nan}

    def check(s) -> bool:
        ang = p.start_angle + p.tilt_rate * (s.time - t0)
        b = s.bodies()["positions"]
        if len(b) < sb + 1 or b[sb, 0] - x0 > slip:
            out["angle"] = ang
            return True
        if ang >= p.max_angle:
            return True
        s.gravity = _gravity(p.gravity, min(ang + step_deg, p.max_angle))
        return False

    sim.run(duration=(p.max_angle - p.start_angle) / p.tilt_rate + interval, callback=check,
            callback_interval=interval)
    moved = float(np.linalg.norm(sim.bodies()["positions"][0] - layer0)) if grains else 0.0
    return out["angle"], moved, d, ctpl.count if grains else 0, sim


def _prepare(seed_material, powder, seed_powder, powder_wall, seed_wall, params, profile, template):
    """What the layer slide and roll-out set up alike: the profile, the three pair interactions, the
    seed template with its reach, and the softened seed and powder materials."""
    p, prof = params, get_profile(profile)
    sp, pw, sw = (as_interaction(n, v) for n, v in (("seed_powder", seed_powder), ("powder_wall", powder_wall),
                                                     ("seed_wall", seed_wall)))
    tpl = _seed_template(template, p.seed_diameter)
    return (p, prof, sp, pw, sw, tpl, clump_reach(tpl), soften(seed_material, prof.stiffness_factor),
            soften(powder, prof.stiffness_factor))


def _slide_one(seed_material, powder, wall, *, seed_powder, powder_wall, seed_wall, params, profile, template,
               rolling_model, seed, threads, time_step_fraction) -> Result:
    p, prof, sp, pw, sw, tpl, reach, ms, mp = _prepare(seed_material, powder, seed_powder, powder_wall, seed_wall,
                                                       params, profile, template)
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 41]))
    watch, flags = Stopwatch(), []
    at, steps, wall_s = np.full(p.count, np.nan), 0, 0.0
    for k in range(p.count):
        at[k], moved, d, grains, sim = _slide_seed(k, tpl, reach, ms, mp, wall, sp, pw, sw, p, rng, threads,
                                                   time_step_fraction, rolling_model)
        steps += sim.stats["steps"]
        wall_s += sim.stats["wall_time_s"]
        if moved > 0.1 * d:
            flags.append(f"seed {k}: the powder layer moved {moved * 1e3:.2f} mm in its tray")
    watch.lap("run")
    if np.any(np.isnan(at)):
        flags.append(f"{int(np.sum(np.isnan(at)))} of {p.count} seeds did not slide up to {p.max_angle} deg")
    if np.any(at[np.isfinite(at)] <= p.start_angle + 0.1):
        flags.append(f"a seed slid at the start angle {p.start_angle} deg: start lower")
    ok = at[np.isfinite(at)]
    ang = float(np.mean(ok)) if ok.size else math.nan
    timings = dict(watch.times, steps=steps, wall_time_s=wall_s, time_step_s=sim.time_step)
    return Result("layer_slide", {"sliding_angle_deg": ang,
                                  "static_friction": math.tan(math.radians(ang)) if ok.size else math.nan},
                  {"sliding_angle_deg": float(np.std(ok, ddof=1)) if ok.size > 1 else math.nan}, flags, timings,
                  {"params": asdict(p), "profile": asdict(prof), "seed": seed, "seed_powder": interaction_fields(sp),
                   "template_spheres": tpl.count},
                  {"sliding_angles_deg": at.tolist(), "layer_grains": grains}, sim.state())


def run_layer_slide(seed_material, powder, wall, *, seed_powder, powder_wall, seed_wall=None,
                    params: LayerSlide | None = None, profile="full", template=None,
                    rolling_model: str = "epsd", seed: int = 0, replicates: int = 1, threads: int | None = None,
                    time_step_fraction: float = 0.2) -> Result:
    """Tilt a powder-covered plate under seeds; responses ``sliding_angle_deg`` (mean over the
    seeds) and ``static_friction`` (its tangent, as the lab's inclinometer reading gives).
    rolling_model: default "epsd" (a rolling spring holds a resting seed still; the standard
    type-A torque chatters at rest and lets bodies creep, see :mod:`demcal.experiments.incline`).
    """
    params = LayerSlide() if params is None else params
    if not isinstance(params, LayerSlide):
        raise bad_value("params", params, "a LayerSlide")
    return run_replicates(_slide_one, replicates, seed, seed_material=seed_material, powder=powder, wall=wall,
                          seed_powder=seed_powder, powder_wall=powder_wall,
                          seed_wall=seed_wall if seed_wall is not None else powder_wall, params=params,
                          profile=profile, template=template, rolling_model=rolling_model, threads=threads,
                          time_step_fraction=time_step_fraction)


# ------------------------------------------------------------------------------ roll-out on a layer
@dataclass(frozen=True)
class LayerRollout:
    """Seed released on a steel ramp, running out onto a powder layer (SI; angle in deg).
    Defaults: seed 000's roll-out set-up (b = 75 mm along a 30 deg ramp; seed 001 prints none).
    flat_length: powder layer length (a seed reaching its end is an error); width: layer width.
    layer: "plate" (default) — ramp and flat are faced with the powder material (smooth, the
    seed-powder pair acts on both: a fine powder under a seed 10x its grain size), or
    "grains" — a steel ramp and a flat of rigid powder-grain tiles (the scaled grains; costly)."""

    ramp_length: float = 0.075
    ramp_angle: float = 30.0
    flat_length: float = 0.2
    width: float = 0.008
    powder_diameter: float = 1.5e-3
    powder_std: float = 0.0
    seed_diameter: float = 1.4e-3
    tile_length: float = 0.02
    layer: str = "plate"
    rest_speed: float = 2e-3
    time_max: float = 3.0
    gravity: float = 9.81

    def __post_init__(self):
        _positive("LayerRollout", self, ("ramp_length", "ramp_angle", "flat_length", "width", "powder_diameter",
                                         "seed_diameter", "tile_length", "rest_speed", "time_max", "gravity"))
        if not self.ramp_angle < 90:
            raise bad_value("LayerRollout.ramp_angle", self.ramp_angle, "0 < angle < 90 deg")
        if self.layer not in LAYERS:
            raise bad_value("LayerRollout.layer", self.layer, f"one of {LAYERS}")


def _rollout_one(seed_material, powder, wall, *, seed_powder, powder_wall, seed_wall, params, profile, template,
                 rolling_model, seed, threads, time_step_fraction) -> Result:
    import demcal as dc

    p, prof, sp, pw, sw, tpl, reach, ms, mp = _prepare(seed_material, powder, seed_powder, powder_wall, seed_wall,
                                                       params, profile, template)
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 51]))
    grains = p.layer == "grains"
    if grains:
        ctpl, lo, hi, d = _layer_scene(p, wall, mp, p.tile_length, p.width, rng)
        props = ctpl.mass_properties(powder.density, resolution=d / 6)
        top = hi[2]  # the layer's top: the ramp's foot meets the flat at this height
    else:
        d, top = p.powder_diameter, 0.0
    th = math.radians(p.ramp_angle)
    s, c = math.sin(th), math.cos(th)
    lr = p.ramp_length + 4 * 2 * reach
    scene = dc.Scene(gravity=(0, 0, -p.gravity), domain=[(-lr - 0.05, -p.width - 0.05, -0.05),
                                                           (p.flat_length + 0.05, p.width + 0.05, lr * s + 0.05)])
    _pairs(scene, ms, mp, wall, sp, as_interaction("powder_powder", powder_wall), pw, sw)
    face = wall if grains else mp  # "plate": the surfaces are of the powder (seed-powder pair)
    scene.add_plate(center=(-lr / 2 * c, 0, top + lr / 2 * s), normal=(s, 0, c), half_size=(lr / 2, p.width),
                    direction=(-c, 0, s), material=face, name="ramp")
    scene.add_plane(point=(0, 0, 0), normal=(0, 0, 1), material=face, name="flat")
    n_tiles = 0
    if grains:
        span = hi[0] - lo[0] + 0.02 * d
        n_tiles = int(math.ceil(p.flat_length / span))
        xs = props.com[0] - lo[0] + np.arange(n_tiles) * span
        scene.add_clumps(ctpl, np.column_stack([xs, np.full(n_tiles, props.com[1]),
                                                np.full(n_tiles, props.com[2] + 1e-6)]),
                         mp, orientations=np.repeat(_principal_quaternion(props), n_tiles, axis=0))
    # the seed lies flat on the ramp, long axis across the slope, its lowest point b up the ramp
    b = p.ramp_length
    pr = tpl.mass_properties(1.0)
    half_t = float(np.max(np.abs(pr.offsets[:, 2]) + pr.radii))
    contact = np.array([-b * c, 0.0, top + b * s])
    centre = contact + (half_t + 0.02 * d) * np.array([s, 0.0, c])
    # body z (thickness) along the ramp normal, body x (length) across the slope (y)
    rot = np.column_stack([[0.0, 1.0, 0.0], [-c, 0.0, s], [s, 0.0, c]])
    from scipy.spatial.transform import Rotation

    xyzw = Rotation.from_matrix(rot).as_quat()
    q = np.array([[xyzw[3], xyzw[0], xyzw[1], xyzw[2]]])
    if tpl.count == 1:
        q = None
    scene.add_clumps(tpl, [centre], ms, orientations=q)
    sim = dc.Simulation(scene, threads=threads, rolling_model=rolling_model, time_step_fraction=time_step_fraction,
                        on_lost="remove")
    watch = Stopwatch()
    seed_body = n_tiles
    quiet = [0]

    def stopped(sm) -> bool:
        bd = sm.bodies()
        if len(bd["positions"]) <= seed_body:
            return True  # the seed left the domain (off the layer's side): said below
        x, v = bd["positions"][seed_body], bd["velocities"][seed_body]
        on_flat = x[0] > reach
        quiet[0] = quiet[0] + 1 if (on_flat and np.linalg.norm(v) < p.rest_speed) else 0
        return quiet[0] >= 3 or x[0] > p.flat_length - 2 * reach

    sim.run(duration=p.time_max, callback=stopped, callback_interval=0.005)
    watch.lap("run")
    bd = sim.bodies()
    if len(bd["positions"]) <= seed_body:
        raise SimulationError(f"roll-out: the seed left the domain by t = {sim.time:.3f} s, more than "
                              f"{(p.width + 0.05) * 1e3:.0f} mm to the side of the ramp's axis: it did not roll "
                              "straight (a bent or tumbling seed curves away); no distance can be measured")
    x = float(bd["positions"][seed_body, 0])
    if x > p.flat_length - 2 * reach:
        raise SimulationError(f"roll-out: the seed ran to the end of the {p.flat_length} m powder layer "
                              "(LayerRollout.flat_length; expected a longer layer)")
    flags = [] if quiet[0] >= 3 else [f"seed not at rest after {p.time_max} s: distance {x * 1e3:.1f} mm is a "
                                       "lower bound"]
    if x <= 0:
        flags.append(f"the seed stopped on the ramp (x = {x * 1e3:.1f} mm)")
    return Result("layer_rollout", {"roll_distance_m": x}, {}, flags, run_timings(watch, sim),
                  {"params": asdict(p), "profile": asdict(prof), "seed": seed, "seed_powder": interaction_fields(sp),
                   "template_spheres": tpl.count},
                  {"tiles": n_tiles, "layer_grains": n_tiles * (ctpl.count if grains else 0), "layer": p.layer,
                   "stop_time_s": sim.time}, sim.state())


def run_layer_rollout(seed_material, powder, wall, *, seed_powder, powder_wall, seed_wall=None,
                      params: LayerRollout | None = None, profile="full", template=None,
                      rolling_model: str = "standard", seed: int = 0, replicates: int = 1,
                      threads: int | None = None, time_step_fraction: float = 0.2) -> Result:
    """Release a seed on a ramp onto a powder layer; response ``roll_distance_m`` (foot of the
    ramp to the seed's resting centre of mass, m)."""
    params = LayerRollout() if params is None else params
    if not isinstance(params, LayerRollout):
        raise bad_value("params", params, "a LayerRollout")
    return run_replicates(_rollout_one, replicates, seed, seed_material=seed_material, powder=powder, wall=wall,
                          seed_powder=seed_powder, powder_wall=powder_wall,
                          seed_wall=seed_wall if seed_wall is not None else powder_wall, params=params,
                          profile=profile, template=template, rolling_model=rolling_model, threads=threads,
                          time_step_fraction=time_step_fraction)
