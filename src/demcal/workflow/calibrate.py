"""Run a project's stages in order against the run store; resume by running it again.

:func:`calibrate` is what ``demcal calibrate`` calls. With ``executor=None`` it runs nothing
and rebuilds whatever the store already holds (``demcal status`` / ``demcal report``):
stages whose jobs are all finished are analysed, the first unfinished one stops the chain.
That mode opens the store read-only and writes nothing (a missing store is a
:class:`~demcal.workflow.store.StoreError`; :func:`profile_stores` lists the ones there are).

With an executor it holds the store's lock for the whole run (a second ``calibrate`` on the
same store is refused, naming the holder), first puts back to ``pending`` the jobs a killed
run left ``running``, marks a job ``running`` only when a worker starts it, and on an
interrupt (Ctrl-C, SIGTERM turned into KeyboardInterrupt by the CLI) puts the jobs it had
in flight back to ``pending`` and raises :class:`CalibrationInterrupted` saying how far it got.

Example (the bundled quick profile; minutes)::

    from demcal.workflow import calibrate, load, make_executor
    project = load("examples/rapeseed/project.toml", profile="quick")
    result = calibrate(project, executor=make_executor(workers=2))
    result.stage("confirmation").summary["responses"]
"""

from __future__ import annotations

import inspect
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

from demcal.workflow import stages as _st
from demcal.workflow import sweep as _sw
from demcal.workflow import validation as _val
from demcal.workflow.plan import base_experiment, output_folder, parameter_vector
from demcal.workflow.store import RunStore, StoreLock, job_key

__all__ = ["CalibrationInterrupted", "CalibrationResult", "Context", "Verdict", "calibrate", "open_store",
           "profile_stores", "run_stages", "store_path"]


def store_path(project) -> Path:
    """``output/<stem>[-profile]/runs.sqlite`` beside the project file."""
    return output_folder(project) / "runs.sqlite"


def open_store(project, *, readonly: bool = False) -> RunStore:
    """The project's run store (created unless ``readonly``)."""
    return RunStore(store_path(project), readonly=readonly)


def profile_stores(project) -> dict[str, Path]:
    """Profile name ('default' for none) -> run store path, for the stores that exist."""
    out = {}
    p = Path(project.path)
    for name in ["", *sorted(project.profiles)]:
        path = p.parent / "output" / (p.stem + (f"-{name}" if name else "")) / "runs.sqlite"
        if path.exists():
            out[name or "default"] = path
    return out


class CalibrationInterrupted(KeyboardInterrupt):
    """A calibration stopped by Ctrl-C or SIGTERM; finished jobs are stored, a rerun resumes."""

    def __init__(self, stage: str | None, done: int, total: int, store_done: int, store_total: int):
        self.stage, self.done, self.total = stage, done, total
        self.store_done, self.store_total = store_done, store_total
        where = f"{stage}: {done}/{total} runs done" if stage else "before any run"
        super().__init__(f"interrupted, {where} ({store_done}/{store_total} jobs in the store done); "
                         "rerun to resume")


@dataclass(frozen=True)
class Verdict:
    """The calibration's outcome in one word and one line.

    ``state``: "passed" (confirmation within tolerance for every target), "failed"
    (confirmation outside), "incomplete" (stages still to run), "unconfirmed" (finished
    without a confirmation stage). ``ok`` is True only for "passed".
    """

    state: str
    text: str

    @property
    def ok(self) -> bool:
        return self.state == "passed"


