"""Report section of the bayesian strategy: posterior, corner plot, valleys, runs per iteration.

Presentation only: every number comes from the ``bayesian`` stage the strategy built
(:mod:`demcal.workflow.strategies.bayes`); the figures are drawn from its posterior samples
and surrogates.

>>> bayes_json(type("R", (), {"stages": []})())
{}
"""

from __future__ import annotations

import html

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from demcal.report.figures import png_base64  # noqa: E402

__all__ = ["bayes_html", "bayes_json", "corner_figure", "iterations_figure", "valley_figure"]


def _e(x) -> str:
    return html.escape(str(x))


def corner_figure(samples: np.ndarray, names: list[str], best: dict | None = None) -> str:
    """Marginal histograms on the diagonal, pairwise sample clouds below it."""
    k = len(names)
    fig, axes = plt.subplots(k, k, figsize=(2.4 * k + 0.6, 2.4 * k + 0.6), squeeze=False)
    for i in range(k):
        for j in range(k):
            ax = axes[i, j]
            if j > i:
                ax.axis("off")
                continue
            if i == j:
                ax.hist(samples[:, i], bins=40, color="tab:blue", alpha=0.7)
                lo, hi = np.quantile(samples[:, i], [0.05, 0.95])
                for q in (lo, hi):
                    ax.axvline(q, color="k", ls="--", lw=0.8)
                ax.set_yticks([])
            else:
                ax.hist2d(samples[:, j], samples[:, i], bins=40, cmap="Blues")
                if best:
                    ax.plot(best[names[j]], best[names[i]], "r+", ms=10)
            if i == k - 1:
                ax.set_xlabel(names[j])
            if j == 0 and i > 0:
                ax.set_ylabel(names[i])
    fig.tight_layout()
    return png_base64(fig)


def valley_figure(u, v, chi2, a: str, b: str, ranges: dict, samples=None, ia=0, ib=1, best=None) -> str:
    """Misfit (sum of squared target errors in SDs) over parameters ``a`` x ``b``, others at the best point."""
    (alo, ahi), (blo, bhi) = ranges[a], ranges[b]
    x = alo + (np.asarray(u) + 1) / 2 * (ahi - alo)
    y = blo + (np.asarray(v) + 1) / 2 * (bhi - blo)
    fig, ax = plt.subplots(figsize=(4.6, 3.8))
    d = chi2 - chi2.min()
    cs = ax.contourf(x, y, np.log10(1 + d), levels=20, cmap="viridis_r")
    ax.contour(x, y, d, levels=[1.0, 4.0, 9.0], colors=["w", "w", "w"], linewidths=[1.5, 1.0, 0.6])
    if samples is not None:
        ax.plot(samples[::20, ia], samples[::20, ib], ".", color="tab:red", ms=1.5, alpha=0.5)
    if best:
        ax.plot(best[a], best[b], "r+", ms=12)
    fig.colorbar(cs, ax=ax, label="log10(1 + misfit above the best)")
    ax.set_xlabel(a)
    ax.set_ylabel(b)
    ax.set_title("white: 1, 2, 3 SD above the best fit", fontsize=9)
    fig.tight_layout()
    return png_base64(fig)


def iterations_figure(iterations: list[dict]) -> str:
    """Runs per iteration (bars) and the surrogate's variance against the targets' (line)."""
    fig, ax = plt.subplots(figsize=(5.5, 3.2))
    it = [d["iteration"] for d in iterations]
    ax.bar(it, [d["runs"] for d in iterations], color="tab:blue", alpha=0.7)
    ax.set_xlabel("iteration (0: space-filling design)")
    ax.set_ylabel("runs")
    ax2 = ax.twinx()
    # a fill batch (design too small for a surrogate) has no ratio: left out of the line
    fitted = [(d["iteration"], max(d["surrogate_ratio"], 1e-6)) for d in iterations
              if d.get("surrogate_ratio") is not None]
    ax2.semilogy([i for i, _ in fitted], [r for _, r in fitted], "o-", color="tab:red")
    ax2.set_ylabel("surrogate variance / target SD²", color="tab:red")
    fig.tight_layout()
    return png_base64(fig)


