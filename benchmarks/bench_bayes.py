"""Bayesian strategy benchmarks: interval coverage, GrainLearning comparison, Pak Choi quick.

    PYTHONPATH=src python benchmarks/bench_bayes.py coverage --repeats 50     # ~10-30 min
    PYTHONPATH=src python benchmarks/bench_bayes.py pakchoi --workers 2      # DEM, tens of minutes
    PYTHONPATH=src python benchmarks/bench_bayes.py examples --example both --workers 2   # RSM vs bayesian
    ~/.venvs/grainlearning/bin/python benchmarks/bench_bayes.py grainlearning --repeats 10

``coverage``: synthetic problems with a known truth (demcal.workflow.strategies.synthetic:
an angle of repose of (mu_s, mu_r) and a slide angle of mu_s, 0.2 deg run scatter): truths
drawn from the prior, measured targets = truth response + N(0, SD); counts how often the 90 %
intervals contain the truth, and the runs used. Writes benchmarks/results/local/bayes_coverage.json.

``grainlearning``: the same problems with GrainLearning's iterative Bayesian filter (run in
its own venv: GrainLearning is GPL-2 and never a demcal dependency); runs and interval widths.
Writes benchmarks/results/local/bayes_grainlearning.json.

``pakchoi``: examples/pakchoi quick profile with ``[strategy] kind = "bayesian"`` on the two
factors the RSM screening carries on (D, E), the target SD an assumption (the paper gives none),
then its confirmation runs; compare with the RSM chain's 33 runs (examples/pakchoi/README.md).

``examples``: per example (pakchoi, rapeseed; quick profile), in the same run and each in its own
temporary copy of the project file (own output folder): the RSM chain as the project is, then
``[strategy] kind = "bayesian"`` on the factors that run's response-surface stage used (the
project's ranges for them), the same confirmation stage and tolerance. Counting rule (2026-12-23):
the *search* simulations (every job in the run store but the confirmation's) are compared; the
confirmation piles are counted apart and are the same number for both (the project's
``[stages.confirmation] replicates``): a confirmation that can judge the tolerance band may need more
piles than the search itself, and counting it in would make "half the RSM's simulations" impossible
whatever the strategy. The bayesian budget ``max_runs`` = floor(RSM search / 2); its initial design
replicates the ranges' centre as often as the RSM design has centre points (``replicates``: the
same replicate information, from which its surrogate learns the run-to-run scatter); the target SD
is assumed (``--sd``) where the project gives none. The seed-metering validation stage is off in
both (it is not calibration). Prints simulations (search + confirmation), wall time, confirmation
mean ± SD (n) vs target, relative error, within/outside tolerance, and PASS/FAIL for "bayesian
within tolerance with <= half the RSM's search simulations". Writes
benchmarks/results/local/bayes_examples_<example>.json. ``--work DIR`` keeps the run stores (a killed
run resumes when the same command is started again).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "results" / "local"
LOW, HIGH = np.array([0.2, 0.02]), np.array([0.8, 0.12])
SD = 0.5      # target SD (deg)
NOISE = 0.2   # run-to-run scatter (deg)


def repose_mean(mu_s, mu_r):  # same as demcal.workflow.strategies.synthetic (kept here for the GL venv)
    return 8.0 + 30.0 * (1.0 - math.exp(-2.5 * mu_s)) + 80.0 * mu_r


def sliding_mean(mu_s):
    return math.degrees(math.atan(mu_s))


def problems(repeats: int, seed: int = 2026):
    """(truth mu_s, truth mu_r, measured angle, measured slide angle) per repeat."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(repeats):
        mus, mur = rng.uniform(LOW, HIGH)
        out.append((float(mus), float(mur), repose_mean(mus, mur) + SD * rng.standard_normal(),
                    sliding_mean(mus) + SD * rng.standard_normal()))
    return out


