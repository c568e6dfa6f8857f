"""Layer 4: the DEM solver. The only package that imports numba."""

from demcal.engine.simulation import Simulation
from demcal.engine.state import State

__all__ = ["Simulation", "State"]
