"""A compliant bristle brush: rows of hinged flaps whose stiffness is the bristles' bending.

Model (documented, not fitted). A row of nylon bristles packed side by side is cut across the
track into segments of ``segment_width``; each segment is a thin rigid flap (a two-facet mesh
part) hinged on the line of the bristles' roots, ``free_length`` above their tips. Its rotation
theta about the hinge obeys

    I theta'' = tau - k_theta theta - c theta'

* tau: the seeds' torque on the flap about the hinge, read from the engine's wall loads each
  step (friction along the flap has no moment about the hinge, the normal force does);
* k_theta = k_tip L^2 with k_tip = n_b 3 E I_b / L^3, the cantilever tip stiffness of the
  flap's n_b bristles (E the bristle Young's modulus, I_b = pi d^4 / 64, L the free length):
  the flap's tip moves against a seed exactly as the bristles' tips do for small deflections
  (a rigid-link approximation of the bent shape; a contact 1-2 mm above the tips sees a
  stiffness (L/l)^2 of k_tip instead of the cantilever's (L/l)^3);
* n_b = packing x segment_width x row_depth / (pi d^2 / 4): the bristles in the flap's slab;
* I = n_b m_b L^2 / 3, the bristles' own inertia as rigid rods about their roots
  (m_b = rho pi d^2 / 4 L);
* c = 2 zeta sqrt(k_theta I), ``damping_ratio`` zeta an assumption (bristle-bristle friction
  and air in a tuft; no paper gives it).

The engine moves each flap as a kinematic mesh part; this module integrates theta between
steps (semi-implicit Euler, implicit in the spring and damper) and sets the flap's angular
velocity for the next step (``Simulation.part_index`` / ``part_loads`` / ``set_spin``: the
small engine hooks this needs, cheap enough for every step). The coupling lags the contact
force by one step: stable while the flap's inertia is not far below a seed's mass (the run
reports the ratio, ``details["brush"]["flap_to_seed_mass"]``: ~0.5 by default). The tip
swings at most ``max_angle`` (a bristle bent further is a different problem). What this is
not: it has no bristle-bristle contact, one flap stands for n_b bristles that bend together,
and the tips cannot splay sideways around a seed.

>>> b = BristleBrush()
>>> round(b.tip_stiffness(0.5e-3, 1.0e-3), 2)          # N/m, one 0.5 mm x 1 mm flap
3.26
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from demcal.core.errors import bad_value

__all__ = ["BristleBrush", "FlapBrush"]


@dataclass(frozen=True)
class BristleBrush:
    """Bristle properties (SI units). Defaults: an ASSUMED nylon 6/6 brush (the papers name
    only "nylon"): E 3.0 GPa (dry nylon 6/6, 2.5-3.5 GPa), density 1140 kg/m^3, 0.2 mm
    bristles, 12 mm free length, half the cross-section filled with bristles."""

    modulus: float = 3.0e9
    bristle_diameter: float = 0.2e-3
    free_length: float = 12e-3
    density: float = 1140.0
    packing: float = 0.5
    damping_ratio: float = 0.2
    segment_width: float = 0.5e-3
    max_angle: float = 60.0

    def __post_init__(self):
        for name in ("modulus", "bristle_diameter", "free_length", "density", "segment_width"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise bad_value(f"brush.{name}", v, f"{name} > 0 (SI units)")
        if not 0 < self.packing <= 0.9069:
            raise bad_value("brush.packing", self.packing, "0 < packing <= 0.907 (hexagonal packing of bristles)")
        if not 0 <= self.damping_ratio <= 2:
            raise bad_value("brush.damping_ratio", self.damping_ratio, "0 <= damping_ratio <= 2")
        if not 0 < self.max_angle < 90:
            raise bad_value("brush.max_angle", self.max_angle, "0 < max_angle < 90 deg")

    def bristles(self, width: float, depth: float) -> float:
        """Number of bristles (fractional) in a flap of ``width`` x ``depth`` (m)."""
        return self.packing * width * depth / (math.pi * self.bristle_diameter**2 / 4)

    def tip_stiffness(self, width: float, depth: float) -> float:
        """Cantilever tip stiffness (N/m) of a flap's bristles: n_b 3 E I / L^3."""
        i_b = math.pi * self.bristle_diameter**4 / 64
        return self.bristles(width, depth) * 3 * self.modulus * i_b / self.free_length**3

    def inertia(self, width: float, depth: float) -> float:
        """Moment of inertia (kg m^2) of a flap's bristles about their roots (rigid rods)."""
        m_b = self.density * math.pi * self.bristle_diameter**2 / 4 * self.free_length
        return self.bristles(width, depth) * m_b * self.free_length**2 / 3