PROJECT = """
[project]
name = "coverage {rep}"
seed = {rep}

[experiment]
kind = "python:demcal.workflow.strategies.synthetic:repose"
params = {{noise = {noise}}}

[parameters.mus]
path = "static_friction"
low = {l0}
high = {h0}

[parameters.mur]
path = "rolling_friction"
low = {l1}
high = {h1}

[targets.angle_deg]
value = {a}
sd = {sd}

[stages.confirmation]
enabled = false

[strategy]
kind = "bayesian"
max_runs = {max_runs}
batch = 4

[strategy.tests.slide]
kind = "python:demcal.workflow.strategies.synthetic:sliding"
params = {{noise = {noise}}}
parameters = {{mus = "static_friction"}}
targets = {{slide_angle_deg = {{value = {s}, sd = {sd}}}}}
"""


def coverage(repeats: int, max_runs: int) -> dict:
    from demcal.workflow import SerialExecutor, calibrate, load

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for rep, (mus, mur, a, s) in enumerate(problems(repeats)):
            p = Path(tmp) / f"p{rep}.toml"
            p.write_text(PROJECT.format(rep=rep, noise=NOISE, l0=LOW[0], h0=HIGH[0], l1=LOW[1], h1=HIGH[1], a=a, s=s,
                                        sd=SD, max_runs=max_runs), encoding="utf-8")
            t0 = time.perf_counter()
            res = calibrate(load(p), executor=SerialExecutor())
            sm = res.stage("bayesian").summary
            post = sm["posterior"]
            row = {"rep": rep, "truth": {"mus": mus, "mur": mur}, "runs_used": sm["runs_used"],
                   "stopped": sm["stopped"], "wall_s": time.perf_counter() - t0}
            for n, t in (("mus", mus), ("mur", mur)):
                lo, hi = post[n]["interval_90"]
                row[n] = {"interval_90": [lo, hi], "width": hi - lo, "inside": bool(lo <= t <= hi)}
            rows.append(row)
            print(f"{rep:3d} runs {row['runs_used']:3d} {row['stopped']:7s} mus {mus:.3f} in "
                  f"[{row['mus']['interval_90'][0]:.3f}, {row['mus']['interval_90'][1]:.3f}] {row['mus']['inside']}  "
                  f"mur {mur:.4f} in [{row['mur']['interval_90'][0]:.4f}, {row['mur']['interval_90'][1]:.4f}] "
                  f"{row['mur']['inside']}  ({row['wall_s']:.1f} s)", flush=True)
    return _summary(rows, "demcal bayesian")


def _summary(rows, who) -> dict:
    inside = [r[n]["inside"] for r in rows for n in ("mus", "mur")]
    both = [r["mus"]["inside"] and r["mur"]["inside"] for r in rows]
    return {"who": who, "repeats": len(rows), "coverage_90": float(np.mean(inside)),
            "coverage_90_mus": float(np.mean([r["mus"]["inside"] for r in rows])),
            "coverage_90_mur": float(np.mean([r["mur"]["inside"] for r in rows])),
            "both_inside": float(np.mean(both)),
            "runs_used_mean": float(np.mean([r["runs_used"] for r in rows])),
            "runs_used_max": int(max(r["runs_used"] for r in rows)),
            "width_mus_median": float(np.median([r["mus"]["width"] for r in rows])),
            "width_mur_median": float(np.median([r["mur"]["width"] for r in rows])),
            "wall_s_total": float(sum(r.get("wall_s", 0.0) for r in rows)), "rows": rows}


