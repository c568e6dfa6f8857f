"""``demcal calibrate`` / ``status`` / ``report``: the whole calibration from one project file.

Thin layer: parse options, call :mod:`demcal.workflow` and :mod:`demcal.report`, map outcomes
to exit codes:

* 0 — the calibration is confirmed within tolerance (or has no confirmation stage: said so);
* 1 — a stage could not go on, the run store is damaged or in use by another process;
* 2 — bad project file or option;
* 3 — the calibration finished but its confirmation is outside the tolerance;
* 130 / 143 — interrupted by Ctrl-C / SIGTERM (finished jobs are kept, rerun to resume).

``status`` and ``report`` only read the store (SQLite ``mode=ro``) and never create one.
"""

from __future__ import annotations

import signal
import sqlite3
import threading
from pathlib import Path

import typer

__all__ = ["EXIT_CONFIRMATION_FAILED", "register"]

EXIT_STAGE, EXIT_CONFIG, EXIT_CONFIRMATION_FAILED = 1, 2, 3


_PROJECT = typer.Argument(..., help="Project TOML file.")


def _fail(exc: Exception, code: int) -> None:
    typer.echo(f"error: {exc}", err=True)
    raise typer.Exit(code=code)


def _load(project: Path, quick: bool, profile: str | None):
    from demcal.workflow import load

    if quick and profile and profile != "quick":
        raise typer.BadParameter(f"--quick and --profile {profile} contradict each other")
    return load(project, profile="quick" if quick else profile)


def _rerun(project: Path, quick: bool, profile: str | None, cmd: str = "calibrate") -> str:
    return f"demcal {cmd} {project}" + (" --quick" if quick else f" --profile {profile}" if profile else "")


def _flag(name: str) -> str:
    return "" if name == "default" else " --quick" if name == "quick" else f" --profile {name}"


def _other_stores(proj, project: Path, cmd: str) -> str:
    """'runs exist for: quick (27 jobs: `demcal status x.toml --quick`)' or that there are none."""
    from demcal.workflow.calibrate import profile_stores
    from demcal.workflow.store import RunStore, StoreError

    parts = []
    for name, path in profile_stores(proj).items():
        try:
            with RunStore(path, readonly=True) as s:
                n = sum(s.counts().values())
            parts.append(f"{name} ({n} jobs: `demcal {cmd} {project}{_flag(name)}`)")
        except StoreError:
            parts.append(f"{name} (store damaged: {path})")
    return ("runs exist for profile " + ", ".join(parts)) if parts else "no profile of this project has runs yet"


def _no_store(proj, project: Path, cmd: str) -> str:
    from demcal.workflow.calibrate import store_path

    return (f"no runs for profile {proj.profile_name or 'default'} yet ({store_path(proj)} does not exist); "
            + _other_stores(proj, project, cmd))


def _verdict_line(result, console) -> None:
    v = result.verdict
    colour = {"passed": "green", "failed": "red"}.get(v.state, "yellow")
    console.print(f"[bold {colour}]verdict: {v.text}[/]", soft_wrap=True)


def _report(result):
    from demcal.report import write_report
    from demcal.workflow import output_folder

    return write_report(result, output_folder(result.project) / "report")


