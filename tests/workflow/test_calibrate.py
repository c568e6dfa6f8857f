"""The whole chain on the analytic stand-in: stages, resume without reruns, failures, executors."""

import math

import pytest

from demcal.workflow import DaskExecutor, LocalExecutor, SerialExecutor, WorkflowError, calibrate, load, open_store
from demcal.workflow.calibrate import store_path
from demcal.workflow.store import StoreError

PB_STEEPEST_CCD = """
[parameters.X1]
path = "particle_particle.restitution"
low = 0.2
high = 0.6

[stages.screening]
enabled = true
min_factors = 2
max_factors = 2

[stages.steepest]
enabled = true
steps = 4
key_step = 0.5
levels = "axial"
"""


class Counting(SerialExecutor):
    def __init__(self):
        self.submitted = 0

    def run(self, jobs, on_start=None):
        self.submitted += len(jobs)
        yield from super().run(jobs, on_start)


def test_box_behnken_to_confirmation_and_resume_reruns_nothing(write_project):
    project = load(write_project())
    ex = Counting()
    res = calibrate(project, executor=ex)
    assert res.complete
    assert [s.name for s in res.stages] == ["response_surface", "optimisation", "confirmation"]
    rs = res.stage("response_surface")
    assert len(rs.table) == 15 and (rs.table["status"] == "done").all()
    fit = rs.objects["fits"]["angle_deg"]
    assert fit.fit_statistics["R²"] > 0.99
    opt = res.stage("optimisation").summary
    assert opt["predictions"]["angle_deg"] == pytest.approx(20.41, abs=0.01)
    conf = res.stage("confirmation").summary["responses"]["angle_deg"]
    assert conf["n"] == 2 and conf["relative_error_percent"] < 2 and conf["within_tolerance"]
    assert math.isfinite(conf["ci95"]) and conf["replicates_for_tolerance"] is not None
    assert ex.submitted == 15 + 2
    again = Counting()
    res2 = calibrate(project, executor=again)
    assert again.submitted == 0 and res2.complete
    assert res2.stage("optimisation").summary["settings"] == opt["settings"]


def test_screening_steepest_ccd_chain(write_project):
    text = write_project(extra=PB_STEEPEST_CCD).read_text()
    project = load(write_project(text.replace('design = "box-behnken"', 'design = "central-composite"'),
                                 name="ccd.toml"))
    res = calibrate(project, executor=SerialExecutor())
    assert res.complete
    scr = res.stage("screening")
    assert len(scr.table) == 13  # 12-run Plackett-Burman + 1 centre
    assert scr.summary["chosen"] == ["X2", "X3"]  # the two largest effects, X1 has none
    st = res.stage("steepest")
    assert st.summary["factors"] == ["X2", "X3"] and 1 <= st.summary["best_step"] <= 4
    rs = res.stage("response_surface")
    assert rs.design.kind == "central-composite-rotatable" and rs.summary["factors"] == ["X2", "X3"]
    assert rs.summary["levels"] == "axial"  # the steepest ranges are the +-alpha levels


def test_failed_jobs_are_kept_and_stop_when_asked(write_project):
    extra = """
    [parameters.X1]
    path = "particle_particle.restitution"
    low = 0.5
    high = 0.99
    """
    project = load(write_project(extra=extra))
    res = calibrate(project, executor=SerialExecutor())
    rs = res.stage("response_surface")
    failed = rs.table[rs.table["status"] == "failed"]
    assert len(failed) > 0 and failed["error"].str.contains("restitution too high").all()
    assert rs.summary["dropped_runs"]["angle_deg"] == failed["Run"].tolist()
    with open_store(project) as s:
        assert s.counts()["failed"] == len(failed)
    stop = load(write_project(write_project(extra=extra).read_text().replace(
        'seed = 1', 'seed = 1\non_failure = "stop"'), name="stop.toml"))
    with pytest.raises(WorkflowError, match="failed and project.on_failure = 'stop'.*restitution too high"):
        calibrate(stop, executor=SerialExecutor())


def test_local_process_executor_runs_jobs(write_project):
    project = load(write_project(extra="[profiles.p.stages.confirmation]\nenabled = false\n", name="p.toml"),
                   profile="p")
    ex = LocalExecutor(workers=2)
    try:
        res = calibrate(project, executor=ex)
    finally:
        ex.close()
    assert res.complete and [s.name for s in res.stages] == ["response_surface", "optimisation"]


