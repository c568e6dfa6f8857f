"""The bayesian strategy on synthetic problems with a known truth (python: kinds, seeded noise)."""

import json

import numpy as np
import pytest

from demcal.core.errors import ConfigError
from demcal.workflow import SerialExecutor, calibrate, load, open_store
from demcal.workflow.strategies.synthetic import repose_mean, sliding_mean

TRUTH = {"mus": 0.5, "mur": 0.06}
SYN = "python:demcal.workflow.strategies.synthetic"

PROJECT = f"""
[project]
name = "synthetic"
seed = 3

[experiment]
kind = "{SYN}:repose"
params = {{noise = 0.2}}

[parameters.mus]
path = "static_friction"
low = 0.2
high = 0.8

[parameters.mur]
path = "rolling_friction"
low = 0.02
high = 0.12

[targets.angle_deg]
value = {repose_mean(TRUTH["mus"], TRUTH["mur"]):.4f}
sd = 0.5

[stages.confirmation]
replicates = 2

[strategy]
kind = "bayesian"
max_runs = 32
batch = 4
walkers = 16
steps = 300
"""

SLIDING = f"""
[strategy.tests.slide]
kind = "{SYN}:sliding"
params = {{noise = 0.2}}
parameters = {{mus = "static_friction"}}
targets = {{slide_angle_deg = {{value = {sliding_mean(TRUTH["mus"]):.4f}, sd = 0.5}}}}
"""