def calibrate_cmd(
    project: Path = _PROJECT,
    workers: int = typer.Option(None, "--workers", "-j", help="Local worker processes (default: one per core)."),
    quick: bool = typer.Option(False, "--quick", help="Use the file's 'profiles.quick' table of overrides."),
    profile: str = typer.Option(None, "--profile", help="Use the file's 'profiles.NAME' table of overrides."),
    dask: str = typer.Option(None, "--dask", help="Dask scheduler address (tcp://host:8786) or 'local'."),
    retry_failed: bool = typer.Option(False, "--retry-failed", help="Run failed jobs again."),
    report: bool = typer.Option(True, "--report/--no-report", help="Write the HTML report at the end."),
    gpu: bool = typer.Option(False, "--gpu", help="Pack each stage's runs into one ensemble on the GPU "
                             "(an NVIDIA GPU with numba-cuda; without one this is an error)."),
    ensemble: bool = typer.Option(False, "--ensemble", help="Pack each stage's runs into one ensemble on the "
                                  "CPU (the --gpu path without a GPU)."),
    device: int = typer.Option(None, "--device", help="CUDA device index for --gpu (default: "
                               "DEMCAL_CUDA_DEVICE, else 0)."),
    batch: int = typer.Option(None, "--batch", help="At most this many runs in one ensemble (default: the "
                              "whole stage, fewer if the GPU memory is short)."),
) -> None:
    """Run every stage of the calibration; run it again to resume (finished jobs are kept)."""
    from rich.console import Console

    from demcal.core.errors import ConfigError
    from demcal.workflow import WorkflowError, calibrate, make_executor
    from demcal.workflow.calibrate import CalibrationInterrupted
    from demcal.workflow.progress import RichProgress
    from demcal.workflow.store import StoreError

    try:
        proj = _load(project, quick, profile)
        n = workers or proj.project.workers
        executor = make_executor(workers=n, dask=dask, gpu=gpu, ensemble=ensemble, device=device, batch=batch)
    except ConfigError as exc:
        _fail(exc, EXIT_CONFIG)
    console = Console(stderr=True)
    where = (f"{getattr(executor, 'workers', 1)} worker(s)" + (f", dask {dask}" if dask else "")
             if not (gpu or ensemble) else f"one ensemble per stage on the {'GPU' if gpu else 'CPU'}")
    console.print(f"[bold]{proj.project.name}[/] — profile {proj.profile_name or 'default'}, {where}")
    progress = RichProgress(console, responses=list(proj.targets), units=_response_units(proj))
    got = []

    def on_term(signum, frame):  # SIGTERM (kill, a batch system's time limit): stop as Ctrl-C does
        got.append(signum)
        raise KeyboardInterrupt

    main = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGTERM, on_term) if main else None
    try:
        result = calibrate(proj, executor=executor, progress=progress, retry_failed=retry_failed)
    except CalibrationInterrupted as exc:
        progress.stop()
        console.print(f"[bold yellow]{exc}[/]: {_rerun(project, quick, profile)}", soft_wrap=True)
        raise typer.Exit(code=143 if got else 130) from None
    except (ConfigError, WorkflowError, StoreError) as exc:
        progress.stop()
        _fail(exc, EXIT_CONFIG if isinstance(exc, ConfigError) else EXIT_STAGE)
    except sqlite3.DatabaseError as exc:  # a write failed mid-run (disk full, file damaged meanwhile)
        progress.stop()
        from demcal.workflow.calibrate import store_path

        _fail(f"run store {store_path(proj)}: {exc}. The jobs recorded before this are kept; free disk "
              "space or check the file, then rerun to resume", EXIT_STAGE)
    finally:
        progress.stop()
        executor.close()
        if main:
            signal.signal(signal.SIGTERM, old)
    _summary(result, console)
    if getattr(executor, "ran_alone", 0):
        console.print(f"note: {executor.ran_alone} simulation(s) could not be packed into the ensemble (mesh parts) "
                      "and ran one by one on the CPU")
    if report:
        page = _report(result)
        console.print(f"report: {page}")
    _verdict_line(result, console)
    state = result.verdict.state
    if state == "failed":
        raise typer.Exit(code=EXIT_CONFIRMATION_FAILED)
    if state == "incomplete":
        raise typer.Exit(code=EXIT_STAGE)


def _response_units(proj) -> dict[str, str]:
    """Unit of every response a run of this project can print: its own kind's, and those of the
    other registered kinds (a validation stage's meter reports rates in %)."""
    from demcal.workflow.calibrate import response_unit
    from demcal.workflow.experiments import KINDS

    out = {}
    for kind in [*KINDS.values(), proj.kind]:
        responses = kind.responses if isinstance(kind.responses, dict) else {}
        out.update({n: response_unit(n, d) for n, d in responses.items()})
    return out


def _units(proj) -> dict[str, str]:
    from demcal.workflow.calibrate import response_unit

    kind = proj.kind
    out = {n: response_unit(n, kind.parameters.get(p.path, "dimensionless")) for n, p in proj.parameters.items()}
    out.update({n: response_unit(n, d) for n, d in kind.responses.items()})
    return out


