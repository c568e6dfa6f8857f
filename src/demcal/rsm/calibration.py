"""One-factor calibration curves: polynomial fit and inversion (seed 001 Eq. 9-11).

A parameter is swept in simulation, the response (rebound height, tilt angle, rolling
distance) is fitted as a polynomial of the parameter in actual units, and the measured value is
put into the inverse.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from demcal.core.errors import ConfigError, bad_value

__all__ = ["CalibrationCurve", "fit_calibration_curve"]


@dataclass(frozen=True)
class CalibrationCurve:
    """y = sum c_j x^j, coefficients highest power first (as ``numpy.polyfit``)."""

    coefficients: tuple[float, ...]
    x_range: tuple[float, float]
    r_squared: float

    def __call__(self, x):
        return np.polyval(self.coefficients, x)

    def invert(self, y: float, *, within: tuple[float, float] | None = None) -> float:
        """The x in ``within`` (default the fitted x range) where the curve equals ``y``.

        Raises ConfigError when no root lies in range, or when several do.
        """
        a, b = within if within is not None else self.x_range
        c = np.array(self.coefficients, dtype=float)
        c[-1] -= y
        roots = np.roots(c)
        real = roots[np.abs(roots.imag) < 1e-9 * max(1.0, np.abs(roots).max())].real
        tol = 1e-9 * (b - a)
        inside = sorted({float(r) for r in real if a - tol <= r <= b + tol})
        if not inside:
            ys = self(np.linspace(a, b, 201))
            raise ConfigError(
                f"measured value {y:g} is not reached for x in [{a:g}, {b:g}]; the curve spans "
                f"{ys.min():.4g} .. {ys.max():.4g} there"
            )
        if len(inside) > 1:
            raise ConfigError(f"measured value {y:g} is reached at several x {inside}; narrow `within`")
        return inside[0]

    def to_text(self, x: str = "x", y: str = "y") -> str:
        deg = len(self.coefficients) - 1
        parts = [f"{c:+.6g}" + (f"*{x}^{deg - i}" if deg - i > 1 else (f"*{x}" if deg - i else ""))
                 for i, c in enumerate(self.coefficients)]
        return f"{y} = " + " ".join(parts)


def fit_calibration_curve(x, y, degree: int = 2) -> CalibrationCurve:
    """Least-squares polynomial of ``degree`` through (x, y).

    >>> c = fit_calibration_curve([0, 1, 2, 3], [1, 2, 5, 10])
    >>> round(c.invert(5.0), 6)
    2.0
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.shape != y.shape or x.ndim != 1:
        raise ConfigError(f"x and y must be 1-D of the same length, got {x.shape} and {y.shape}")
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        raise ConfigError("calibration data contain missing or non-finite values")
    if degree < 1:
        raise bad_value("degree", degree, "an integer >= 1")
    if np.unique(x).size <= degree:
        raise ConfigError(f"{np.unique(x).size} distinct x values cannot fit a degree-{degree} curve")
    coef = np.polyfit(x, y, degree)
    resid = y - np.polyval(coef, x)
    sst = float(((y - y.mean()) ** 2).sum())
    r2 = 1.0 - float(resid @ resid) / sst if sst > 0 else 1.0
    return CalibrationCurve(tuple(float(c) for c in coef), (float(x.min()), float(x.max())), r2)