def grainlearning(repeats: int, samples: int, iterations: int) -> dict:
    """GrainLearning's iterative Bayesian filter on the same problems (both tests, same noise).

    GrainLearning tunes its likelihood width to an effective-sample-size target instead of
    taking the targets' SD; its 90 % interval here is the weighted 5-95 % quantile range of
    the last iteration's samples. Runs = samples x iterations actually done.
    """
    import contextlib
    import io

    from grainlearning import BayesianCalibration

    rows = []
    for rep, (mus, mur, a, s) in enumerate(problems(repeats)):
        rng = np.random.default_rng(10_000 + rep)

        def model(calib, rng=rng):
            sim = [[[repose_mean(p[0], p[1]) + NOISE * rng.standard_normal()],
                    [sliding_mean(p[0]) + NOISE * rng.standard_normal()]] for p in calib.system.param_data]
            calib.system.set_sim_data(sim)  # (num_samples, num_obs, num_steps)

        t0 = time.perf_counter()
        calib = BayesianCalibration.from_dict({
            "num_iter": iterations, "callback": model,
            "system": {"param_min": LOW.tolist(), "param_max": HIGH.tolist(), "param_names": ["mus", "mur"],
                       "num_samples": samples, "obs_data": [[a], [s]], "obs_names": ["angle", "slide"],
                       "ctrl_data": [0.0], "ctrl_name": "step", "sim_name": "synthetic"},
            "inference": {"Bayes_filter": {"ess_target": 0.3, "scale_cov_with_max": True},
                          "sampling": {"max_num_components": 2, "random_state": rep}},
            "save_fig": -1, "threads": 1,
        })
        with contextlib.redirect_stdout(io.StringIO()):
            calib.run()
        params = np.asarray(calib.system.param_data)
        w = np.asarray(calib.inference.Bayes_filter.posteriors)[-1, :]
        row = {"rep": rep, "truth": {"mus": mus, "mur": mur}, "runs_used": int(samples * calib.num_iter),
               "stopped": "iterations", "wall_s": time.perf_counter() - t0}
        for k, (n, t) in enumerate((("mus", mus), ("mur", mur))):
            order = np.argsort(params[:, k])
            cdf = np.cumsum(w[order]) / w.sum()
            lo = float(params[order[min(np.searchsorted(cdf, 0.05), len(cdf) - 1)], k])
            hi = float(params[order[min(np.searchsorted(cdf, 0.95), len(cdf) - 1)], k])
            row[n] = {"interval_90": [lo, hi], "width": hi - lo, "inside": bool(lo <= t <= hi)}
        rows.append(row)
        print(f"{rep:3d} runs {row['runs_used']} mus {mus:.3f} in {row['mus']['interval_90']} "
              f"mur {mur:.4f} in {row['mur']['interval_90']}", flush=True)
    return _summary(rows, "GrainLearning iterative Bayesian filter")


BAYES_EXTRA = """
[profiles.quick.targets.{target}]
sd = "{sd} deg"                        # ASSUMED: the paper gives no SD for the measured angle

[profiles.quick.strategy]
kind = "bayesian"
parameters = {names}                   # the factors of the RSM chain's response-surface stage
max_runs = {max_runs}
initial_runs = {initial}
batch = {workers}
"""

REPLICATES_EXTRA = """replicates = {replicates}    # runs at the ranges' centre (the RSM design's centre points)
"""

#: example folder -> (its target response, the RSM's response-surface factors as its README gives them;
#: ``examples`` takes them from the RSM run itself, the stand-alone ``pakchoi`` subcommand from here)
EXAMPLES = {"pakchoi": ("angle_silhouette_deg", ["D", "E"]),
            "rapeseed": ("angle_silhouette_deg", ["X1", "X2", "X3", "X4"])}


