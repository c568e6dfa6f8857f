"""Funnel pile (seed 000 §angle of repose): particles poured through a funnel onto a base disc.

A particle factory fills a cylinder region just above the funnel's top with ``mass`` of
particles over ``fill_time`` (seed 000: 30 g in 1 s, generated on a virtual plane above the
funnel). They fall into the funnel (a cone frustum of the wall material), run out of its
outlet and build a pile on a horizontal base disc of the wall material; grains that roll off
the disc's edge fall away and are removed (counted). The run ends when the factory is done,
the funnel is empty and the pile is at rest (rms speed below ``rest_speed`` for three
checks), or at ``time_max`` (flagged). The pile is measured as in
:mod:`demcal.experiments.pile`: particle profiles in 4 planes (8 flanks) and a rendered side
silhouette through the photo pipeline.

Default dimensions. Seed 000 imports its home-made tester's CAD file and gives no sizes, so
the defaults are a common funnel tester's proportions, chosen from physics: top diameter 60 mm,
outlet 15 mm (about 9 seed diameters: Beverloo's law, W = 0.58 rho_b sqrt(g) (D - 1.5 d)^2.5,
passes ~20 g/s of 1.63 mm seeds, so 30 g arrive in 1 s without the funnel overflowing its
~60 cm^3; and spheres jam an orifice only below ~5 diameters), cone height 45 mm (wall 27 deg
from the vertical: the seeds slide on it at mu_s < 1.9), outlet 40 mm above a 100 mm base disc
(a 30 g pile at 24 deg is ~20 mm high and ~90 mm wide).

Clogging: after the factory has finished, the number of particles still above the outlet is
checked every ``clog_window`` seconds; if it has not fallen while the grains in the funnel are
(nearly) still, the funnel is clogged: the result is flagged (``details["clogged"]``), the
remaining particles are reported, and the pile below is measured as it is (or not at all). A
pile that has grown up to the outlet holds the rest in the funnel: that is flagged as a column
(``details["pile_reached_outlet"]``), not as a clog, since a wider outlet would not help.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from demcal.core.errors import bad_value
from demcal.experiments._common import (
    TYPE_A_CREEP_HINT,
    RestMonitor,
    Stopwatch,
    as_interaction,
    clump_reach,
    get_profile,
    interaction_fields,
    run_timings,
    soften,
)
from demcal.experiments.pile import measure_both, silhouette_azimuths_deg
from demcal.experiments.result import Result, pile_result, run_replicates

__all__ = ["Funnel", "run"]


@dataclass(frozen=True)
class Funnel:
    """Funnel-pile parameters (SI units; defaults: seed 000 and the module text).

    mass or count: how much is poured (exactly one); fill_time: over how long (s).
    top_diameter, outlet_diameter, cone_height: the funnel; outlet_height: outlet above the
    base; base_diameter: the base disc. rest_speed: rms speed (m/s) counted as at rest.
    time_max: simulated-time limit (s; seed 000 simulated 6 s). clog_window: clog check (s).
    silhouette_views: side views rendered for ``angle_silhouette_deg`` (evenly over 180 deg, their
    mean; 2 = 0 and 90 deg).
    """

    mass: float | None = 0.030
    count: int | None = None
    fill_time: float = 1.0
    mean_diameter: float = 1.63e-3
    std_diameter: float = 0.08e-3
    top_diameter: float = 0.060
    outlet_diameter: float = 0.015
    cone_height: float = 0.045
    outlet_height: float = 0.040
    base_diameter: float = 0.100
    rest_speed: float = 2e-3
    time_max: float = 6.0
    check_interval: float = 0.01
    clog_window: float = 0.2
    n_planes: int = 4
    silhouette_views: int = 2

    def __post_init__(self):
        silhouette_azimuths_deg(self.silhouette_views, owner="Funnel.silhouette_views")  # checks it
        for name in ("fill_time", "mean_diameter", "top_diameter", "outlet_diameter",
                     "cone_height", "outlet_height", "base_diameter", "rest_speed", "time_max",
                     "check_interval", "clog_window"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and v > 0 and math.isfinite(v)):
                raise bad_value(f"Funnel.{name}", v, f"{name} > 0 (SI units)")
        if (self.mass is None) == (self.count is None):
            raise bad_value("Funnel.mass", self.mass, "exactly one of mass (kg) or count")
        if self.mass is not None and not (self.mass > 0 and math.isfinite(self.mass)):
            raise bad_value("Funnel.mass", self.mass, "mass > 0 kg")
        if self.count is not None and (int(self.count) != self.count or self.count < 1):
            raise bad_value("Funnel.count", self.count, "an integer >= 1")
        if not self.top_diameter > self.outlet_diameter:
            raise bad_value("Funnel.top_diameter", self.top_diameter,
                            f"> outlet_diameter = {self.outlet_diameter} m")
        d_max = self.mean_diameter + 3 * self.std_diameter
        if self.outlet_diameter <= d_max:
            raise bad_value("Funnel.outlet_diameter", self.outlet_diameter,
                            f"> the largest particle diameter {d_max:.4g} m")
        if not (0 <= self.std_diameter < self.mean_diameter / 3):
            raise bad_value("Funnel.std_diameter", self.std_diameter,
                            f"0 <= std < mean_diameter / 3 = {self.mean_diameter / 3:.4g} m")


def _one(particle, wall, *, particle_particle, particle_wall, params, profile, rolling_model,
         seed, threads, output_dir, vtk, time_step_fraction, template=None) -> Result:
    import demcal as dc

    p, prof = params, get_profile(profile)
    pp = as_interaction("particle_particle", particle_particle)
    pw = as_interaction("particle_wall", particle_wall)
    m = soften(particle, prof.stiffness_factor)
    z_out, z_top = p.outlet_height, p.outlet_height + p.cone_height
    rb = p.base_diameter / 2
    # grains leaving the disc fall below it and are removed at the domain's floor
    scene = dc.Scene(gravity=(0.0, 0.0, -9.81),
                     domain=[(-rb - 0.05, -rb - 0.05, -0.02), (rb + 0.05, rb + 0.05, z_top + 0.05)])
    scene.interaction(m, m, **interaction_fields(pp))
    scene.interaction(m, wall, **interaction_fields(pw))
    scene.add_disc(center=(0, 0, 0), normal=(0, 0, 1), radius=rb, material=wall, name="base")
    scene.add_cone(base=(0, 0, z_out), axis=(0, 0, 1), radius_bottom=p.outlet_diameter / 2,
                   radius_top=p.top_diameter / 2, height=p.cone_height, material=wall,
                   name="funnel")
    size = dc.NormalSize(p.mean_diameter, p.std_diameter)
    d_max = p.mean_diameter + 3 * p.std_diameter
    if template is not None:  # multi-sphere seeds: the template fixes the size
        size, d_max = None, clump_reach(template) * 2
        if p.outlet_diameter <= d_max:
            raise bad_value("Funnel.outlet_diameter", p.outlet_diameter,
                            f"> the clump's largest extent {d_max:.4g} m")
    # a layer 3 largest diameters thick, just above the funnel's rim, inside its top circle
    region = dc.CylinderRegion(base=(0, 0, z_top + 0.5 * d_max), axis=(0, 0, 1),
                               radius=p.top_diameter / 2 - d_max, height=3 * d_max)
    amount = dict(mass=p.mass, mass_rate=p.mass / p.fill_time) if p.mass is not None else \
        dict(count=p.count, rate=p.count / p.fill_time)
    scene.add_factory(dc.ParticleFactory(m, region=region, size=size, seed=int(seed), template=template,
                                         **amount))
    sim = dc.Simulation(scene, rolling_model=rolling_model, on_lost="remove", threads=threads,
                        time_step_fraction=time_step_fraction)
    watch, flags = Stopwatch(), []
    r_top = p.top_diameter / 2

    def in_funnel(st) -> np.ndarray:
        z = st.positions[:, 2]
        return (z > z_out) & (np.hypot(st.positions[:, 0], st.positions[:, 1]) < r_top + d_max)

    clog = {"last_n": None, "last_t": 0.0, "clogged": False}
    rest = RestMonitor(p.rest_speed)

    def check(s) -> bool:
        st = s.state()
        inside = in_funnel(st)
        n_in = int(inside.sum())
        if s.factories_done and n_in and s.time - clog["last_t"] >= p.clog_window:
            v = np.linalg.norm(st.velocities[inside], axis=1)
            # jammed: nothing left the funnel over the window and the grains there are still
            # (a slow but flowing funnel keeps its outlet grains moving at ~sqrt(g D))
            if clog["last_n"] is not None and n_in >= clog["last_n"] and \
                    float(np.median(v)) < 10 * p.rest_speed:
                clog["clogged"] = True
                return True
            clog["last_n"], clog["last_t"] = n_in, s.time
        if not s.factories_done or n_in:
            rest.quiet = 0
            return False
        return rest(s)

    sim.run(duration=p.time_max, callback=check, callback_interval=p.check_interval)
    watch.lap("run")
    st = sim.state()
    n_left = int(in_funnel(st).sum()) if st.count else 0
    n_total = st.count + len(sim.removed)
    details = {"clogged": clog["clogged"], "particles_in_funnel": n_left,
               "particles_generated": n_total, "particles_lost": len(sim.removed),
               "mass_in_scene_kg": float(np.sum(st.masses)), "at_rest": rest.at_rest,
               "final_rms_speed_m_s": rest.last, "factories_done": sim.factories_done}
    below = st.positions[:, 2] < z_out if st.count else np.zeros(0, bool)
    top = float(np.max(st.positions[below, 2] + st.radii[below])) if below.any() else 0.0
    column = bool(n_left) and top >= z_out - d_max  # the pile holds up what is left in the funnel
    details["pile_reached_outlet"] = column
    if column:
        flags.append(f"pile reached the funnel outlet ({top * 1e3:.1f} mm high, outlet at "
                     f"{z_out * 1e3:.1f} mm) with {n_left} particles standing in the funnel: a column "
                     f"under the outlet, not a heap (too cohesive or too much rolling friction for "
                     f"this funnel: a wider base, a larger pour or a higher outlet)")
    elif clog["clogged"]:
        flags.append(f"funnel clogged: {n_left} of {n_total} particles stuck above the "
                     f"{p.outlet_diameter * 1e3:.1f} mm outlet (Funnel.outlet_diameter = "
                     f"{p.outlet_diameter} m; expected a wider outlet)")
    if not rest.at_rest and not clog["clogged"]:
        speed = f"rms speed {rest.last:.3g} m/s" if math.isfinite(rest.last) else \
            "not checked while grains stand in the funnel"
        flags.append(f"pile not at rest after {p.time_max} s ({speed}, {n_left} particles still in "
                     f"the funnel, factory done: {sim.factories_done})")
        if rolling_model == "standard" and math.isfinite(rest.last):
            flags.append(TYPE_A_CREEP_HINT)
    if len(sim.removed) > 0.05 * max(n_total, 1):
        flags.append(f"{len(sim.removed)} particles ({100 * len(sim.removed) / n_total:.0f} %) "
                     f"fell off the {p.base_diameter * 1e3:.0f} mm base disc")
    pos, rad = st.positions[below], st.radii[below]
    meas, sil_deg, sil = measure_both(pos, rad, flags, details, n_planes=p.n_planes,
                                      views=p.silhouette_views)
    watch.lap("measure")
    timings = run_timings(watch, sim)
    return pile_result(
        "funnel", positions=pos, radii=rad, state=st, meas=meas, silhouettes=sil, silhouette_deg=sil_deg,
        flags=flags, timings=timings,
        meta={"params": asdict(p), "profile": asdict(prof), "rolling_model": rolling_model, "seed": seed,
              "particle_particle": interaction_fields(pp), "particle_wall": interaction_fields(pw),
              "particle": particle.name, "wall": wall.name},
        details=details, output_dir=output_dir, file_stem=f"funnel_seed{seed}", vtk=vtk,
        title=f"funnel pile, {prof.name} profile")


def run(particle, wall, *, particle_particle, particle_wall, params: Funnel | None = None,
        profile="full", rolling_model: str = "standard", seed: int = 0, replicates: int = 1,
        threads: int | None = None, output_dir: str | None = None, vtk: bool = False,
        time_step_fraction: float = 0.2, template=None) -> Result:
    """Pour particles through a funnel onto a base disc (``template``: a
    :class:`~demcal.particles.shapes.ClumpTemplate` pours multi-sphere particles instead of
    spheres; ``mean_diameter``/``std_diameter`` are then unused); responses ``angle_deg`` (particle
    profiles, mean +- SD over 8 flanks), ``angle_silhouette_deg`` and ``pile_height_m``.
    Arguments as in :func:`demcal.experiments.lifted_cylinder.run`. A clogged funnel, a pile
    not at rest by ``time_max`` or one that cannot be measured is flagged (``Result.ok`` is
    False), with ``details["clogged"]`` and the particles left in the funnel.

    Example (a tiny pile; about a minute)::

        import demcal as dc
        from demcal.experiments import funnel
        seed = dc.Material("pakchoi", density=1082, youngs_modulus=45.6e6, poisson_ratio=0.342)
        pla = dc.Material("PLA", density=1240, youngs_modulus=3.5e9, poisson_ratio=0.35)
        r = funnel.run(seed, pla, particle_particle=dict(restitution=0.297, static_friction=0.486,
                       rolling_friction=0.104), particle_wall=dict(restitution=0.473,
                       static_friction=0.46, rolling_friction=0.163),
                       params=funnel.Funnel(mass=0.002), profile="quick")
        r.responses["angle_deg"], r.flags
    """
    params = Funnel() if params is None else params
    if not isinstance(params, Funnel):
        raise bad_value("params", params, "a Funnel")
    return run_replicates(_one, replicates, seed, particle=particle, wall=wall,
                          particle_particle=particle_particle, particle_wall=particle_wall,
                          params=params, profile=profile, rolling_model=rolling_model,
                          threads=threads, output_dir=output_dir, vtk=vtk,
                          time_step_fraction=time_step_fraction, template=template)