def test_dask_local_cluster_gives_the_same_results(write_project):
    distributed = pytest.importorskip("dask.distributed")
    project = load(write_project())
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        res = calibrate(project, executor=DaskExecutor(client=client))
    serial = calibrate(load(write_project(name="other.toml")), executor=SerialExecutor())
    assert res.complete
    a = res.stage("response_surface").table["angle_deg"].tolist()
    b = serial.stage("response_surface").table["angle_deg"].tolist()
    assert a == b


class Idle(SerialExecutor):
    """Takes the jobs and runs none (a run stopped before any finished)."""

    def run(self, jobs, on_start=None):
        return iter(())


def test_status_without_executor_is_read_only_and_stops_at_the_first_unfinished_stage(write_project):
    project = load(write_project())
    with pytest.raises(StoreError, match="does not exist"):
        calibrate(project, executor=None)
    assert not (write_project().parent / "output").exists()  # nothing created
    assert not calibrate(project, executor=Idle()).complete
    path = store_path(project)
    before = {p.name: p.read_bytes() for p in path.parent.iterdir() if p.suffix == ".sqlite"}
    res = calibrate(project, executor=None)
    assert not res.complete and [s.name for s in res.stages] == ["response_surface"]
    assert res.verdict.state == "incomplete" and "response_surface" in res.verdict.text
    assert {p.name: p.read_bytes() for p in path.parent.iterdir() if p.suffix == ".sqlite"} == before


def test_verdict_states_a_failed_confirmation(write_project):
    text = write_project().read_text().replace("replicates = 2", "replicates = 2\ntolerance_percent = 0.001")
    project = load(write_project(text, name="tight.toml"))
    res = calibrate(project, executor=SerialExecutor())
    assert res.complete and res.verdict.state == "failed" and not res.verdict.ok
    assert res.verdict.text.startswith("FAILED") and "deg" in res.verdict.text and "outside 0.001 %" in res.verdict.text
    ok = calibrate(load(write_project()), executor=SerialExecutor()).verdict
    assert ok.ok and ok.text.startswith("PASSED") and "within 5 %" in ok.text


def test_started_is_stamped_in_the_worker_and_queued_jobs_stay_pending(write_project):
    seen = []

    class Watching(SerialExecutor):
        def run(self, jobs, on_start=None):
            def spy(i, when, host):
                on_start(i, when, host)
                with open_store(project, readonly=True) as s:
                    seen.append(s.counts())
            yield from super().run(jobs, on_start=spy)

    project = load(write_project())
    calibrate(project, executor=Watching())
    # while run 1 of 15 starts: one running, 14 queued and pending (not 15 'running')
    assert seen[0] == {"running": 1, "pending": 14}
    assert all(c.get("running", 0) == 1 for c in seen)
    with open_store(project, readonly=True) as s:
        jobs = s.jobs()
    assert all(j["started"] is not None and j["started"] <= j["finished"] for j in jobs)


def test_optimum_warnings_edge_and_ties():
    from demcal.doe import Factor, FactorSpace
    from demcal.workflow.stages import optimum_warnings

    sp = FactorSpace([Factor("A", 0.1, 0.6), Factor("B", 0.001, 0.03)])
    inside = {"settings": {"A": 0.35, "B": 0.015}, "desirability": 0.98}
    assert optimum_warnings(sp, [inside, {"settings": {"A": 0.36, "B": 0.016}, "desirability": 0.98}]) == []
    edge = optimum_warnings(sp, [{"settings": {"A": 0.595, "B": 0.015}, "desirability": 1.0}])
    assert len(edge) == 1 and "A = 0.595 at its high bound 0.6" in edge[0]
    tie = optimum_warnings(sp, [inside, {"settings": {"A": 0.15, "B": 0.015}, "desirability": 0.9795},
                                {"settings": {"A": 0.5, "B": 0.015}, "desirability": 0.5}])
    assert len(tie) == 1 and tie[0].startswith("1 other solution(s) are as desirable") and "far from it in A" in tie[0]
    assert optimum_warnings(sp, [{"settings": {"A": 0.1, "B": 0.015}, "desirability": 1.0}], fixed={"A": 0.1}) == []


