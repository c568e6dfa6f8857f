"""Optimisation: seed 002 Section 3.3, seed 000 Eq. 12-13, seed 001 Eq. 9-11 inversions."""

import numpy as np
import pandas as pd
import pytest

from demcal.core.errors import ConfigError
from demcal.doe import central_composite
from demcal.rsm import (
    Equation,
    Goal,
    UnreachableTargetWarning,
    fit_calibration_curve,
    optimize,
    refit,
    solve_for,
)
from demcal.rsm.desirability import overall_desirability

EQ5_TERMS = {
    "alpha1": ["X2", "X3", "X4", "X2*X3", "X2*X4", "X3*X4", "X2^2"],
    "alpha2": ["X2", "X3", "X4", "X3*X4", "X2^2"],
    "alpha3": ["X2", "X3", "X4", "X2*X3", "X2^2"],
}


@pytest.fixture(scope="module")
def targets(ref):
    return pd.read_csv(ref / "seed002" / "section33_optimum.csv").set_index("response")


def test_alpha1_target_20_41_gives_several_distinct_exact_solutions(seed002_fits, targets):
    fit = seed002_fits["alpha1"]
    t = targets.loc["alpha1", "measured_angle"]
    sols = optimize({"alpha1": fit}, {"alpha1": Goal("target", 11.0, 26.0, target=t)},
                    n_solutions=5, seed=1, n_starts=20)
    assert len(sols) == 5
    for s in sols:
        assert s.desirability > 0.9999
        assert s.predictions["alpha1"] == pytest.approx(t, abs=5e-3)
        assert all(0.1 - 1e-12 <= s.settings[n] <= 0.6 + 1e-12 for n in ("X1", "X2"))
    xs = np.array([[s.settings[n] for n in fit.space.names] for s in sols])
    assert np.min(np.ptp(xs, axis=0)[1:]) > 0  # distinct points on the 20.41 surface


def test_paper_optimum_alpha1_x4_under_full_model(seed002_fits, targets):
    # Section 3.3: X2 = 0.377, X3 = 0.017 -> X4 = 0.016 on aluminium. With the full quadratic
    # model (Table 7) and X1 at its middle level 0.35 the data give X4 = 0.0162 -> 0.016.
    row = targets.loc["alpha1"]
    fixed = {"X1": 0.35, "X2": row.X2, "X3": row.X3}
    sol = optimize({"alpha1": seed002_fits["alpha1"]},
                   {"alpha1": Goal("target", 11.0, 26.0, target=row.measured_angle)},
                   fixed=fixed, n_starts=8)[0]
    assert round(sol.settings["X4"], 3) == row.X4
    assert sol.desirability > 0.9999


def test_section33_second_step_per_plate_material(seed002_fits, targets):
    # alpha3 (HDPE): full model -> 0.0186 -> 0.019 as printed. alpha2 (acrylic): the printed
    # 0.011 follows from the reduced model of Eq. 5 (0.0114); the full model gives 0.0100.
    # The paper does not say which model it optimised; each printed value is reproduced by one.
    fixed = {"X1": 0.35, "X2": 0.377, "X3": 0.017}
    full3 = solve_for(seed002_fits["alpha3"], "X4", targets.loc["alpha3", "measured_angle"],
                      fixed=fixed)
    assert round(full3, 3) == targets.loc["alpha3", "X4"]
    red2 = refit(seed002_fits["alpha2"], EQ5_TERMS["alpha2"])
    x4 = solve_for(red2, "X4", targets.loc["alpha2", "measured_angle"], fixed=fixed)
    assert round(x4, 3) == targets.loc["alpha2", "X4"]


def test_three_plates_at_once_with_importance(seed002_fits, targets):
    # One shared X4 cannot hit all three plates' angles (the paper solves X4 per plate), so the
    # joint optimum is a compromise; raising alpha1's importance pulls it towards alpha1's target.
    models = {r: refit(seed002_fits[r], EQ5_TERMS[r]) for r in ("alpha1", "alpha2", "alpha3")}

    def miss(imp1):
        goals = {r: Goal("target", 10.0, 27.0, target=targets.loc[r, "measured_angle"],
                         importance=imp1 if r == "alpha1" else 1) for r in models}
        best = optimize(models, goals, n_starts=8, seed=3)[0]
        assert 0.9 < best.desirability < 1
        return abs(best.predictions["alpha1"] - targets.loc["alpha1", "measured_angle"])

    assert miss(5) <= miss(1) + 1e-6


def test_unreachable_target_warns_and_names_range(seed002_fits):
    with pytest.warns(UnreachableTargetWarning, match="alpha1: target 40 is outside"):
        sols = optimize({"alpha1": seed002_fits["alpha1"]},
                        {"alpha1": Goal("target", 10.0, 45.0, target=40.0)}, n_starts=6)
    assert sols[0].desirability < 1


