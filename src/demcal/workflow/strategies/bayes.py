"""``[strategy] kind = "bayesian"``: sequential Bayesian calibration, several tests at once.

1. A space-filling design (Latin hypercube or Sobol) over the parameter ranges (the prior:
   uniform on each range) is run for every test.
2. Each target response gets a Gaussian-process surrogate over the runs so far; its white
   noise term is the run-to-run scatter of the simulation. ``replicates = n`` runs the centre of
   the ranges n times in the initial design (each run its own seed); the pooled scatter of all
   runs at one point (those and any other repeated point) is the least noise the surrogate may
   fit, so it cannot read run-to-run scatter as a response (a few single DEM piles can look
   smooth).
3. The posterior over the parameters given every target (value ± SD) is sampled by MCMC
   (emcee) on the surrogates; the surrogate's own variance is added to each target's, so an
   unsure surrogate gives a wide posterior, not a wrong narrow one. A target's ``sd`` is the
   likelihood's SD as given (the uncertainty of the measured value you accept; it is not
   divided by sqrt(n)); every target needs one.
4. The next batch (the worker count, or ``batch``) goes where runs most reduce the surrogate
   variance over the posterior, and the loop repeats until the posterior is stable (means and
   SDs moved little, surrogate variance small against the targets' SDs) or ``max_runs`` is spent.
5. The report gets the posterior per parameter (mean, SD, 90 % interval), the corner plot,
   the valley of equal fit for every pair, which parameters the targets determine and what
   extra test would pin the others; then confirmation runs at the best point (``[stages.confirmation]``).

Several tests share parameters: ``[strategy.tests.<name>]`` adds an experiment (any kind,
its own settings, material overrides, targets) and maps project parameters onto its paths::

    [strategy]
    kind = "bayesian"
    max_runs = 40
    [strategy.tests.sliding]
    kind = "python:mypkg.sims:sliding"
    parameters = { X2 = "mu_s" }               # project parameter -> this test's path
    targets = { slide_angle_deg = { value = 19.3, sd = 0.4 } }

Every proposal is stored before it runs (``stages`` table, ``bayesian.iteration.<k>``) and
every run is a job of the run store (stage ``bayesian.<test>``): a killed calibration resumes
with the same batches and reruns nothing.

>>> BayesianStrategy.kind
'bayesian'
"""

from __future__ import annotations

import copy
import math
import re
from typing import Any, Literal

import numpy as np
import pandas as pd
from pydantic import BaseModel, ConfigDict, Field

from demcal.core.errors import ConfigError
from demcal.workflow.strategies import surrogate as sg
from demcal.workflow.strategies.base import Strategy, StrategySettings, register_strategy

__all__ = ["BayesianSettings", "BayesianStrategy", "TestSettings"]

MAIN = "main"


class _Problem(ConfigError):
    """A bad [strategy] value: key path, value and what is allowed (config.py words the message)."""

    def __init__(self, loc: str, value, allowed: str):
        super().__init__(f"{loc} = {value!r} is not allowed: expected {allowed}")
        self.problem = (loc, value, allowed)
_SEED_OFFSET = 20000
#: what pins a parameter that the targets leave free, by the leaf of its path
_PINS = {
    "static_friction": "a sliding test (inclined plane or sliding ramp: the slide angle gives the static "
                       "friction directly)",
    "rolling_friction": "a roll-out test (a seed rolling down an incline and out on the plate)",
    "restitution": "a drop test (rebound height of a seed dropped on the plate)",
    "youngs_modulus": "a compression test (force-displacement of a seed or a bed)",
    "density": "a bulk density measurement",
}


