"""Multi-sphere seeds from measured dimensions: fit an n-sphere clump to length x width x thickness.

A seed is measured with calipers as length L >= width W >= thickness T (mm). Its outline is an
ellipsoid with semi-axes L/2, W/2, T/2 (``outline="ellipsoid"``) or the same ellipsoid bent in
its L-W plane (``outline="kidney"``: the centre line is a circular arc whose sagitta is
``bend`` x W; the result is rescaled so its bounding box is still L x W x T). Alfalfa seeds are
kidney-shaped ("reniform in outline with a distinct peripheral notch", USDA ID tools, Medicago
sativa fact sheet).

The fit (hand-written: no library fits sphere clumps to a solid): ``count`` spheres with centres
in the seed's mid-plane (z = 0; the seed is symmetric about it) start on the centre line, radii
inscribed in the local cross-section, and are moved by L-BFGS-B to maximise the intersection
over union (IoU) of the clump and the outline on 4 096 fixed Sobol points, with the bounding
box's relative mismatch to L, W, T added as a penalty. The sigmoid-softened membership makes
the objective smooth. Two arrangements:

* ``"plane"`` (default): centres anywhere in the mid-plane, radii <= T/2 (a larger sphere would
  stick out of the faces). The closest volume match (alfalfa IoU 0.92), but where W > T the
  width is made of side-by-side spheres, so the section across the long axis is scalloped: the
  seed cannot roll about that axis without an impact at every change of supporting sphere.
* ``"chain"``: centres on the centre line (a straight line, or the kidney's arc), radii up to
  W/2 — one sphere across, so the section across the long axis is a circle (between T and W
  wide) and the seed rolls about it as a real, smooth seed does. Less volume match where W and
  T differ; the choice for tests that measure rolling (the roll-out of seed 001 Table 10).
:func:`shape_report` compares volume, mass, inertia, equivalent diameter and sphericity of the
fitted clump with those of the measured outline (the template's mass properties are the
union-volume voxel integrals of :class:`~demcal.particles.shapes.ClumpTemplate`).

>>> fit = fit_seed_template(2.25e-3, 1.45e-3, 0.85e-3, count=7)
>>> fit.template.count, round(fit.iou, 1) >= 0.8
(7, True)
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from demcal.core.errors import bad_value
from demcal.particles.shapes import ClumpTemplate

__all__ = ["ARRANGEMENTS", "OUTLINES", "SHAPE_KEYS", "SeedFit", "check_seed", "fit_seed_template", "outline_inside",
           "shape_report", "template_extents", "template_from_shape"]

OUTLINES = ("ellipsoid", "kidney")
ARRANGEMENTS = ("plane", "chain")
_N_POINTS = 4096  # Sobol points in the fit's bounding box (a power of 2; IoU noise ~1 %)


def check_seed(length, width, thickness, count=7, outline="ellipsoid", bend=0.25, *, where="seed",
               arrangement="plane"):
    """Raise a ConfigError naming ``<where>.<key>`` for a dimension or option that cannot be a seed."""
    vals = {"length": length, "width": width, "thickness": thickness}
    for name, v in vals.items():
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise bad_value(f"{where}.{name}", v, f"{name} > 0 m")
    if not length >= width:
        raise bad_value(f"{where}.length", length, f"length >= width = {width} m (L >= W >= T, calipers)")
    if not width >= thickness:
        raise bad_value(f"{where}.width", width, f"width >= thickness = {thickness} m (L >= W >= T, calipers)")
    if int(count) != count or not 1 <= count <= 40:
        raise bad_value(f"{where}.spheres", count, "an integer from 1 to 40")
    if outline not in OUTLINES:
        raise bad_value(f"{where}.outline", outline, f"one of {OUTLINES}")
    if not (0 <= bend < 1):
        raise bad_value(f"{where}.bend", bend, "0 <= bend < 1 (sagitta of the centre line / width)")
    if arrangement not in ARRANGEMENTS:
        raise bad_value(f"{where}.arrangement", arrangement, f"one of {ARRANGEMENTS}")


def _bent_coords(x, y, a, sag):
    """(u, v): arc length along a centre line of half-chord ``a`` and sagitta ``sag`` (bulging
    to +y at its middle), and the offset across it; the straight line for sag = 0."""
    if sag <= 0:
        return x, y
    rc = (a * a + sag * sag) / (2 * sag)
    # the arc's centre is at (0, sag - rc); the centre line passes (0, sag) and (+-a, 0)
    dy = y - (sag - rc)
    rho = np.hypot(x, dy)
    return rc * np.arctan2(x, dy), rho - rc


def _raw_inside(p, a, b, c, sag):
    u, v = _bent_coords(p[:, 0], p[:, 1], a, sag)
    return (u / a) ** 2 + (v / b) ** 2 + (p[:, 2] / c) ** 2 <= 1.0


@functools.lru_cache(maxsize=32)
def _outline_scale(length, width, thickness, outline, bend):
    """(a, b, c, sag, sx, sy, y0): the raw outline and the x/y scales and y shift that give it a
    bounding box of exactly L x W x T centred on the origin."""
    a, b, c = length / 2, width / 2, thickness / 2
    sag = bend * width if outline == "kidney" else 0.0
    if sag == 0:
        return a, b, c, 0.0, 1.0, 1.0, 0.0
    # the bent ellipsoid's box: sample its boundary in the mid-plane
    t = np.linspace(0, 2 * math.pi, 4001)
    u, v = a * np.cos(t), b * np.sin(t)
    rc = (a * a + sag * sag) / (2 * sag)
    phi = u / rc
    x = (rc + v) * np.sin(phi)
    y = (sag - rc) + (rc + v) * np.cos(phi)
    sx = length / (x.max() - x.min())
    sy = width / (y.max() - y.min())
    y0 = -0.5 * (y.max() + y.min())
    return a, b, c, sag, sx, sy, y0


def outline_inside(points, length, width, thickness, *, outline="ellipsoid", bend=0.25) -> np.ndarray:
    """True for points (n, 3) m inside the measured seed outline, box L x W x T about the origin.

    >>> bool(outline_inside(np.zeros((1, 3)), 2e-3, 1e-3, 1e-3)[0])
    True
    """
    check_seed(length, width, thickness, 1, outline, bend)
    a, b, c, sag, sx, sy, y0 = _outline_scale(float(length), float(width), float(thickness), outline, float(bend))
    p = np.atleast_2d(np.asarray(points, float)).copy()
    p[:, 0] /= sx
    p[:, 1] = p[:, 1] / sy - y0
    return _raw_inside(p, a, b, c, sag)


def template_extents(template: ClumpTemplate) -> np.ndarray:
    """Bounding-box sides (3,) m of a template along its own x, y, z axes."""
    c, r = template.centres, template.radii[:, None]
    return (c + r).max(axis=0) - (c - r).min(axis=0)


@dataclass(frozen=True)
class SeedFit:
    """A fitted template and how well it matches: ``iou`` (volume overlap / union with the
    outline, 1 = perfect), ``extents`` (its box, m) against ``measured`` (L, W, T, m)."""

    template: ClumpTemplate
    iou: float
    extents: tuple[float, float, float]
    measured: tuple[float, float, float]
    outline: str
    bend: float
    arrangement: str = "plane"


def _centre_line(us, a, sag, sx, sy, y0):
    """(x, y) of the points at arc length ``us`` along the outline's centre line (final frame)."""
    if sag > 0:
        rc = (a * a + sag * sag) / (2 * sag)
        phi = us / rc
        x, y = rc * np.sin(phi), (sag - rc) + rc * np.cos(phi)
    else:
        x, y = us, np.zeros_like(us)
    return x * sx, (y + y0) * sy


