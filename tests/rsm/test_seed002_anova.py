"""Seed 002 (rapeseed): Table 7 ANOVA and Eq. 5 from Table 6's raw data."""

import pandas as pd
import pytest

from demcal.rsm import backward_elimination, refit

RESPONSES = ("alpha1", "alpha2", "alpha3")


@pytest.fixture(scope="module")
def table7(ref):
    return pd.read_csv(ref / "seed002" / "table7_anova.csv", dtype=str).fillna("")


@pytest.mark.parametrize("resp", RESPONSES)
def test_table7_every_printed_cell(seed002_fits, table7, resp, assert_printed):
    anova = seed002_fits[resp].anova().set_index("Source")
    for row in table7.itertuples(index=False):
        src = row.Source
        ss, f, p = (getattr(row, f"{c}_{resp}") for c in ("SS", "F", "p"))
        assert_printed(anova.loc[src, "Sum of Squares"], ss, f"{resp} {src} SS")
        if f:
            assert_printed(anova.loc[src, "F-value"], f, f"{resp} {src} F")
            assert_printed(anova.loc[src, "p-value"], p, f"{resp} {src} p")


@pytest.mark.parametrize("resp", RESPONSES)
def test_table7_degrees_of_freedom_and_pure_error_from_five_centres(seed002_fits, resp):
    a = seed002_fits[resp].anova().set_index("Source")
    assert a.loc["Model", "df"] == 14 and a.loc["Residual", "df"] == 14
    assert a.loc["Lack of Fit", "df"] == 10 and a.loc["Pure Error", "df"] == 4
    assert a.loc["Cor Total", "df"] == 28


def test_table7_r2_and_cv(seed002_fits, ref, assert_printed):
    stats = pd.read_csv(ref / "seed002" / "table7_fitstats.csv", dtype=str)
    for row in stats.itertuples(index=False):
        fs = seed002_fits[row.response].fit_statistics
        assert_printed(fs["R²"], row.R2, f"{row.response} R2")
        assert_printed(fs["C.V. %"], row.CV_percent, f"{row.response} CV")


def test_fit_statistics_are_consistent(seed002_fits):
    f = seed002_fits["alpha1"]
    fs = f.fit_statistics
    assert fs["C.V. %"] == pytest.approx(100 * fs["Std. Dev."] / fs["Mean"])
    sst = f.anova().set_index("Source").loc["Cor Total", "Sum of Squares"]
    assert fs["Predicted R²"] == pytest.approx(1 - fs["PRESS"] / sst)
    assert fs["Adjusted R²"] < fs["R²"] and fs["Predicted R²"] < fs["Adjusted R²"]
    assert fs["Adeq Precision"] > 4


@pytest.fixture(scope="module")
def eq5(ref):
    return pd.read_csv(ref / "seed002" / "eq5_actual.csv", dtype={"coefficient": str})


@pytest.mark.parametrize("resp", RESPONSES)
def test_eq5_actual_unit_refit_of_reduced_model(seed002_fits, resp, eq5, assert_printed):
    eq = eq5.query("response == @resp")
    terms = [t for t in eq.term if t != "Intercept"]
    reduced = refit(seed002_fits[resp], terms)
    actual = reduced.actual_equation
    assert set(actual.as_dict()) == set(eq.term)  # hierarchical: no extra actual-unit terms
    for row in eq.itertuples(index=False):
        assert_printed(actual.coefficient(row.term), row.coefficient, f"{resp} {row.term}")


@pytest.mark.parametrize("resp", ["alpha1", "alpha2"])
def test_backward_elimination_finds_eq5_terms(seed002_fits, resp, eq5):
    eq = eq5.query("response == @resp")
    reduced = backward_elimination(seed002_fits[resp], 0.05, hierarchy=True)
    assert set(reduced.term_names) == set(eq.term) - {"Intercept"}


def test_backward_elimination_alpha3_keeps_x3x4_where_paper_drops_it(seed002_fits):
    # The paper's own Table 7 gives X3*X4 p = 0.0421 < 0.05 for alpha3 (printed without a star);
    # backward elimination at alpha = 0.05 therefore keeps it, while Eq. 5 leaves it out. The
    # paper's term list is reproduced exactly by the explicit refit above.
    reduced = backward_elimination(seed002_fits["alpha3"], 0.05)
    assert set(reduced.term_names) == {"X2", "X3", "X4", "X2*X3", "X3*X4", "X2^2"}


def test_backward_elimination_without_hierarchy_may_drop_parents(seed002_fits):
    # Without hierarchy alpha1 keeps X1^2 (p < 0.05 once X1's interactions have gone).
    free = backward_elimination(seed002_fits["alpha1"], 0.05, hierarchy=False)
    assert "X1^2" in free.term_names and "X1" not in free.term_names