SCREEN_ONLY = """
[parameters.X1]
path = "particle_particle.restitution"
low = {lo}
high = 0.99

[stages.screening]
enabled = true
min_factors = 3
max_factors = 3

[stages.steepest]
enabled = false
"""


def test_screening_leaves_out_lost_runs_and_says_so(write_project):
    # the stand-in fails at restitution > 0.95 with mu_s > 0.55: the 3 PB runs with X1 and X2
    # both high are lost; 10 runs still fit intercept, 4 factors and curvature with 4 dof
    project = load(write_project(extra=SCREEN_ONLY.format(lo=0.5)))
    res = calibrate(project, executor=SerialExecutor())
    scr = res.stage("screening")
    lost = scr.table[scr.table["status"] == "failed"]
    assert len(lost) == 3
    assert scr.summary["dropped_runs"] == lost["Run"].tolist()
    assert all("restitution too high" in w for w in scr.summary["dropped_why"].values())
    assert set(scr.summary["chosen"]) == {"X2", "X3", "X4"}  # X1 (restitution) has no effect
    assert scr.objects["screening"].error_df == 4
    from demcal.report.html import _stage_html
    assert "Runs left out" in _stage_html(scr, project, {})


def test_screening_that_loses_a_whole_level_stops_and_names_the_runs(write_project):
    # every run with X2 high is lost: X2 no longer varies, so its effect cannot be estimated
    project = load(write_project(extra=SCREEN_ONLY.format(lo=0.96), name="lost.toml"))
    with pytest.raises(WorkflowError, match=r"screening: the 7 runs .*\(runs \[.*\] left out\).*aliased"):
        calibrate(project, executor=SerialExecutor())
    few = load(write_project(extra=SCREEN_ONLY.format(lo=0.96).replace("0.99", "0.995").replace(
        '[stages.screening]', '[parameters.X2b]\npath = "particle_wall.rolling_friction"\nlow = 0.001\n'
        'high = 0.03\n\n[stages.screening]'), name="few.toml"))
    with pytest.raises(WorkflowError, match="screening: only 7 of 13 runs.*at least 8.*restitution too high"):
        calibrate(few, executor=SerialExecutor())


def test_a_stage_short_of_runs_names_what_was_lost_not_the_first_flag():
    # the flag that says the pile was lost comes after a long 'not at rest' one: it must survive
    import numpy as np
    import pandas as pd

    from demcal.workflow.stages import _finite
    table = pd.DataFrame({"Run": [1, 2], "angle_deg": [30.0, np.nan], "error": ["", ""],
                          "flags": ["", "pile not at rest after 1.6 s (rms speed " + "x" * 300
                                    + "); 1211 particles (100 %) fell off the 30 mm base disc"]})
    with pytest.raises(WorkflowError, match=r"only 1 of 2 runs .*run 2: 1211 particles \(100 %\) fell off"):
        _finite(table, "angle_deg", "screening", 2)


def test_response_surface_replicates_rerun_the_design_and_keep_the_first_pass(write_project):
    # a noisy response (piles) needs more than one pass of the design: the second pass adds pure
    # error and reuses the first pass's stored runs (alfalfa seeds, 2026-12-23)
    path = write_project()
    calibrate(load(path), executor=SerialExecutor())
    path.write_text(path.read_text().replace('centre_points = 3\n', 'centre_points = 3\nreplicates = 2\n'))
    ex = Counting()
    res = calibrate(load(path), executor=ex)
    rs = res.stage("response_surface")
    assert len(rs.table) == 30 and rs.summary["replicates"] == 2
    first, second = rs.table.iloc[:15], rs.table.iloc[15:]
    assert first[["X2", "X3", "X4"]].to_numpy().tolist() == second[["X2", "X3", "X4"]].to_numpy().tolist()
    assert not (first["angle_deg"].to_numpy() == second["angle_deg"].to_numpy()).all()  # new seeds
    assert ex.submitted == 15 + 2  # the second pass and the new optimum's confirmations only
    anova = {r["Source"]: r for r in rs.objects["fits"]["angle_deg"].to_dict()["anova"]}
    assert anova["Pure Error"]["df"] == 30 - 13  # 13 distinct BBD points
