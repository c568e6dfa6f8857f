"""Drop / rebound test: one sphere dropped from ``height`` onto a plate; response: rebound height.

The sphere starts at rest with its lowest point ``height`` above a horizontal plate of the
wall material. After the first impact, once it has left the plate and moves up, the rebound
height (lowest point of the sphere at the apex) follows exactly from ballistics,
``h = z - r + vz^2 / (2 g)``, so the run stops right after the bounce. For a normal impact
on a rigid plate with restitution e (no air drag) theory gives ``h = e^2 H``; the derived
coefficient ``sqrt(h / H)`` is reported too, as the papers (seed 001 Table 8) compute it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from demcal.core.errors import SimulationError, bad_value
from demcal.experiments._common import Stopwatch, as_interaction, get_profile, soften
from demcal.experiments.result import Result, run_replicates

__all__ = ["Drop", "run"]


@dataclass(frozen=True)
class Drop:
    """Drop-test parameters (SI): drop ``height`` of the sphere's lowest point, ``diameter``."""

    height: float = 0.3
    diameter: float = 1.96e-3
    gravity: float = 9.81

    def __post_init__(self):
        for name in ("height", "diameter", "gravity"):
            v = getattr(self, name)
            if not (v > 0 and math.isfinite(v)):
                raise bad_value(f"Drop.{name}", v, f"{name} > 0 (SI units)")


def _one(particle, wall, *, particle_wall, params, profile, seed, threads,
         time_step_fraction) -> Result:
    import demcal as dc

    p, prof = params, get_profile(profile)
    pw = as_interaction("particle_wall", particle_wall)
    m = soften(particle, prof.stiffness_factor)
    r = p.diameter / 2
    scene = dc.Scene(gravity=(0, 0, -p.gravity),
                     domain=[(-0.05, -0.05, -0.01), (0.05, 0.05, 2 * p.height + 0.05)])
    scene.interaction(m, wall, restitution=pw.restitution, static_friction=pw.static_friction,
                      rolling_friction=pw.rolling_friction)
    scene.add_plane(point=(0, 0, 0), normal=(0, 0, 1), material=wall)
    # free fall is ballistic: start just above the plate with the speed of a fall from
    # ``height`` (v^2 = 2 g (H - gap)) instead of integrating ~1e5 steps of empty flight
    gap = min(0.01 * r, 0.5 * p.height)
    v0 = math.sqrt(2 * p.gravity * (p.height - gap))
    scene.add_spheres([[0.0, 0.0, r + gap]], [r], material=m, velocities=[[0.0, 0.0, -v0]])
    # a wall contact lasts only ~17 steps at 20 % of the Rayleigh step and the measured
    # restitution then depends on where in a step the contact starts (0.484-0.501 for e = 0.5);
    # 5 % makes that < 1 %, and one sphere is cheap
    sim = dc.Simulation(scene, threads=threads, time_step_fraction=time_step_fraction)
    watch = Stopwatch()
    t_fall = math.sqrt(2 * p.height / p.gravity)

    touched = [False]

    def bounced(s):
        st = s.state()
        z, vz = st.positions[0, 2], st.velocities[0, 2]
        if z < r:
            touched[0] = True
        return touched[0] and z > r and vz > 0

    # the contact lasts ~100 steps; check every 5 steps
    sim.run(duration=0.1 * t_fall + 0.01, callback=bounced, callback_interval=5 * sim.time_step)
    if not bounced(sim):
        raise SimulationError(f"drop from {p.height} m: the sphere did not leave the plate after the "
                              "impact (restitution too low to measure a rebound)")
    st = sim.state()
    z, vz = float(st.positions[0, 2]), float(st.velocities[0, 2])
    h = z - r + vz * vz / (2 * p.gravity)
    watch.lap("run")
    stats = sim.stats
    return Result("drop", {"rebound_height": h, "restitution": math.sqrt(max(h, 0.0) / p.height)},
                  {}, [], dict(watch.times, **{k: stats[k] for k in ("steps", "wall_time_s",
                                                                     "particle_steps_per_s")},
                               time_step_s=sim.time_step),
                  {"params": asdict(p), "profile": asdict(prof), "seed": seed,
                   "particle_wall": {"restitution": pw.restitution}}, {}, st)


def run(particle, wall, *, particle_wall, params: Drop | None = None, profile="full", seed: int = 0,
        replicates: int = 1, threads: int | None = None, time_step_fraction: float = 0.05) -> Result:
    """Drop one sphere onto a plate; responses ``rebound_height`` (m) and ``restitution``.

    >>> import demcal as dc
    >>> s = dc.Material("seed", density=1058, youngs_modulus=52e6, poisson_ratio=0.25)
    >>> al = dc.Material("al", density=2780, youngs_modulus=26e9, poisson_ratio=0.33)
    >>> r = run(s, al, particle_wall=dict(restitution=0.5, static_friction=0.3),
    ...         params=Drop(height=0.05))
    >>> abs(r.responses["rebound_height"] / 0.05 - 0.25) < 0.01
    True
    """
    params = Drop() if params is None else params
    if not isinstance(params, Drop):
        raise bad_value("params", params, "a Drop")
    return run_replicates(_one, replicates, seed, particle=particle, wall=wall,
                          particle_wall=particle_wall, params=params, profile=profile,
                          threads=threads, time_step_fraction=time_step_fraction)