def _initial(count, a, b, c, sag, sx, sy, y0, r_section):
    # spheres along the centre line, ends touching the tips, radii inscribed in the section
    r_end = r_section * 0.9
    half = max(a - r_end, 0.0)
    us = np.linspace(-half, half, count) if count > 1 else np.zeros(1)
    prof = np.sqrt(np.clip(1 - (us / a) ** 2, 0.05, 1.0))
    r = r_section * prof
    if count > 1:
        r[0] = r[-1] = r_end
    x, y = _centre_line(us, a, sag, sx, sy, y0)
    return us, x, y, np.maximum(r, 0.05 * c)


@functools.lru_cache(maxsize=32)
def _fit(length, width, thickness, count, outline, bend, arrangement="plane"):
    from scipy.optimize import minimize
    from scipy.stats import qmc

    a, b, c, sag, sx, sy, y0 = _outline_scale(length, width, thickness, outline, bend)
    lo = np.array([-0.55 * length, -0.55 * width, -0.55 * thickness])
    pts = lo + qmc.Sobol(3, seed=7).random(_N_POINTS) * (-2 * lo)
    target = outline_inside(pts, length, width, thickness, outline=outline, bend=bend).astype(float)
    chain = arrangement == "chain"
    # a chain's one sphere across starts at the section's area-equivalent radius sqrt(b c)
    us0, xi, yi, ri = _initial(count, a, b, c, sag, sx, sy, y0, math.sqrt(b * c) if chain else min(b, c))
    x0 = np.concatenate([us0, ri]) if chain else np.concatenate([xi, yi, ri])
    tau = 0.02 * thickness  # softening width of the sphere surfaces
    meas = np.array([length, width, thickness])

    def unpack(v):
        if chain:  # centres on the centre line: arc length and radius per sphere
            x, y = _centre_line(v[:count], a, sag, sx, sy, y0)
            return x, y, v[count:]
        return v[:count], v[count:2 * count], v[2 * count:]

    def objective(v):
        x, y, r = unpack(v)
        d = np.sqrt((pts[:, 0:1] - x) ** 2 + (pts[:, 1:2] - y) ** 2 + pts[:, 2:3] ** 2)
        s_i = 0.5 * (1 + np.tanh((r - d) / tau))
        s = 1 - np.prod(1 - s_i, axis=1)
        inter = float(np.sum(s * target))
        union = float(np.sum(s + target - s * target))
        ext = np.array([np.max(x + r) - np.min(x - r), np.max(y + r) - np.min(y - r), 2 * np.max(r)])
        return 1 - inter / union + float(np.sum(((ext - meas) / meas) ** 2))

    if chain:
        bounds = [(-a, a)] * count + [(0.05 * thickness / 2, width / 2)] * count
    else:
        bounds = ([(-length / 2, length / 2)] * count + [(-width / 2, width / 2)] * count
                  + [(0.05 * thickness / 2, thickness / 2)] * count)
    res = minimize(objective, x0, method="L-BFGS-B", bounds=bounds, options={"maxiter": 200})
    x, y, r = unpack(res.x)
    tpl = ClumpTemplate(np.column_stack([x, y, np.zeros(count)]), r,
                        name=f"{outline} seed, {count} spheres" + (" in a chain" if chain else ""))
    inside = np.zeros(len(pts), bool)
    for ci, ri in zip(tpl.centres, tpl.radii, strict=True):
        inside |= np.sum((pts - ci) ** 2, axis=1) <= ri * ri
    t = target.astype(bool)
    iou = float(np.sum(inside & t) / max(np.sum(inside | t), 1))
    return tpl, iou


