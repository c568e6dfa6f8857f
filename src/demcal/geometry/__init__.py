"""Layer 3: walls (primitive surfaces) and their prescribed motion."""

from demcal.geometry.motion import Motion
from demcal.geometry.primitives import Disc, Frustum, Plane, Plate, Wall, WallKind

__all__ = ["Motion", "Wall", "WallKind", "Plane", "Plate", "Frustum", "Disc"]
