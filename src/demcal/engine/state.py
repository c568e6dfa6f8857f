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

    @property
    def count(self) -> int:
        return int(len(self.radii))

    def kinetic_energy(self) -> float:
        """Translational plus rotational kinetic energy (J)."""
        trans = 0.5 * float(np.sum(self.masses * np.sum(self.velocities**2, axis=1)))
        inertia = 0.4 * self.masses * self.radii**2
        rot = 0.5 * float(np.sum(inertia * np.sum(self.angular_velocities**2, axis=1)))
        return trans + rot
