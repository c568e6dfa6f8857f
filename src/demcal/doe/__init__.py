"""Designed experiments: factors, coding, screening, response-surface and space-filling designs.

Knows nothing about DEM.
"""

from demcal.doe.design import Design, read_design_csv
from demcal.doe.factors import Factor, FactorSpace, parse_factor
from demcal.doe.path import best_step, path_from_model, relative_error, steepest_path
from demcal.doe.response_surface import box_behnken, central_composite
from demcal.doe.screening import fold_over, fractional_factorial, full_factorial, plackett_burman
from demcal.doe.space_filling import latin_hypercube, sobol

__all__ = [
    "Design",
    "Factor",
    "FactorSpace",
    "best_step",
    "box_behnken",
    "central_composite",
    "fold_over",
    "fractional_factorial",
    "full_factorial",
    "latin_hypercube",
    "parse_factor",
    "path_from_model",
    "plackett_burman",
    "read_design_csv",
    "relative_error",
    "sobol",
    "steepest_path",
]
