"""The run store under real faults: SIGTERM, SIGINT, kill -9, a second calibrate, status during a run.

Each test runs ``demcal calibrate`` in a subprocess on the analytic stand-in (runs of 1 s
each, two worker processes) and sends it real signals.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

import demcal.doe  # noqa: F401 - imported before the subprocess starts: status must be quick
import demcal.rsm  # noqa: F401
from demcal.cli.main import app
from demcal.workflow import load, open_store
from demcal.workflow.calibrate import store_path
from demcal.workflow.store import StoreLock
from tests.workflow import standin
from tests.workflow.conftest import ANALYTIC

standin.register()
runner = CliRunner()
ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc and POSIX signals")


@pytest.fixture
def slow_project(tmp_path):
    # runs of 3 s: the 15 runs take ~22 s on 2 workers, so a loaded host still has the signal
    # arrive mid-stage (with 1 s runs every run had finished before the SIGINT under load ~4)
    p = tmp_path / "slow.toml"
    p.write_text(ANALYTIC.replace("params = {noise = 0.05}", 'params = {noise = 0.05, sleep = "3 s"}'),
                 encoding="utf-8")
    return p


def _start(path, *args):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT / "src"), str(ROOT)]))
    return subprocess.Popen([sys.executable, "-m", "tests.cli.standin_cli", "calibrate", str(path), "--workers", "2",
                             "--no-report", *args], cwd=ROOT, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def _counts(project):
    try:
        with open_store(project, readonly=True) as s:
            return s.counts()
    except Exception:  # noqa: BLE001 - not created yet
        return {}


def _wait(cond, what, timeout=60.0):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        v = cond()
        if v:
            return v
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def _children(pid):
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(d.name))
    return out


def _workers(pid):
    """The pool's worker processes among ``pid``'s children (not multiprocessing's resource tracker)."""
    out = []
    for p in _children(pid):
        try:
            if "spawn_main" in (Path("/proc") / str(p) / "cmdline").read_text():
                out.append(p)
        except OSError:
            pass
    return out


def _alive(pid):
    try:
        state = (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def test_sigint_while_a_second_calibrate_and_status_look_on(slow_project):
    project = load(slow_project)
    proc = _start(slow_project)
    try:
        counts = _wait(lambda: (c := _counts(project)).get("done", 0) >= 2 and c, "two runs done")
        # only what a worker has started is 'running' (2 workers), the queued rest is pending
        assert counts.get("running", 0) <= 2 and counts["pending"] >= 8, counts
        st = runner.invoke(app, ["status", str(slow_project)])
        assert st.exit_code == 0 and f"calibrating now: process {proc.pid} on host" in st.output, st.output
        second = runner.invoke(app, ["calibrate", str(slow_project), "--workers", "1", "--no-report"])
        assert second.exit_code == 1, second.output
        assert f"is in use by process {proc.pid}" in second.output and "since" in second.output
        workers = _workers(proc.pid)
        assert len(workers) == 2
        proc.send_signal(signal.SIGINT)  # Ctrl-C
        out, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 130, err[-3000:]
    assert "interrupted, response_surface:" in err and "/15 runs done" in err
    assert f"rerun to resume: demcal calibrate {slow_project}" in err
    after = _counts(project)
    assert "running" not in after and 2 <= after["done"] < 15, after
    assert not [p for p in workers if _alive(p)]  # the workers were stopped with it, not left running
    assert StoreLock.holder(store_path(project)) is None


def test_kill_9_leaves_no_orphans_and_a_resume_after_sigterm_says_how_far(slow_project):
    project = load(slow_project)
    proc = _start(slow_project)
    try:
        _wait(lambda: _counts(project).get("running", 0) >= 1, "a job running")
        workers = _wait(lambda: _workers(proc.pid), "workers")
        proc.kill()  # SIGKILL: no handler runs in the main process
        proc.wait()
        proc.stdout.close()  # orphans would hold these pipes open: do not wait on them
        proc.stderr.close()
        t0 = time.monotonic()
        _wait(lambda: not [p for p in workers if _alive(p)], "orphaned workers to exit", timeout=10)
        assert time.monotonic() - t0 < 5
    finally:
        for p in workers if "workers" in locals() else []:
            if _alive(p):
                os.kill(p, signal.SIGKILL)  # only if the test failed: leave no orphan behind
        proc.kill()
        proc.wait()
    left = _counts(project)
    st = runner.invoke(app, ["status", str(slow_project)])
    if left.get("running"):  # cut off mid-run: shown as interrupted, not as running
        assert "interrupted" in st.output and "calibrating now" not in st.output, st.output
    again = _start(slow_project)
    try:
        done0 = left.get("done", 0)
        _wait(lambda: _counts(project).get("done", 0) >= done0 + 1, "the resume to finish a run")
        again.send_signal(signal.SIGTERM)  # kill, a batch system's time limit
        out, err = again.communicate(timeout=30)
    finally:
        again.kill()
    assert again.returncode == 143, err
    assert "interrupted, response_surface:" in err and "rerun to resume" in err
    assert "running" not in _counts(project)


def test_failed_confirmation_exits_3_and_says_so_last_and_in_the_report(tmp_path):
    p = tmp_path / "tight.toml"
    p.write_text(ANALYTIC.replace("replicates = 2", "replicates = 2\ntolerance_percent = 0.001"), encoding="utf-8")
    res = runner.invoke(app, ["calibrate", str(p), "--workers", "1"])
    assert res.exit_code == 3, res.output
    last = res.output.strip().splitlines()[-1]
    assert last.startswith("verdict: FAILED: confirmation outside tolerance") and "deg" in last, last
    html = (tmp_path / "output" / "tight" / "report" / "report.html").read_text()
    body = html[html.index("<body>"):]
    assert body.index('class="verdict fail"') < body.index("Material card") and "FAILED" in body[:2000]
    assert "complete</span>" not in html  # the old green 'complete' for a failed confirmation
    st = runner.invoke(app, ["status", str(p)])
    assert st.exit_code == 0 and "verdict: FAILED" in st.output


def test_status_and_report_read_only_and_name_the_profiles_with_runs(tmp_path):
    p = tmp_path / "proj.toml"
    p.write_text(ANALYTIC + "\n[profiles.quick.stages.confirmation]\nreplicates = 1\n", encoding="utf-8")
    assert runner.invoke(app, ["calibrate", str(p), "--quick", "--workers", "1", "--no-report"]).exit_code == 0
    def files():  # SQLite's -wal/-shm companions may appear on a read-only open: not data
        return sorted(x.relative_to(tmp_path) for x in (tmp_path / "output").rglob("*")
                      if not x.name.endswith(("-wal", "-shm")))

    listing = files()
    st = runner.invoke(app, ["status", str(p)])  # no --quick: the default profile has no runs
    assert st.exit_code == 0, st.output
    flat = " ".join(st.output.split())
    assert "no runs for profile default yet" in flat and "runs exist for profile quick (16 jobs" in flat
    rep = runner.invoke(app, ["report", str(p)])
    assert rep.exit_code == 1 and "no runs for profile default yet" in " ".join(rep.output.split())
    assert files() == listing  # no new store, folder or report
    store = tmp_path / "output" / "proj-quick" / "runs.sqlite"
    before = store.read_bytes()
    st = runner.invoke(app, ["status", str(p), "--quick"])
    assert st.exit_code == 0 and "done 16" in st.output
    assert store.read_bytes() == before  # stage rows not rewritten
