"""ResponseSurface: a fitted model with Design-Expert's ANOVA, fit statistics and equations."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pandas as pd
import statsmodels.api as sm
from scipy import stats

from demcal.core.errors import DemcalWarning
from demcal.doe.factors import FactorSpace
from demcal.rsm.equation import Equation, Polynomial, as_matrix
from demcal.rsm.terms import model_matrix, term_name

__all__ = ["ResponseSurface", "ANOVA_COLUMNS", "replicate_groups"]

ANOVA_COLUMNS = ["Source", "Sum of Squares", "df", "Mean Square", "F-value", "p-value"]


def replicate_groups(coded: np.ndarray) -> list[np.ndarray]:
    """Row indices grouped by identical settings (the replicates that give pure error)."""
    keys = [tuple(np.round(r, 9)) for r in coded]
    groups: dict[tuple, list[int]] = {}
    for i, key in enumerate(keys):
        groups.setdefault(key, []).append(i)
    return [np.array(g) for g in groups.values()]


class ResponseSurface:
    """A least-squares polynomial fit in coded units.

    Built by :func:`demcal.rsm.fit_response_surface`. Blank ANOVA cells (e.g. the F of
    Residual) are NaN in the DataFrame and ``None`` in :meth:`to_dict`.
    """

    def __init__(
        self, space: FactorSpace, terms, coded, y, *, name: str = "response", model: str = "custom"
    ):
        self.space = space
        self.terms = list(terms)
        self.coded_settings = np.asarray(coded, dtype=float)
        self.y = np.asarray(y, dtype=float)
        self.name = name
        self.model = model
        self.X = model_matrix(self.coded_settings, self.terms)
        self.ols = sm.OLS(self.y, self.X).fit()
        self.term_names = [term_name(t, space.names) for t in self.terms]
        coefs = {(0,) * len(space): self.ols.params[0]}
        coefs.update({t: b for t, b in zip(self.terms, self.ols.params[1:], strict=True)})
        self.equation = Equation(space, coefs)

    # ---- basic quantities -------------------------------------------------------------
    @property
    def n(self) -> int:
        return self.X.shape[0]

    @property
    def p(self) -> int:
        return self.X.shape[1]

    @property
    def fitted(self) -> np.ndarray:
        return self.ols.fittedvalues

    @property
    def residuals(self) -> np.ndarray:
        return self.ols.resid

    @property
    def mse(self) -> float:
        return float(self.ols.mse_resid)

    @property
    def leverage(self) -> np.ndarray:
        return self.ols.get_influence().hat_matrix_diag

    @property
    def actual_equation(self) -> Polynomial:
        return self.equation.actual

    def predict(self, actual) -> np.ndarray:
        """Predictions at actual settings (array, mapping or DataFrame by factor name)."""
        return self.equation.predict(as_matrix(actual, self.space))

    def term_ss(self) -> np.ndarray:
        """Partial (type III) sums of squares of the terms: t^2 * MSE = b^2 / (X'X)^-1_jj."""
        return np.asarray(self.ols.tvalues[1:]) ** 2 * self.mse

    def pure_error(self) -> tuple[float, int]:
        ss, df = 0.0, 0
        for g in replicate_groups(self.coded_settings):
            if g.size > 1:
                v = self.y[g]
                ss += float(((v - v.mean()) ** 2).sum())
                df += g.size - 1
        return ss, df

    # ---- tables -----------------------------------------------------------------------
    def anova(self) -> pd.DataFrame:
        """Design-Expert layout: Model, terms, Residual, Lack of Fit, Pure Error, Cor Total."""
        dfe = int(self.ols.df_resid)
        mse = self.mse
        sse = float(self.ols.ssr)
        sst = float(self.ols.centered_tss)
        rows = []

        def row(src, ss, df, test=True, den=mse, dfd=dfe):
            ms = ss / df if df > 0 else math.nan
            if test and df > 0 and den > 0:
                f = ms / den
                pv = float(stats.f.sf(f, df, dfd))
            else:
                f = pv = math.nan
            rows.append([src, ss, df, ms, f, pv])

        row("Model", sst - sse, self.p - 1)
        for nm, ss in zip(self.term_names, self.term_ss(), strict=True):
            row(nm, float(ss), 1)
        row("Residual", sse, dfe, test=False)
        pe_ss, pe_df = self.pure_error()
        lof_df = dfe - pe_df
        if pe_df > 0 and lof_df > 0:
            row("Lack of Fit", sse - pe_ss, lof_df, den=pe_ss / pe_df, dfd=pe_df)
            row("Pure Error", pe_ss, pe_df, test=False)
        row("Cor Total", sst, self.n - 1, test=False)
        rows[-1][3] = math.nan  # Design-Expert leaves Cor Total's mean square blank
        return pd.DataFrame(rows, columns=ANOVA_COLUMNS)

    @property
    def press(self) -> float:
        h = self.leverage
        if np.any(h >= 1 - 1e-9):
            rows = (np.nonzero(h >= 1 - 1e-9)[0] + 1).tolist()
            warnings.warn(
                f"{self.name}: run(s) {rows} have leverage 1 (the model passes through them "
                "whatever they measure): PRESS and Predicted R² are undefined (NaN)",
                DemcalWarning, stacklevel=2,
            )
            return math.nan
        return float(((self.residuals / (1 - h)) ** 2).sum())

    @property
    def fit_statistics(self) -> dict[str, float]:
        """Std. Dev., Mean, C.V. %, R², Adjusted R², Predicted R², PRESS, Adeq Precision."""
        sd = math.sqrt(self.mse)
        mean = float(self.y.mean())
        sst = float(self.ols.centered_tss)
        press = self.press
        # Adeq Precision: range of predictions over the average prediction std. error,
        # mean V(y_hat) = p * MSE / n (Design-Expert's definition).
        adeq = (
            float(np.ptp(self.fitted) / math.sqrt(self.p * self.mse / self.n))
            if self.mse > 0
            else math.inf
        )
        return {
            "Std. Dev.": sd,
            "Mean": mean,
            "C.V. %": 100.0 * sd / mean if mean != 0 else math.nan,
            "R²": float(self.ols.rsquared),
            "Adjusted R²": float(self.ols.rsquared_adj),
            "Predicted R²": 1.0 - press / sst if sst > 0 else math.nan,
            "PRESS": press,
            "Adeq Precision": adeq,
        }

    def coefficients(self) -> pd.DataFrame:
        """Coded coefficients with standard error, 95 % CI and VIF."""
        ci = np.asarray(self.ols.conf_int(0.05))
        vif = [math.nan] + [_vif(self.X, j) for j in range(1, self.p)]
        return pd.DataFrame(
            {
                "Term": ["Intercept"] + self.term_names,
                "Coefficient": np.asarray(self.ols.params),
                "Std. Error": np.asarray(self.ols.bse),
                "95% CI Low": ci[:, 0],
                "95% CI High": ci[:, 1],
                "VIF": vif,
            }
        )

    def to_dict(self) -> dict:
        """Every table cell, fit statistic and coefficient as a number (None for blanks)."""
        return {
            "response": self.name,
            "model": self.model,
            "terms": self.term_names,
            "factors": self.space.to_list(),
            "anova": _records(self.anova()),
            "fit_statistics": {k: _num(v) for k, v in self.fit_statistics.items()},
            "coefficients": _records(self.coefficients()),
            "coded_equation": {k: _num(v) for k, v in self.equation.coded.as_dict().items()},
            "actual_equation": {k: _num(v) for k, v in self.actual_equation.as_dict().items()},
        }

    def summary(self, digits: int = 4) -> str:
        """Plain-text ANOVA, fit statistics and both equations."""
        a = self.anova()
        lines = [
            f"Response: {self.name}   model: {self.model}",
            "",
            "ANOVA (partial sums of squares)",
        ]
        lines.append(
            f"{'Source':<14}{'Sum of Sq.':>14}{'df':>5}{'Mean Sq.':>14}"
            f"{'F-value':>12}{'p-value':>10}"
        )
        for r in a.itertuples(index=False):
            pv = "" if math.isnan(r[5]) else ("< 0.0001" if r[5] < 1e-4 else f"{r[5]:.4f}")
            lines.append(
                f"{r[0]:<14}{_fmt(r[1], digits):>14}{r[2]:>5}{_fmt(r[3], digits):>14}"
                f"{_fmt(r[4], digits):>12}{pv:>10}"
            )
        lines += ["", "Fit statistics"]
        lines += [f"  {k:<16}{_fmt(v, digits)}" for k, v in self.fit_statistics.items()]
        lines += [
            "",
            "Coded equation:",
            "  " + self.equation.coded.to_text(self.name),
            "Actual equation:",
            "  " + self.actual_equation.to_text(self.name),
        ]
        return "\n".join(lines)


def _vif(X: np.ndarray, j: int) -> float:
    others = np.delete(X, j, axis=1)
    beta, *_ = np.linalg.lstsq(others, X[:, j], rcond=None)
    r = X[:, j] - others @ beta
    ss = ((X[:, j] - X[:, j].mean()) ** 2).sum()
    return float(ss / (r @ r)) if r @ r > 0 else math.inf


def _num(v):
    if isinstance(v, int | np.integer) and not isinstance(v, bool):
        return int(v)
    v = float(v)
    return None if not math.isfinite(v) else v


def _records(df: pd.DataFrame) -> list[dict]:
    out = []
    for rec in df.to_dict(orient="records"):
        out.append(
            {k: (_num(v) if isinstance(v, int | float | np.number) else v) for k, v in rec.items()}
        )
    return out


def _fmt(v, digits: int) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    return f"{v:.{digits}g}" if abs(v) < 1e-3 or abs(v) >= 1e5 else f"{v:.{digits}f}"