def _img(png: str, caption: str) -> str:
    return (f'<figure><img alt="{_e(caption)}" src="data:image/png;base64,{png}">'
            f"<figcaption>{_e(caption)}</figcaption></figure>")


def _table(df: pd.DataFrame) -> str:
    head = "".join(f"<th>{_e(c)}</th>" for c in df.columns)
    rows = []
    for _, r in df.iterrows():
        cells = []
        for v in r:
            if isinstance(v, float):
                cells.append(f"<td>{v:.4g}</td>")
            else:
                cells.append(f'<td class="l">{_e(v)}</td>')
        rows.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><tr>{head}</tr>{''.join(rows)}</table>"


def bayes_html(stage) -> str:
    """The HTML of the ``bayesian`` stage (its heading is written by the caller)."""
    sm, ob = stage.summary, stage.objects
    names = sm["parameters"]
    ident = sm["identifiability"]["parameters"]
    parts = [f"<p>Sequential Bayesian calibration: {sm['runs_used']} simulations in "
             f"{len(sm['iterations'])} iterations (tests: {_e(', '.join(sm['tests']))}); stopped: "
             f"<b>{_e(sm['stopped'])}</b> ("
             + ("posterior stable" if sm["stopped"] == "stable" else "budget max_runs spent") + ").</p>"]
    post = pd.DataFrame([{"parameter": n, "mean": p["mean"], "sd": p["sd"], "90 % low": p["interval_90"][0],
                          "90 % high": p["interval_90"][1], "best fit": sm["best"][n],
                          "prior low": sm["ranges"][n][0], "prior high": sm["ranges"][n][1],
                          "SD / prior SD": ident[n]["sd_ratio"],
                          "determined": "yes" if ident[n]["determined"] else "NO"}
                         for n, p in sm["posterior"].items()])
    parts.append("<h3>Posterior</h3>" + _table(post))
    parts.append("<h3>What the data determine</h3><ul>"
                 + "".join(f"<li>{_e(v)}</li>" for v in sm["verdicts"].values()) + "</ul>")
    corr = sm["identifiability"]["correlation"]
    if corr:
        parts.append("<p>Posterior correlations: " + ", ".join(f"{_e(k.replace('|', ' x '))} {v:+.2f}"
                                                              for k, v in corr.items()) + "</p>")
    tg = pd.DataFrame([{"target": k, **v} for k, v in sm["targets"].items()])
    parts.append("<h3>Targets at the best fit (surrogate)</h3>" + _table(tg))
    if "samples" in ob:
        parts.append(_img(corner_figure(ob["samples"], names, sm["best"]), "posterior corner plot"))
    for (a, b), (u, v, chi2) in list(ob.get("valleys", {}).items())[:10]:
        parts.append(_img(valley_figure(u, v, chi2, a, b, sm["ranges"], ob.get("samples"), names.index(a),
                                        names.index(b), sm["best"]), f"valley of equal fit: {a} x {b}"))
    its = pd.DataFrame([{"iteration": d["iteration"], "points": d["points"], "runs": d["runs"],
                         "surrogate var / SD²": d["surrogate_ratio"],
                         "max mean change / SD": (d.get("change") or {}).get("mean", float("nan")),
                         "max SD change / SD": (d.get("change") or {}).get("sd", float("nan")),
                         "stop": d.get("stop") or ""} for d in sm["iterations"]])
    parts.append("<h3>Iterations</h3>" + _table(its) + _img(iterations_figure(sm["iterations"]), "runs per iteration"))
    return "".join(parts)


def bayes_json(result) -> dict:
    """``posterior`` (per parameter mean, sd, interval_90) and ``runs_used`` for results.json."""
    for s in result.stages:
        if s.name == "bayesian" and s.complete:
            sm = s.summary
            return {"strategy": "bayesian", "posterior": sm["posterior"], "runs_used": sm["runs_used"],
                    "identifiability": sm["verdicts"]}
    return {}
