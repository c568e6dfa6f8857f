"""One self-contained HTML page (plots embedded as PNG) plus CSV/JSON of every number.

:func:`write_report` takes a :class:`~demcal.workflow.CalibrationResult` and writes, into
``folder``: ``report.html``; ``runs.csv`` (every job of every stage); ``<stage>.csv`` (each
run table with its responses); ``results.json`` (materials, decisions, ANOVA tables, fit
statistics, equations, optimum, confirmation). No network, no scripts: the page opens the
same from a laptop, a cluster's file browser or a journal's supplementary material.

The page opens with the verdict (passed / FAILED / incomplete, with the confirmation
numbers) and the optimiser's warnings (optimum on the edge of the design space, tied
solutions). Every quantity carries its unit ("–" for dimensionless); pictures say which
view of which run they show and quote that run's tabulated responses.

Example::

    from demcal.workflow import calibrate, load
    from demcal.report import write_report
    write_report(calibrate(load("examples/rapeseed/project.toml", profile="quick")), "out/")
"""

from __future__ import annotations

import html
import json
import math
from pathlib import Path

import pandas as pd

from demcal._version import __version__
from demcal.core.io import atomic_write_json, atomic_write_text
from demcal.report import figures as fg
from demcal.report.bayes import bayes_html, bayes_json
from demcal.workflow.calibrate import response_unit
from demcal.workflow.plan import base_experiment
from demcal.workflow.stages import confirmation_sharpness

__all__ = ["write_report"]

_CSS = """body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;color:#222}
table{border-collapse:collapse;margin:.6em 0;font-size:13px}td,th{border:1px solid #bbb;padding:2px 6px;
text-align:right}th{background:#eee}td.l,th.l{text-align:left}h2{border-bottom:2px solid #357;margin-top:1.6em}
.fail{color:#b00}.ok{color:#070}img{max-width:100%;margin:.3em}figure{display:inline-block;margin:.4em}
figcaption{font-size:12px;color:#555;max-width:900px}code{background:#f4f4f4;padding:1px 3px}
.verdict{font-size:18px;font-weight:bold;padding:.5em .8em;border:2px solid}.verdict.ok{background:#eafbea}
.verdict.fail{background:#fdecec}.verdict.warn{color:#850;background:#fff6e0}.warn{color:#850}"""

#: Units of material fields (SI, as stored).
_MATERIAL_UNITS = {"density": "kg/m^3", "youngs_modulus": "Pa", "shear_modulus": "Pa", "poisson_ratio": "–",
                   "name": ""}
_NO_UNIT = {"Run", "seed", "status", "flags", "error", "key", "df", "Source", "Term", "response", "factor",
            "quantity", "statistic", "n", "within_tolerance", "label", "path", "source", "unit"}


def _unit_of(dimension: str) -> str:
    return response_unit("", dimension) or "–"


def _units(project) -> dict[str, str]:
    """Column/field name -> unit for everything of ``project`` a table may show."""
    kind = project.kind
    u = {n: _unit_of(d) for n, d in kind.settings.items()}
    for n, par in project.parameters.items():
        u[n] = u[par.path] = _unit_of(kind.parameters.get(par.path, "dimensionless"))
    for n, d in kind.responses.items():
        u[n] = _unit_of(d)
        u[f"{n}_relative_error_percent"] = "%"
    u.update({"relative_error_percent": "%", "wall_s": "s", "desirability": "–", "tolerance_percent": "%"})
    return u


def _head(name: str, units: dict | None) -> str:
    unit = (units or {}).get(name)
    return f"{name} [{unit}]" if unit and name not in _NO_UNIT else name


def _e(x) -> str:
    return html.escape(str(x))


def _num(v) -> str:
    if isinstance(v, float):
        if math.isnan(v):
            return ""
        return f"{v:.4g}" if abs(v) >= 1e-3 or v == 0 else f"{v:.3e}"
    return _e(v)