class TestSettings(BaseModel):
    """One more experiment calibrated together with the project's main ``[experiment]``."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    kind: str
    rolling_model: str = "standard"
    params: dict[str, Any] = {}
    profile: dict[str, Any] = {}
    materials: dict[str, dict[str, Any]] = {}
    interactions: dict[str, dict[str, Any]] = {}
    parameters: dict[str, str] = {}
    targets: dict[str, dict[str, Any]]


class BayesianSettings(StrategySettings):
    """The ``[strategy]`` table of the Bayesian strategy (defaults in brackets)."""

    kind: Literal["bayesian"] = "bayesian"
    max_runs: int = Field(60, ge=2)                 # budget: simulations of all tests together
    initial_runs: int | None = Field(None, ge=2)    # [3 x parameters + 2, up to a whole batch]
    replicates: int = Field(0, ge=0)                # runs at the ranges' centre, added to the initial design
    batch: int | None = Field(None, ge=1)           # [the executor's worker count]
    design: Literal["latin-hypercube", "sobol"] = "latin-hypercube"
    parameters: list[str] | None = None             # calibrated [all project parameters]
    main_parameters: list[str] | None = None        # those the main experiment uses [all]
    tests: dict[str, TestSettings] = {}
    walkers: int = Field(32, ge=4)
    steps: int = Field(800, ge=100)
    min_iterations: int = Field(2, ge=0)            # batches after the initial design before stopping
    stable_mean: float = Field(0.15, gt=0)          # |change of a mean| / posterior SD
    stable_sd: float = Field(0.2, gt=0)             # |change of an SD| / SD
    surrogate_ratio: float = Field(0.1, gt=0)       # posterior mean of surrogate variance / SD²
    determined: float = Field(0.5, gt=0, lt=1)      # posterior SD / prior SD below this: determined


def _relabel(msg: str, test: str) -> str:
    lines = [ln.strip() for ln in msg.splitlines()[1:]] or [msg]
    out = re.sub(r"experiment = \{.*\} is not allowed: expected (kind = )", f"strategy.tests.{test}.\\1",
                 "; ".join(lines))
    return (out.replace("experiment.", f"strategy.tests.{test}.")
            .replace("parameters.", f"strategy.tests.{test}.parameters.")
            .replace("targets", f"strategy.tests.{test}.targets"))


class _Test:
    """A test as the strategy runs it: its validated sub-project, job base and targets."""

    def __init__(self, name: str, project, names: list[str]):
        from demcal.workflow.plan import base_experiment

        self.name, self.project = name, project
        self.base = base_experiment(project)
        self.stage = f"bayesian.{name}"
        self.names = [n for n in names if n in project.parameters]  # calibrated names it sees
        self.targets = {r: (float(t.value), float(t.sd)) for r, t in project.targets.items()}


def _finite(v) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


@register_strategy
class BayesianStrategy(Strategy):
    """Sequential Bayesian calibration (see the module docstring)."""

    kind = "bayesian"
    Settings = BayesianSettings

    # ---- configuration ---------------------------------------------------------------
    @classmethod
    def problems(cls, project, settings) -> list[tuple[str, Any, str]]:
        out: list[tuple[str, Any, str]] = []
        pars = set(project.parameters)
        for key in ("parameters", "main_parameters"):
            for n in getattr(settings, key) or ():
                if n not in pars:
                    out.append((f"strategy.{key}", n, f"one of the parameters {sorted(pars)}"))
        if out:
            return out
        if not cls._names(project, settings):
            out.append(("strategy.parameters", settings.parameters, "at least one parameter to calibrate"))
        for name, t in project.targets.items():
            if t.sd is None or not t.sd > 0:
                out.append((f"targets.{name}.sd", t.sd, "a standard deviation > 0 in the response's unit "
                            "(the bayesian strategy weighs every target by its SD)"))
        if out:
            return out
        try:
            tests = cls._tests(project, settings)
        except _Problem as exc:
            return out + [exc.problem]
        if not any(t.targets for t in tests):
            out.append(("targets", {}, "at least one target with its SD"))
        n_init = cls._initial(project, settings, 1) + settings.replicates
        n_tests = sum(1 for t in tests if t.targets)
        if n_init * n_tests > settings.max_runs:
            out.append(("strategy.max_runs", settings.max_runs,
                        f"at least the initial design's {n_init} points x {n_tests} test(s) = {n_init * n_tests} runs"))
        return out

    @staticmethod
    def _names(project, s) -> list[str]:
        return list(s.parameters or project.parameters)

    @staticmethod
    def _initial(project, s, batch: int) -> int:
        if s.initial_runs:
            return s.initial_runs
        n = 3 * len(BayesianStrategy._names(project, s)) + 2
        return max(n, batch)

    @classmethod
    def _tests(cls, project, s) -> list[_Test]:
        from pydantic import ValidationError

        from demcal.workflow.config import Project, _explain

        names = cls._names(project, s)
        main_pars = s.main_parameters or list(project.parameters)
        main = project.model_copy(update={"parameters": {n: project.parameters[n] for n in main_pars},
                                          "strategy": {}})
        tests = [_Test(MAIN, main, names)]
        dump = project.model_dump()
        for tname, t in s.tests.items():
            for pn in t.parameters:
                if pn not in project.parameters:
                    raise _Problem(f"strategy.tests.{tname}.parameters.{pn}", t.parameters[pn],
                                      f"a key among the parameters {sorted(project.parameters)}")
            for r, tg in t.targets.items():
                if not isinstance(tg, dict) or tg.get("sd") is None:
                    raise _Problem(f"strategy.tests.{tname}.targets.{r}.sd",
                                      tg.get("sd") if isinstance(tg, dict) else tg,
                                      "a standard deviation > 0 (every target needs its SD)")
            data = dict(dump, experiment={"kind": t.kind, "rolling_model": t.rolling_model,
                                          "params": copy.deepcopy(t.params), "profile": copy.deepcopy(t.profile)},
                        parameters={pn: dict(dump["parameters"][pn], path=path) for pn, path in t.parameters.items()},
                        targets=copy.deepcopy(t.targets), strategy={}, profiles={})
            for sec in ("materials", "interactions"):
                merged = copy.deepcopy(dump[sec])
                for k, v in getattr(t, sec).items():
                    merged[k] = {**merged.get(k, {}), **v}
                data[sec] = merged
            try:
                sub = Project.model_validate(data)
            except ValidationError as exc:
                raise _Problem(f"strategy.tests.{tname}", t.kind,
                                  "a valid test: " + _relabel("x\n" + _explain(exc), tname)) from None
            except ConfigError as exc:
                raise _Problem(f"strategy.tests.{tname}", t.kind, str(exc)) from None
            for r, (_v, sd) in _Test(tname, sub, names).targets.items():
                if not sd > 0:
                    raise _Problem(f"strategy.tests.{tname}.targets.{r}.sd", sd, "a standard deviation > 0")
            tests.append(_Test(tname, sub, names))
        return tests

    # ---- running -----------------------------------------------------------------------
    def run(self, ctx, result) -> None:
        from demcal.workflow.stages import StageResult

        s, project = self.settings, ctx.project
        names = self._names(project, s)
        low = np.array([project.parameters[n].low for n in names], float)
        high = np.array([project.parameters[n].high for n in names], float)
        tests = [t for t in self._tests(project, s) if t.targets]
        workers = int(getattr(ctx.executor, "workers", 1) or 1) if ctx.executor is not None else 1
        batch = s.batch or workers
        stored = ctx.store.stages()
        space = _space(project, names, low, high)
        _check_space(ctx.store, stored.get("bayesian.iteration.0"), space)
        rows: list[dict] = []          # every design point so far, in run order
        iters: list[dict] = []
        state = None
        fill = False  # the last batch left too few finite responses for a surrogate: extend the design
        k = 0
        while True:
            rec = stored.get(f"bayesian.iteration.{k}")
            if rec is not None:
                new = rec["summary"]["rows"]
            elif k == 0:
                new = self._initial_rows(project, names, low, high, self._initial(project, s, batch))
                centre = {n: float(0.5 * (lo + hi)) for n, lo, hi in zip(names, low, high, strict=True)}
                new = new + [dict(centre) for _ in range(s.replicates)]
            elif ctx.executor is None:
                break  # the next batch is chosen when the calibration runs again
            elif fill:
                new = self._fill_rows(rows, names, low, high, batch, project.project.seed + k)
            else:
                new = self._propose(state, names, low, high, batch, len(rows), len(tests), project.project.seed + k)
            if rec is None:
                first_rec = {"iteration": k, "rows": new} | ({"space": space} if k == 0 else {})
                ctx.save_stage(f"bayesian.iteration.{k}", 1000 + k, {"summary": first_rec})
            first = len(rows)
            rows.extend(new)
            records = {t.name: self._run(ctx, t, rows[first:], first, names) for t in tests}
            if not all(r["status"] in ("done", "failed") for recs in records.values() for r in recs):
                result.stages.append(StageResult("bayesian", False, summary={"iterations": iters,
                                                                              "tests": {t.name: {} for t in tests}}))
                result.complete = False
                return
            nxt_stored = f"bayesian.iteration.{k + 1}" in stored
            short = self._short(ctx, tests, rows)
            budget_left = (s.max_runs - len(rows) * len(tests)) // len(tests)
            if short and budget_left >= 1:
                # a design smaller than the surrogate needs (a small initial_runs, or failed runs):
                # more space-filling points, not a fit that cannot be made
                fill = True
                it = {"iteration": k, "rows": new, "runs": len(new) * len(tests), "posterior": None,
                      "surrogate_ratio": None, "change": None, "stop": None,
                      "fill": f"{short}: the space-filling design is extended"}
                if k == 0:
                    it["space"] = space
                iters.append(it)
                ctx.save_stage(f"bayesian.iteration.{k}", 1000 + k, {"summary": it})
                batch = min(batch, budget_left)
                k += 1
                continue
            fill = False
            cached = (rec or {}).get("summary", {}).get("posterior")
            if cached is not None and nxt_stored:
                iters.append(rec["summary"])  # decided before: the next batch is already stored
                k += 1
                continue
            state = self._fit(ctx, tests, rows, names, low, high, seed=project.project.seed + k)
            it = {"iteration": k, "rows": new, "runs": len(new) * len(tests),
                  "posterior": state["posterior"], "surrogate_ratio": state["surrogate_ratio"]}
            if k == 0:
                it["space"] = space  # what the stored proposals were drawn over (checked on resume)
            prev = iters[-1]["posterior"] if iters else None  # None after a fill batch
            it["change"] = _change(prev, state["posterior"]) if prev else None
            runs_used = len(rows) * len(tests)
            stable = (k >= s.min_iterations and it["change"] is not None
                      and it["change"]["mean"] < s.stable_mean and it["change"]["sd"] < s.stable_sd
                      and state["surrogate_ratio"] < s.surrogate_ratio)
            budget_left = (s.max_runs - runs_used) // len(tests)
            it["stop"] = "stable" if stable else ("budget" if budget_left < 1 else None)
            iters.append(it)
            ctx.save_stage(f"bayesian.iteration.{k}", 1000 + k, {"summary": it})
            if it["stop"]:
                break
            batch = min(batch, budget_left)
            k += 1
        if state is None or not iters or not iters[-1].get("stop"):
            result.stages.append(StageResult("bayesian", False, summary={"iterations": iters,
                                                                              "tests": {t.name: {} for t in tests}}))
            result.complete = False
            return
        stage = self._stage_result(ctx, state, tests, rows, iters, names, low, high)
        result.stages.append(stage)
        ctx.save_stage("bayesian", 999, {"summary": stage.summary})
        result.complete = True
        main = next((t for t in tests if t.name == MAIN), None)
        if main is not None and project.stages.confirmation.enabled:
            conf = self._confirm(ctx, main, stage)
            result.stages.append(conf)
            result.complete = conf.complete

    def _initial_rows(self, project, names, low, high, n) -> list[dict]:
        from demcal.doe import Factor, FactorSpace, latin_hypercube, sobol

        space = FactorSpace(Factor(nm, lo, hi) for nm, lo, hi in zip(names, low, high, strict=True))
        make = sobol if self.settings.design == "sobol" else latin_hypercube
        design = make(space, n, seed=project.project.seed)
        return [dict(zip(names, map(float, r), strict=True)) for r in design.actual]

    def _short(self, ctx, tests, rows) -> str | None:
        """Why the runs so far cannot carry a surrogate yet (fewer finite responses than a test's
        parameters + 2), or None."""
        for t in tests:
            recs = ctx.store.stage_jobs(t.stage)[: len(rows)]
            for resp in t.targets:
                n = sum(1 for r in recs if r["status"] == "done" and _finite(((r.get("result") or {})
                                                                            .get("responses") or {}).get(resp)))
                if n < len(t.names) + 2:
                    return (f"test {t.name}: {n} of {len(recs)} runs have a finite {resp}, its surrogate "
                            f"needs {len(t.names) + 2}")
        return None

    def _fill_rows(self, rows, names, low, high, batch, seed) -> list[dict]:
        """``batch`` more space-filling points: greedy maximin (coded units) over a Latin hypercube of
        candidates, away from every point so far."""
        from scipy.stats import qmc

        cands = 2.0 * qmc.LatinHypercube(len(names), seed=seed).random(256) - 1.0
        have = [sg.to_coded(np.array([[r[n] for n in names]]), low, high)[0] for r in rows]
        out = []
        for _ in range(batch):
            pts = np.array(have + out)
            d = np.min(np.linalg.norm(cands[:, None, :] - pts[None, :, :], axis=2), axis=1)
            out.append(cands[int(np.argmax(d))])
        act = sg.to_actual(np.array(out), low, high)
        return [dict(zip(names, map(float, r), strict=True)) for r in act]

    def _run(self, ctx, test: _Test, rows: list[dict], first: int, names) -> list[dict]:
        """Register and run ``rows`` (indices first...) of one test; the job records in order."""
        from demcal.workflow.plan import parameter_vector
        from demcal.workflow.stages import WorkflowError
        from demcal.workflow.store import job_key

        store, seed0 = ctx.store, ctx.project.project.seed + _SEED_OFFSET
        keys, todo = [], []
        for i, row in enumerate(rows):
            idx = first + i
            params = parameter_vector(test.project, {n: row[n] for n in test.names})
            if store.readonly:  # status/report: look the run up, register nothing
                keys.append(job_key(test.base, params, seed0 + idx))
                continue
            key = store.add_job(test.stage, idx, test.base, params, seed=seed0 + idx)
            keys.append(key)
            rec = store.job(key)
            if rec["status"] == "done" or (rec["status"] == "failed" and not ctx.retry_failed):
                continue
            todo.append((key, dict(test.base, parameters=params, seed=seed0 + idx, threads=1)))
        if todo and ctx.executor is not None:
            ctx._execute(test.stage, todo, len(rows))
        recs = [store.job(k) or {"key": k, "status": "pending", "result": None, "error": None} for k in keys]
        failed = [r for r in recs if r["status"] == "failed"]
        if failed and ctx.project.project.on_failure == "stop":
            raise WorkflowError(f"stage {test.stage}: {len(failed)} run(s) failed and project.on_failure = "
                                f"'stop'; first: {failed[0]['error']}")
        return recs

    def _data(self, ctx, tests, rows, names, low, high):
        """Per (test, response): coded X of the runs with a finite response, and y."""
        from demcal.workflow.stages import WorkflowError

        out = {}
        for t in tests:
            recs = ctx.store.stage_jobs(t.stage)[: len(rows)]
            cols = [names.index(n) for n in t.names]
            for resp in t.targets:
                X, y, seen = [], [], set()
                for rec in recs:
                    vals = (rec.get("result") or {}).get("responses") or {}
                    seen.update(vals)
                    v = vals.get(resp)
                    if rec["status"] == "done" and v is not None and math.isfinite(v):
                        X.append([rows[rec["idx"]][names[c]] for c in cols])
                        y.append(float(v))
                if not y and any(r["status"] == "done" for r in recs):
                    raise WorkflowError(f"test {t.name}: experiment kind {t.base['kind']!r} returned no "
                                        f"response {resp!r} in any of its {len(recs)} runs; it returned "
                                        f"{sorted(seen)} — expected the target's name among them")
                need = len(cols) + 2
                if len(y) < need:
                    bad = [r for r in recs if r["status"] != "done"][:3]
                    why = "; ".join(f"{(r.get('error') or 'no value')[:160]}" for r in bad)
                    raise WorkflowError(f"test {t.name}: only {len(y)} of {len(recs)} runs have a finite {resp}, "
                                        f"at least {need} are needed for its surrogate ({why})")
                Xc = sg.to_coded(np.array(X), low[cols], high[cols])
                out[(t.name, resp)] = (cols, Xc, np.array(y))
        return out

    def _fit(self, ctx, tests, rows, names, low, high, *, seed: int) -> dict:
        from threadpoolctl import threadpool_limits

        # one BLAS thread: the matrices are tiny, and threads cost 20x on a busy machine
        with threadpool_limits(1):
            return self._fit_one_thread(ctx, tests, rows, names, low, high, seed=seed)

    def _fit_one_thread(self, ctx, tests, rows, names, low, high, *, seed: int) -> dict:
        s = self.settings
        data = self._data(ctx, tests, rows, names, low, high)
        models = []
        for t in tests:
            for resp, (value, sd) in t.targets.items():
                cols, X, y = data[(t.name, resp)]
                rep_var, dof = sg.replicate_variance(X, y)
                gp = sg.ResponseGP().fit(X, y, seed=seed, noise_floor_var=rep_var if dof else None,
                                         noise_floor_dof=dof)
                models.append(sg.Model(f"{t.name}:{resp}", gp, cols, value, sd))
        samples, logp = sg.sample_posterior(models, len(names), seed=seed, walkers=s.walkers, steps=s.steps,
                                            burn=s.steps // 3)
        ratio = 0.0
        sub = samples[:: max(1, len(samples) // 400)]
        for m in models:
            _, var = m.gp.predict(sub[:, m.cols])
            ratio = max(ratio, float(np.mean(var) / m.sd ** 2))
        return {"models": models, "samples": samples, "logp": logp, "data": data,
                "posterior": sg.summarise(samples, low, high, names), "surrogate_ratio": ratio}

    def _propose(self, state, names, low, high, batch, n_done, n_tests, seed) -> list[dict]:
        from scipy.stats import qmc
        from threadpoolctl import threadpool_limits

        rng = np.random.default_rng(seed)
        samples = state["samples"]
        pick = samples[rng.choice(len(samples), size=min(300, len(samples)), replace=False)]
        spread = 2.0 * qmc.LatinHypercube(len(names), seed=seed).random(100) - 1.0
        cands = np.vstack([pick, spread])
        with threadpool_limits(1):
            idx = sg.choose_batch(state["models"], pick, cands, batch)
        act = sg.to_actual(cands[idx], low, high)
        return [dict(zip(names, map(float, r), strict=True)) for r in act]

    # ---- results -----------------------------------------------------------------------
    def _stage_result(self, ctx, state, tests, rows, iters, names, low, high):
        from demcal.workflow.stages import StageResult

        samples, models = state["samples"], state["models"]
        best = samples[int(np.argmax(state["logp"]))]
        best_act = sg.to_actual(best, low, high)
        ident = sg.identifiability(samples, names, determined=self.settings.determined)
        paths = {}
        for t in reversed(tests):
            for n in t.names:
                paths[n] = t.project.parameters[n].path
        verdicts = {}
        for n, d in ident["parameters"].items():
            leaf = paths.get(n, "").rpartition(".")[2]
            if d["determined"]:
                text = f"{n} is determined by the targets (posterior SD {d['sd_ratio']:.2f} x the prior's)"
            else:
                why = (f"trades off with {', '.join(d['trades_off_with'])} along a valley of equal fit"
                       if d["trades_off_with"] else "the targets barely depend on it")
                pin = _PINS.get(leaf, f"a test whose response depends on {n} but not on its partners")
                text = (f"{n} is NOT determined (posterior SD {d['sd_ratio']:.2f} x the prior's): {why}; "
                        f"{pin} would pin it")
            d["path"] = paths.get(n, "")
            d["verdict"] = text
            verdicts[n] = text
        target_rows = {}
        for m in models:
            mu, var = m.gp.predict(best[m.cols][None, :])
            target_rows[m.name] = {"target": m.target, "target_sd": m.sd, "predicted_at_best": float(mu[0]),
                                   "surrogate_sd_at_best": float(np.sqrt(var[0])),
                                   "simulation_scatter_sd": float(np.sqrt(m.gp.noise_var)),
                                   "replicate_sd": (None if m.gp.noise_floor_var is None
                                                    else float(np.sqrt(m.gp.noise_floor_var))),
                                   "replicate_dof": m.gp.noise_floor_dof,
                                   "runs_in_fit": int(len(m.gp.y))}
        table = self._table(ctx, tests, rows, names, iters)
        runs_used = int(len(rows) * len(tests))
        summary = {"parameters": names, "ranges": {n: [float(a), float(b)] for n, a, b in zip(names, low, high,
                                                                                               strict=True)},
                   "posterior": state["posterior"], "runs_used": runs_used,
                   "best": {n: float(v) for n, v in zip(names, best_act, strict=True)},
                   "stopped": iters[-1]["stop"], "tests": {t.name: {"kind": t.base["kind"],
                                                                    "parameters": t.names,
                                                                    "targets": list(t.targets)} for t in tests},
                   "targets": target_rows, "identifiability": ident, "verdicts": verdicts,
                   "iterations": [{k: v for k, v in it.items() if k != "rows"} | {"points": len(it["rows"])}
                                  for it in iters]}
        valleys = {}
        for a in range(len(names)):
            for b in range(a + 1, len(names)):
                valleys[(names[a], names[b])] = sg.valley_map(models, best, a, b)
        return StageResult("bayesian", True, table, None, summary,
                           {"samples": sg.to_actual(samples, low, high), "models": models, "valleys": valleys,
                            "low": low, "high": high})

    def _table(self, ctx, tests, rows, names, iters) -> pd.DataFrame:
        iteration = [it["iteration"] for it in iters for _ in it["rows"]]
        out = []
        for t in tests:
            for rec in ctx.store.stage_jobs(t.stage)[: len(rows)]:
                i = rec["idx"]
                res = rec.get("result") or {}
                d = {"Run": i + 1, "iteration": iteration[i] if i < len(iteration) else None, "test": t.name,
                     **rows[i], "seed": rec["seed"]}
                for r in t.targets:
                    v = (res.get("responses") or {}).get(r)
                    d[f"{t.name}:{r}" if len(tests) > 1 else r] = math.nan if v is None else float(v)
                d["status"] = rec["status"]
                d["error"] = rec.get("error") or ""
                d["key"] = rec["key"][:12]
                out.append(d)
        return pd.DataFrame(out)

    def _confirm(self, ctx, main: _Test, stage):
        from demcal.workflow.calibrate import Context
        from demcal.workflow.stages import StageResult, confirmation

        settings = {n: stage.summary["best"][n] for n in main.names}
        preds = {name.partition(":")[2]: r["predicted_at_best"] for name, r in stage.summary["targets"].items()
                 if name.startswith(MAIN + ":")}
        opt = StageResult("optimisation", True, summary={"settings": settings, "predictions": preds})

        class _Prefixed(Context):
            def run_jobs(self, stage_name, rows, seeds, *, pictures=False):
                return super().run_jobs("bayesian." + stage_name, rows, seeds, pictures=pictures)

            def pictures(self, stage_name):
                return super().pictures("bayesian." + stage_name)

        sub = _Prefixed(main.project, ctx.store, ctx.executor, ctx.progress, retry_failed=ctx.retry_failed)
        res = confirmation(sub, {"optimisation": opt})
        ctx.ran += sub.ran
        return res


def _space(project, names, low, high) -> dict:
    """The parameter space the proposals are drawn over: {name: {path, low, high}} (JSON-able)."""
    return {n: {"path": project.parameters[n].path, "low": float(lo), "high": float(hi)}
            for n, lo, hi in zip(names, low, high, strict=True)}


def _check_space(store, first: dict | None, space: dict) -> None:
    """Refuse to resume a bayesian calibration whose stored proposals were drawn over another space.

    The stored batches are points of the old parameters and ranges: reusing them would run a design
    outside the new ranges (or fail on a missing name), and mixing the two in one surrogate is wrong.
    Stores written before this check have no record of the space and are resumed as before.
    """
    old = ((first or {}).get("summary") or {}).get("space")
    if old is None or old == space:
        return
    from demcal.workflow.stages import WorkflowError

    changes = []
    for n in sorted(set(old) | set(space)):
        if n not in space:
            changes.append(f"parameters.{n} was calibrated in the store and is not now")
        elif n not in old:
            changes.append(f"parameters.{n} is new (not in the store)")
        elif old[n] != space[n]:
            was, now = old[n], space[n]
            diff = [f"{k} {was[k]!r} -> {now[k]!r}" for k in ("path", "low", "high") if was.get(k) != now.get(k)]
            changes.append(f"parameters.{n}: " + ", ".join(diff))
    raise WorkflowError(
        f"the run store {store.path} holds a bayesian calibration over other parameters than the project now "
        f"has ({'; '.join(changes)}): its stored batches cannot be reused. Expected the parameters and ranges "
        "the store was started with, or a new store: give the project another output folder (or profile), "
        "or move the old store away to start again")


def _change(prev: dict, post: dict) -> dict:
    """Largest |change of mean| / SD and |change of SD| / SD over the parameters."""
    dm = max(abs(post[n]["mean"] - prev[n]["mean"]) / max(post[n]["sd"], 1e-300) for n in post)
    ds = max(abs(post[n]["sd"] - prev[n]["sd"]) / max(post[n]["sd"], 1e-300) for n in post)
    return {"mean": float(dm), "sd": float(ds)}
