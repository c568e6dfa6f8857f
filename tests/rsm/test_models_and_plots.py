"""Model orders, term names, actual-unit equations, screening centres, figures."""

import matplotlib
import numpy as np
import pandas as pd
import pytest

from demcal.doe import Factor, FactorSpace, central_composite, full_factorial, plackett_burman
from demcal.rsm import fit_response_surface, screen_effects
from demcal.rsm.terms import hierarchy_closure, is_hierarchical, model_terms, parse_term, term_name


def test_model_orders_and_names():
    names = ["A", "B", "C"]
    assert len(model_terms(3, "linear")) == 3
    assert len(model_terms(3, "2fi")) == 6
    assert len(model_terms(3, "quadratic")) == 9
    cubic = model_terms(3, "cubic")
    assert len(cubic) == 19  # 3 + 6 + 10 degree-3 monomials (A^3, A^2*B, ..., A*B*C)
    assert "A*B*C" in [term_name(t, names) for t in cubic]
    assert parse_term("A^2*B", names) == (2, 1, 0)
    assert not is_hierarchical([(1, 1, 0)])
    assert hierarchy_closure([(1, 1, 0)]) == [(1, 0, 0), (0, 1, 0), (1, 1, 0)]


def test_actual_equation_equals_coded_predictions_with_descending_factor(rng):
    space = FactorSpace([Factor("B_s", 0.9, 0.82), Factor("C_s", 0.25, 0.33)])
    d = central_composite(space, centre_points=5)
    y = 3 + d.coded @ [1.0, -2.0] + d.coded[:, 0] * d.coded[:, 1] + rng.normal(0, 0.1, d.n_runs)
    fit = fit_response_surface(d, y)
    x = space.to_actual(rng.uniform(-1.4, 1.4, (20, 2)))
    np.testing.assert_allclose(fit.actual_equation(x), fit.predict(x), rtol=1e-10)


def test_cubic_fit_on_full_factorial_with_centres_is_exact_for_cubic_data():
    d = central_composite(2, kind="face-centred", centre_points=3)
    x = d.coded
    y = 1 + x[:, 0] ** 2 * x[:, 1] + 0.5 * x[:, 0]
    fit = fit_response_surface(d, y, terms=["A", "B", "A*B", "A^2", "B^2", "A^2*B"])
    assert fit.equation.coded.coefficient("A^2*B") == pytest.approx(1.0)
    assert fit.fit_statistics["R²"] == pytest.approx(1.0)


def test_screening_with_replicated_centres_adds_pure_error_and_curvature(rng):
    d = plackett_burman(5, centre_points=3)
    y = 10 + 3 * d.coded[:, 0] + np.where(np.array(d.point_type) == "centre", 4.0, 0.0)
    y = y + rng.normal(0, 0.05, d.n_runs)
    res = screen_effects(d, y)
    assert res.error_df == 12 - 1 - 5 + 2  # dummies + centre replicates
    t = res.table.set_index("Term")
    assert t.loc["Curvature", "p-value"] < 1e-4
    assert t.loc["A", "Effect"] == pytest.approx(6.0, abs=0.1)
    assert res.significant() == ["A"]
    assert t["% Contribution"].drop(["Residual", "Cor Total"]).sum() + \
        t.loc["Residual", "% Contribution"] == pytest.approx(100)


def test_full_factorial_linear_fit_anova_without_replicates_has_no_lack_of_fit():
    d = full_factorial(3)
    y = d.coded @ [1.0, 2.0, 3.0] + np.array([0.1, -0.1, 0.2, 0, 0, -0.2, 0.1, -0.1])
    a = fit_response_surface(d, y, model="linear").anova()
    assert "Lack of Fit" not in a.Source.tolist() and a.Source.iloc[-1] == "Cor Total"


def test_figures(seed002_fits, tmp_path):
    from demcal.rsm import plots

    assert matplotlib.get_backend().lower() == "agg"
    fit = seed002_fits["alpha1"]
    figs = plots.standard_figures(fit)
    assert set(figs) == {"diagnostics", "perturbation", "surface", "contour"}
    figs["surface"].savefig(tmp_path / "s.png")
    for f in figs.values():
        plots.close(f)
    fig = plots.contour_plot(fit, "X3", "X4", hold={"X2": 0.377})
    plots.close(fig)
    with pytest.raises(ValueError, match="one of X1"):
        plots.surface_plot(fit, "X2", "Q")
    df = pd.DataFrame(plackett_burman(4).coded, columns=list("ABCD"))
    df["y"] = np.arange(12.0)
    res = screen_effects(df, "y", space=FactorSpace(Factor(n, -1, 1) for n in "ABCD"))
    plots.close(plots.pareto_chart(res))
