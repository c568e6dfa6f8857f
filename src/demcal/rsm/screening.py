"""Two-level (Plackett-Burman) screening analysis.

Main effects only. The error is what the main effects leave: on a Plackett-Burman design that
is exactly the sum of squares of the unused (dummy) columns, as seed 001 uses it. Centre
points enter as a 1-df curvature term (factorial mean vs centre mean), so they test for
curvature instead of inflating the error; replicated centres add pure error.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import statsmodels.api as sm
from scipy import stats

from demcal.core.errors import ConfigError
from demcal.doe.factors import FactorSpace
from demcal.rsm.fit import prepare_data

__all__ = ["ScreeningResult", "screen_effects"]

SCREENING_COLUMNS = ["Term", "Effect", "Coefficient", "Sum of Squares", "df", "% Contribution",
                     "t-value", "F-value", "p-value"]


class ScreeningResult:
    """Effects table (one row per factor, plus Curvature, Residual, Cor Total)."""

    def __init__(self, table: pd.DataFrame, *, error_df: int, response: str, curvature: bool):
        self.table = table
        self.error_df = error_df
        self.response = response
        self.has_curvature = curvature

    @property
    def effects(self) -> pd.DataFrame:
        """Only the factor rows."""
        return self.table[~self.table["Term"].isin(["Curvature", "Residual", "Cor Total"])]

    def significant(self, alpha: float = 0.05) -> list[str]:
        """Factors with p < alpha, largest effect first."""
        e = self.effects
        e = e[e["p-value"] < alpha]
        return e.reindex(e["Effect"].abs().sort_values(ascending=False).index)["Term"].tolist()

    def t_critical(self, alpha: float = 0.05) -> float:
        """Two-sided t limit for the Pareto chart."""
        return float(stats.t.ppf(1 - alpha / 2, self.error_df))

    def to_dict(self) -> dict:
        from demcal.rsm.results import _records

        return {"response": self.response, "error_df": self.error_df,
                "effects": _records(self.table)}


def screen_effects(data, response, *, space: FactorSpace | None = None) -> ScreeningResult:
    """Main effects, sums of squares, contribution %, t, F and p of a two-level design.

    >>> from demcal.doe import plackett_burman
    >>> d = plackett_burman(3)
    >>> r = screen_effects(d, 10 + 2 * d.coded[:, 0] + np.sin(np.arange(12)))
    >>> r.effects["Term"].tolist()
    ['A', 'B', 'C']
    """
    space, coded, y = prepare_data(data, response, space)
    name = response if isinstance(response, str) else "response"
    centre = np.all(np.abs(coded) < 1e-9, axis=1)
    corner = np.all(np.isclose(np.abs(coded), 1.0), axis=1)
    if not np.all(centre | corner):
        raise ConfigError("a screening analysis needs two-level runs (coded +-1) and centre points only")
    n_f = int(corner.sum())
    cols = [np.ones(len(y)), *coded.T]
    curvature = bool(centre.any())
    if curvature:
        cols.append(centre.astype(float))
    X = np.column_stack(cols)
    if np.linalg.matrix_rank(X) < X.shape[1]:
        raise ConfigError("factor columns are aliased (not an orthogonal two-level design)")
    if len(y) <= X.shape[1]:
        raise ConfigError(
            f"{len(y)} runs leave no error for {len(space)} factors: use a design with unused "
            "(dummy) columns or replicated centre points"
        )
    fit = sm.OLS(y, X).fit()
    mse = float(fit.mse_resid)
    dfe = int(fit.df_resid)
    sst = float(fit.centered_tss)
    t = np.asarray(fit.tvalues)
    ss = t**2 * mse  # partial SS; equals N/4 * effect^2 for an orthogonal design
    rows = []
    for j, f in enumerate(space.names, start=1):
        b = float(fit.params[j])
        rows.append([f, 2 * b, b, ss[j], 1, 100 * ss[j] / sst, t[j], t[j] ** 2,
                     float(fit.pvalues[j])])
    if curvature:
        j = X.shape[1] - 1
        rows.append(["Curvature", math.nan, float(fit.params[j]), ss[j], 1, 100 * ss[j] / sst,
                     t[j], t[j] ** 2, float(fit.pvalues[j])])
    rows.append(["Residual", math.nan, math.nan, float(fit.ssr), dfe, 100 * fit.ssr / sst,
                 math.nan, math.nan, math.nan])
    rows.append(["Cor Total", math.nan, math.nan, sst, len(y) - 1, 100.0, math.nan, math.nan,
                 math.nan])
    if n_f == 0:
        raise ConfigError("no factorial runs in the data")
    table = pd.DataFrame(rows, columns=SCREENING_COLUMNS)
    return ScreeningResult(table, error_df=dfe, response=name, curvature=curvature)
