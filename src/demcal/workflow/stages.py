"""The calibration stages: screening -> steepest ascent -> response surface -> optimum -> confirmation.

Each stage function takes the :class:`~demcal.workflow.calibrate.Context` (project, store,
job runner) and what earlier stages decided, asks for its jobs, and returns a
:class:`StageResult`. Stages are deterministic functions of the project and the stored job
results, so a resumed calibration rebuilds every decision exactly and reruns nothing.

Rules (the papers' practice, made explicit):

* screening keeps the factors with p < ``alpha``; fewer than ``min_factors`` are topped up
  with the largest remaining |effects|, more than ``max_factors`` are cut to the largest;
* steepest ascent climbs from the screening centre along the first-order model's gradient
  towards the target (ascent when the centre is below it), or along a path given by hand;
  the step with the smallest relative error and its neighbours become the next ranges (a factor
  the bounds stopped there, left under half a step of range, keeps its screening range);
* the response surface is fitted on the runs with a finite response; failed or unmeasured
  runs are listed, not silently dropped;
* optimisation hits every target with a Derringer target goal (limits: the observed range
  widened to include the target), other parameters held.

>>> STAGES
('screening', 'steepest', 'response_surface', 'optimisation', 'confirmation')
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from demcal.core.errors import ConfigError, DemcalError

__all__ = ["STAGES", "StageResult", "WorkflowError", "confirmation", "optimisation", "optimum_warnings",
           "response_surface", "screening", "steepest"]

STAGES = ("screening", "steepest", "response_surface", "optimisation", "confirmation")
#: A steepest-path neighbour range under this many steps means the bounds stopped the factor:
#: it keeps its screening range.
MIN_RANGE_STEPS = 0.5
#: Seed offsets: each stage's runs get their own seeds (design centre replicates differ,
#: confirmation replicates are new piles, not repeats of design runs).
_SEED_OFFSET = {"screening": 0, "steepest": 1000, "response_surface": 2000, "confirmation": 10000}


class WorkflowError(DemcalError, RuntimeError):
    """A stage cannot go on (too many failed runs, an unanalysable design)."""


@dataclass
class StageResult:
    """What one stage did: its run table, decisions (JSON ``summary``) and analysis objects."""

    name: str
    complete: bool
    table: pd.DataFrame | None = None
    design: object = None
    summary: dict = field(default_factory=dict)
    objects: dict = field(default_factory=dict)


def _targets(ctx):
    return ctx.project.targets


def _primary(ctx) -> tuple[str, float]:
    name, t = next(iter(ctx.project.targets.items()))
    return name, float(t.value)


def _table(ctx, stage: str, rows: list[dict], records: list[dict]) -> pd.DataFrame:
    resp = list(ctx.project.kind.responses)
    out = []
    for i, (row, rec) in enumerate(zip(rows, records, strict=True)):
        res = rec.get("result") or {}
        values = res.get("responses") or {}
        d = {"Run": i + 1, **row, "seed": rec["seed"]}
        for r in resp:
            v = values.get(r)
            d[r] = math.nan if v is None else float(v)
        d["status"] = rec["status"]
        d["flags"] = "; ".join(res.get("flags", []))
        d["error"] = rec.get("error") or ""
        d["key"] = rec["key"][:12]
        out.append(d)
    return pd.DataFrame(out)


def _run_rows(ctx, stage: str, rows: list[dict], *, pictures: bool = False):
    seeds = [ctx.project.project.seed + _SEED_OFFSET[stage] + i for i in range(len(rows))]
    records = ctx.run_jobs(stage, rows, seeds, pictures=pictures)
    complete = all(r["status"] in ("done", "failed") for r in records)
    failed = [r for r in records if r["status"] == "failed"]
    if failed and ctx.project.project.on_failure == "stop":
        raise WorkflowError(f"stage {stage}: {len(failed)} run(s) failed and project.on_failure = "
                            f"'stop'; first: {failed[0]['error']}")
    return _table(ctx, stage, rows, records) if complete else None, complete


_LOST = ("could not be measured", "fell off", "clogged", "no particles", "reached the funnel outlet")


def _why_lost(error: str, flags: str) -> str:
    """Why a run has no response, short: its error, else the flags that say what was lost.

    >>> _why_lost("", "pile not at rest after 1.6 s; 1211 particles (100 %) fell off the 30 mm base disc")
    '1211 particles (100 %) fell off the 30 mm base disc'
    """
    if error:
        return error[:300]
    parts = [q for q in str(flags or "").split("; ") if any(k in q for k in _LOST)]
    return ("; ".join(q[:200] for q in parts) or flags or "no value")[:600]


def _finite(table: pd.DataFrame, response: str, stage: str, need: int) -> pd.DataFrame:
    ok = table[np.isfinite(table[response])]
    if len(ok) < need:
        bad = table[~np.isfinite(table[response])]
        why = "; ".join(f"run {r.Run}: {_why_lost(r.error, r.flags)}"[:300]
                        for r in bad.head(3).itertuples())
        raise WorkflowError(f"stage {stage}: only {len(ok)} of {len(table)} runs have a finite "
                            f"{response}, at least {need} are needed ({why})")
    return ok


def _space(ctx, names, ranges=None):
    from demcal.doe import Factor, FactorSpace

    ranges = ranges or {}
    pars = ctx.project.parameters
    return FactorSpace(Factor(n, *(ranges.get(n) or (pars[n].low, pars[n].high))) for n in names)


def _rows(design) -> list[dict]:
    names = design.space.names
    return [dict(zip(names, map(float, r), strict=True)) for r in design.actual]


# ---- stages ----------------------------------------------------------------------------
def screening(ctx) -> StageResult:
    from demcal.doe import plackett_burman
    from demcal.rsm import screen_effects

    cfg = ctx.project.stages.screening
    names = cfg.factors or list(ctx.project.parameters)
    design = plackett_burman(_space(ctx, names), n_runs=cfg.n_runs, centre_points=cfg.centre_points)
    table, complete = _run_rows(ctx, "screening", _rows(design))
    if not complete:
        return StageResult("screening", False, design=design)
    resp, _ = _primary(ctx)
    # A run without a finite response (a pile that cannot be measured, a diverged job) is left out
    # and the effects are the least-squares fit of the rest, as Design-Expert does with a missing
    # run: the design is then no longer orthogonal (the effects are correlated a little), which
    # the report says. The fit needs the intercept, every factor, the curvature term and >= 1
    # residual degree of freedom; with fewer runs the stage stops and names the lost runs.
    finite = np.isfinite(table[resp].to_numpy(float))
    at_centre_all = np.array([t == "centre" for t in design.point_type])
    ok = table[finite]
    dropped = [int(r) for r in table.loc[~finite, "Run"]]
    need = len(names) + 2 + int(at_centre_all[finite].any())
    _finite(table, resp, "screening", need)
    try:
        sr = screen_effects(ok, resp, space=design.space)
    except ConfigError as exc:
        raise WorkflowError(f"stage screening: the {len(ok)} runs with a finite {resp} (runs "
                            f"{dropped} left out) cannot be analysed: {exc}") from None
    eff = sr.effects.assign(abs_effect=lambda d: d["Effect"].abs()).sort_values("abs_effect",
                                                                                ascending=False)
    chosen = sr.significant(cfg.alpha)
    for t in eff["Term"]:
        if len(chosen) >= cfg.min_factors:
            break
        if t not in chosen:
            chosen.append(t)
    if cfg.max_factors is not None:
        chosen = chosen[: cfg.max_factors]
    coefs = dict(zip(sr.effects["Term"], map(float, sr.effects["Coefficient"]), strict=True))
    # The path starts at the centre, so its direction (ascent or descent) is judged on the response
    # measured there: the centre points where the design has them. The mean of all runs is the
    # first-order intercept, off by any curvature (Pak Choi quick, 2026-12-23: 12 PB runs averaged
    # 24.08 deg, the centre point read 26.23 deg, the target 24.3 deg: the mean sent the path up).
    y = ok[resp].to_numpy(float)
    at_centre = at_centre_all[finite]
    centre_mean = float(y[at_centre].mean()) if at_centre.any() else float(y.mean())
    why = {int(r.Run): _why_lost(r.error, r.flags) for r in table[~finite].itertuples()}
    summary = {"factors": names, "chosen": chosen, "alpha": cfg.alpha, "response": resp,
               "coefficients": coefs, "centre_mean": centre_mean, "mean": float(y.mean()),
               "centre_runs": int(at_centre.sum()), "dropped_runs": dropped, "dropped_why": why,
               "effects": sr.to_dict()}
    return StageResult("screening", True, table, design, summary, {"screening": sr})


def steepest(ctx, prev: dict) -> StageResult:
    from demcal.doe import path_from_model, relative_error, steepest_path

    cfg = ctx.project.stages.steepest
    resp, target = _primary(ctx)
    scr = prev.get("screening")
    names = cfg.factors or (scr.summary["chosen"] if scr else None)
    if not names:
        raise ConfigError("stages.steepest.factors = None is not allowed: expected factor names "
                          "(or an enabled screening stage to choose them)")
    if cfg.start is not None:
        path = steepest_path({n: cfg.start[n] for n in names}, {n: cfg.step[n] for n in names}, cfg.steps)
        how = "given by hand"
    else:
        if scr is None:
            raise ConfigError("stages.steepest.start = None is not allowed without screening: "
                              "expected start and step tables")
        coefs = {n: scr.summary["coefficients"][n] for n in names}
        key = max(coefs, key=lambda n: abs(coefs[n]))
        up = scr.summary["centre_mean"] < target
        path = path_from_model(_space(ctx, names), coefs, key=key, key_step=cfg.key_step,
                               n_steps=cfg.steps, maximise=up)
        at = (f"the centre points' {scr.summary['centre_mean']:.4g}" if scr.summary.get("centre_runs")
              else f"the runs' mean {scr.summary['centre_mean']:.4g}")
        how = (f"{'ascent' if up else 'descent'} from the screening model, key factor {key} "
               f"({at} {'below' if up else 'above'} the target {target:.4g})")
    # one step of each factor, before the bounds stop it (the path moves by equal steps)
    step_of = {n: abs(float(path[n].iloc[1] - path[n].iloc[0])) if len(path) > 1 else 0.0 for n in names}
    for n in names:  # the path may leave a parameter's allowed range: stop it at the bound
        par = ctx.project.parameters[n]
        path[n] = path[n].clip(par.low, par.high)
    rows = [{n: float(path[n].iloc[i]) for n in names} for i in range(len(path))]
    table, complete = _run_rows(ctx, "steepest", rows)
    if not complete:
        return StageResult("steepest", False, summary={"path": path.to_dict("list")})
    err = relative_error(table[resp].to_numpy(float), target)
    err = np.where(np.isfinite(err), err, np.inf)
    table["relative_error_percent"] = err
    if not np.isfinite(err).any():
        _finite(table, resp, "steepest", 1)
    b = int(np.argmin(err))
    lo_i, hi_i = max(b - 1, 0), min(b + 1, len(rows) - 1)
    # The next ranges are the best step's neighbours. A factor that the bounds stopped there can
    # be left a sliver of a range (alfalfa powder, 2026-12-23: D_s 0.05-0.0511 of 0.05-0.25, 0.5 %
    # of its range and 4 % of a step), on which the surface cannot tell its effect from the noise
    # and the optimum sits where the sliver is: such a factor, like one that does not move along
    # the path, keeps its screening range, and the summary says so.
    ranges, kept = {}, {}
    for n in names:
        a, c = sorted((rows[lo_i][n], rows[hi_i][n]))
        if c > a and c - a >= MIN_RANGE_STEPS * step_of[n]:
            ranges[n] = (a, c)
        elif step_of[n] > 0:
            par = ctx.project.parameters[n]
            kept[n] = (f"its neighbours on the path span {a:.4g} to {c:.4g}, "
                       f"{(c - a) / step_of[n]:.0%} of a step ({step_of[n]:.4g}): the path stopped at "
                       f"its bound, so it keeps its screening range {par.low:.4g} to {par.high:.4g}")
    summary = {"factors": names, "how": how, "best_step": b + 1, "ranges": ranges,
               "screening_ranges_kept": kept, "levels": cfg.levels, "target": target, "response": resp}
    return StageResult("steepest", True, table, None, summary, {"path": path})


def response_surface(ctx, prev: dict) -> StageResult:
    from demcal.doe import box_behnken, central_composite
    from demcal.rsm import backward_elimination, fit_response_surface

    cfg = ctx.project.stages.response_surface
    st, scr = prev.get("steepest"), prev.get("screening")
    names = (cfg.factors or (st.summary["factors"] if st else None)
             or (scr.summary["chosen"] if scr else None) or list(ctx.project.parameters))
    ranges = dict(st.summary["ranges"]) if st else {}
    levels = st.summary["levels"] if st and not cfg.ranges else cfg.levels
    ranges.update(cfg.ranges or {})
    space = _space(ctx, names, ranges)
    if cfg.design == "box-behnken":
        if not 3 <= len(names) <= 7:
            raise ConfigError(f"stages.response_surface.design = 'box-behnken' is not allowed with "
                              f"{len(names)} factors {names}: expected 3 to 7 factors, or "
                              "'central-composite'")
        design = box_behnken(space, centre_points=cfg.centre_points)
    else:
        design = central_composite(space, kind=cfg.ccd_kind, centre_points=cfg.centre_points,
                                   levels=levels)
    # replicates repeat the whole design after the first pass, so a pass that was run already keeps
    # its seeds (and its stored runs) when replicates are added later
    table, complete = _run_rows(ctx, "response_surface", _rows(design) * cfg.replicates)
    if not complete:
        return StageResult("response_surface", False, design=design)
    fits, dropped = {}, {}
    for resp in _targets(ctx):
        ok = _finite(table, resp, "response_surface", 3)
        dropped[resp] = [int(r) for r in table.loc[~table.index.isin(ok.index), "Run"]]
        try:
            fit = fit_response_surface(ok, resp, space=design.space, model=cfg.model)
        except ConfigError as exc:
            raise WorkflowError(f"stage response_surface: the {len(ok)} runs with a finite {resp} "
                                f"(runs {dropped[resp]} left out) cannot fit the {cfg.model} model: "
                                f"{exc}") from None
        if cfg.reduce == "backward":
            fit = backward_elimination(fit, cfg.alpha)
        fits[resp] = fit
    summary = {"factors": names, "design": design.kind, "levels": levels, "replicates": cfg.replicates,
               "space": design.space.to_list(), "dropped_runs": dropped,
               "fits": {r: f.to_dict() for r, f in fits.items()}}
    return StageResult("response_surface", True, table, design, summary, {"fits": fits})


def optimisation(ctx, prev: dict) -> StageResult:
    from demcal.rsm import Goal, optimize

    cfg = ctx.project.stages.optimisation
    rs = prev.get("response_surface")
    if cfg.settings is not None or rs is None:
        settings = dict(cfg.settings or {})
        summary = {"how": "given by hand", "settings": settings, "predictions": {}, "solutions": []}
        return StageResult("optimisation", True, summary=summary)
    fits = rs.objects["fits"]
    goals = {}
    for resp, t in _targets(ctx).items():
        y = fits[resp].y
        lo, hi = min(float(y.min()), t.value), max(float(y.max()), t.value)
        if hi - lo < 1e-12:
            lo, hi = lo - 1.0, hi + 1.0
        goals[resp] = Goal("target", low=lo, high=hi, target=float(t.value))
    fixed = {k: v for k, v in cfg.fixed.items() if k in rs.summary["factors"]}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sols = optimize(fits, goals, fixed=fixed or None, n_starts=cfg.n_starts,
                        n_solutions=cfg.n_solutions, seed=ctx.project.project.seed)
    best = sols[0]
    settings = dict(best.settings)
    settings.update({k: v for k, v in cfg.fixed.items() if k not in settings})
    space = next(iter(fits.values())).space
    summary = {"how": "desirability, target goals", "settings": settings,
               "predictions": best.predictions, "desirability": best.desirability,
               "goals": {k: vars(g) for k, g in goals.items()},
               "solutions": [s.to_dict() for s in sols],
               "warnings": [str(w.message) for w in caught]
               + optimum_warnings(space, [s.to_dict() for s in sols], fixed=fixed)}
    return StageResult("optimisation", True, summary=summary, objects={"solutions": sols})


#: An optimum within this fraction of a factor's range from a bound is "on the edge".
EDGE_FRACTION = 0.05
#: Solutions within this desirability of the best, and this far apart (fraction of a
#: factor's range), are ties the targets cannot tell apart.
TIE_DESIRABILITY, TIE_DISTANCE = 1e-3, 0.2


def optimum_warnings(space, solutions: list[dict], *, fixed: dict | None = None) -> list[str]:
    """Warnings about the best of ``solutions`` (ranked, as ``Solution.to_dict()``).

    * on the edge: a factor within 5 % of its range from a bound of the design space (the
      true optimum may lie outside what was simulated: widen or move that range);
    * ties: other solutions as desirable (within 0.001) but far away (20 % of a range in
      some factor): the targets do not determine the parameters.

    >>> from demcal.doe import Factor, FactorSpace
    >>> sp = FactorSpace([Factor("A", 0, 1), Factor("B", 0, 1)])
    >>> optimum_warnings(sp, [{"settings": {"A": 0.99, "B": 0.5}, "desirability": 1.0}])[0][:40]
    'optimum on the edge of the design space:'
    """
    if not solutions:
        return []
    fixed = fixed or {}
    out = []
    best = solutions[0]
    edge = []
    for f in space:
        if f.name in fixed or f.name not in best["settings"]:
            continue
        v, width = best["settings"][f.name], f.high - f.low
        side = "low" if v - f.low <= EDGE_FRACTION * width else "high" if f.high - v <= EDGE_FRACTION * width else None
        if side:
            edge.append(f"{f.name} = {v:.4g} at its {side} bound {getattr(f, side):.4g}")
    if edge:
        out.append("optimum on the edge of the design space: " + "; ".join(edge)
                   + ". The best setting may lie outside the simulated range: widen or move that range "
                     "and run again (the model is not trusted outside it).")
    ties = []
    for s in solutions[1:]:
        if best["desirability"] - s["desirability"] > TIE_DESIRABILITY:
            continue
        far = [f.name for f in space if f.name in s["settings"] and f.name in best["settings"]
               and abs(s["settings"][f.name] - best["settings"][f.name]) > TIE_DISTANCE * (f.high - f.low)]
        if far:
            ties.append((s, far))
    if ties:
        shown = "; ".join(", ".join(f"{k} = {v:.4g}" for k, v in s["settings"].items())
                          + f" (desirability {s['desirability']:.3f})" for s, _ in ties[:3])
        out.append(f"{len(ties)} other solution(s) are as desirable as the optimum (within "
                   f"{TIE_DESIRABILITY:g}) but far from it in {', '.join(sorted({n for _, f in ties for n in f}))}: "
                   f"{shown}. The targets do not pin these parameters down; the chosen one is one of "
                   "several: add a target response from another test, or fix a parameter by a measurement.")
    return out


def _mean_interval(sd: float, n: int, tolerance: float, n_max: int = 200) -> tuple[float, int | None]:
    """Half-width of the mean's 95 % interval (Student t), and the replicates whose interval is
    within ``tolerance`` at this scatter (None: more than ``n_max``, or no scatter measured).

    A confirmation judged on its mean is only as sharp as that mean: piles that scatter 5 deg
    need about 25 replicates before a 2 deg tolerance can be told from luck.

    >>> _mean_interval(5.0, 2, 2.0)[1]
    27
    """
    from scipy.stats import t as student_t

    if n < 2 or not math.isfinite(sd):
        return math.nan, None
    k = np.arange(2, max(n, n_max) + 1)
    half = student_t.ppf(0.975, k - 1) * sd / np.sqrt(k)  # the interval at every replicate count
    fits = np.flatnonzero(half[k <= n_max] <= tolerance)
    return float(half[n - 2]), (int(k[fits[0]]) if fits.size else None)


def confirmation_sharpness(resp: str, r: dict, tolerance_percent: float, unit: str = "") -> str | None:
    """A sentence where a confirmation mean's 95 % interval is wider than the tolerance, else None.

    ``r`` is one of the confirmation summary's ``responses``.

    >>> r = {"ci95": 4.5, "n": 8, "target": 40.0, "replicates_for_tolerance": 29}
    >>> confirmation_sharpness("angle_deg", r, 5, "deg").split(": ", 1)[1]  # doctest: +ELLIPSIS
    'the mean of 8 replicates is known to ±4.5 deg (95 %), wider than the 5 % tolerance (±2 deg): ...29 replicates...'
    """
    tol = tolerance_percent / 100 * abs(r["target"])
    ci = r.get("ci95")
    if ci is None or not math.isfinite(ci) or ci <= tol:
        return None
    need = r.get("replicates_for_tolerance")
    more = f"{need} replicates are needed" if need else "no practical number of replicates is enough"
    return (f"{resp}: the mean of {r['n']} replicates is known to ±{ci:.3g} {unit} (95 %), wider than the "
            f"{tolerance_percent:g} % tolerance (±{tol:.3g} {unit}): at this scatter {more} to tell a pass from luck.")


def confirmation(ctx, prev: dict) -> StageResult:
    cfg = ctx.project.stages.confirmation
    opt = prev.get("optimisation")
    if opt is None:
        raise ConfigError("stages.confirmation.enabled = True is not allowed without an optimum: "
                          "expected stages.optimisation enabled or its settings given by hand")
    settings = opt.summary["settings"]
    table, complete = _run_rows(ctx, "confirmation", [dict(settings)] * cfg.replicates, pictures=True)
    if not complete:
        return StageResult("confirmation", False, summary={"settings": settings})
    rows = {}
    for resp, t in _targets(ctx).items():
        v = table[resp].to_numpy(float)
        v = v[np.isfinite(v)]
        mean = float(v.mean()) if v.size else math.nan
        sd = float(v.std(ddof=1)) if v.size > 1 else math.nan
        rel = abs(mean - t.value) / abs(t.value) * 100 if v.size and t.value else math.nan
        table[f"{resp}_relative_error_percent"] = abs(table[resp] - t.value) / abs(t.value) * 100
        ci, need = _mean_interval(sd, v.size, cfg.tolerance_percent / 100 * abs(t.value))
        rows[resp] = {"target": t.value, "target_sd": t.sd, "mean": mean, "sd": sd, "n": int(v.size),
                      "ci95": ci, "replicates_for_tolerance": need,
                      "predicted": opt.summary["predictions"].get(resp),
                      "relative_error_percent": rel,
                      "within_tolerance": bool(rel <= cfg.tolerance_percent) if v.size else False}
    pics = [p for p in ctx.pictures("confirmation")]
    summary = {"settings": settings, "tolerance_percent": cfg.tolerance_percent, "responses": rows,
               "pictures": pics}
    return StageResult("confirmation", True, table, None, summary)