def fit_seed_template(length: float, width: float, thickness: float, *, count: int = 7,
                      outline: str = "ellipsoid", bend: float = 0.25, arrangement: str = "plane") -> SeedFit:
    """Fit ``count`` spheres to a seed of measured ``length`` >= ``width`` >= ``thickness`` (m).

    The template's x axis is the length, y the width, z the thickness (its principal frame is
    computed when it is placed). Deterministic (fixed Sobol points); results are cached.

    >>> f = fit_seed_template(2.25e-3, 1.45e-3, 0.85e-3, count=7, outline="kidney")
    >>> [round(e / m, 1) for e, m in zip(f.extents, f.measured)]
    [1.0, 1.0, 1.0]
    """
    check_seed(length, width, thickness, count, outline, bend, arrangement=arrangement)
    tpl, iou = _fit(float(length), float(width), float(thickness), int(count), outline, float(bend), arrangement)
    ext = template_extents(tpl)
    return SeedFit(tpl, iou, tuple(float(e) for e in ext), (float(length), float(width), float(thickness)),
                   outline, float(bend), arrangement)


def _ellipsoid_area(a, b, c, p=1.6075):
    # Knud Thomsen's approximation (relative error < 1.1 %)
    return 4 * math.pi * (((a * b) ** p + (a * c) ** p + (b * c) ** p) / 3) ** (1 / p)


def _union_area(template: ClumpTemplate, n: int = 4000) -> float:
    """Surface area (m^2) of the union of the spheres: each sphere's area times the fraction of
    its surface (Fibonacci points) not inside another sphere."""
    k = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * k / n)
    th = math.pi * (1 + 5**0.5) * k
    unit = np.column_stack([np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)])
    area = 0.0
    for i, (ci, ri) in enumerate(zip(template.centres, template.radii, strict=True)):
        p = ci + ri * unit
        free = np.ones(n, bool)
        for j, (cj, rj) in enumerate(zip(template.centres, template.radii, strict=True)):
            if j != i:
                free &= np.sum((p - cj) ** 2, axis=1) > rj * rj
        area += 4 * math.pi * ri * ri * free.mean()
    return area