def _write(tmp_path, text, name="p.toml"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


class Counting(SerialExecutor):
    def __init__(self, stop_after=None):
        self.submitted, self.stop_after = 0, stop_after

    def run(self, jobs):
        for i, out in super().run(jobs):
            if self.stop_after is not None and self.submitted >= self.stop_after:
                raise KeyboardInterrupt("killed")
            self.submitted += 1
            yield i, out


def test_joint_repose_and_sliding_pin_both_frictions_that_the_angle_alone_cannot(tmp_path):
    alone = calibrate(load(_write(tmp_path, PROJECT.replace("max_runs = 32", "max_runs = 16"), "alone.toml")),
                      executor=SerialExecutor())
    a = alone.stage("bayesian").summary
    assert not a["identifiability"]["parameters"]["mus"]["determined"]
    assert not a["identifiability"]["parameters"]["mur"]["determined"]
    assert a["identifiability"]["correlation"]["mus|mur"] < -0.6  # the valley: more mu_s, less mu_r
    assert "sliding test" in a["verdicts"]["mus"] and "roll-out test" in a["verdicts"]["mur"]

    joint = calibrate(load(_write(tmp_path, PROJECT + SLIDING, "joint.toml")), executor=SerialExecutor())
    j = joint.stage("bayesian").summary
    assert joint.complete and j["runs_used"] <= 32
    for n, truth in TRUTH.items():
        lo, hi = j["posterior"][n]["interval_90"]
        assert lo < truth < hi, (n, lo, hi)
        assert j["identifiability"]["parameters"][n]["determined"], j["verdicts"][n]
        assert hi - lo < 0.3 * (a["posterior"][n]["interval_90"][1] - a["posterior"][n]["interval_90"][0]) + 0.2 * (
            hi - lo)  # joint interval much narrower than the angle alone's
    conf = joint.stage("confirmation").summary["responses"]["angle_deg"]
    assert conf["n"] == 2 and conf["within_tolerance"]


def test_killed_calibration_resumes_to_the_same_posterior_and_reruns_nothing(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    from demcal.workflow import DaskExecutor

    text = PROJECT.replace("[stages.confirmation]\nreplicates = 2", "[stages.confirmation]\nenabled = false")
    text = text.replace("steps = 300", "steps = 150")  # the same posterior twice is the point, not its quality
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        whole = calibrate(load(_write(tmp_path, text, "whole.toml")), executor=DaskExecutor(client=client))
    path = _write(tmp_path, text, "killed.toml")
    with pytest.raises(KeyboardInterrupt):
        calibrate(load(path), executor=Counting(stop_after=13))  # during the second batch
    with open_store(load(path)) as s:
        assert s.counts()["done"] == 13  # every finished run kept
    again = Counting()
    res = calibrate(load(path), executor=again)
    assert res.complete
    assert again.submitted == whole.stage("bayesian").summary["runs_used"] - 13
    assert res.stage("bayesian").summary["posterior"] == whole.stage("bayesian").summary["posterior"]
    status = calibrate(load(path), executor=None)  # demcal status / report: rebuild, run nothing
    assert status.complete and status.stage("bayesian").summary["posterior"] == res.stage(
        "bayesian").summary["posterior"]


def test_report_has_posterior_per_parameter_corner_and_valley_maps(tmp_path):
    from demcal.report import write_report

    res = calibrate(load(_write(tmp_path, PROJECT + SLIDING)), executor=SerialExecutor())
    page = write_report(res, tmp_path / "report")
    data = json.loads((tmp_path / "report" / "results.json").read_text())
    post = data["posterior"]
    assert set(post) == {"mus", "mur"} and data["runs_used"] == res.stage("bayesian").summary["runs_used"]
    for n in post:
        assert set(post[n]) == {"mean", "sd", "interval_90"} and post[n]["interval_90"][0] < post[n]["mean"]
    html = page.read_text()
    for caption in ("posterior corner plot", "valley of equal fit: mus x mur", "runs per iteration"):
        assert caption in html
    assert "is determined by the targets" in html
    from typer.testing import CliRunner

    from demcal.cli.main import app

    out = CliRunner().invoke(app, ["status", str(tmp_path / "p.toml")])
    assert out.exit_code == 0, out.output
    assert "stop: stable" in out.output or "stop: budget" in out.output
    assert "posterior mus:" in out.output and f"runs used: {data['runs_used']}" in out.output


@pytest.mark.parametrize("extra,where", [
    ('[strategy]\nkind = "annealing"\n', "strategy.kind = 'annealing' is not allowed: expected one of"),
    ('[strategy]\nkind = "bayesian"\nmax_run = 3\n', "strategy.max_run = 3 is not allowed: expected a key of"),
    ('[strategy]\nkind = "bayesian"\nmax_runs = 4\n', "strategy.max_runs = 4 is not allowed: expected at least"),
    ('[strategy]\nkind = "bayesian"\nparameters = ["mux"]\n', "strategy.parameters = 'mux' is not allowed"),
])
def test_strategy_table_errors_name_key_value_allowed(tmp_path, extra, where):
    base = PROJECT[: PROJECT.index("[strategy]")]
    with pytest.raises(ConfigError, match=where.replace("[", r"\[").replace("(", r"\(")):
        load(_write(tmp_path, base + extra))


def test_targets_need_an_sd_and_priors_need_low_below_high(tmp_path):
    with pytest.raises(ConfigError, match=r"targets.angle_deg.sd = None is not allowed: expected a standard "
                                          r"deviation > 0"):
        load(_write(tmp_path, PROJECT.replace("sd = 0.5\n", "", 1)))
    with pytest.raises(ConfigError, match=r"strategy.tests.slide.targets.slide_angle_deg.sd = None is not allowed"):
        load(_write(tmp_path, PROJECT + SLIDING.replace(", sd = 0.5", ""), "b.toml"))
    with pytest.raises(ConfigError, match=r"parameters.mus.high = 0.2 is not allowed: expected a value above low"):
        load(_write(tmp_path, PROJECT.replace("low = 0.2\nhigh = 0.8", "low = 0.2\nhigh = 0.2"), "c.toml"))
    with pytest.raises(ConfigError, match=r"strategy.tests.slide.parameters.mux = 'static_friction' is not allowed"):
        load(_write(tmp_path, PROJECT + SLIDING.replace("{mus =", "{mux ="), "d.toml"))
    with pytest.raises(ConfigError, match=r"strategy.tests.slide.kind = 'python:.*:nope' is not allowed: module "
                                          r"demcal.workflow.strategies.synthetic has no function 'nope'"):
        load(_write(tmp_path, PROJECT + SLIDING.replace(":sliding", ":nope"), "e.toml"))


def test_coverage_of_the_90_percent_intervals_on_a_few_random_problems(tmp_path):
    """Small version of benchmarks/bench_bayes.py: truths drawn from the prior, noisy targets."""
    rng = np.random.default_rng(11)
    hits = total = 0
    for rep in range(3):
        mus, mur = rng.uniform(0.25, 0.75), rng.uniform(0.03, 0.11)
        a = repose_mean(mus, mur) + 0.5 * rng.standard_normal()
        sl = sliding_mean(mus) + 0.5 * rng.standard_normal()
        text = (PROJECT + SLIDING).replace(f"value = {repose_mean(0.5, 0.06):.4f}", f"value = {a:.4f}").replace(
            f"value = {sliding_mean(0.5):.4f}", f"value = {sl:.4f}").replace("seed = 3", f"seed = {rep}")
        text = text.replace("[stages.confirmation]\nreplicates = 2", "[stages.confirmation]\nenabled = false")
        res = calibrate(load(_write(tmp_path, text, f"r{rep}.toml")), executor=SerialExecutor())
        post = res.stage("bayesian").summary["posterior"]
        for n, truth in (("mus", mus), ("mur", mur)):
            lo, hi = post[n]["interval_90"]
            hits += lo <= truth <= hi
            total += 1
    assert hits >= total - 2  # 90 % intervals: 6 draws, at most 2 misses (P ~ 0.98 when calibrated)


PLATES = f"""
[project]
name = "two plates"
seed = 5

[experiment]
kind = "{SYN}:repose"
params = {{noise = 0.1}}

[parameters.mus]
path = "static_friction"
low = 0.2
high = 0.8

[parameters.mur_al]
path = "rolling_friction"
low = 0.02
high = 0.12

[parameters.mur_ac]
path = "rolling_friction"
low = 0.02
high = 0.12

[targets.angle_deg]
value = {repose_mean(0.5, 0.05):.4f}
sd = 0.5

[stages.confirmation]
enabled = false

[strategy]
kind = "bayesian"
main_parameters = ["mus", "mur_al"]
initial_runs = 8
max_runs = 16
walkers = 16
steps = 200

[strategy.tests.acrylic]
kind = "{SYN}:repose"
params = {{noise = 0.1}}
parameters = {{mus = "static_friction", mur_ac = "rolling_friction"}}
targets = {{angle_deg = {{value = {repose_mean(0.5, 0.09):.4f}, sd = 0.5}}}}
"""


def test_plates_share_the_seed_seed_friction_and_keep_one_rolling_friction_each(tmp_path):
    proj = load(_write(tmp_path, PLATES))
    res = calibrate(proj, executor=SerialExecutor())
    sm = res.stage("bayesian").summary
    assert sm["runs_used"] == 16 and sm["stopped"] == "budget"
    assert sm["tests"]["main"]["parameters"] == ["mus", "mur_al"]
    assert sm["tests"]["acrylic"]["parameters"] == ["mus", "mur_ac"]
    with open_store(proj) as s:
        main, acr = s.stage_jobs("bayesian.main"), s.stage_jobs("bayesian.acrylic")
    rows = res.stage("bayesian").table
    for rec, (_, row) in zip(main, rows[rows["test"] == "main"].iterrows(), strict=True):
        assert rec["parameters"] == {"static_friction": row["mus"], "rolling_friction": row["mur_al"]}
    for rec, (_, row) in zip(acr, rows[rows["test"] == "acrylic"].iterrows(), strict=True):
        assert rec["parameters"] == {"static_friction": row["mus"], "rolling_friction": row["mur_ac"]}
    # the acrylic pile is steeper at the same mu_s: its rolling friction comes out higher
    assert sm["posterior"]["mur_ac"]["mean"] > sm["posterior"]["mur_al"]["mean"]


def test_rsm_strategy_named_is_the_default_staged_chain(write_project):
    named = calibrate(load(write_project(extra='[strategy]\nkind = "rsm"\n', name="named.toml")),
                      executor=SerialExecutor())
    default = calibrate(load(write_project(name="default.toml")), executor=SerialExecutor())
    assert [s.name for s in named.stages] == [s.name for s in default.stages] == [
        "response_surface", "optimisation", "confirmation"]
    assert named.stage("optimisation").summary["settings"] == default.stage("optimisation").summary["settings"]
    with pytest.raises(ConfigError, match=r"strategy.max_runs = 10 is not allowed: expected a key of \[strategy\]"):
        load(write_project(extra='[strategy]\nkind = "rsm"\nmax_runs = 10\n', name="bad.toml"))


def test_changed_parameters_with_an_existing_store_are_a_clear_error_not_a_reused_design(tmp_path):
    from demcal.workflow.stages import WorkflowError

    text = PROJECT.replace("max_runs = 32", "max_runs = 8").replace("steps = 300", "steps = 100")
    text = text.replace("[stages.confirmation]\nreplicates = 2", "[stages.confirmation]\nenabled = false")
    path = _write(tmp_path, text)
    first = calibrate(load(path), executor=SerialExecutor())
    assert first.complete
    again = calibrate(load(path), executor=SerialExecutor())  # unchanged: resumes, same posterior
    assert again.stage("bayesian").summary["posterior"] == first.stage("bayesian").summary["posterior"]
    path.write_text(text.replace("high = 0.12", "high = 0.15"), encoding="utf-8")
    with pytest.raises(WorkflowError, match=r"parameters\.mur: high 0\.12 -> 0\.15.*new store"):
        calibrate(load(path), executor=SerialExecutor())
    path.write_text(text.replace("[parameters.mur]", "[parameters.mu_r]"), encoding="utf-8")
    with pytest.raises(WorkflowError, match=r"parameters\.mu_r is new.*parameters\.mur was calibrated"):
        calibrate(load(path), executor=None)  # demcal status / report say it too


def test_a_design_too_small_for_the_surrogate_is_extended_not_a_crash(tmp_path):
    # 3 initial points for 2 parameters: the surrogate needs 4 (parameters + 2). Before, the first fit
    # raised "only 3 of 3 runs have a finite angle_deg" (the rapeseed benchmark, 2026-12-15); now a
    # space-filling batch is added, then the strategy goes on as usual, and resumes to the same result.
    from demcal.report import write_report

    text = PROJECT.replace("max_runs = 32", "max_runs = 9\ninitial_runs = 3").replace("batch = 4", "batch = 2")
    text = text.replace("steps = 300", "steps = 100")
    text = text.replace("[stages.confirmation]\nreplicates = 2", "[stages.confirmation]\nenabled = false")
    path = _write(tmp_path, text)
    res = calibrate(load(path), executor=SerialExecutor())
    sm = res.stage("bayesian").summary
    assert res.complete and sm["runs_used"] == 9
    its = sm["iterations"]
    assert "fill" in its[0] and its[0]["posterior"] is None and its[0]["points"] == 3
    assert "fill" not in its[1] and its[1]["posterior"] is not None  # 5 points: fitted from here on
    with open_store(load(path)) as s:
        rows = [json.loads(r["parameters"]) if isinstance(r["parameters"], str) else r["parameters"]
                for r in s.stage_jobs("bayesian.main")]
    assert len({json.dumps(r, sort_keys=True) for r in rows}) == 9  # the fill points are new points
    again = calibrate(load(path), executor=None)  # status / report: rebuild, run nothing
    assert again.stage("bayesian").summary["posterior"] == sm["posterior"]
    assert "runs per iteration" in write_report(res, tmp_path / "report").read_text()
