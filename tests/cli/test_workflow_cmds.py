"""demcal calibrate / status / report end to end on a real, tiny lifted-cylinder DEM project."""

import json
import textwrap

import pytest
from typer.testing import CliRunner

from demcal.cli.main import app

runner = CliRunner()

# A real DEM experiment, made tiny: 150 spheres of 1 mm in an 8 mm tube, stiffness x0.01;
# pile height is the response (always measurable, unlike the angle of a 150-sphere heap).
TINY = """
[project]
name = "tiny real lifted cylinder"
seed = 3

[materials.particle]
density = "1058 kg/m^3"
youngs_modulus = "52 MPa"
poisson_ratio = 0.25

[materials.wall]
density = "2780 kg/m^3"
youngs_modulus = "26 GPa"
poisson_ratio = 0.33

[interactions.particle_particle]
restitution = 0.3
static_friction = 0.5
rolling_friction = 0.1

[interactions.particle_wall]
restitution = 0.3
static_friction = 0.5
rolling_friction = 0.1

[experiment]
kind = "lifted_cylinder"
profile = { stiffness_factor = 0.01, lift_speed_factor = 1.0 }
[experiment.params]
count = 150
inner_diameter = "8 mm"
outer_diameter = "10 mm"
tube_height = "20 mm"
mean_diameter = "1 mm"
std_diameter = "0.05 mm"
lift_speed = "0.05 m/s"
plate_half_size = "40 mm"
settle_time_max = "0.4 s"
relax_time_max = "0.4 s"

[parameters.mu_s]
path = "particle_particle.static_friction"
low = 0.3
high = 0.7

[parameters.mu_r]
path = "particle_particle.rolling_friction"
low = 0.05
high = 0.15

[targets.pile_height_m]
value = "5 mm"

[stages.response_surface]
design = "central-composite"
ccd_kind = "face-centred"
centre_points = 1
model = "linear"

[stages.confirmation]
replicates = 1
tolerance_percent = 30
"""


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    p = tmp_path_factory.mktemp("cli") / "tiny.toml"
    p.write_text(textwrap.dedent(TINY), encoding="utf-8")
    res = runner.invoke(app, ["calibrate", str(p), "--workers", "2"])
    return p, res


def test_calibrate_runs_real_dem_and_writes_report(calibrated):
    p, res = calibrated
    assert res.exit_code == 0, res.output
    assert "optimum:" in res.output and "confirmation pile_height_m" in res.output
    out = p.parent / "output" / "tiny"
    assert (out / "runs.sqlite").exists()
    data = json.loads((out / "report" / "results.json").read_text())
    assert data["complete"] and set(data["stages"]) == {"response_surface", "optimisation", "confirmation"}
    conf = data["stages"]["confirmation"]["summary"]
    assert conf["responses"]["pile_height_m"]["n"] == 1
    # too small a heap for an angle: kept, flagged, and the fit is on the height
    assert (out / "report" / "response_surface.csv").read_text().count("pile could not be measured") >= 1
    html = (out / "report" / "report.html").read_text()
    assert "data:image/png;base64," in html and "Residual" in html and "Actual:" in html


def test_status_and_rerun_do_not_simulate_again(calibrated):
    p, _ = calibrated
    res = runner.invoke(app, ["status", str(p)])
    assert res.exit_code == 0, res.output
    assert "response_surface" in res.output and "complete" in res.output and "done 10" in res.output
    again = runner.invoke(app, ["calibrate", str(p), "--workers", "1", "--no-report"])
    assert again.exit_code == 0 and "seed" not in again.output  # no run line: nothing simulated
    rep = runner.invoke(app, ["report", str(p)])
    assert rep.exit_code == 0 and rep.output.strip().endswith("report.html")


def test_bad_project_file_exits_2_with_key_path(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text(textwrap.dedent(TINY).replace('value = "5 mm"', 'value = "5 deg"'), encoding="utf-8")
    res = runner.invoke(app, ["calibrate", str(p)])
    assert res.exit_code == 2
    assert "targets.pile_height_m.value = '5 deg' is not allowed" in res.output
    res = runner.invoke(app, ["status", str(p), "--profile", "nope"])
    assert res.exit_code == 2 and "profile = 'nope' is not allowed" in res.output
