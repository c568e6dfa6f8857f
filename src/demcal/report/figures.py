"""Figures for the calibration report, returned as base64 PNG for embedding in one HTML page.

Presentation only: every figure is drawn from result objects the workflow built (fits,
screening, the path table); nothing here computes a new number.

>>> import matplotlib.pyplot as plt
>>> fig, ax = plt.subplots(); _ = ax.plot([0, 1]); png_base64(fig)[:8]
'iVBORw0K'
"""

from __future__ import annotations

import base64
import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["file_base64", "png_base64", "steepest_figure", "surface_figures", "pareto_figure"]


def png_base64(fig, dpi: int = 90) -> str:
    """``fig`` as a base64 PNG string; the figure is closed."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode("ascii")


def file_base64(path: str) -> str:
    with open(path, "rb") as fh:
        return base64.b64encode(fh.read()).decode("ascii")


def pareto_figure(screening) -> str:
    from demcal.rsm.plots import pareto_chart

    return png_base64(pareto_chart(screening))


def steepest_figure(table, response: str, target: float) -> str:
    """Response and relative error along the steepest-ascent path."""
    fig, ax = plt.subplots(figsize=(6, 3.6))
    steps = table["Run"].to_numpy()
    ax.plot(steps, table[response], "o-", label=response)
    ax.axhline(target, color="k", ls="--", lw=0.8, label=f"target {target:g}")
    ax.set_xlabel("step")
    ax.set_ylabel(response)
    ax2 = ax.twinx()
    err = np.where(np.isfinite(table["relative_error_percent"]), table["relative_error_percent"], np.nan)
    ax2.bar(steps, err, alpha=0.25, color="tab:red", label="relative error %")
    ax2.set_ylabel("relative error (%)")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    return png_base64(fig)


def surface_figures(fit, hold: dict | None = None, limit: int = 3) -> list[tuple[str, str]]:
    """(title, png) of contour and 3-D surface plots for the strongest factor pairs of ``fit``."""
    from demcal.rsm.plots import contour_plot, surface_plot

    names = fit.space.names
    if len(names) < 2:
        return []
    used = [n for n in names if any(e and n == m for t in fit.terms for m, e in zip(names, t, strict=True))]
    pool = used if len(used) >= 2 else names
    pairs = [(a, b) for i, a in enumerate(pool) for b in pool[i + 1:]][:limit]
    out = []
    for a, b in pairs:
        out.append((f"{fit.name}: contour {a} x {b}", png_base64(contour_plot(fit, a, b, hold=hold))))
        out.append((f"{fit.name}: surface {a} x {b}", png_base64(surface_plot(fit, a, b, hold=hold))))
    return out