def _summary(result, console) -> None:
    from demcal.workflow.stages import confirmation_sharpness

    _strategy_progress(result, console)
    opt, conf = result.stage("optimisation"), result.stage("confirmation")
    units = _units(result.project)

    def q(name, v, fmt=".4g"):
        return f"{v:{fmt}} {units.get(name, '')}".rstrip()

    st = result.stage("steepest")
    if st is not None and st.complete:
        for n, why in st.summary.get("screening_ranges_kept", {}).items():
            console.print(f"[yellow]warning: steepest: {n}: {why}[/]", soft_wrap=True)
    if opt is not None and opt.complete:
        console.print("optimum: " + ", ".join(f"{k} = {q(k, v)}" for k, v in opt.summary["settings"].items()),
                      soft_wrap=True)
        for w in opt.summary.get("warnings", []):
            console.print(f"[yellow]warning: {w}[/]", soft_wrap=True)
    if conf is not None and conf.complete:
        for resp, r in conf.summary["responses"].items():
            mark = "[green]within[/]" if r["within_tolerance"] else "[red]outside[/]"
            console.print(f"confirmation {resp}: {q(resp, r['mean'])} (sd {q(resp, r['sd'], '.3g')}, n {r['n']}) "
                          f"vs target {q(resp, r['target'])}: relative error {r['relative_error_percent']:.2f} % "
                          f"— {mark} {conf.summary['tolerance_percent']} %", soft_wrap=True)
            line = confirmation_sharpness(resp, r, conf.summary["tolerance_percent"], units.get(resp, ""))
            if line:
                console.print(f"[yellow]note: {line}[/]", soft_wrap=True)
    val = result.stage("validation")
    if val is not None and val.complete:  # seed metering: simulated vs bench per speed (metering helper)
        for r in val.summary["rows"]:
            rates = ", ".join(f"{k.replace('_rate', '')} {r.get(f'sim_{k}', float('nan')):.1f} % vs bench "
                              f"{r.get(f'bench_{k}', float('nan')):.4g} %"
                              for k in ("qualified_rate", "multiple_rate", "missed_rate"))
            console.print(f"validation {val.summary['device']} at {r['speed_rpm']:g} r/min, {r['cells']} cells: "
                          f"{rates}", soft_wrap=True)
        console.print(f"validation verdict: {val.summary['verdict']} ({val.summary['tolerance_percent']} %)",
                      soft_wrap=True)
    console.print(f"store: {result.store_path}  ({result.wall_s:.0f} s)")


def status_cmd(
    project: Path = _PROJECT,
    quick: bool = typer.Option(False, "--quick", help="Use the file's 'profiles.quick' table of overrides."),
    profile: str = typer.Option(None, "--profile", help="Use the file's 'profiles.NAME' table of overrides."),
) -> None:
    """Show which stages and jobs are done, failed or still to run (reads the store only)."""
    from rich.console import Console
    from rich.table import Table

    from demcal.core.errors import ConfigError
    from demcal.workflow import WorkflowError, calibrate, open_store
    from demcal.workflow.calibrate import store_path
    from demcal.workflow.store import StoreError, StoreLock, describe_holder

    console = Console()
    try:
        proj = _load(project, quick, profile)
        if not store_path(proj).exists():
            console.print(_no_store(proj, project, "status"))
            return
        result = calibrate(proj, executor=None)
        holder = StoreLock.holder(store_path(proj))
        with open_store(proj, readonly=True) as store:
            per_stage = {s.name: store.stage_jobs(s.name) or _strategy_jobs(s, store) for s in result.stages}
            counts = store.counts()
    except (ConfigError, WorkflowError, StoreError) as exc:
        _fail(exc, EXIT_CONFIG if isinstance(exc, ConfigError) else EXIT_STAGE)
    # 'running' is true only while a calibration holds the store; otherwise those jobs were
    # cut off by a killed run and will run again
    live = holder is not None
    cut = "running" if live else "interrupted"
    table = Table(title=f"{proj.project.name} ({proj.profile_name or 'default'})")
    for col in ("stage", "runs", "done", "failed", cut, "to run", "state"):
        table.add_column(col)
    for s in result.stages:
        jobs = per_stage[s.name]
        c = {k: sum(j["status"] == k for j in jobs) for k in ("done", "failed", "running")}
        table.add_row(s.name, str(len(jobs)), str(c["done"]), str(c["failed"]), str(c["running"]),
                      str(len(jobs) - c["done"] - c["failed"] - c["running"]),
                      "complete" if s.complete else ("running" if live else "to run"))
    console.print(table)
    if live:
        console.print(f"calibrating now: {describe_holder(holder)}")
    shown = {("interrupted" if k == "running" and not live else k): v for k, v in counts.items()}
    console.print("jobs in the store: " + ", ".join(f"{k} {v}" for k, v in sorted(shown.items())))
    if counts.get("running") and not live:
        console.print(f"{counts['running']} job(s) were cut off by a stopped run; "
                      f"`{_rerun(project, quick, profile)}` runs them again")
    console.print(_other_stores(proj, project, "status"))
    _summary(result, console)
    _verdict_line(result, console)


