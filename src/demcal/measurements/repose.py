"""Profile -> line -> angle: the one angle-of-repose fit used for photos and simulated piles.

A pile flank is given as points ``(x, z)``: ``x`` the horizontal distance from the pile axis
(any length unit; the sign is ignored, ``|x|`` is used so either flank can be passed as is),
``z`` the height of the free surface there (same unit). The top and the toe of the pile are
rounded and spread, so a set fraction of the pile's height range is removed at each end
before a straight line ``z = slope * |x| + intercept`` is fitted (ordinary least squares as
in the papers' MATLAB scripts, or a Huber-weighted robust fit). The angle of repose is
``atan(|slope|)``.

Both the photo pipeline (:mod:`demcal.imaging.angle`) and the virtual lifting-cylinder test
call :func:`fit_flank`, so a measured and a simulated pile are reduced the same way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from demcal.core.errors import MeasurementError

#: Fewest points a flank fit accepts after the top and toe are removed.
MIN_POINTS = 5

__all__ = ["MIN_POINTS", "FlankFit", "ReposeFit", "fit_flank", "repose_from_profiles"]


@dataclass(frozen=True)
class FlankFit:
    """A straight line fitted to one flank of a pile.

    angle_deg: angle of repose of this flank, degrees, ``atan(|slope|)``.
    slope, intercept: the line ``z = slope * |x| + intercept`` (negative slope for a pile).
    residual_rms: root-mean-square vertical residual of the fitted points (unit of ``z``).
    n_points: points used after exclusion.
    x_range, z_range: (min, max) of ``|x|`` and ``z`` over the points used.
    """

    angle_deg: float
    slope: float
    intercept: float
    residual_rms: float
    n_points: int
    x_range: tuple[float, float]
    z_range: tuple[float, float]

    def to_dict(self) -> dict:
        """Plain JSON-ready values."""
        return {
            "angle_deg": self.angle_deg,
            "slope": self.slope,
            "intercept": self.intercept,
            "residual_rms": self.residual_rms,
            "n_points": self.n_points,
            "x_range": list(self.x_range),
            "z_range": list(self.z_range),
        }


@dataclass(frozen=True)
class ReposeFit:
    """Both flanks of one pile and their mean angle (degrees)."""

    left: FlankFit
    right: FlankFit

    @property
    def left_deg(self) -> float:
        return self.left.angle_deg

    @property
    def right_deg(self) -> float:
        return self.right.angle_deg

    @property
    def angle_deg(self) -> float:
        """Mean of the left and right flank angles, as the papers report."""
        return 0.5 * (self.left.angle_deg + self.right.angle_deg)

    def to_dict(self) -> dict:
        return {
            "left_deg": self.left_deg,
            "right_deg": self.right_deg,
            "angle_deg": self.angle_deg,
            "left": self.left.to_dict(),
            "right": self.right.to_dict(),
        }


def _check_fraction(name: str, value: float) -> float:
    v = float(value)
    if not (math.isfinite(v) and 0.0 <= v < 1.0):
        raise MeasurementError(f"{name} = {value!r} is not allowed: expected 0 <= {name} < 1")
    return v


def _huber_line(
    x: np.ndarray, z: np.ndarray, slope: float, intercept: float
) -> tuple[float, float]:
    # Iteratively reweighted least squares with Huber weights; the scale is the MAD of the
    # residuals, so a few stray grains or a shadow do not pull the line.
    for _ in range(50):
        r = z - (slope * x + intercept)
        s = 1.4826 * np.median(np.abs(r - np.median(r)))
        if s <= 1e-12 * max(1.0, float(np.ptp(z))):
            break
        k = 1.345 * s
        w = np.where(np.abs(r) <= k, 1.0, k / np.maximum(np.abs(r), 1e-300))
        sw = np.sqrt(w)
        A = np.column_stack([x * sw, sw])
        (new_slope, new_intercept), *_ = np.linalg.lstsq(A, z * sw, rcond=None)
        done = abs(new_slope - slope) <= 1e-10 * max(1.0, abs(slope))
        slope, intercept = float(new_slope), float(new_intercept)
        if done:
            break
    return slope, intercept


def fit_flank(
    x,
    z,
    *,
    exclude_top: float = 0.1,
    exclude_toe: float = 0.1,
    robust: bool = False,
) -> FlankFit:
    """Fit a straight line to one pile flank and return its angle of repose.

    Parameters
    ----------
    x : array_like, shape (n,)
        Horizontal distance from the pile axis (m, mm or px; the sign is ignored).
    z : array_like, shape (n,)
        Height of the free surface at ``x``, same unit as ``x``.
    exclude_top, exclude_toe : float
        Fractions of the height range ``max(z) - min(z)`` dropped at the top and at the toe.
    robust : bool
        Huber-weighted fit instead of ordinary least squares.

    Raises
    ------
    MeasurementError
        Shapes differ, values are not finite, the fractions are outside [0, 1) or leave
        nothing, or fewer than :data:`MIN_POINTS` points remain.

    Examples
    --------
    >>> import numpy as np
    >>> x = np.linspace(0, 10, 50)
    >>> round(fit_flank(x, 10 - np.tan(np.radians(30)) * x).angle_deg, 6)
    30.0
    """
    x = np.asarray(x, dtype=float).ravel()
    z = np.asarray(z, dtype=float).ravel()
    if x.shape != z.shape:
        raise MeasurementError(f"flank profile: x has {x.size} points but z has {z.size}")
    top = _check_fraction("exclude_top", exclude_top)
    toe = _check_fraction("exclude_toe", exclude_toe)
    if top + toe >= 1.0:
        raise MeasurementError(
            f"exclude_top + exclude_toe = {top + toe:g} leaves no part of the flank: expected < 1"
        )
    finite = np.isfinite(x) & np.isfinite(z)
    x, z = np.abs(x[finite]), z[finite]
    if x.size < MIN_POINTS:
        raise MeasurementError(
            f"flank profile has {x.size} finite points: at least {MIN_POINTS} are needed"
        )
    z_lo, z_hi = float(z.min()), float(z.max())
    height = z_hi - z_lo
    if height <= 0:
        raise MeasurementError("flank profile is flat (all z equal): no pile to fit")
    keep = (z >= z_lo + toe * height) & (z <= z_hi - top * height)
    xs, zs = x[keep], z[keep]
    if xs.size < MIN_POINTS:
        raise MeasurementError(
            f"flank profile has {xs.size} points left after excluding the top {top:.0%} and "
            f"the toe {toe:.0%} of its height: at least {MIN_POINTS} are needed"
        )
    if np.ptp(xs) <= 0:
        raise MeasurementError("flank profile is vertical (all |x| equal): cannot fit a line")
    A = np.column_stack([xs, np.ones_like(xs)])
    (slope, intercept), *_ = np.linalg.lstsq(A, zs, rcond=None)
    slope, intercept = float(slope), float(intercept)
    if robust:
        slope, intercept = _huber_line(xs, zs, slope, intercept)
    resid = zs - (slope * xs + intercept)
    return FlankFit(
        angle_deg=math.degrees(math.atan(abs(slope))),
        slope=slope,
        intercept=intercept,
        residual_rms=float(np.sqrt(np.mean(resid**2))),
        n_points=int(xs.size),
        x_range=(float(xs.min()), float(xs.max())),
        z_range=(float(zs.min()), float(zs.max())),
    )


def _as_xz(name: str, profile) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(profile, tuple | list) and len(profile) == 2:
        return np.asarray(profile[0], dtype=float), np.asarray(profile[1], dtype=float)
    arr = np.asarray(profile, dtype=float)
    if arr.ndim == 2 and arr.shape[1] == 2:
        return arr[:, 0], arr[:, 1]
    raise MeasurementError(f"{name} profile: expected (x, z) arrays or an (n, 2) array")


def repose_from_profiles(
    left,
    right,
    *,
    exclude_top: float = 0.1,
    exclude_toe: float = 0.1,
    robust: bool = False,
) -> ReposeFit:
    """Fit both flanks of a pile; ``left`` and ``right`` are ``(x, z)`` pairs or (n, 2) arrays.

    >>> import numpy as np
    >>> x = np.linspace(0, 5, 40); z = 5 - x
    >>> round(repose_from_profiles((-x, z), (x, z)).angle_deg, 6)
    45.0
    """
    fits = []
    for name, prof in (("left", left), ("right", right)):
        x, z = _as_xz(name, prof)
        try:
            fits.append(
                fit_flank(x, z, exclude_top=exclude_top, exclude_toe=exclude_toe, robust=robust)
            )
        except MeasurementError as exc:
            raise MeasurementError(f"{name} flank: {exc}") from None
    return ReposeFit(left=fits[0], right=fits[1])
