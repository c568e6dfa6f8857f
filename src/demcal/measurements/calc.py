"""Calculators: lab readings (SI) -> the numbers a simulation needs.

Every function takes scalars or arrays in SI units and returns the same shape. Values that
cannot be physical raise :class:`MeasurementError` naming the argument and the offending
entry; pass ``labels`` (one per entry, e.g. ``"dims.csv line 7"``) to name rows instead.

Formulas follow the seed papers: equivalent (geometric mean) diameter, sphericity and
ellipsoid volume from triaxial dimensions (seed 000 Eqs. 1-3), liquid-displacement density
(Eq. 4), wet-basis moisture (Eq. 5), Poisson's ratio (Eq. 6, as a strain ratio), E from
compression (Eq. 7), G = E / (2 (1 + nu)) (Eq. 8), mu_s = tan(alpha) (Eq. 9), rolling
friction from an incline roll-out (Eq. 10) and e = sqrt(h / H) (Eq. 11).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from demcal.core.errors import MeasurementError

__all__ = [
    "equivalent_diameter",
    "sphericity",
    "ellipsoid_volume",
    "density_liquid_displacement",
    "moisture_wet_basis",
    "youngs_modulus_from_stress_strain",
    "youngs_modulus_from_force_curve",
    "poisson_ratio",
    "shear_modulus",
    "static_friction",
    "rolling_friction_incline",
    "restitution_from_heights",
]


def _arr(name: str, x) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    if not np.all(np.isfinite(a)):
        raise MeasurementError(f"{name}: values must be finite")
    return a


def _require(
    name: str,
    values: np.ndarray,
    ok: Callable[[np.ndarray], np.ndarray],
    allowed: str,
    labels: Sequence[str] | None,
) -> None:
    good = np.broadcast_to(ok(values), values.shape)
    if np.all(good):
        return
    idx = np.flatnonzero(~good.ravel())[0]
    where = labels[idx] if labels is not None else (f"entry {idx}" if values.ndim else "value")
    bad = values.ravel()[idx]
    raise MeasurementError(f"{where}: {name} = {bad:.6g} is not allowed: expected {allowed}")


def _out(x: np.ndarray):
    return float(x) if x.ndim == 0 else x


def _positive(name, x, labels):
    a = _arr(name, x)
    _require(name, a, lambda v: v > 0, f"{name} > 0", labels)
    return a


def equivalent_diameter(length, width, thickness, *, labels=None):
    """Geometric-mean (equivalent) diameter ``(L W T)^(1/3)`` (seed 000 Eq. 1), m.

    >>> round(equivalent_diameter(1.74e-3, 1.63e-3, 1.53e-3) * 1e3, 2)
    1.63
    """
    L, W, T = (_positive(n, v, labels) for n, v in
               (("length", length), ("width", width), ("thickness", thickness)))
    return _out(np.cbrt(L * W * T))


def sphericity(length, width, thickness, *, labels=None):
    """Sphericity ``(L W T)^(1/3) / L`` as a fraction (seed 000 Eq. 2 without the 100 %).

    >>> round(sphericity(1.74, 1.63, 1.53) * 100, 1)
    93.7
    """
    L = _positive("length", length, labels)
    return _out(np.asarray(equivalent_diameter(L, width, thickness, labels=labels)) / L)


def ellipsoid_volume(length, width, thickness, *, labels=None):
    """Triaxial-ellipsoid volume ``4/3 pi l w h`` with semi-axes l = L/2 ... (Eq. 3), m^3.

    >>> round(ellipsoid_volume(2.0, 2.0, 2.0), 4)  # unit sphere
    4.1888
    """
    L, W, T = (_positive(n, v, labels) for n, v in
               (("length", length), ("width", width), ("thickness", thickness)))
    return _out(np.pi / 6.0 * L * W * T)


def density_liquid_displacement(mass, volume_before, volume_after, *, labels=None):
    """Particle density ``m / (V2 - V1)`` from liquid displacement (Eq. 4), kg/m^3.

    >>> density_liquid_displacement(0.010, 40e-6, 49.25e-6).__round__(1)
    1081.1
    """
    m = _positive("mass", mass, labels)
    v1 = _arr("volume_before", volume_before)
    v2 = _arr("volume_after", volume_after)
    dv = v2 - v1
    _require("volume_after - volume_before", dv, lambda v: v > 0, "> 0 (seeds displace liquid)",
             labels)
    return _out(m / dv)


def moisture_wet_basis(mass_wet, mass_dry, *, labels=None):
    """Moisture content, wet basis, ``(m_a - m_b) / m_a`` as a fraction (Eq. 5).

    >>> round(moisture_wet_basis(10.0, 9.218), 4)
    0.0782
    """
    ma = _positive("mass_wet", mass_wet, labels)
    mb = _positive("mass_dry", mass_dry, labels)
    mb = np.broadcast_to(mb, np.broadcast(ma, mb).shape)
    _require("mass_dry", mb, lambda v: v <= ma, "mass_dry <= mass_wet", labels)
    return _out((ma - mb) / ma)


def youngs_modulus_from_stress_strain(max_stress, strain, *, labels=None):
    """Young's modulus ``sigma / epsilon`` from a compression test (Eq. 7), Pa.

    >>> youngs_modulus_from_stress_strain(4.56e6, 0.1)
    45600000.0
    """
    s = _positive("max_stress", max_stress, labels)
    e = _arr("strain", strain)
    _require("strain", e, lambda v: (v > 0) & (v < 1), "0 < strain < 1", labels)
    return _out(s / e)


def youngs_modulus_from_force_curve(force, displacement, *, thickness, contact_area,
                                    elastic_fraction=0.5):
    """E from the initial linear part of a force-displacement curve, Pa.

    The slope dF/d(delta) of the first ``elastic_fraction`` of the peak force is fitted by
    least squares, then ``E = slope * thickness / contact_area`` (stress over strain).

    >>> d = np.linspace(0, 1e-4, 20)
    >>> round(youngs_modulus_from_force_curve(2e3 * d, d, thickness=1.5e-3, contact_area=1e-6))
    3000000
    """
    F = _arr("force", force).ravel()
    d = _arr("displacement", displacement).ravel()
    if F.shape != d.shape or F.size < 3:
        raise MeasurementError("force curve: force and displacement need the same length >= 3")
    h = float(_positive("thickness", thickness, None))
    a = float(_positive("contact_area", contact_area, None))
    upto = int(np.argmax(F))
    keep = np.flatnonzero(F[: upto + 1] <= elastic_fraction * F[upto])
    if keep.size < 3:
        raise MeasurementError("force curve: fewer than 3 points in its elastic part")
    slope = np.polyfit(d[keep], F[keep], 1)[0]
    if slope <= 0:
        raise MeasurementError("force curve: force does not rise with displacement")
    return float(slope * h / a)


def poisson_ratio(length_before, length_after, thickness_before, thickness_after, *,
                  labels=None):
    """Poisson's ratio: lateral (length) strain over axial (thickness) strain, |.| (Eq. 6).

    Seed 000 prints Eq. 6 as a ratio of deformations ``|y1 - y2| / |b1 - b2|``; that equals
    the strain ratio used here only when y1 = b1, so strains are used, as the definition of
    nu requires.

    >>> round(poisson_ratio(1.70, 1.7171, 1.50, 1.45), 3)
    0.302
    """
    y1 = _positive("length_before", length_before, labels)
    y2 = _positive("length_after", length_after, labels)
    b1 = _positive("thickness_before", thickness_before, labels)
    b2 = _positive("thickness_after", thickness_after, labels)
    axial = (b1 - b2) / b1
    _require("thickness_before - thickness_after", np.asarray(b1 - b2), lambda v: v > 0,
             "> 0 (the seed is compressed through its thickness)", labels)
    nu = np.abs((y2 - y1) / y1) / axial
    _require("poisson_ratio", np.asarray(nu), lambda v: v < 0.5, "0 <= poisson_ratio < 0.5",
             labels)
    return _out(nu)


def shear_modulus(youngs_modulus, poisson_ratio, *, labels=None):
    """Shear modulus ``G = E / (2 (1 + nu))`` (Eq. 8), Pa.

    >>> round(shear_modulus(4.56e7, 0.342) / 1e7, 3)
    1.699
    """
    E = _positive("youngs_modulus", youngs_modulus, labels)
    nu = _arr("poisson_ratio", poisson_ratio)
    _require("poisson_ratio", nu, lambda v: (v >= 0) & (v < 0.5), "0 <= poisson_ratio < 0.5",
             labels)
    return _out(E / (2.0 * (1.0 + nu)))


def static_friction(angle, *, labels=None):
    """Coefficient of static friction ``tan(alpha)`` from a sliding angle in rad (Eq. 9).

    >>> round(static_friction(np.radians(45.0)), 12)
    1.0
    """
    a = _arr("sliding_angle", angle)
    _require("sliding_angle", a, lambda v: (v > 0) & (v < np.pi / 2), "0 < angle < 90 deg",
             labels)
    return _out(np.tan(a))


def rolling_friction_incline(ramp_length, ramp_angle, roll_distance, *, labels=None):
    """Rolling friction from an incline roll-out, seed 000 Eq. 10, dimensionless.

    Energy balance ``m g sin(theta) b = mu_r m g (cos(theta) b + T)`` with ``b`` the length
    rolled down the ramp (m), ``theta`` its angle (rad) and ``T`` the distance rolled on the
    horizontal plate (m): ``mu_r = sin(theta) b / (cos(theta) b + T)``.

    >>> round(rolling_friction_incline(0.075, np.radians(30), 0.165), 3)
    0.163
    """
    b = _positive("ramp_length", ramp_length, labels)
    th = _arr("ramp_angle", ramp_angle)
    _require("ramp_angle", th, lambda v: (v > 0) & (v < np.pi / 2), "0 < angle < 90 deg", labels)
    T = _arr("roll_distance", roll_distance)
    _require("roll_distance", T, lambda v: v >= 0, "roll_distance >= 0", labels)
    return _out(np.sin(th) * b / (np.cos(th) * b + T))


def restitution_from_heights(drop_height, rebound_height, *, labels=None):
    """Coefficient of restitution ``sqrt(h / H)`` from drop height H and rebound h (Eq. 11).

    >>> round(restitution_from_heights(0.250, 0.056), 3)
    0.473
    """
    H = _positive("drop_height", drop_height, labels)
    h = _arr("rebound_height", rebound_height)
    h = np.broadcast_to(h, np.broadcast(H, h).shape)
    _require("rebound_height", h, lambda v: (v > 0) & (v <= H), "0 < rebound_height <= drop_height",
             labels)
    return _out(np.sqrt(h / H))
