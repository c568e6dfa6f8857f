"""Two-level designs: Plackett-Burman, full and fractional factorials, fold-over.

Plackett-Burman is written by hand from the published generator rows (Plackett & Burman
1946, the rows Design-Expert uses): pyDOE3's ``pbdesign`` builds N=24 by doubling N=12 instead
of from the N=24 generator, cannot give 20 runs for fewer than 16 factors, and orders its
columns differently from the published tables (seed 001 Table 2 follows the generator).
"""

from __future__ import annotations

import string
from collections.abc import Iterable, Mapping

import numpy as np
import pyDOE3

from demcal.core.errors import ConfigError, bad_value
from demcal.doe.design import Design
from demcal.doe.factors import Factor, FactorSpace

__all__ = [
    "as_space",
    "fold_over",
    "fractional_factorial",
    "full_factorial",
    "plackett_burman",
    "PB_GENERATORS",
]

# First row of each cyclic Plackett-Burman design; later rows are right shifts, last row all -.
PB_GENERATORS: dict[int, str] = {
    12: "++-+++---+-",
    20: "++--++++-+-+----++-",
    24: "+++++-+-++--++--+-+----",
}


def as_space(factors) -> FactorSpace:
    """Accept a FactorSpace, Factors, ``{name: (low, high)}`` or a factor count."""
    if isinstance(factors, FactorSpace):
        return factors
    if isinstance(factors, int):
        if factors < 1:
            raise bad_value("number of factors", factors, "an integer >= 1")
        names = list(string.ascii_uppercase) + [f"X{i}" for i in range(27, factors + 1)]
        return FactorSpace(Factor(names[i], -1.0, 1.0) for i in range(factors))
    if isinstance(factors, Mapping):
        return FactorSpace(Factor(n, float(lo), float(hi)) for n, (lo, hi) in factors.items())
    if isinstance(factors, Iterable):
        return FactorSpace(factors)
    raise bad_value("factors", factors, "a FactorSpace, Factors, {name: (low, high)} or a count")


def plackett_burman_matrix(n_runs: int) -> np.ndarray:
    """The full (n_runs, n_runs-1) +-1 Plackett-Burman matrix from its generator row."""
    if n_runs not in PB_GENERATORS:
        raise bad_value("n_runs", n_runs, f"one of {sorted(PB_GENERATORS)}")
    row = np.array([1.0 if c == "+" else -1.0 for c in PB_GENERATORS[n_runs]])
    rows = [np.roll(row, i) for i in range(n_runs - 1)]
    return np.vstack(rows + [-np.ones(n_runs - 1)])


def plackett_burman(factors, *, n_runs: int | None = None, centre_points: int = 0) -> Design:
    """Plackett-Burman screening design; unused columns are kept as dummy (error) columns.

    ``n_runs`` defaults to the smallest of 12, 20, 24 with room for every factor.

    >>> d = plackett_burman({"A": (0.3, 0.5), "B": (5, 15)}, centre_points=1)
    >>> d.n_runs, d.dummy.shape[1]
    (13, 9)
    """
    space = as_space(factors)
    k = len(space)
    if n_runs is None:
        fits = [n for n in sorted(PB_GENERATORS) if n - 1 >= k]
        if not fits:
            raise bad_value("number of factors", k, "at most 23 for Plackett-Burman")
        n_runs = fits[0]
    if k > n_runs - 1:
        raise bad_value("number of factors", k, f"at most {n_runs - 1} for {n_runs} runs")
    m = plackett_burman_matrix(n_runs)
    d = Design(
        space,
        m[:, :k],
        ("factorial",) * n_runs,
        "plackett-burman",
        dummy=m[:, k:],
        info={"n_runs": n_runs},
    )
    return d.with_centre_points(centre_points)


def fold_over(design: Design) -> Design:
    """Append the mirror image (all signs reversed) of the non-centre runs.

    A full fold-over frees main effects from two-factor interactions.
    """
    keep = np.array([p != "centre" for p in design.point_type])
    centres = int((~keep).sum())
    base = Design(
        design.space,
        np.vstack([design.coded[keep], -design.coded[keep]]),
        tuple(p for p in design.point_type if p != "centre") * 2,
        design.kind + "+fold-over",
        dummy=np.vstack([design.dummy[keep], -design.dummy[keep]]),
        info=dict(design.info, fold_over=True),
    )
    return base.with_centre_points(centres)


def full_factorial(factors, *, centre_points: int = 0) -> Design:
    """Two-level full factorial (2^k runs, pyDOE3 ``ff2n``) plus centre points."""
    space = as_space(factors)
    if len(space) > 12:
        raise bad_value("number of factors", len(space), "at most 12 for a full factorial")
    m = pyDOE3.ff2n(len(space))
    return Design(space, m, ("factorial",) * len(m), "full-factorial").with_centre_points(
        centre_points
    )


def fractional_factorial(factors, generators: str, *, centre_points: int = 0) -> Design:
    """Two-level fractional factorial from generator words, e.g. ``"a b c abc"`` (2^(4-1)).

    One word per factor; pyDOE3 ``fracfact`` builds it.

    >>> fractional_factorial(4, "a b c abc").n_runs
    8
    """
    space = as_space(factors)
    words = generators.split()
    if len(words) != len(space):
        raise ConfigError(
            f"generators {generators!r} give {len(words)} columns "
            f"but there are {len(space)} factors"
        )
    try:
        m = pyDOE3.fracfact(generators)
    except Exception as exc:  # pyDOE3 raises bare ValueError/AssertionError on bad words
        raise bad_value("generators", generators, f"letters a..z per base factor ({exc})") from None
    if np.linalg.matrix_rank(m) < len(space):
        raise ConfigError(f"generators {generators!r} repeat a column; factors would be aliased")
    return Design(
        space, m, ("factorial",) * len(m), "fractional-factorial", info={"generators": generators}
    ).with_centre_points(centre_points)
