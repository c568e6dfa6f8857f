"""python: and command: experiment kinds: responses come back, failures are stored with their message."""

import sys
from pathlib import Path

import pytest

from demcal.core.errors import ConfigError
from demcal.workflow import SerialExecutor, WorkflowError, calibrate, load, open_store

BASE = """
[project]
name = "sim"
seed = 2

[experiment]
kind = "{kind}"

[parameters.mus]
path = "mu_s"
low = 0.2
high = 0.8

[parameters.mur]
path = "mu_r"
low = 0.02
high = 0.12

[targets.angle_deg]
value = 30.0
sd = 0.5

[stages.response_surface]
design = "central-composite"
centre_points = 2

[stages.confirmation]
enabled = false
"""


def _project(tmp_path, kind, extra="", name="p.toml"):
    p = tmp_path / name
    p.write_text(BASE.replace("{kind}", kind.replace("\\", "\\\\").replace('"', '\\"')) + extra, encoding="utf-8")
    return p


def test_python_kind_runs_the_function_with_the_rsm_chain(tmp_path):
    path = _project(tmp_path, "python:demcal.workflow.strategies.synthetic:repose")
    path.write_text(path.read_text().replace('"mu_s"', '"static_friction"').replace('"mu_r"', '"rolling_friction"'))
    res = calibrate(load(path), executor=SerialExecutor())
    assert res.complete
    rs = res.stage("response_surface")
    assert rs.objects["fits"]["angle_deg"].fit_statistics["R²"] > 0.95
    pred = res.stage("optimisation").summary["predictions"]["angle_deg"]
    assert pred == pytest.approx(30.0, abs=0.05)


def test_python_kind_that_cannot_be_imported_is_a_load_error(tmp_path):
    with pytest.raises(ConfigError, match=r"python:no_such_pkg.mod:f' cannot be imported \(ModuleNotFoundError"):
        load(_project(tmp_path, "python:no_such_pkg.mod:f"))
    with pytest.raises(ConfigError, match=r"has no function 'nope'"):
        load(_project(tmp_path, "python:tests.workflow.sims:nope"))


def test_python_kind_failures_are_runs_stored_as_failed(tmp_path):
    res = calibrate(load(_project(tmp_path, "python:tests.workflow.sims:raises")), executor=SerialExecutor())
    tab = res.stage("response_surface").table
    failed = tab[tab["status"] == "failed"]
    assert len(failed) > 0 and failed["error"].str.contains("simulated blow-up at mu_s").all()


def test_python_kind_with_no_such_response_is_a_clear_error(tmp_path):
    extra = '[strategy]\nkind = "bayesian"\nmax_runs = 12\nsteps = 200\n'
    with pytest.raises(WorkflowError, match=r"returned no response 'angle_deg'.*\['other_response'\]"):
        calibrate(load(_project(tmp_path, "python:tests.workflow.sims:wrong_name", extra)), executor=SerialExecutor())
    proj = load(_project(tmp_path, "python:tests.workflow.sims:not_a_dict", extra.replace("bayesian", "rsm")
                         .replace("max_runs = 12\nsteps = 200\n", ""), name="q.toml"))
    with pytest.raises(WorkflowError, match="returned list: expected a dict of response name -> number"):
        calibrate(proj, executor=SerialExecutor())
    with open_store(proj) as s:
        assert s.counts() == {"failed": 10}


def test_command_kind_reads_the_json_and_stores_a_failing_command(tmp_path):
    script = Path(__file__).with_name("sims.py")
    kind = f"command: {sys.executable} {script} {{mu_s}} {{mu_r}} {{seed}} {{output}}"
    proj = load(_project(tmp_path, kind))
    res = calibrate(proj, executor=SerialExecutor())
    tab = res.stage("response_surface").table
    done, failed = tab[tab["status"] == "done"], tab[tab["status"] == "failed"]
    assert len(done) >= 6
    r = done.iloc[0]
    assert r["angle_deg"] == pytest.approx(10 + 20 * r["mus"] + 80 * r["mur"] + 1e-3 * r["seed"])
    assert len(failed) == 1  # the rotatable CCD's axial point mu_s = 0.92 is above 0.85
    assert failed["error"].str.contains("exited with status 3").all()
    assert failed["error"].str.contains("mu_s too high for this rig").all()


