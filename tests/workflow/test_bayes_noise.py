"""The bayesian surrogate learns the run-to-run scatter from replicates (issue 13: "replicate scatter
as noise"). The rapeseed quick benchmark (2026-12-15) fitted a white noise of ~0.001 deg to six single
piles whose scatter is ~2.5 deg: the GP read pile scatter as signal. A synthetic problem shaped like it
(3 parameters, 7 runs, a response varying by a few degrees, 2.5 deg of scatter per run) shows both."""

import numpy as np
import pytest
from scipy.stats import qmc

from demcal.workflow import SerialExecutor, calibrate, load
from demcal.workflow.store import RunStore
from demcal.workflow.strategies import surrogate as sg

SIG = 2.5  # deg, SD of one run


def _f(X):
    return 20.0 + 1.5 * X[:, 0] + 1.0 * X[:, 1] * X[:, 2] - 0.8 * X[:, 0] ** 2


def _draw(r, replicates):
    rng = np.random.default_rng(100 + r)
    n_lhs = 7 - replicates
    X = 2.0 * qmc.LatinHypercube(3, seed=r).random(n_lhs) - 1.0
    X = np.vstack([X, np.zeros((replicates, 3))])
    return X, _f(X) + SIG * rng.standard_normal(len(X))


def test_replicate_variance_pools_the_groups_and_ignores_single_points():
    X = np.array([[0.0, 1.0], [0.0, 1.0], [0.5, 0.5], [0.5, 0.5], [0.5, 0.5], [1.0, 0.0]])
    y = np.array([1.0, 3.0, 10.0, 12.0, 14.0, 100.0])
    v, dof = sg.replicate_variance(X, y)
    assert dof == 1 + 2
    assert v == pytest.approx((2.0 + 8.0) / 3.0)
    v, dof = sg.replicate_variance(np.eye(3), np.array([1.0, 2.0, 3.0]))
    assert dof == 0 and np.isnan(v)


def test_single_runs_read_the_scatter_as_signal_replicates_set_the_noise():
    single, floored, free_with_reps, rep_sd = [], [], [], []
    for r in range(8):
        X, y = _draw(r, 0)
        single.append(np.sqrt(sg.ResponseGP().fit(X, y, seed=r).noise_var))
        X, y = _draw(r, 3)
        v, dof = sg.replicate_variance(X, y)
        assert dof == 2
        rep_sd.append(np.sqrt(v))
        free_with_reps.append(np.sqrt(sg.ResponseGP().fit(X, y, seed=r).noise_var))
        gp = sg.ResponseGP().fit(X, y, seed=r, noise_floor_var=v)
        floored.append(np.sqrt(gp.noise_var))
        assert gp.noise_floor_var == pytest.approx(v)
    single, floored, free_with_reps, rep_sd = map(np.array, (single, floored, free_with_reps, rep_sd))
    # the failure measured on rapeseed: seven single runs, a noise of ~0 for a 2.5 deg scatter
    assert np.median(single) < 0.1 * SIG
    # with 3 replicates the noise never falls below their pooled SD, and is about the truth
    assert np.all(floored >= rep_sd * (1 - 1e-6))
    assert 0.7 * SIG < np.median(floored) < 1.4 * SIG
    # the floor is what holds it there: left free the fit goes below the replicates' SD in some draws
    assert np.sum(free_with_reps < 0.95 * rep_sd) >= 2


PROJECT = """
[project]
name = "noisy synthetic"
seed = 5

[experiment]
kind = "python:demcal.workflow.strategies.synthetic:repose"
params = {noise = 2.0}

[parameters.mus]
path = "static_friction"
low = 0.2
high = 0.8

[parameters.mur]
path = "rolling_friction"
low = 0.02
high = 0.12

[targets.angle_deg]
value = 30.0
sd = 0.6

[stages.confirmation]
enabled = false

[strategy]
kind = "bayesian"
max_runs = 9
initial_runs = 4
batch = 2
walkers = 16
steps = 200
"""


@pytest.mark.parametrize("replicates", [0, 3])
def test_strategy_replicates_the_centre_and_fits_no_less_noise_than_they_scatter(tmp_path, replicates):
    text = PROJECT.replace("batch = 2", f"batch = 2\nreplicates = {replicates}")
    p = tmp_path / "p.toml"
    p.write_text(text, encoding="utf-8")
    res = calibrate(load(p), executor=SerialExecutor())
    sm = res.stage("bayesian").summary
    row = sm["targets"]["main:angle_deg"]
    table = res.stage("bayesian").table
    centre = table[np.isclose(table["mus"], 0.5) & np.isclose(table["mur"], 0.07)]
    if replicates == 0:
        assert row["replicate_sd"] is None and row["replicate_dof"] == 0
        assert len(centre) == 0
        return
    assert sm["runs_used"] <= 9
    assert len(centre) == 3 and centre["seed"].nunique() == 3  # three runs, three seeds
    assert row["replicate_dof"] == 2
    sd = float(np.std(centre["angle_deg"], ddof=1))
    assert row["replicate_sd"] == pytest.approx(sd)
    assert row["simulation_scatter_sd"] >= sd * (1 - 1e-6)
    with RunStore(res.store_path, readonly=True) as st:  # the replicates are ordinary runs of the store
        assert len(st.stage_jobs("bayesian.main")) == sm["runs_used"]
    from demcal.report import write_report

    html = write_report(res, tmp_path / "report").read_text()  # the report shows the replicates' SD
    assert "replicate_sd" in html


def test_negative_replicates_are_a_clear_error(tmp_path):
    from demcal.core.errors import ConfigError

    p = tmp_path / "p.toml"
    p.write_text(PROJECT.replace("batch = 2", "batch = 2\nreplicates = -1"), encoding="utf-8")
    with pytest.raises(ConfigError, match="replicates"):
        load(p)