def _table(df: pd.DataFrame, drop=(), units: dict | None = None) -> str:
    """HTML table; a column with a unit in ``units`` gets it in its header ("angle_deg [deg]")."""
    cols = [c for c in df.columns if c not in drop]
    head = "".join(f"<th>{_e(_head(c, units))}</th>" for c in cols)
    body = []
    for _, r in df.iterrows():
        cells = []
        for c in cols:
            v = r[c]
            cls = ' class="l"' if isinstance(v, str) else ""
            if c == "status" and v == "failed":
                cls = ' class="l fail"'
            cells.append(f"<td{cls}>{_num(v)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>"


def _dict_table(d: dict, key="quantity", value="value", units: dict | None = None) -> str:
    """Two-column table with a third, ``unit``, when ``units`` is given ("–": dimensionless)."""
    cols = {key: list(d), value: list(d.values())}
    if units is not None:
        cols["unit"] = [units.get(k, "") for k in d]
    return _table(pd.DataFrame(cols))


def _img(png: str, caption: str) -> str:
    return (f'<figure><img alt="{_e(caption)}" src="data:image/png;base64,{png}">'
            f"<figcaption>{_e(caption)}</figcaption></figure>")


def _materials(project) -> str:
    base = base_experiment(project)
    units = _units(project)
    parts = ["<h2>Material card and fixed values</h2>"]
    for name, vals in base["materials"].items():
        parts.append(f"<h3>{_e(name)}</h3>" + _dict_table(vals, units=_MATERIAL_UNITS))
    for name, vals in base["interactions"].items():
        parts.append(f"<h3>{_e(name)}</h3>" + _dict_table(vals, units=dict.fromkeys(vals, "–")))
    profile = {f"profile.{k}": v for k, v in base["profile"].items()}
    parts.append("<h3>Experiment</h3>" + _dict_table(
        {"kind": base["kind"], "rolling_model": base["rolling_model"], **base["settings"], **profile},
        units={**units, **{k: ("" if k == "profile.name" else "–") for k in profile}}))
    pars = pd.DataFrame([{"factor": n, "path": p.path, "low": p.low, "high": p.high,
                          "hold": p.hold if p.hold is not None else (p.low + p.high) / 2,
                          "unit": units.get(n, "–"), "label": p.label} for n, p in project.parameters.items()])
    tg = pd.DataFrame([{"response": n, "target": t.value, "sd": t.sd if t.sd is not None else math.nan,
                        "unit": units.get(n, ""), "source": t.source} for n, t in project.targets.items()])
    parts.append("<h3>Parameters to calibrate</h3>" + (_table(pars) if len(pars) else "<p>none</p>"))
    parts.append("<h3>Measured targets</h3>" + (_table(tg) if len(tg) else "<p>none</p>"))
    return "".join(parts)


def _stat_units(unit: str) -> dict[str, str]:
    sq = f"{unit}²" if unit not in ("", "–") else "–"
    return {"Std. Dev.": unit, "Mean": unit, "C.V. %": "%", "R²": "–", "Adjusted R²": "–",
            "Predicted R²": "–", "PRESS": sq, "Adeq Precision": "–"}


def _fit_html(fit, units: dict) -> str:
    a = fit.anova().copy()
    st = fit.fit_statistics
    unit = units.get(fit.name, "")
    sq = f"{unit}²" if unit not in ("", "–") else "–"
    a_units = {"Sum of Squares": sq, "Mean Square": sq, "F-value": "–", "p-value": "–"}
    factor_units = ", ".join(f"{n} [{units.get(n, '–')}]" for n in fit.space.names)
    return (f"<h4>{_e(fit.name)} [{_e(unit)}] — {_e(fit.model)} model</h4>" + _table(a, units=a_units)
            + _dict_table({k: float(v) for k, v in st.items()}, "statistic", units=_stat_units(unit))
            + f"<p>Coded: <code>{_e(fit.equation.coded.to_text(fit.name))}</code> (factors from −1 to +1, "
              f"{_e(fit.name)} in {_e(unit)})</p>"
            + f"<p>Actual: <code>{_e(fit.actual_equation.to_text(fit.name))}</code> ({_e(factor_units)}; "
              f"{_e(fit.name)} in {_e(unit)})</p>")


def _picture_caption(i: int, row, kind, units: dict) -> str:
    resp = ", ".join(f"{r} = {_num(float(row[r]))} {units.get(r, '')}".rstrip() for r in kind.responses
                     if r in row.index)
    if "angle_silhouette_deg" in kind.responses:  # the pile pictures of experiments.plots.plot_pile
        what = ("side view of this run's pile. Left: the particles of the first measuring plane with its "
                "two fitted flanks; the title's angle is the mean over all fitted flanks of all planes "
                "(= angle_deg). Right: silhouette view 1 of 2; its angle is one of the two views averaged "
                "into angle_silhouette_deg, so it may differ from the table.")
    else:
        what = "picture of this run."
    return f"Run {i} (seed {row['seed']}): {what} This run's tabulated responses: {resp}."


def _stage_html(s, project, prev: dict) -> str:
    title = s.name.replace("_", " ")
    parts = [f"<h2>{_e(title.capitalize())}</h2>"]
    if not s.complete:
        return parts[0] + "<p>Not finished: run <code>demcal calibrate</code> again to resume.</p>"
    sm = s.summary
    units = _units(project)
    if s.name == "screening":
        parts.append(f"<p>Design: Plackett-Burman, {len(s.table)} runs. Chosen factors (p &lt; "
                     f"{sm['alpha']}, topped up/cut by the rules): <b>{_e(', '.join(sm['chosen']))}</b></p>")
        if sm.get("dropped_runs"):
            why = "; ".join(f"run {k}: {v}" for k, v in (sm.get("dropped_why") or {}).items())
            parts.append(f"<p><b>Runs left out</b> (no finite {_e(sm['response'])}): "
                         f"{_e(', '.join(map(str, sm['dropped_runs'])))} of {len(s.table)}. The effects below "
                         f"are the least-squares fit of the other {len(s.table) - len(sm['dropped_runs'])} "
                         f"runs: the design is no longer orthogonal, so they are correlated a little, and "
                         f"a lost run at an extreme corner biases the effects of its factors. Why: "
                         f"{_e(why)}</p>")
        sr = s.objects["screening"]
        parts.append(_table(sr.table) + _img(fg.pareto_figure(sr), "Pareto chart of standardised effects "
                                                                  "(t-values, dimensionless)"))
    elif s.name == "steepest":
        ranges = "; ".join(f"{n} {a:.4g} to {b:.4g} {units.get(n, '–')}" for n, (a, b) in sm["ranges"].items())
        parts.append(f"<p>Path: {_e(sm['how'])}. Best step {sm['best_step']}; next ranges: "
                     f"{_e(ranges)} (as {sm['levels']} levels).</p>")
        for n, why in sm.get("screening_ranges_kept", {}).items():
            parts.append(f"<p class='warn'>{_e(n)}: {_e(why)}.</p>")
        unit = units.get(sm["response"], "")
        parts.append(_img(fg.steepest_figure(s.table, sm["response"], sm["target"], unit=unit),
                          f"Steepest path: measured {sm['response']} [{unit}] of each step (the values of the "
                          "run table below) and the relative error to the target [%]"))
    elif s.name == "response_surface":
        parts.append(f"<p>Design: {_e(sm['design'])} on {_e(', '.join(sm['factors']))}, "
                     f"{len(s.table)} runs"
                     + (f" ({sm['replicates']} passes of the design)" if sm.get("replicates", 1) > 1 else "")
                     + ". Runs without a finite response (left out of the fit): "
                     f"{_e(json.dumps(sm['dropped_runs']))}</p>")
        opt = prev.get("optimisation")
        hold = (opt.summary.get("settings") if opt is not None and opt.complete else None) or {}
        for fit in s.objects["fits"].values():
            parts.append(_fit_html(fit, units))
            for cap, png in fg.surface_figures(fit, hold=hold, units=units,
                                               labels={n: p.label for n, p in project.parameters.items()}):
                parts.append(_img(png, cap))
    elif s.name == "optimisation":
        parts.append(f"<p>{_e(sm['how'])}</p>" + _dict_table(sm["settings"], "factor", units=units))
        if sm.get("predictions"):
            parts.append("<p>Predicted at the optimum (model):</p>"
                         + _dict_table(sm["predictions"], "response", units=units))
        if sm.get("solutions"):
            sols = pd.DataFrame([{"rank": i + 1, **x["settings"], **x["predictions"],
                                  "desirability": x["desirability"]} for i, x in enumerate(sm["solutions"])])
            parts.append("<p>Ranked solutions:</p>" + _table(sols, units=units))
        for w in sm.get("warnings", []):
            parts.append(f'<p class="warn">warning: {_e(w)}</p>')
    elif s.name == "bayesian":
        parts.append(bayes_html(s))
    elif s.name == "sweep":
        from demcal.report.sweep import sweep_figure, sweep_text

        fu, ru = units.get(sm["factor"], ""), units.get(sm["response"], "")
        cls = ' class="warn"' if sm.get("error") else ""
        parts.append(f"<p{cls}>{_e(sweep_text(sm, ru))}</p>"
                     + _img(sweep_figure(sm, s.table, factor_unit=fu, response_unit=ru),
                            f"Sweep of {sm['factor']}: simulated {sm['response']} [{ru or '–'}], quadratic fit, "
                            "measured value and inversion"))
    elif s.name == "confirmation":
        rows = pd.DataFrame([{"response": k, **v, "unit": units.get(k, "")} for k, v in sm["responses"].items()])
        parts.append(f"<p>{len(s.table)} replicate run(s) at the optimum; tolerance "
                     f"{sm['tolerance_percent']} % (relative error of the mean to the target).</p>"
                     + _table(rows, units={"relative_error_percent": "%"}))
        for k, v in sm["responses"].items():
            line = confirmation_sharpness(k, v, sm["tolerance_percent"], units.get(k, ""))
            if line:
                parts.append(f"<p class='warn'>{_e(line)}</p>")
        pics = [p for p in sm.get("pictures", []) if Path(p).exists()]
        for i, row in enumerate(s.table.itertuples(index=False), start=1):
            r = pd.Series(row._asdict())
            for p in pics:
                if Path(p).parent.name.startswith(str(r["key"])):
                    parts.append(_img(fg.file_base64(p), _picture_caption(i, r, project.kind, units)))
    elif s.name == "validation":
        parts.append(_validation_html(sm))
    if s.table is not None:
        parts.append(f"<details><summary>Runs ({len(s.table)})</summary>"
                     + _table(s.table, drop=("key",), units=units) + "</details>")
    return "".join(parts)


def _validation_html(sm: dict) -> str:
    """The validation stage: verdict, simulated vs bench per speed (rates with Wilson 95 %
    intervals, Eq. 15 relative errors, within tolerance or not), driving torque, the plot and the
    device pictures (metering helper)."""
    rows = []
    for r in sm.get("rows", []):
        row = {"speed [r/min]": r["speed_rpm"], "cells": r["cells"], "runs": r["runs"]}
        for k in ("qualified_rate", "multiple_rate", "missed_rate"):
            name = k.replace("_rate", "")
            sim = r.get(f"sim_{k}")
            row[f"{name} sim [%]"] = (f"{sim:.1f} ({r[f'sim_{k}_low']:.1f}–{r[f'sim_{k}_high']:.1f})"
                                      if sim is not None and math.isfinite(sim) else "–")
            row[f"{name} bench [%]"] = r.get(f"bench_{k}")
            err, ok = r.get(f"{k}_relative_error_percent"), r.get(f"{k}_within_tolerance")
            row[f"{name} rel. error [%]"] = err
            row[f"{name} verdict"] = "–" if ok is None else ("within" if ok else "outside")
            inside = r.get(f"{k}_bench_in_interval_95")
            row[f"{name} bench in 95 %"] = "–" if inside is None else ("yes" if inside else "no")
        row["driving torque [N m]"] = r.get("driving_torque_Nm")
        rows.append(row)
    out = [f"<p>Device: <b>{_e(sm.get('device'))}</b> at the calibrated optimum; verdict against the "
           f"bench (tolerance {sm.get('tolerance_percent')} % relative error, seed 000 Eq. 15): "
           f"<b>{_e(sm.get('verdict'))}</b>. {_e(sm.get('definitions', ''))}. Intervals: Wilson 95 %.</p>"]
    if rows:
        out.append(_table(pd.DataFrame(rows)))
    flags = sorted({r["flags"] for r in sm.get("rows", []) if r.get("flags")})
    for f in flags:
        out.append(f'<p class="warn">flagged: {_e(f)}</p>')
    if sm.get("plot") and Path(sm["plot"]).exists():
        out.append(_img(fg.file_base64(sm["plot"]), "Cell-count rates vs speed: simulated (Wilson 95 % intervals) "
                                                    "and bench [%]"))
    for p in sm.get("pictures", []):
        if Path(p).exists():
            out.append(_img(fg.file_base64(p), f"The device with its seeds at the end of a run ({Path(p).stem})"))
    return "".join(out)


def _top(result) -> str:
    """The verdict box and the optimiser's warnings: the first thing on the page."""
    v = result.verdict
    cls = {"passed": "ok", "failed": "fail"}.get(v.state, "warn")
    out = [f'<p class="verdict {cls}" id="verdict">{_e(v.text)}</p>']
    opt = result.stage("optimisation")
    for w in (opt.summary.get("warnings", []) if opt is not None and opt.complete else []):
        out.append(f'<p class="warn">warning: {_e(w)}</p>')
    return "".join(out)


def write_report(result, folder: str | Path) -> Path:
    """Write report.html, per-stage CSVs, runs.csv and results.json into ``folder``; returns the page."""
    from demcal.workflow.store import RunStore

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    project = result.project
    verdict = result.verdict
    body = [f"<h1>{_e(project.project.name)}</h1>", _top(result),
            f"<p>Project file <code>{_e(project.path)}</code>, profile "
            f"<b>{_e(project.profile_name or 'default')}</b>, demcal {__version__}. Stages: "
            + ("all run" if result.complete else '<span class="fail">not all run</span>') + ".</p>",
            _materials(project)]
    data: dict = {"project": project.project.model_dump(), "profile": project.profile_name,
                  "demcal_version": __version__, "complete": result.complete,
                  "verdict": {"state": verdict.state, "text": verdict.text},
                  "units": _units(project), "experiment": base_experiment(project), "stages": {}}
    prev = {s.name: s for s in result.stages}
    for s in result.stages:
        body.append(_stage_html(s, project, prev))
        data["stages"][s.name] = {"complete": s.complete, "summary": s.summary}
        if s.table is not None:
            p = folder / f"{s.name}.csv"
            atomic_write_text(p, s.table.to_csv(index=False, float_format="%.10g"))
            data["stages"][s.name]["table_csv"] = p.name
    with RunStore(result.store_path, readonly=True) as store:
        jobs = store.jobs()
    runs = pd.DataFrame([{"key": j["key"], "status": j["status"], "seed": j["seed"],
                          "wall_s": j["wall_s"], "error": j["error"] or "", **j["parameters"],
                          **((j.get("result") or {}).get("responses") or {})} for j in jobs])
    atomic_write_text(folder / "runs.csv", runs.to_csv(index=False, float_format="%.10g"))
    data.update(bayes_json(result))  # posterior per parameter, runs_used (bayesian strategy)
    atomic_write_json(folder / "results.json", _clean(data))
    page = ("<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{_e(project.project.name)} — demcal calibration report</title>"
            f"<style>{_CSS}</style></head><body>{''.join(body)}</body></html>")
    return atomic_write_text(folder / "report.html", page)


def _clean(x):
    """NaN/inf -> None so results.json is strict JSON."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if hasattr(x, "item") and not isinstance(x, str | bytes):
        try:
            return _clean(x.item())
        except (TypeError, ValueError):
            return str(x)
    return x