def test_command_kind_with_unknown_placeholder_fails_with_the_allowed_names(tmp_path):
    proj = load(_project(tmp_path, f"command: {sys.executable} -c pass {{mu_x}}"))
    with pytest.raises(WorkflowError, match=r"placeholder \{mu_x\} is not a parameter path.*'mu_s'"):
        calibrate(proj, executor=SerialExecutor())
    with open_store(proj) as s:
        assert s.counts() == {"failed": 10}


_LATER_STAGES_OFF = """
[stages.response_surface]
enabled = false
[stages.optimisation]
enabled = false
[stages.confirmation]
enabled = false
"""


def _early_stages(tmp_path, kind, target, stages):
    """A project of BASE's parameters on ``kind`` with only ``stages`` (screening/steepest) run."""
    text = BASE.split("[targets.angle_deg]")[0].replace("{kind}", kind)
    text += f"\n[targets.angle_deg]\nvalue = {target}\nsd = 0.5\n" + stages + _LATER_STAGES_OFF
    p = tmp_path / "q.toml"
    p.write_text(text, encoding="utf-8")
    return calibrate(load(p), executor=SerialExecutor())


def test_steepest_path_direction_is_judged_at_the_centre_points(tmp_path):
    # corners average 21 deg, the centre reads 25 deg, the target is 23 deg: the path must go down
    # (bug fixed 2026-12-23: the mean of all screening runs sent it up, away from the target)
    res = _early_stages(tmp_path, "python:tests.workflow.sims:curved", 23.0, """
[stages.screening]
enabled = true
centre_points = 1
min_factors = 2
max_factors = 2

[stages.steepest]
enabled = true
steps = 3
key_step = 0.5
""")
    scr, st = res.stage("screening"), res.stage("steepest")
    assert scr.summary["mean"] < 23.0 < scr.summary["centre_mean"] == pytest.approx(25.0)
    assert scr.summary["centre_runs"] == 1
    assert st.summary["how"].startswith("descent")
    mus = st.table["mus"].to_numpy(float)
    assert mus[-1] < mus[0]


# a hand-given path on which mus runs into its bound 0.8 at step 3 and mur moves freely
_PATH_INTO_MUS_BOUND = """
[stages.steepest]
enabled = true
steps = 4
factors = ["mus", "mur"]
start = { mus = 0.5, mur = 0.03 }
step = { mus = 0.28, mur = 0.02 }
"""


def test_steepest_factor_stopped_at_its_bound_keeps_its_screening_range(tmp_path):
    # mus climbs 0.5 -> 0.78 -> 0.8 (bound) -> 0.8: the best step's neighbours leave it 0.78-0.8, 7 % of a
    # step, and a surface on that sliver cannot see mus (bug fixed 2026-12-23: alfalfa powder D_s got
    # 0.05-0.0511 of 0.05-0.25); mur moves freely and keeps its neighbours 0.05-0.09
    st = _early_stages(tmp_path, "python:tests.workflow.sims:raises", 28.0, _PATH_INTO_MUS_BOUND).stage("steepest")
    assert st.summary["best_step"] == 3
    assert st.table["mus"].tolist() == pytest.approx([0.5, 0.78, 0.8, 0.8])
    assert set(st.summary["ranges"]) == {"mur"}
    assert st.summary["ranges"]["mur"] == pytest.approx((0.05, 0.09))
    why = st.summary["screening_ranges_kept"]["mus"]
    assert "0.78 to 0.8" in why and "7% of a step" in why and "screening range 0.2 to 0.8" in why


def test_steepest_kept_range_is_a_warning_in_the_report(tmp_path):
    from demcal.report import write_report

    res = _early_stages(tmp_path, "python:tests.workflow.sims:raises", 28.0, _PATH_INTO_MUS_BOUND)
    page = write_report(res, tmp_path / "report").read_text()
    assert "<p class='warn'>mus: its neighbours on the path span 0.78 to 0.8" in page
