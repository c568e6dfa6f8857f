"""Pieces every virtual experiment shares: run profiles, pair parameters, rest criterion."""

from __future__ import annotations

import math
import time as _time
from dataclasses import dataclass

import numpy as np

from demcal.core.errors import bad_value
from demcal.materials import schema
from demcal.materials.params import Interaction, Material

__all__ = ["FULL", "PROFILES", "QUICK", "Profile", "RestMonitor", "as_interaction", "clump_reach", "get_profile",
           "rms_speed", "soften"]


@dataclass(frozen=True)
class Profile:
    """How faithfully an experiment is run.

    stiffness_factor multiplies the particle materials' elastic moduli (walls keep theirs):
    the Rayleigh time step grows as 1/sqrt(factor), so 0.1 makes a run ~3.2x cheaper.
    Bulk responses of quasi-static piles are insensitive to stiffness over this range
    (physics.md, and the quick-vs-full benchmark in benchmarks/bench_experiments.py).
    lift_speed_factor multiplies the lifted-cylinder speed (1 keeps the paper's 0.01 m/s);
    the pile angle depends strongly on it (lifted_cylinder's notes), so keep 1 for numbers.
    """

    name: str
    stiffness_factor: float = 1.0
    lift_speed_factor: float = 1.0

    def __post_init__(self):
        if not (0 < self.stiffness_factor <= 1):
            raise bad_value("Profile.stiffness_factor", self.stiffness_factor, "0 < factor <= 1")
        if not (self.lift_speed_factor > 0 and math.isfinite(self.lift_speed_factor)):
            raise bad_value("Profile.lift_speed_factor", self.lift_speed_factor, "factor > 0")


FULL = Profile("full")
QUICK = Profile("quick", stiffness_factor=0.1)
PROFILES = {"full": FULL, "quick": QUICK}


def get_profile(profile: str | Profile) -> Profile:
    """A :class:`Profile` from its name ("full", "quick") or itself."""
    if isinstance(profile, Profile):
        return profile
    if profile not in PROFILES:
        raise bad_value("profile", profile, f"one of {sorted(PROFILES)} or a Profile")
    return PROFILES[profile]


def soften(material: Material, factor: float) -> Material:
    """``material`` with its Young's modulus scaled by ``factor`` (Poisson ratio kept)."""
    if factor == 1.0:
        return material
    return material.with_values(youngs_modulus=material.youngs_modulus * factor)


def run_timings(watch, sim) -> dict:
    """Phase times of a Stopwatch plus the simulation's work: steps, particle-steps/s, dt."""
    stats = sim.stats
    return dict(watch.times, wall_time_s=stats["wall_time_s"], steps=stats["steps"],
                particle_steps=stats["particle_steps"], particle_steps_per_s=stats["particle_steps_per_s"],
                time_step_s=sim.time_step, simulated_time_s=sim.time)


def interaction_fields(it: Interaction) -> dict:
    """The keyword arguments of ``Scene.interaction`` for an Interaction (cohesion included).

    >>> interaction_fields(Interaction(0.3, 0.5, 0.1))["static_friction"]
    0.5
    """
    return it.as_dict()


def as_interaction(name: str, value) -> Interaction:
    """An :class:`Interaction` from itself or a dict of its fields."""
    if isinstance(value, Interaction):
        return value
    if isinstance(value, dict):
        try:
            return Interaction(**value)
        except TypeError as exc:
            raise bad_value(name, value, "a dict of the pair fields " + ", ".join(schema.PAIR)) from exc
    raise bad_value(name, value, "an Interaction or a dict of its fields")


def clump_reach(template) -> float:
    """Radius (m) of the sphere about its centre of mass that holds a clump template whole."""
    props = template.mass_properties(1.0)
    return float(np.max(np.linalg.norm(props.offsets, axis=1) + props.radii))


def rms_speed(sim) -> float:
    """Speed (m/s) whose kinetic energy, with the total mass, equals the total (trans. + rot.)."""
    s = sim.state()
    if s.count == 0:
        return 0.0
    # a clump's rows each carry the whole body's mass: count free spheres and bodies once each
    free = np.ones(s.count, bool) if s.body_ids is None else s.body_ids < 0
    total = float(np.sum(s.masses[free]))
    if s.bodies is not None and len(s.bodies["masses"]):
        total += float(np.sum(s.bodies["masses"]))
    return math.sqrt(2.0 * s.kinetic_energy() / total)


#: added to a "not at rest" flag under rolling_model "standard" (measured: benchmarks/README.md, the
#: incline table; examples/alfalfa/README.md, "Type A and the resting heap")
TYPE_A_CREEP_HINT = ("under rolling_model 'standard' (type A as documented) a static pile creeps: the torque "
                     "flips with the spin every step and cannot hold a grain still. If a longer time limit does "
                     "not bring it to rest, use 'standard_limited' (the same torque with its static limit)")


class RestMonitor:
    """Callback that stops a run once the rms speed stays below ``speed`` for ``hold`` checks.

    One quiet check is not enough: a pile passes through a still moment between an avalanche's
    start and its run-out; requiring ``hold`` consecutive quiet checks avoids stopping there.
    ``extra(sim)`` may add a condition that must also hold (e.g. factories done).
    """

    def __init__(self, speed: float, hold: int = 3, extra=None):
        self.speed, self.hold, self.extra = float(speed), int(hold), extra
        self.quiet = 0
        self.last = math.inf
        self.at_rest = False

    def __call__(self, sim) -> bool:
        self.last = rms_speed(sim)
        ok = self.last < self.speed and (self.extra is None or self.extra(sim))
        self.quiet = self.quiet + 1 if ok else 0
        self.at_rest = self.quiet >= self.hold
        return self.at_rest


class Stopwatch:
    """Wall time of named stages."""

    def __init__(self):
        self.times: dict[str, float] = {}
        self._t0 = _time.perf_counter()

    def lap(self, name: str) -> None:
        t = _time.perf_counter()
        self.times[name + "_s"] = t - self._t0
        self._t0 = t
