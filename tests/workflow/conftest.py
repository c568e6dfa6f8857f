"""Project files for the workflow tests."""

import textwrap

import pytest

from tests.workflow import standin

standin.register()

ANALYTIC = """
[project]
name = "analytic"
seed = 1

[materials.particle]
density = "1058 kg/m^3"
youngs_modulus = "52 MPa"
poisson_ratio = 0.25

[materials.wall]
density = 2780
youngs_modulus = "26 GPa"
poisson_ratio = 0.33

[interactions.particle_particle]
restitution = 0.35
static_friction = 0.35
rolling_friction = 0.01

[interactions.particle_wall]
restitution = 0.35
static_friction = 0.38

[experiment]
kind = "analytic"
params = {noise = 0.05}

[parameters.X2]
path = "particle_particle.static_friction"
low = 0.1
high = 0.6

[parameters.X3]
path = "particle_particle.rolling_friction"
low = 0.001
high = 0.03

[parameters.X4]
path = "particle_wall.rolling_friction"
low = 0.001
high = 0.03

[targets.angle_deg]
value = "20.41 deg"
sd = 0.5

[stages.response_surface]
design = "box-behnken"
centre_points = 3

[stages.confirmation]
replicates = 2
"""


@pytest.fixture
def write_project(tmp_path):
    def write(text=ANALYTIC, extra="", name="project.toml"):
        p = tmp_path / name
        p.write_text(textwrap.dedent(text) + textwrap.dedent(extra), encoding="utf-8")
        return p
    return write
