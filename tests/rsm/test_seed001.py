"""Seed 001 (alfalfa seed + coating powder): Tables 3, 4, 7, Eq. 7-8 from the raw tables."""

import numpy as np
import pandas as pd
import pytest

from demcal.doe import Factor, FactorSpace, best_step, plackett_burman, relative_error, steepest_path
from demcal.rsm import fit_response_surface, screen_effects

CODED = -1.0, 1.0


def _coded_space(names):
    return FactorSpace(Factor(n, *CODED) for n in names)


@pytest.fixture(scope="module", params=["seed", "powder"])
def pb(request, ref):
    df = pd.read_csv(ref / "seed001" / f"table2_pb_{request.param}.csv")
    names = [c for c in df.columns if c not in ("No", "angle")]
    return request.param, df, names


def test_table2_is_the_published_plackett_burman_12(pb):
    _, df, names = pb
    d = plackett_burman(len(names), centre_points=1)
    np.testing.assert_array_equal(d.coded, df[names].to_numpy(float))


def test_table3_sums_of_squares_and_p_values(pb, ref, assert_printed):
    test, df, names = pb
    res = screen_effects(df, "angle", space=_coded_space(names))
    t3 = pd.read_csv(ref / "seed001" / "table3_pb_significance.csv", dtype=str).query("test == @test")
    eff = res.effects.set_index("Term")
    for row in t3.itertuples(index=False):
        assert_printed(eff.loc[row.term, "Sum of Squares"], row.SS, f"{test} {row.term} SS")
        assert_printed(eff.loc[row.term, "p-value"], row.p, f"{test} {row.term} p")
    # error = the unused PB columns: 11 - k dummy df; the centre point tests curvature.
    assert res.error_df == 11 - len(names)
    assert res.has_curvature


def test_table3_significant_parameters_match_the_text(pb):
    test, df, names = pb
    res = screen_effects(df, "angle", space=_coded_space(names))
    expected = {"seed": {"C_m", "D_m", "G_m"}, "powder": {"B_s", "C_s", "G_s"}}[test]
    assert set(res.significant(0.05)) == expected
    contrib = res.effects.set_index("Term")["% Contribution"]
    assert contrib.idxmax() == ("D_m" if test == "seed" else "G_s")


def test_table4_steepest_ascent_levels_and_best_step(ref):
    t4 = pd.read_csv(ref / "seed001" / "table4_steepest.csv")
    seed = steepest_path({"C_m": 0.1, "D_m": 0.5, "G_m": 0.25},
                         {"C_m": 0.04, "D_m": 0.08, "G_m": 0.04}, 6)
    powder = steepest_path({"B_s": 0.9, "C_s": 0.25, "G_s": 0.1},
                           {"B_s": -0.04, "C_s": 0.04, "G_s": 0.04}, 6)
    for path in (seed, powder):
        for c in path.columns.drop("Step"):
            np.testing.assert_allclose(path[c], t4[c], atol=1e-12)
    assert best_step(t4.err_seed) == 4 and best_step(t4.err_powder) == 2
    # relative error in percent, as the table's response
    assert relative_error(32.74 * 1.2193, 32.74) == pytest.approx(21.93)


@pytest.fixture(scope="module", params=["seed", "powder"])
def bbd(request, ref):
    df = pd.read_csv(ref / "seed001" / f"table6_bbd_{request.param}.csv")
    names = [c for c in df.columns if c not in ("No", "angle")]
    return request.param, fit_response_surface(df, "angle", space=_coded_space(names))


def test_table7_anova(bbd, ref, assert_printed):
    test, fit = bbd
    a = fit.anova().set_index("Source")
    t7 = pd.read_csv(ref / "seed001" / "table7_anova.csv", dtype=str).fillna("").query("test == @test")
    for row in t7.itertuples(index=False):
        assert_printed(a.loc[row.Source, "Sum of Squares"], row.SS, f"{test} {row.Source} SS")
        assert a.loc[row.Source, "df"] == int(row.df)
        if row.MS:
            assert_printed(a.loc[row.Source, "Mean Square"], row.MS, f"{test} {row.Source} MS")
        if row.p:
            assert_printed(a.loc[row.Source, "p-value"], row.p, f"{test} {row.Source} p")


def test_table7_fit_statistics(bbd, ref, assert_printed):
    test, fit = bbd
    row = pd.read_csv(ref / "seed001" / "table7_fitstats.csv", dtype=str).query("test == @test").iloc[0]
    fs = fit.fit_statistics
    assert_printed(fs["R²"], row.R2, "R2")
    assert_printed(fs["Adjusted R²"], row.adjR2, "adj R2")
    assert_printed(fs["C.V. %"], row.CV_percent, "CV")


def test_eq7_eq8_coded_equations(bbd, ref, assert_printed):
    test, fit = bbd
    eq = pd.read_csv(ref / "seed001" / "eq7_eq8_coded.csv", dtype={"coefficient": str})
    eq = eq[eq.equation == (7 if test == "seed" else 8)]
    for row in eq.itertuples(index=False):
        # Eq. 7 prints its second term as "4.32C_m": a typo for D_m; the file lists it as D_m
        # and the data give 4.3187, which prints as 4.32.
        got = fit.equation.coded.coefficient(row.term)
        assert_printed(got, row.coefficient, f"Eq. {row.equation} {row.term}")
    if test == "seed":
        # Eq. 7 leaves out the G_m term altogether; the data give +1.695 (p = 0.0032).
        assert fit.equation.coded.coefficient("G_m") == pytest.approx(1.695, abs=5e-4)
