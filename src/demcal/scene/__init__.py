"""Layer between geometry/particles and the engine: a backend-neutral description of one run."""

from demcal.scene.scene import Scene, WallGroup

__all__ = ["Scene", "WallGroup"]