def _run_example(example: str, work: Path, workers: int, extra: str = "") -> dict:
    """Calibrate a copy of examples/<example>/project.toml (+ ``extra`` TOML), quick profile, in
    ``work`` (its own output folder); the seed-metering validation stage is left off (not calibration).

    Returns the result, the simulations the run store holds (every run of every stage), the wall time
    and the confirmation's numbers.
    """
    from demcal.workflow import calibrate, load, make_executor
    from demcal.workflow.store import RunStore

    work.mkdir(parents=True, exist_ok=True)
    text = (ROOT / "examples" / example / "project.toml").read_text(encoding="utf-8")
    p = work / "project.toml"
    p.write_text(text + extra, encoding="utf-8")
    project = load(p, profile="quick")
    stages = project.stages.model_copy(update={"validation": project.stages.validation.model_copy(
        update={"enabled": False})})
    project = project.model_copy(update={"stages": stages})
    ex = make_executor(workers=workers)
    t0 = time.perf_counter()
    try:
        res = calibrate(project, executor=ex)
    finally:
        ex.close()
    wall = time.perf_counter() - t0
    with RunStore(res.store_path, readonly=True) as st:
        counts = st.counts()
        per_stage = {}  # stage -> runs it asked for, in the order they were created
        for stage, n in st._db.execute("SELECT s.stage, COUNT(*) FROM stage_jobs s JOIN jobs j ON j.key = s.key "
                                       "GROUP BY s.stage ORDER BY MIN(j.created)").fetchall():
            per_stage[stage] = int(n)
    conf = res.stage("confirmation")
    n_conf = sum(n for stage, n in per_stage.items() if stage.endswith("confirmation"))
    c = None
    if conf is not None and conf.complete:
        resp, r = next(iter(conf.summary["responses"].items()))
        c = {"response": resp, "mean": r["mean"], "sd": r["sd"], "n": r["n"], "target": r["target"],
             "relative_error_percent": r["relative_error_percent"], "within_tolerance": r["within_tolerance"],
             "tolerance_percent": conf.summary["tolerance_percent"], "settings": conf.summary["settings"]}
    return {"result": res, "simulations": int(sum(counts.values())), "job_status": counts,
            "search": int(sum(counts.values())) - n_conf, "confirmation_runs": n_conf,
            "per_stage": per_stage, "wall_s": wall, "confirmation": c, "verdict": res.verdict.text}


def _bayes_extra(target: str, names: list[str], sd: float, max_runs: int, initial: int, workers: int) -> str:
    return BAYES_EXTRA.format(target=target, sd=sd, names=json.dumps(names), max_runs=max_runs, initial=initial,
                              workers=workers)


def pakchoi(workers: int, max_runs: int, initial: int, sd: float) -> dict:
    target, names = EXAMPLES["pakchoi"]
    r = _run_example("pakchoi", OUT / "pakchoi_bayes", workers,
                     _bayes_extra(target, names, sd, max_runs, initial, workers))
    sm = r["result"].stage("bayesian").summary
    conf = r["result"].stage("confirmation")
    return {"runs_bayesian": sm["runs_used"], "posterior": sm["posterior"], "best": sm["best"],
            "verdicts": sm["verdicts"], "stopped": sm["stopped"], "wall_s": r["wall_s"],
            "confirmation": conf.summary if conf is not None else None, "runs_total": r["simulations"],
            "rsm_runs": 33, "target_sd_assumed_deg": sd}


def _row(strategy: str, r: dict) -> dict:
    c = r["confirmation"] or {}
    return {"strategy": strategy, "simulations": r["simulations"], "search": r["search"],
            "confirmation_runs": r["confirmation_runs"], "per_stage": r["per_stage"],
            "job_status": r["job_status"], "wall_s": round(r["wall_s"], 1), "confirmation": c,
            "within_tolerance": bool(c.get("within_tolerance", False)), "verdict": r["verdict"]}