def _strategy_jobs(stage, store) -> list:
    """Jobs of a strategy stage that runs several tests (``bayesian`` -> ``bayesian.<test>``)."""
    return [j for name in sorted(n for n in (stage.summary.get("tests") or {"main": 0})) for j in
            store.stage_jobs(f"{stage.name}.{name}")] if stage.name == "bayesian" else []


def _strategy_progress(result, console) -> None:
    """Iterations of the bayesian strategy: runs, posterior change, stop reason, posterior."""
    bay = result.stage("bayesian")
    if bay is None:
        return
    for it in bay.summary.get("iterations", []):
        ch = it.get("change") or {}
        console.print(f"iteration {it['iteration']}: {it.get('points', len(it.get('rows', [])))} point(s), "
                      f"{it['runs']} run(s); surrogate var / target SD² {it['surrogate_ratio']:.3g}"
                      + (f"; largest change of a mean {ch['mean']:.2f} SD, of an SD {ch['sd'] * 100:.0f} %"
                         if ch else "")
                      + (f" — stop: {it['stop']}" if it.get("stop") else ""))
    for n, p in (bay.summary.get("posterior") or {}).items():
        lo, hi = p["interval_90"]
        console.print(f"posterior {n}: {p['mean']:.4g} ± {p['sd']:.2g} (90 % [{lo:.4g}, {hi:.4g}]) — "
                      + ("determined" if bay.summary["identifiability"]["parameters"][n]["determined"]
                         else "[yellow]not determined[/]"))
    if bay.summary.get("runs_used") is not None:
        console.print(f"runs used: {bay.summary['runs_used']}")


def report_cmd(
    project: Path = _PROJECT,
    quick: bool = typer.Option(False, "--quick", help="Use the file's 'profiles.quick' table of overrides."),
    profile: str = typer.Option(None, "--profile", help="Use the file's 'profiles.NAME' table of overrides."),
) -> None:
    """Write the HTML report (and CSV/JSON) from what the run store holds; runs nothing."""
    from demcal.core.errors import ConfigError
    from demcal.workflow import WorkflowError, calibrate
    from demcal.workflow.calibrate import store_path
    from demcal.workflow.store import StoreError

    try:
        proj = _load(project, quick, profile)
        if not store_path(proj).exists():
            _fail(_no_store(proj, project, "report"), EXIT_STAGE)
        result = calibrate(proj, executor=None)
    except (ConfigError, WorkflowError, StoreError) as exc:
        _fail(exc, EXIT_CONFIG if isinstance(exc, ConfigError) else EXIT_STAGE)
    page = _report(result)
    typer.echo(f"verdict: {result.verdict.text}", err=True)
    typer.echo(str(page))


def register(app: typer.Typer) -> None:
    """Add calibrate, status and report to ``app``."""
    app.command("calibrate")(calibrate_cmd)
    app.command("status")(status_cmd)
    app.command("report")(report_cmd)