@njit(cache=True)
def _hinge_step(loads, axes, theta, omega, dt, inertia, k, c, max_theta):
    """Advance every flap's hinge angle ``theta`` and rate ``omega`` (in place) by ``dt`` under the
    seeds' torque (``loads[:, 3:6]`` along ``axes``): I w' = tau - k theta - c w, implicit in the
    spring and damper, theta clipped to +-max_theta; returns the largest |theta| (rad)."""
    inv = dt / inertia
    seen = 0.0
    for i in range(theta.shape[0]):
        tau = loads[i, 3] * axes[i, 0] + loads[i, 4] * axes[i, 1] + loads[i, 5] * axes[i, 2]
        w = (omega[i] + inv * (tau - k * theta[i])) / (1.0 + inv * c + inv * dt * k)
        th = min(max(theta[i] + dt * w, -max_theta), max_theta)
        omega[i] = (th - theta[i]) / dt
        theta[i] = th
        seen = max(seen, abs(th))
    return seen


class FlapBrush:
    """The flaps of one brush in a scene and their hinge dynamics (a ``Simulation.run`` callback).

    flaps: one dict per flap with ``name`` (its mesh part), ``axis`` (unit hinge axis) and
    ``point`` (a point of the hinge line), all in the world frame, and ``group`` (its wall group,
    whose motion turns about that hinge); every flap has the same
    ``width`` x ``depth`` (m) of bristles.
    """

    def __init__(self, bristles: BristleBrush, flaps: list[dict], width: float, depth: float):
        self.bristles, self.flaps = bristles, flaps
        self.groups = [f["group"] for f in flaps]
        self.axes = np.array([f["axis"] for f in flaps], dtype=float).reshape(-1, 3)
        L = bristles.free_length
        self.k = bristles.tip_stiffness(width, depth) * L * L
        self.inertia = bristles.inertia(width, depth)
        self.c = 2 * bristles.damping_ratio * math.sqrt(self.k * self.inertia)
        self.theta = np.zeros(len(flaps))
        self.omega = np.zeros(len(flaps))
        self.max_theta = math.radians(bristles.max_angle)
        self.max_seen = 0.0
        self._t = None
        self._index = None

    @property
    def natural_frequency(self) -> float:
        """Free flap's natural angular frequency (rad/s)."""
        return math.sqrt(self.k / self.inertia)

    def mass_ratio(self, seed_mass: float) -> float:
        """Flap's effective mass at its tip (I / L^2) over a seed's mass."""
        return self.inertia / self.bristles.free_length**2 / seed_mass

    def __call__(self, sim) -> None:
        """Advance every flap by the time since the last call and set its rotation rate."""
        t = sim.time
        if self._t is None or t <= self._t:
            self._t = t
            return
        dt, self._t = t - self._t, t
        if self._index is None:
            self._index = sim.part_index(self.groups)
        # one compiled call instead of ~15 numpy calls: this runs every time step (~45 -> ~10 us)
        seen = _hinge_step(sim.part_loads(self._index), self.axes, self.theta, self.omega, dt, self.inertia,
                           self.k, self.c, self.max_theta)
        sim.set_spin(self._index, self.omega)
        self.max_seen = max(self.max_seen, seen)

    def summary(self) -> dict:
        b = self.bristles
        return {"model": "compliant: hinged flaps, cantilever bending stiffness of nylon bristles",
                "flaps": len(self.flaps), "tip_stiffness_N_per_m": self.k / b.free_length**2,
                "natural_frequency_Hz": self.natural_frequency / (2 * math.pi),
                "largest_deflection_deg": math.degrees(self.max_seen),
                "bristle_modulus_Pa": b.modulus, "bristle_diameter_m": b.bristle_diameter,
                "free_length_m": b.free_length, "packing": b.packing, "damping_ratio": b.damping_ratio}
