"""Project-file validation: every error names the key path, the value and what is allowed."""

import pytest

from demcal.core.errors import ConfigError
from demcal.workflow import load


def test_valid_file_converts_units(write_project):
    p = load(write_project())
    assert p.experiment.kind == "analytic"
    assert p.materials["particle"].youngs_modulus == 52e6
    assert p.materials["wall"].youngs_modulus == 26e9
    assert p.targets["angle_deg"].value == pytest.approx(20.41)
    assert p.parameters["X3"].low == 0.001


@pytest.mark.parametrize("extra,where,allowed", [
    ("[project.bogus]\nx = 1\n", "project.bogus", "unknown key; expected one of name, seed"),
    ("[stages.response_surface.colour]\nx=1\n", "stages.response_surface.colour", "expected one of enabled, design"),
    ("[parameters.X9]\npath = 'particle.colour'\nlow = 0\nhigh = 1\n", "parameters.X9.path",
     "a parameter of the analytic experiment"),
    ("[parameters.X8]\npath = 'particle_particle.restitution'\nlow = 0.6\nhigh = 0.2\n",
     "parameters.X8.high", "a value above low = 0.6"),
])
def test_errors_name_path_value_allowed(write_project, extra, where, allowed):
    with pytest.raises(ConfigError) as e:
        load(write_project(extra=extra))
    assert where in str(e.value) and allowed in str(e.value)
    assert "is not allowed" in str(e.value)


def test_wrong_unit_names_allowed_units(write_project):
    text = write_project().read_text().replace('youngs_modulus = "52 MPa"', 'youngs_modulus = "52 mm"')
    with pytest.raises(ConfigError) as e:
        load(write_project(text, name="b.toml"))
    msg = str(e.value)
    assert "materials.particle.youngs_modulus = '52 mm' is not allowed" in msg
    assert "'MPa'" in msg and "pressure" in msg


def test_wrong_target_unit(write_project):
    text = write_project().read_text().replace('value = "20.41 deg"', 'value = "20.41 mm"')
    with pytest.raises(ConfigError, match=r"targets.angle_deg.value = '20.41 mm' is not allowed: expected an? angle"):
        load(write_project(text, name="c.toml"))


def test_stage_factor_must_be_a_parameter(write_project):
    text = write_project().read_text().replace('design = "box-behnken"',
                                               'design = "box-behnken"\nfactors = ["X2", "X7"]')
    with pytest.raises(ConfigError, match=r"stages.response_surface.factors = 'X7' is not allowed"):
        load(write_project(text, name="d.toml"))


def test_profile_overrides_and_unknown_profile(write_project):
    path = write_project(extra="[profiles.quick.stages.confirmation]\nreplicates = 1\n")
    assert load(path, profile="quick").stages.confirmation.replicates == 1
    assert load(path).stages.confirmation.replicates == 2
    with pytest.raises(ConfigError, match="profile = 'fast' is not allowed: expected one of \\['quick'\\]"):
        load(path, profile="fast")


def test_experiment_settings_checked_against_kind(write_project):
    text = write_project().read_text().replace("params = {noise = 0.05}", "params = {nois = 0.05}")
    with pytest.raises(ConfigError, match=r"experiment.params.nois = 0.05 is not allowed: expected one of the keys"):
        load(write_project(text, name="e.toml"))
