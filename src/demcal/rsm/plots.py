"""Figures: response surface, contour, perturbation, diagnostics, Pareto chart.

Matplotlib with the Agg backend (files, no window). Each function returns a Figure.
"""

from __future__ import annotations

from collections.abc import Mapping

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from scipy import stats  # noqa: E402

from demcal.core.errors import bad_value  # noqa: E402

__all__ = ["contour_plot", "diagnostics_plots", "pareto_chart", "perturbation_plot",
           "standard_figures", "surface_plot", "close"]


def close(fig) -> None:
    plt.close(fig)


def _grid(fit, x: str, y: str, hold: Mapping[str, float] | None, n: int):
    space = fit.space
    for name in (x, y):
        if name not in space.names:
            raise bad_value("factor", name, f"one of {', '.join(space.names)}")
    if x == y:
        raise bad_value("y", y, "a factor different from x")
    hold = dict(hold or {})
    fx, fy = space[x], space[y]
    gx = np.linspace(fx.low, fx.high, n)
    gy = np.linspace(fy.low, fy.high, n)
    X, Y = np.meshgrid(gx, gy)
    pts = {nm: np.full(X.size, hold.get(nm, space[nm].centre)) for nm in space.names}
    pts[x], pts[y] = X.ravel(), Y.ravel()
    Z = fit.predict(pts).reshape(X.shape)
    return X, Y, Z


def _label(f) -> str:
    return f"{f.name} [{f.unit}]" if f.unit else f.name


def surface_plot(fit, x: str, y: str, *, hold=None, n: int = 40):
    """3-D response surface of ``fit`` over factors x, y (others at ``hold`` or centre)."""
    X, Y, Z = _grid(fit, x, y, hold, n)
    fig = plt.figure(figsize=(6, 4.5))
    ax = fig.add_subplot(projection="3d")
    ax.plot_surface(X, Y, Z, cmap="viridis", linewidth=0, antialiased=True)
    ax.set_xlabel(_label(fit.space[x]))
    ax.set_ylabel(_label(fit.space[y]))
    ax.set_zlabel(fit.name)
    return fig


def contour_plot(fit, x: str, y: str, *, hold=None, n: int = 60, levels: int = 12):
    """Contour plot with the design points that lie in the plotted plane."""
    X, Y, Z = _grid(fit, x, y, hold, n)
    fig, ax = plt.subplots(figsize=(5.5, 4.5))
    cs = ax.contourf(X, Y, Z, levels=levels, cmap="viridis")
    ax.contour(X, Y, Z, levels=levels, colors="k", linewidths=0.4)
    fig.colorbar(cs, ax=ax, label=fit.name)
    actual = fit.space.to_actual(fit.coded_settings)
    ix, iy = fit.space.names.index(x), fit.space.names.index(y)
    ax.plot(actual[:, ix], actual[:, iy], "ro", ms=3)
    ax.set_xlabel(_label(fit.space[x]))
    ax.set_ylabel(_label(fit.space[y]))
    return fig


def perturbation_plot(fit, *, reference=None, n: int = 41):
    """Response as each factor moves from -1 to +1 (coded) through the reference point."""
    space = fit.space
    ref = np.zeros(len(space)) if reference is None else space.to_coded(
        [[reference.get(nm, f.centre) for nm, f in zip(space.names, space, strict=True)]])[0]
    t = np.linspace(-1, 1, n)
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for j, name in enumerate(space.names):
        pts = np.tile(ref, (n, 1))
        pts[:, j] = t
        ax.plot(t, fit.equation.predict_coded(pts), label=name)
    ax.set_xlabel("Deviation from reference point (coded)")
    ax.set_ylabel(fit.name)
    ax.legend()
    return fig


def diagnostics_plots(fit):
    """Normal probability of studentised residuals, residuals vs predicted, predicted vs actual."""
    infl = fit.ols.get_influence()
    r = np.asarray(infl.resid_studentized_external)
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    osm, osr = stats.probplot(r, dist="norm", fit=False)
    axes[0].plot(osr, stats.norm.cdf(osm) * 100, "o")
    axes[0].set_xlabel("Externally studentised residuals")
    axes[0].set_ylabel("Normal % probability")
    axes[1].plot(fit.fitted, r, "o")
    axes[1].axhline(0, color="k", lw=0.8)
    axes[1].set_xlabel("Predicted")
    axes[1].set_ylabel("Externally studentised residuals")
    axes[2].plot(fit.y, fit.fitted, "o")
    lim = [min(fit.y.min(), fit.fitted.min()), max(fit.y.max(), fit.fitted.max())]
    axes[2].plot(lim, lim, "k-", lw=0.8)
    axes[2].set_xlabel("Actual")
    axes[2].set_ylabel("Predicted")
    fig.suptitle(fit.name)
    fig.tight_layout()
    return fig


def pareto_chart(screening, *, alpha: float = 0.05):
    """Bars of |t| (standardised effects), largest first, with the t limit at ``alpha``."""
    e = screening.effects
    order = e["t-value"].abs().sort_values(ascending=True).index
    fig, ax = plt.subplots(figsize=(5.5, 0.35 * len(e) + 1.5))
    vals = e.loc[order, "t-value"]
    ax.barh(e.loc[order, "Term"], vals.abs(), color=np.where(vals > 0, "tab:orange", "tab:blue"))
    ax.axvline(screening.t_critical(alpha), color="k", ls="--", label=f"t limit (alpha={alpha})")
    ax.set_xlabel("|standardised effect| (t-value)")
    ax.legend(loc="lower right")
    ax.set_title(screening.response)
    fig.tight_layout()
    return fig


def standard_figures(result) -> dict:
    """The figures ``demcal analyze --plots`` writes for one result."""
    if hasattr(result, "effects"):
        return {"pareto": pareto_chart(result)}
    figs = {"diagnostics": diagnostics_plots(result), "perturbation": perturbation_plot(result)}
    names = result.space.names
    if len(names) >= 2:
        used = {n for t in result.terms for n, e in zip(names, t, strict=True) if e}
        pick = [n for n in names if n in used][:2]
        if len(pick) == 2:
            figs["surface"] = surface_plot(result, *pick, n=25)
            figs["contour"] = contour_plot(result, *pick, n=30)
    return figs
