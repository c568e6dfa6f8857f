"""Response-surface analysis: fits, Design-Expert ANOVA, screening, reduction, optimisation.

Knows nothing about DEM.
"""

from demcal.rsm.equation import Equation, Polynomial
from demcal.rsm.fit import fit_response_surface
from demcal.rsm.reduce import backward_elimination, refit
from demcal.rsm.results import ResponseSurface

__all__ = [
    "Equation",
    "Polynomial",
    "ResponseSurface",
    "backward_elimination",
    "fit_response_surface",
    "refit",
]
