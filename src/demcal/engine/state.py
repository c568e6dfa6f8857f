"""The state of a simulation at one time, as plain numpy arrays (copies)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class State:
    """Particle state at ``time`` (s). Arrays are (n, 3) or (n,), SI units.

    ids are persistent particle ids (stable across removals and insertions).
    """

    time: float
    positions: np.ndarray
    velocities: np.ndarray
    angular_velocities: np.ndarray
    radii: np.ndarray
    masses: np.ndarray
    material_ids: np.ndarray
    ids: np.ndarray
    forces: np.ndarray
    torques: np.ndarray
    contacts: np.ndarray  # per particle: number of contacts (particles and walls)
    body_ids: np.ndarray | None = None  # per sphere: clump index, -1 for a free sphere
    bodies: dict | None = None  # rigid clumps (see Simulation.bodies)

    @property
    def count(self) -> int:
        return int(len(self.radii))

    def kinetic_energy_parts(self) -> tuple[float, float]:
        """(translational, rotational) kinetic energy (J): free spheres plus rigid clumps."""
        free = np.ones(self.count, bool) if self.body_ids is None else self.body_ids < 0
        m, r = self.masses[free], self.radii[free]
        trans = 0.5 * float(np.sum(m * np.sum(self.velocities[free] ** 2, axis=1)))
        rot = 0.5 * float(np.sum(0.4 * m * r**2 * np.sum(self.angular_velocities[free] ** 2, axis=1)))
        b = self.bodies
        if b is not None and len(b["masses"]):
            from demcal.particles.shapes import quaternion_to_matrix

            trans += 0.5 * float(np.sum(b["masses"] * np.sum(b["velocities"] ** 2, axis=1)))
            wb = np.einsum("nji,nj->ni", quaternion_to_matrix(b["orientations"]), b["angular_velocities"])
            rot += 0.5 * float(np.sum(b["principal_inertia"] * wb**2))
        return trans, rot

    def kinetic_energy(self) -> float:
        """Translational plus rotational kinetic energy (J)."""
        return sum(self.kinetic_energy_parts())
