"""demcal — calibrate DEM parameters of agricultural granular materials, end to end.

The facade loads the public names lazily so that ``import demcal`` stays fast and never
compiles a kernel.

>>> import demcal as dc
>>> dc.Material("rapeseed", density=1058.0, youngs_modulus=52e6, poisson_ratio=0.25).name
'rapeseed'
"""

from __future__ import annotations

import importlib

from demcal._version import __version__

# public name -> module that defines it (one canonical path per name)
_LAZY = {
    "Material": "demcal.materials.params",
    "Interaction": "demcal.materials.params",
    "Scene": "demcal.scene.scene",
    "Simulation": "demcal.engine.simulation",
    "State": "demcal.engine.state",
    "Motion": "demcal.geometry.motion",
    "FixedSize": "demcal.particles.distributions",
    "NormalSize": "demcal.particles.distributions",
    "LogNormalSize": "demcal.particles.distributions",
    "MeasuredSize": "demcal.particles.distributions",
    "BoxRegion": "demcal.particles.factory",
    "CylinderRegion": "demcal.particles.factory",
    "ParticleFactory": "demcal.particles.factory",
    "ClumpTemplate": "demcal.particles.shapes",
}

__all__ = ["__version__", *sorted(_LAZY)]


def __getattr__(name: str):
    try:
        module = _LAZY[name]
    except KeyError:
        raise AttributeError(f"module 'demcal' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__():
    return __all__