def _monte_carlo_props(length, width, thickness, outline, bend, density, n=2**19):
    from scipy.stats import qmc

    lo = np.array([-0.5 * length, -0.5 * width, -0.5 * thickness])
    pts = lo + qmc.Sobol(3, seed=11).random(n) * (-2 * lo)
    inside = outline_inside(pts, length, width, thickness, outline=outline, bend=bend)
    vol = float(inside.mean() * length * width * thickness)
    q = pts[inside]
    q = q - q.mean(axis=0)
    cov = q.T @ q / len(q)
    inertia = density * vol * (np.trace(cov) * np.eye(3) - cov)
    return vol, np.sort(np.linalg.eigvalsh(inertia))


def shape_report(fit: SeedFit, density: float) -> list[dict]:
    """Rows (quantity, unit, measured outline, template, difference %) comparing the template
    with the measured outline: volume, mass, principal moments, equivalent diameter
    (6 V / pi)^(1/3), geometric mean diameter (L W T)^(1/3), Mohsenin sphericity
    (L W T)^(1/3) / L (from the boxes) and Wadell sphericity pi^(1/3) (6 V)^(2/3) / area.

    The outline's values: an ellipsoid's exact volume and moments and Thomsen's area; a
    kidney's by Monte Carlo (2^19 Sobol points) with the ellipsoid's area (bending keeps it).
    """
    if not (density > 0 and math.isfinite(density)):
        raise bad_value("density", density, "density > 0 kg/m^3")
    L, W, T = fit.measured
    a, b, c = L / 2, W / 2, T / 2
    if fit.outline == "ellipsoid":
        vol = 4 / 3 * math.pi * a * b * c
        m = density * vol
        mom = np.sort([m / 5 * (b * b + c * c), m / 5 * (a * a + c * c), m / 5 * (a * a + b * b)])
    else:
        vol, mom = _monte_carlo_props(L, W, T, fit.outline, fit.bend, density)
    area = _ellipsoid_area(a, b, c)
    props = fit.template.mass_properties(density)
    t_area = _union_area(fit.template)
    el, ew, et = fit.extents
    rows = [("volume", "mm^3", vol * 1e9, props.volume * 1e9),
            ("mass", "mg", density * vol * 1e6, props.mass * 1e6),
            ("inertia I1 (smallest)", "kg m^2", mom[0], props.principal_inertia[0]),
            ("inertia I2", "kg m^2", mom[1], props.principal_inertia[1]),
            ("inertia I3 (largest)", "kg m^2", mom[2], props.principal_inertia[2]),
            ("length", "mm", L * 1e3, el * 1e3), ("width", "mm", W * 1e3, ew * 1e3),
            ("thickness", "mm", T * 1e3, et * 1e3),
            ("equivalent diameter (6V/pi)^(1/3)", "mm", (6 * vol / math.pi) ** (1 / 3) * 1e3,
             (6 * props.volume / math.pi) ** (1 / 3) * 1e3),
            ("geometric mean diameter (LWT)^(1/3)", "mm", (L * W * T) ** (1 / 3) * 1e3,
             (el * ew * et) ** (1 / 3) * 1e3),
            ("sphericity, Mohsenin (LWT)^(1/3)/L", "1", (L * W * T) ** (1 / 3) / L, (el * ew * et) ** (1 / 3) / el),
            ("sphericity, Wadell pi^(1/3)(6V)^(2/3)/A", "1", math.pi ** (1 / 3) * (6 * vol) ** (2 / 3) / area,
             math.pi ** (1 / 3) * (6 * props.volume) ** (2 / 3) / t_area),
            ("surface area", "mm^2", area * 1e6, t_area * 1e6)]
    return [{"quantity": q, "unit": u, "measured": mv, "template": tv,
             "difference_percent": 100 * (tv - mv) / mv} for q, u, mv, tv in rows]


#: Keys of a project file's ``[experiment.shape]`` table and their dimensions.
SHAPE_KEYS = {"length": "length", "width": "length", "thickness": "length", "spheres": "count",
              "outline": "text", "bend": "dimensionless", "arrangement": "text"}


def template_from_shape(shape: dict | None):
    """The fitted template of a ``[experiment.shape]`` table (SI values), or None without one.

    >>> template_from_shape({"length": 2e-3, "width": 1e-3, "thickness": 1e-3, "spheres": 3}).count
    3
    """
    if not shape:
        return None
    return fit_seed_template(shape["length"], shape["width"], shape["thickness"], count=int(shape.get("spheres", 7)),
                             outline=shape.get("outline", "ellipsoid"), bend=float(shape.get("bend", 0.25)),
                             arrangement=shape.get("arrangement", "plane")).template
