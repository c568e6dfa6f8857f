"""Seed templates fitted to measured L x W x T: geometry against analytic and Monte-Carlo values."""

import math

import numpy as np
import pytest

from demcal.core.errors import ConfigError
from demcal.particles.scaling import powder_scaling
from demcal.particles.seed_shape import fit_seed_template, outline_inside, shape_report, template_extents
from demcal.particles.shapes import ClumpTemplate

ALFALFA = (2.25e-3, 1.45e-3, 0.85e-3)  # USDA ID tools, Medicago sativa: mid-range L x W x T


def _union_mc(template, n=200_000, seed=3):
    """Volume and central inertia (density 1) of a union of spheres by plain Monte Carlo."""
    rng = np.random.default_rng(seed)
    c, r = template.centres, template.radii
    lo, hi = (c - r[:, None]).min(axis=0), (c + r[:, None]).max(axis=0)
    p = lo + rng.random((n, 3)) * (hi - lo)
    inside = np.zeros(n, bool)
    for ci, ri in zip(c, r, strict=True):
        inside |= np.sum((p - ci) ** 2, axis=1) <= ri * ri
    vol = inside.mean() * np.prod(hi - lo)
    q = p[inside] - p[inside].mean(axis=0)
    cov = q.T @ q / len(q)
    return vol, np.sort(np.linalg.eigvalsh(vol * (np.trace(cov) * np.eye(3) - cov)))


def test_one_sphere_fits_a_sphere_and_its_report_is_analytic():
    d = 2e-3
    fit = fit_seed_template(d, d, d, count=1)
    assert fit.extents == pytest.approx((d, d, d), rel=0.02)
    rows = {r["quantity"]: r for r in shape_report(fit, 1000.0)}
    v = math.pi / 6 * d**3
    assert rows["volume"]["measured"] == pytest.approx(v * 1e9, rel=1e-12)
    assert rows["volume"]["template"] == pytest.approx(v * 1e9, rel=0.03)
    # a sphere: I = 2/5 m R^2 on every axis, Wadell sphericity 1
    assert rows["inertia I1 (smallest)"]["measured"] == pytest.approx(0.4 * 1000 * v * (d / 2) ** 2, rel=1e-9)
    assert rows["sphericity, Wadell pi^(1/3)(6V)^(2/3)/A"]["measured"] == pytest.approx(1.0, abs=1e-9)
    assert rows["sphericity, Wadell pi^(1/3)(6V)^(2/3)/A"]["template"] == pytest.approx(1.0, abs=0.01)


@pytest.mark.parametrize("outline", ["ellipsoid", "kidney"])
def test_seven_sphere_alfalfa_matches_its_outline(outline):
    fit = fit_seed_template(*ALFALFA, count=7, outline=outline)
    assert fit.template.count == 7
    assert fit.iou > 0.8
    assert np.all(np.abs(np.array(fit.extents) / np.array(ALFALFA) - 1) < 0.05)
    rows = {r["quantity"]: r for r in shape_report(fit, 1200.0)}
    assert abs(rows["volume"]["difference_percent"]) < 5
    assert abs(rows["equivalent diameter (6V/pi)^(1/3)"]["difference_percent"]) < 2


def test_template_mass_properties_agree_with_monte_carlo():
    fit = fit_seed_template(*ALFALFA, count=7, outline="kidney")
    props = fit.template.mass_properties(1.0)
    vol, mom = _union_mc(fit.template)
    assert props.volume == pytest.approx(vol, rel=0.01)
    assert props.principal_inertia == pytest.approx(mom, rel=0.02)


def test_kidney_outline_keeps_its_box_and_about_the_ellipsoid_volume():
    L, W, T = ALFALFA
    rng = np.random.default_rng(0)
    p = (rng.random((200_000, 3)) - 0.5) * np.array([L, W, T]) * 1.1
    inside = outline_inside(p, L, W, T, outline="kidney", bend=0.25)
    box = p[inside].max(axis=0) - p[inside].min(axis=0)
    assert box == pytest.approx([L, W, T], rel=0.02)
    vol = inside.mean() * np.prod(np.array([L, W, T]) * 1.1)
    assert vol == pytest.approx(math.pi / 6 * L * W * T, rel=0.05)