@dataclass
class CalibrationResult:
    """Stage results in order; ``complete`` once confirmation (or the last enabled stage) is done."""

    project: object
    stages: list = field(default_factory=list)
    complete: bool = False
    store_path: str = ""
    wall_s: float = 0.0

    def stage(self, name: str):
        for s in self.stages:
            if s.name == name:
                return s
        return None

    @property
    def verdict(self) -> Verdict:
        """Passed / failed / incomplete / unconfirmed, with the confirmation numbers and units."""
        conf = self.stage("confirmation") or self.stage("sweep")  # a sweep confirms its own inversion
        if not self.complete:
            todo = next((s.name for s in self.stages if not s.complete), None)
            return Verdict("incomplete", "INCOMPLETE: " + (f"stage {todo} still has runs to do; run "
                                                          "`demcal calibrate` to resume" if todo else
                                                          "stages still to run"))
        if conf is None or not conf.complete:
            return Verdict("unconfirmed", "NOT CONFIRMED: no confirmation stage was run, the optimum "
                                          "is a model prediction only")
        if conf.summary.get("error"):
            return Verdict("failed", "FAILED: " + conf.summary["error"])
        tol = conf.summary["tolerance_percent"]
        units = getattr(self.project.kind, "responses", {})
        parts, ok = [], True
        for resp, r in conf.summary["responses"].items():
            unit = response_unit(resp, units.get(resp, ""))
            rel = r["relative_error_percent"]
            ok &= bool(r["within_tolerance"])
            rel_txt = "no finite value" if rel is None or not math.isfinite(rel) else f"relative error {rel:.2f} %"
            parts.append(f"{resp} {_fmt(r['mean'])} {unit} (n {r['n']}) vs target {_fmt(r['target'])} {unit}: "
                         f"{rel_txt}, {'within' if r['within_tolerance'] else 'outside'} {tol:g} %".replace("  ", " "))
        head = "PASSED: confirmation within tolerance" if ok else "FAILED: confirmation outside tolerance"
        return Verdict("passed" if ok else "failed", head + " — " + "; ".join(parts))


#: SI unit shown for each response dimension of :class:`~demcal.workflow.ExperimentKind`.
UNITS = {"angle": "deg", "percent": "%", "length": "m", "mass": "kg", "time": "s", "speed": "m/s", "pressure": "Pa",
         "density": "kg/m^3", "dimensionless": "", "count": ""}


def response_unit(name: str, dimension: str) -> str:
    """Unit of a response or setting shown to a user ('deg', 'm', '' for dimensionless)."""
    return UNITS.get(dimension, dimension)


def _fmt(v) -> str:
    return "nan" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.4g}"


class Context:
    """What a stage needs: the project, the store, and a way to get its jobs done."""

    def __init__(self, project, store: RunStore, executor=None, progress=None, *, retry_failed=False):
        self.project, self.store, self.executor, self.progress = project, store, executor, progress
        self.retry_failed = retry_failed
        self.base = base_experiment(project)
        self.artefacts = output_folder(project) / "artefacts"
        self.ran = 0
        self.current: tuple[str, int, int] | None = None  # stage, runs done, runs in the stage

    def save_stage(self, name: str, position: int, payload: dict) -> None:
        """Store a stage's summary; a read-only rebuild (status, report) writes nothing."""
        if not self.store.readonly:
            self.store.save_stage(name, position, payload)

    def run_jobs(self, stage: str, rows: list[dict], seeds: list[int], *, pictures=False) -> list[dict]:
        """Register the stage's jobs, run the unfinished ones (if there is an executor) and
        return every job record in row order."""
        keys, todo, found = [], [], []
        for i, (row, seed) in enumerate(zip(rows, seeds, strict=True)):
            params = parameter_vector(self.project, row)
            if self.store.readonly:  # status/report: look up, register nothing
                key = job_key(self.base, params, seed)
                found.append(self.store.job(key) or {"key": key, "status": "pending", "seed": seed,
                                                     "result": None, "error": None})
                continue
            key = self.store.add_job(stage, i, self.base, params, seed=seed)
            keys.append(key)
            rec = self.store.job(key)
            if rec["status"] == "done" or (rec["status"] == "failed" and not self.retry_failed):
                continue
            job = dict(self.base, parameters=params, seed=seed, threads=1)
            if pictures:
                job["output_dir"] = str(self.artefacts / key[:16])
            todo.append((key, job))
        if self.store.readonly:
            return found
        if todo and self.executor is not None:
            self._execute(stage, todo, len(rows))
        return [self.store.job(k) for k in keys]

    def _execute(self, stage: str, todo, total: int) -> None:
        prog = self.progress
        task = prog.start(stage, total, total - len(todo)) if prog else None
        done = total - len(todo)
        self.current = (stage, done, total)
        store = self.store

        def started(i: int, when: float, host: str) -> None:
            store.mark_running(todo[i][0], started=when, host=host)

        jobs = [j for _, j in todo]
        outcomes = None
        try:
            if "on_start" in inspect.signature(self.executor.run).parameters:
                outcomes = self.executor.run(jobs, on_start=started)
            else:  # an executor written before start reports: nothing is marked running
                outcomes = self.executor.run(jobs)
            for i, outcome in outcomes:
                key = todo[i][0]
                store.record(key, outcome)  # at once: a crash now keeps this result
                self.ran += 1
                done += 1
                self.current = (stage, done, total)
                if prog:
                    prog.advance(task, stage, todo[i][1], outcome)
        except BaseException:
            # the runs cut off are not running any more: pending again, for the resume
            close = getattr(outcomes, "close", None)
            if close is not None:
                close()  # a local executor stops its workers here
            store.mark_pending([k for k, _ in todo])
            raise
        if prog:
            prog.finish(task)

    def pictures(self, stage: str) -> list[str]:
        out = []
        for rec in self.store.stage_jobs(stage):
            pics = (rec.get("result") or {}).get("pictures") or {}
            if "side_view" in pics and Path(pics["side_view"]).exists():
                out.append(pics["side_view"])
        return out


