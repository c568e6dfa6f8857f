"""Response-surface designs: Box-Behnken and central composite.

Box-Behnken for 3-5 factors comes from pyDOE3 ``bbdesign`` (all factor pairs). For 6 and 7
factors pyDOE3 also uses all pairs (60 and 84 runs), which is not Box & Behnken's published
design; those two are written by hand from the 1960 tables (48 and 56 runs, the ones
Design-Expert gives).
"""

from __future__ import annotations

import itertools

import numpy as np
import pyDOE3

from demcal.core.errors import bad_value
from demcal.doe.design import Design
from demcal.doe.factors import Factor, FactorSpace
from demcal.doe.screening import as_space

__all__ = ["box_behnken", "central_composite", "DEFAULT_BBD_CENTRES"]

# Box & Behnken (1960), Technometrics 2(4), Table 1: factor sets (1-based) varied at +-1 together.
_BB_BLOCKS = {
    6: [(1, 2, 4), (2, 3, 5), (3, 4, 6), (1, 4, 5), (2, 5, 6), (1, 3, 6)],
    7: [(4, 5, 6), (1, 6, 7), (2, 5, 7), (1, 2, 4), (3, 4, 7), (1, 3, 5), (2, 3, 6)],
}
DEFAULT_BBD_CENTRES = {3: 5, 4: 5, 5: 6, 6: 6, 7: 6}  # Design-Expert's defaults


def _bb_blocks(k: int) -> np.ndarray:
    rows = []
    for block in _BB_BLOCKS[k]:
        for signs in itertools.product((-1.0, 1.0), repeat=len(block)):
            r = np.zeros(k)
            r[[i - 1 for i in block]] = signs
            rows.append(r)
    return np.array(rows)


def box_behnken(factors, *, centre_points: int | None = None) -> Design:
    """Box-Behnken design for 3-7 factors; ``centre_points`` defaults to Design-Expert's.

    >>> box_behnken(4, centre_points=5).n_runs   # seed 002: 24 + 5
    29
    """
    space = as_space(factors)
    k = len(space)
    if not 3 <= k <= 7:
        raise bad_value("number of factors", k, "3 to 7 for Box-Behnken")
    n0 = DEFAULT_BBD_CENTRES[k] if centre_points is None else centre_points
    if n0 < 0:
        raise bad_value("centre_points", n0, "an integer >= 0")
    m = _bb_blocks(k) if k in _BB_BLOCKS else pyDOE3.bbdesign(k, center=0)
    return Design(space, m, ("edge",) * len(m), "box-behnken").with_centre_points(n0)


_CCD_KINDS = {"rotatable": "ccc", "face-centred": "ccf", "inscribed": "cci"}


def central_composite(
    factors, *, kind: str = "rotatable", centre_points: int | None = None, levels: str = "factorial"
) -> Design:
    """Central composite design on a full 2^k factorial (pyDOE3 ``ccdesign``).

    kind: "rotatable" (axial at alpha = (2^k)^(1/4), 5 levels), "face-centred" (alpha = 1) or
    "inscribed" (axial at +-1, factorial shrunk to +-1/alpha).
    levels: "factorial" when each factor's low/high are the factorial +-1 levels; "axial" when
    they are the extreme (+-alpha) levels, as papers often state their ranges; the coding is then
    rescaled so that low/high sit at -+alpha and Factor.low/high are the +-1 levels.

    >>> d = central_composite({"A": (0.43, 0.57), "B": (0.091, 0.107)}, levels="axial")
    >>> round(d.space["A"].high, 4), d.n_runs
    (0.5495, 13)
    """
    space = as_space(factors)
    k = len(space)
    if kind not in _CCD_KINDS:
        raise bad_value("kind", kind, f"one of {', '.join(_CCD_KINDS)}")
    if k < 2 or k > 8:
        raise bad_value("number of factors", k, "2 to 8 for a central composite design")
    n0 = ({2: 5, 3: 6, 4: 6, 5: 6}.get(k, 6)) if centre_points is None else centre_points
    if n0 < 0:
        raise bad_value("centre_points", n0, "an integer >= 0")
    m = pyDOE3.ccdesign(k, center=(0, 0), alpha="rotatable", face=_CCD_KINDS[kind])
    alpha = float(np.max(np.abs(m)))
    nf = 2**k
    types = ("factorial",) * nf + ("axial",) * (2 * k)
    if levels == "axial":
        a = 1.0 if kind == "inscribed" else alpha
        space = FactorSpace(
            Factor(f.name, f.centre - f.half_range / a, f.centre + f.half_range / a, f.unit)
            for f in space
        )
    elif levels != "factorial":
        raise bad_value("levels", levels, "'factorial' or 'axial'")
    axial = alpha if kind != "inscribed" else 1.0
    d = Design(space, m, types, f"central-composite-{kind}", info={"alpha": axial})
    return d.with_centre_points(n0)