def test_solve_for_outside_range_raises(seed002_fits):
    with pytest.raises(ConfigError, match="not reached for X4"):
        solve_for(seed002_fits["alpha1"], "X4", 60.0, fixed={"X1": 0.35, "X2": 0.3, "X3": 0.01})


def test_bad_goal_and_unknown_factor():
    with pytest.raises(ConfigError, match="target"):
        Goal("target", 0, 1, target=2)
    with pytest.raises(ConfigError, match="goal"):
        Goal("hit", 0, 1)


def test_desirability_shapes():
    g = Goal("maximize", 0, 10, weight_low=2)
    assert g.desirability(5) == pytest.approx(0.25)
    assert Goal("minimize", 0, 10).desirability(2.5) == pytest.approx(0.75)
    assert Goal("in_range", 0, 10).desirability(11) == 0.0
    assert overall_desirability([0.25, 1.0], [1, 1]) == pytest.approx(0.5)


# ---- seed 000 -----------------------------------------------------------------------------

@pytest.fixture(scope="module")
def eq12(ref):
    r = pd.read_csv(ref / "seed000" / "ccd_ranges_and_optimum.csv").set_index("factor")
    design = central_composite({f: (r.loc[f, "axial_low"], r.loc[f, "axial_high"]) for f in r.index},
                               kind="rotatable", levels="axial")
    coefs = pd.read_csv(ref / "seed000" / "eq12.csv")
    return design, Equation(design.space, dict(zip(coefs.term, coefs.coefficient, strict=True))), r


def test_eq12_ccd_is_rotatable_two_factor_five_level(eq12):
    design, _, _ = eq12
    assert design.info["alpha"] == pytest.approx(2 ** 0.5)
    assert design.n_runs == 13
    assert [len(np.unique(design.coded[:, j].round(9))) for j in range(2)] == [5, 5]


def test_eq12_optimum_under_1414_coding(eq12):
    _, eq, r = eq12
    a_opt, b_opt = r.loc["A", "optimum"], r.loc["B", "optimum"]
    # Holding A at the printed 0.486 and solving for 24.3 gives B = 0.1039 -> 0.104 as printed.
    b = solve_for(eq, "B", 24.3, fixed={"A": a_opt},
                  within=(r.loc["B", "axial_low"], r.loc["B", "axial_high"]))
    assert round(b, 3) == b_opt
    # The printed point itself predicts 24.34 (24.3 within the rounding of 0.486/0.104) ...
    assert eq.predict({"A": a_opt, "B": b_opt})[0] == pytest.approx(24.3, abs=0.05)
    # ... whereas +-1 coding of 0.43..0.57 would give 24.0: the paper codes its range as +-1.414.
    from demcal.doe import Factor, FactorSpace
    plain = FactorSpace([Factor("A", 0.43, 0.57), Factor("B", 0.091, 0.107)])
    eq_pm1 = Equation(plain, eq.coded.coefficients)
    assert eq_pm1.predict({"A": a_opt, "B": b_opt})[0] == pytest.approx(24.02, abs=0.01)
    # the desirability search inside Eq. 13's box finds the 24.3 contour too
    sols = optimize({"beta": eq}, {"beta": Goal("target", 20, 28, target=24.3)},
                    bounds={"A": (0.43, 0.57), "B": (0.091, 0.107)}, n_starts=10)
    assert all(s.predictions["beta"] == pytest.approx(24.3, abs=1e-3) for s in sols)


# ---- seed 001 Eq. 9-11 ------------------------------------------------------------------

def test_eq9_to_11_quadratic_fits_and_inversions(ref, assert_printed):
    data = pd.read_csv(ref / "seed001" / "tables8to10_calibration.csv")
    eqs = pd.read_csv(ref / "seed001" / "eq9to11_calibration.csv", dtype=str)
    for row in eqs.itertuples(index=False):
        d = data[data.table == int(row.table)]
        curve = fit_calibration_curve(d.x, d.y, degree=2)
        for got, printed in zip(curve.coefficients, (row.c2, row.c1, row.c0), strict=True):
            assert_printed(got, printed, f"Eq. {row.equation}")
        a = curve.invert(float(row.measured))
        if row.equation == "11":
            # Eq. 11: the data give a3 = 0.25445, which rounds to 0.254; the paper prints 0.255
            # (solving its rounded printed coefficients gives the same 0.2544).
            assert round(a, 3) == 0.254
        else:
            assert round(a, 3) == float(row.solution)


def test_calibration_inversion_out_of_range():
    c = fit_calibration_curve([0.1, 0.2, 0.3, 0.4], [1.0, 2.1, 2.9, 4.2])
    with pytest.raises(ConfigError, match="not reached"):
        c.invert(100.0)