def calibrate(project, *, executor=None, progress=None, retry_failed: bool = False) -> CalibrationResult:
    """Run (or, without ``executor``, only rebuild from the store) every enabled stage.

    Raises WorkflowError when a stage cannot be analysed; the jobs done so far stay stored.
    Raises StoreError for a damaged store (or, without executor, a missing one),
    StoreLockedError when another process calibrates with the store, and
    :class:`CalibrationInterrupted` on KeyboardInterrupt.
    """
    from demcal.workflow.strategies import strategy_for

    t0 = time.perf_counter()
    readonly = executor is None
    strategy = strategy_for(project)  # [strategy] kind: "rsm" (run_stages below) or "bayesian" ...
    lock = None if readonly else StoreLock(store_path(project)).acquire()
    try:
        store = open_store(project, readonly=readonly)
    except BaseException:
        if lock is not None:
            lock.release()
        raise
    ctx = None
    try:
        if not readonly:
            store.mark_pending()  # left 'running' by a killed run: we hold the lock, none runs
        ctx = Context(project, store, executor, progress, retry_failed=retry_failed)
        result = CalibrationResult(project, store_path=str(store.path))
        strategy.run(ctx, result)
        result.wall_s = time.perf_counter() - t0
        return result
    except KeyboardInterrupt as exc:
        if isinstance(exc, CalibrationInterrupted):
            raise
        stage, done, total = ctx.current if ctx is not None and ctx.current else (None, 0, 0)
        counts = store.counts()
        raise CalibrationInterrupted(stage, done, total, counts.get("done", 0), sum(counts.values())) from None
    finally:
        store.close()
        if lock is not None:
            lock.release()


def run_stages(ctx, result: CalibrationResult) -> None:
    """The staged chain (the ``rsm`` strategy): run or rebuild every enabled stage into ``result``."""
    project = ctx.project
    prev: dict = {}
    cfg = project.stages
    chain = [("screening", lambda: _st.screening(ctx)),
             ("steepest", lambda: _st.steepest(ctx, prev)),
             ("response_surface", lambda: _st.response_surface(ctx, prev)),
             ("optimisation", lambda: _st.optimisation(ctx, prev)),
             ("confirmation", lambda: _st.confirmation(ctx, prev)),
             ("sweep", lambda: _sw.sweep(ctx, prev)),
             ("validation", lambda: _val.validation(ctx, prev))]
    result.complete = True
    for pos, (name, fn) in enumerate(chain):
        stage_cfg = getattr(cfg, name)
        if not stage_cfg.enabled and not (name == "optimisation" and stage_cfg.settings):
            continue
        res = fn()
        result.stages.append(res)
        if not res.complete:
            result.complete = False
            break
        prev[name] = res
        ctx.save_stage(name, pos, {"summary": res.summary,
                                   "table": None if res.table is None else res.table.to_dict("list")})


def project_key(project) -> str:
    """A short hash of what the project's jobs share (shown by ``demcal status``)."""
    return job_key(base_experiment(project), {}, 0)[:12]
