"""Response-surface analysis: fits, Design-Expert ANOVA, screening, reduction, optimisation.

Knows nothing about DEM.
"""

from demcal.rsm.calibration import CalibrationCurve, fit_calibration_curve
from demcal.rsm.desirability import Goal
from demcal.rsm.equation import Equation, Polynomial
from demcal.rsm.fit import fit_response_surface
from demcal.rsm.optimize import Solution, UnreachableTargetWarning, optimize, solve_for
from demcal.rsm.reduce import backward_elimination, refit
from demcal.rsm.results import ResponseSurface
from demcal.rsm.screening import ScreeningResult, screen_effects

__all__ = [
    "CalibrationCurve",
    "Equation",
    "Goal",
    "Polynomial",
    "ResponseSurface",
    "ScreeningResult",
    "Solution",
    "UnreachableTargetWarning",
    "backward_elimination",
    "fit_calibration_curve",
    "fit_response_surface",
    "optimize",
    "refit",
    "screen_effects",
    "solve_for",
]