def test_extents_of_a_hand_made_template():
    t = ClumpTemplate([[0, 0, 0], [2e-3, 0, 0]], [1e-3, 0.5e-3])
    assert template_extents(t) == pytest.approx([3.5e-3, 2e-3, 2e-3])


@pytest.mark.parametrize("args, key", [((0.0, 1e-3, 1e-3), "seed.length"), ((2e-3, -1e-3, 1e-3), "seed.width"),
                                       ((1e-3, 2e-3, 1e-3), "seed.length"), ((2e-3, 1e-3, 1.5e-3), "seed.width"),
                                       ((2e-3, 1e-3, math.nan), "seed.thickness")])
def test_bad_dimensions_are_named(args, key):
    with pytest.raises(ConfigError, match=key):
        fit_seed_template(*args)


def test_bad_count_outline_bend():
    with pytest.raises(ConfigError, match="seed.spheres"):
        fit_seed_template(*ALFALFA, count=0)
    with pytest.raises(ConfigError, match="seed.outline"):
        fit_seed_template(*ALFALFA, outline="banana")
    with pytest.raises(ConfigError, match="seed.bend"):
        fit_seed_template(*ALFALFA, outline="kidney", bend=1.5)
    with pytest.raises(ConfigError, match="seed.arrangement"):
        fit_seed_template(*ALFALFA, arrangement="grid")


def test_chain_has_one_sphere_across_and_keeps_the_volume():
    # a straight chain: centres on the long axis, so the section across it is a circle
    L, W, T = 2.356e-3, 1.390e-3, 1.071e-3
    fit = fit_seed_template(L, W, T, count=7, outline="ellipsoid", arrangement="chain")
    c = fit.template.centres
    assert np.all(np.abs(c[:, 1:]) < 1e-12)
    ext = template_extents(fit.template)
    assert ext[1] == pytest.approx(ext[2], rel=1e-9)  # round section
    assert T < ext[2] < W  # between thickness and width
    assert ext[0] == pytest.approx(L, rel=0.03)
    rows = {q["quantity"]: q for q in shape_report(fit, 1200.0)}
    assert abs(rows["volume"]["difference_percent"]) < 5
    assert abs(rows["equivalent diameter (6V/pi)^(1/3)"]["difference_percent"]) < 2
    # the kidney chain follows the bent centre line: centres off the chord, one sphere across
    kid = fit_seed_template(L, W, T, count=7, outline="kidney", arrangement="chain")
    assert np.ptp(kid.template.centres[:, 1]) > 0.05 * W
    assert kid.arrangement == "chain" and fit_seed_template(L, W, T).arrangement == "plane"


def test_powder_scaling_rules():
    s = powder_scaling(6, diameter=0.25e-3, youngs_modulus=7.78e7, surface_energy=0.027, density=1500)
    assert s["diameter"] == pytest.approx(1.5e-3)
    assert s["surface_energy"] == pytest.approx(0.162)  # Eq. 6: gamma ~ R
    assert s["youngs_modulus"] == pytest.approx(6 * 7.78e7)
    assert s["time_step_ratio"] == pytest.approx(math.sqrt(6))  # R / sqrt(E): 6 / sqrt(6)
    assert s["count_ratio"] == pytest.approx(6**-3)
    kept = powder_scaling(6, diameter=0.25e-3, youngs_modulus=7.78e7, surface_energy=0.027, density=1500,
                          modulus_exponent=0, surface_energy_exponent=2)
    assert kept["time_step_ratio"] == pytest.approx(6)
    assert kept["surface_energy"] == pytest.approx(0.027 * 36)
    with pytest.raises(ConfigError, match="factor"):
        powder_scaling(0, diameter=1e-3, youngs_modulus=1e7, surface_energy=0.1, density=1000)
    with pytest.raises(ConfigError, match="diameter"):
        powder_scaling(2, diameter=-1e-3, youngs_modulus=1e7, surface_energy=0.1, density=1000)