def examples(which: list[str], workers: int, sd: float, initial: int | None, partial: Path | None = None,
             work: Path | None = None, replicates: int | None = None) -> dict:
    """Per example, in one run: the RSM chain as the project is, then the bayesian strategy on the
    factors that chain's response-surface stage used (the project's ranges for them, the same
    confirmation stage and tolerance), its budget half the RSM's search simulations (confirmation
    apart, the same number of piles for both), its centre replicated as often as the RSM design's
    (``replicates`` overrides).

    work: keep each example's two run stores in ``work/<example>/{rsm,bayes}`` (default: a temporary
    folder, removed after): the same command started again resumes from them (a killed run loses only
    the simulations in flight)."""
    out = {}
    for ex in which:
        target = EXAMPLES[ex][0]
        folder = (contextlib.nullcontext(str(work / ex)) if work is not None
                  else tempfile.TemporaryDirectory(prefix=f"bench_{ex}_"))
        with folder as tmp:
            print(f"== {ex}: RSM chain (quick profile) ...", flush=True)
            rsm = _run_example(ex, Path(tmp) / "rsm", workers)
            rs = rsm["result"].stage("response_surface")
            names = list(rs.summary["factors"]) if rs is not None else EXAMPLES[ex][1]
            project = rsm["result"].project
            max_runs = rsm["search"] // 2
            k = len(names)
            centre = (int(np.sum(np.asarray(rs.design.point_type) == "centre"))
                      if rs is not None and rs.design is not None else 0)
            n_rep = int(replicates if replicates is not None else centre)
            # 3 per parameter, less if that leaves fewer than 2 batches, never fewer than k + 2 runs in
            # all (the strategy's surrogate needs k + 2; k + 1 left rapeseed's first fit short) nor
            # fewer than k + 1 distinct points beside the centre replicates
            if initial is not None:
                init = initial
            elif n_rep:
                init = max(k + 1, k + 2 - n_rep, min(3 * k, max_runs - n_rep - 2 * workers))
            else:
                init = min(3 * k, max(k + 2, max_runs - 2 * workers))
            given_sd = project.targets[target].sd
            sd_note = (f"target SD {given_sd} from the project" if given_sd is not None else
                       f"target SD {sd} deg ASSUMED (the project gives none)")
            print(f"   RSM: {rsm['simulations']} simulations, {rsm['wall_s']:.0f} s; {rsm['verdict']}", flush=True)
            print(f"== {ex}: bayesian on {names}, max_runs {max_runs}, initial {init} + {n_rep} centre "
                  f"replicates, batch {workers}, {sd_note} ...", flush=True)
            extra = _bayes_extra(target, names, sd, max_runs, init, workers)
            if n_rep:
                extra += REPLICATES_EXTRA.format(replicates=n_rep)
            if given_sd is not None:  # the project's own SD stands
                extra = extra.split("[profiles.quick.strategy]", 1)[1]
                extra = "\n[profiles.quick.strategy]" + extra
            bay = _run_example(ex, Path(tmp) / "bayes", workers, extra)
            sm = bay["result"].stage("bayesian").summary
            print(f"   bayesian: {bay['simulations']} simulations, {bay['wall_s']:.0f} s; {bay['verdict']}",
                  flush=True)
        rows = [_row("rsm", rsm), _row("bayesian", bay)]
        rows[1]["bayesian"] = {"parameters": names, "max_runs": max_runs, "initial_runs": init, "batch": workers,
                               "replicates": n_rep, "stopped": sm["stopped"], "posterior": sm["posterior"],
                               "best": sm["best"], "verdicts": sm["verdicts"], "targets": sm["targets"]}
        same_conf = rows[0]["confirmation_runs"] == rows[1]["confirmation_runs"]
        ok = rows[1]["within_tolerance"] and 2 * rows[1]["search"] <= rows[0]["search"] and same_conf
        out[ex] = {"rows": rows, "target_sd_note": sd_note, "pass": bool(ok),
                   "counting": "search simulations compared (every job but the confirmation's); confirmation "
                               "piles apart, the same number for both" + ("" if same_conf else
                                                                          " -- NOT the same here: no verdict")}
        if partial is not None:  # each example's result is kept as soon as it is known
            partial.write_text(json.dumps(out, indent=1, default=str), encoding="utf-8")
            print(_table({ex: out[ex]}), flush=True)
    return out


