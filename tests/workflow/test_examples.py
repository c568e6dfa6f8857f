"""The bundled example projects: every one loads in every profile; the default one (`make run`)
calibrates for real (slow: ~5 min on two free cores, run with ``pytest -m slow``)."""

import json
import shutil
from pathlib import Path

import pytest
from typer.testing import CliRunner

from demcal.workflow import config

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
PROJECTS = sorted(EXAMPLES.glob("*/project.toml"))


@pytest.mark.parametrize("path", PROJECTS, ids=lambda p: p.parent.name)
def test_example_projects_load_in_every_profile(path):
    import tomllib

    profiles = [None, *tomllib.loads(path.read_text()).get("profiles", {})]
    for prof in profiles:
        project = config.load(path, profile=prof)
        assert project.targets


def test_default_example_ranges_contain_the_papers_calibrated_values():
    # seed 000: seed-seed static friction 0.486, rolling friction 0.104 (abstract, Eq. 13 optimum)
    for prof in (None, "quick"):
        pars = config.load(EXAMPLES / "pakchoi_ccd" / "project.toml", profile=prof).parameters
        assert pars["E"].low < 0.486 < pars["E"].high
        assert pars["D"].low < 0.104 < pars["D"].high


def test_rapeseed_ranges_contain_the_papers_optimum_and_both_profiles_lift_slowly():
    # seed 002 section 3.3: mu_s 0.377, mu_r pp 0.017, mu_r pw (aluminium) 0.016; X1 held at 0.35
    for prof in (None, "quick"):
        project = config.load(EXAMPLES / "rapeseed" / "project.toml", profile=prof)
        pars = project.parameters
        for name, value in (("X1", 0.35), ("X2", 0.377), ("X3", 0.017), ("X4", 0.016)):
            assert pars[name].low < value < pars[name].high, (prof, name)
        # 0.01 m/s (the paper's) measures the column's collapse in demcal (examples/rapeseed/README.md)
        factor = project.experiment.profile.get("lift_speed_factor", 1.0)
        assert project.experiment.params["lift_speed"] * factor <= 0.002 + 1e-12, prof


@pytest.mark.slow
def test_make_run_example_calibrates_and_confirms_within_its_tolerance(tmp_path):
    from demcal.cli.main import app

    p = tmp_path / "project.toml"
    shutil.copy(EXAMPLES / "pakchoi_ccd" / "project.toml", p)
    res = CliRunner().invoke(app, ["calibrate", str(p), "--quick", "--workers", "2"])
    assert res.exit_code == 0, res.output
    data = json.loads((tmp_path / "output" / "project-quick" / "report" / "results.json").read_text())
    conf = data["stages"]["confirmation"]["summary"]["responses"]["angle_silhouette_deg"]
    assert conf["n"] == 7 and conf["within_tolerance"], conf
    opt = data["stages"]["optimisation"]["summary"]
    assert not opt.get("warnings"), opt["warnings"]  # the target is reachable inside the design


def test_rapeseed_quick_confirmation_can_judge_its_tolerance_band():
    # the 1 500-sphere quick pile scatters 1.9-2.9 deg (SD) from seed to seed (benchmarks/README.md,
    # "Rapeseed Bayesian with pile noise"); 3 piles gave an SE of ~1.4 deg against a +-1.02 deg band
    project = config.load(EXAMPLES / "rapeseed" / "project.toml", profile="quick")
    conf = project.stages.confirmation
    band = conf.tolerance_percent / 100 * project.targets["angle_silhouette_deg"].value
    pile_sd = 2.5  # deg, the pooled figure of the 2026-12-15 replicate groups
    assert pile_sd / conf.replicates ** 0.5 <= 0.6 * band, conf.replicates


def test_make_run_confirmation_mean_is_sharper_than_its_band():
    # the quick funnel pile scatters ~1.3 deg (pure error); 3 piles left the mean's 95 % interval +-2.5 deg
    # against the +-1.22 deg band (2026-12-23: 24.88 +- 0.99 deg, n 3), so a pass could not be told from luck
    from demcal.workflow.stages import _mean_interval

    project = config.load(EXAMPLES / "pakchoi_ccd" / "project.toml", profile="quick")
    conf = project.stages.confirmation
    band = conf.tolerance_percent / 100 * project.targets["angle_silhouette_deg"].value
    assert _mean_interval(1.3, conf.replicates, band)[0] <= band, conf.replicates


def test_pakchoi_quick_confirmation_can_judge_its_tolerance_band():
    # the quick funnel pile scatters 1.43 deg (SD, 5 centre replicates, 2026-12-23): 2 piles gave an
    # SE of 1.0 deg against a +-1.22 deg band; the same rule as the rapeseed pile
    project = config.load(EXAMPLES / "pakchoi" / "project.toml", profile="quick")
    conf = project.stages.confirmation
    band = conf.tolerance_percent / 100 * project.targets["angle_silhouette_deg"].value
    assert 1.43 / conf.replicates ** 0.5 <= 0.6 * band, conf.replicates