def _table(res: dict) -> str:
    lines = ["| example | strategy | search sims (jobs per stage) | confirmation sims | wall s | "
             "confirmation mean ± SD (n) vs target | rel. error | tolerance |", "|---|---|---|---|---|---|---|---|"]
    for ex, e in res.items():
        for r in e["rows"]:
            c = r["confirmation"]
            stages = " + ".join(f"{v}" for v in r["per_stage"].values())
            conf = (f"{c['mean']:.2f} ± {c['sd']:.2f}° (n {c['n']}) vs {c['target']:.2f}°" if c else "not run")
            rel = f"{c['relative_error_percent']:.2f} %" if c else "-"
            tol = (f"{'within' if c['within_tolerance'] else 'outside'} {c['tolerance_percent']:g} %" if c else "-")
            lines.append(f"| {ex} | {r['strategy']} | {r['search']} ({stages}) | {r['confirmation_runs']} | "
                         f"{r['wall_s']:.0f} | {conf} | {rel} | {tol} |")
    for ex, e in res.items():
        rsm, bay = e["rows"]
        lines.append(f"\n{ex}: bayesian within tolerance with <= half the RSM's search simulations "
                     f"({bay['search']} vs {rsm['search']}, half {rsm['search'] / 2:g}; confirmation "
                     f"{bay['confirmation_runs']} vs {rsm['confirmation_runs']} piles; "
                     f"{'within' if bay['within_tolerance'] else 'outside'} tolerance): "
                     f"**{'PASS' if e['pass'] else 'FAIL'}** ({e['target_sd_note']})")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    c = sub.add_parser("coverage")
    c.add_argument("--repeats", type=int, default=50)
    c.add_argument("--max-runs", type=int, default=40)
    g = sub.add_parser("grainlearning")
    g.add_argument("--repeats", type=int, default=10)
    g.add_argument("--samples", type=int, default=16)
    g.add_argument("--iterations", type=int, default=4)
    k = sub.add_parser("pakchoi")
    k.add_argument("--workers", type=int, default=2)
    k.add_argument("--max-runs", type=int, default=14)
    k.add_argument("--initial", type=int, default=6)
    k.add_argument("--sd", type=float, default=0.6)
    e = sub.add_parser("examples")
    e.add_argument("--example", choices=["pakchoi", "rapeseed", "both"], default="both")
    e.add_argument("--workers", type=int, default=2)
    e.add_argument("--sd", type=float, default=0.6, help="assumed target SD (deg) where the project gives none")
    e.add_argument("--initial", type=int, default=None)
    e.add_argument("--replicates", type=int, default=None,
                   help="bayesian centre replicates (default: the RSM design's centre points)")
    e.add_argument("--first", choices=["pakchoi", "rapeseed"], default=None,
                   help="with --example both: run this example first (its result is written as soon as known)")
    e.add_argument("--work", type=Path, default=None,
                   help="keep the run stores here (<work>/<example>/{rsm,bayes}); run again to resume a killed run")
    a = ap.parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)
    if a.what == "coverage":
        res, name = coverage(a.repeats, a.max_runs), "bayes_coverage.json"
    elif a.what == "grainlearning":
        res, name = grainlearning(a.repeats, a.samples, a.iterations), "bayes_grainlearning.json"
    elif a.what == "examples":
        which = ["pakchoi", "rapeseed"] if a.example == "both" else [a.example]
        if a.first:
            which = [a.first] + [w for w in which if w != a.first]
        name = f"bayes_examples_{a.example}.json"
        res = examples(which, a.workers, a.sd, a.initial, partial=OUT / name, work=a.work,
                       replicates=a.replicates)
        (OUT / name).write_text(json.dumps(res, indent=1, default=str), encoding="utf-8")
        print(_table(res))
        return 0
    else:
        res, name = pakchoi(a.workers, a.max_runs, a.initial, a.sd), "bayes_pakchoi.json"
    (OUT / name).write_text(json.dumps(res, indent=1), encoding="utf-8")
    print(json.dumps({k: v for k, v in res.items() if k != "rows"}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
