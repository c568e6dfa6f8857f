"""Project values that cannot be right stop at load time, named by their TOML key (issue 15 §3),
and one value travels from the project file into the engine's pair table (issue 10 §2)."""

import textwrap
import warnings

import pytest

from demcal.core.errors import ConfigError
from demcal.workflow import load

PILE = """
[project]
name = "pile"

[materials.particle]
density = "1058 kg/m^3"
youngs_modulus = "52 MPa"
poisson_ratio = 0.25

[materials.wall]
density = "2780 kg/m^3"
youngs_modulus = "26 GPa"
poisson_ratio = 0.33

[interactions.particle_particle]
restitution = 0.35
static_friction = 0.35
rolling_friction = 0.0155
surface_energy = "0.05 J/m^2"

[interactions.particle_wall]
restitution = 0.35
static_friction = 0.38

[experiment]
kind = "lifted_cylinder"
[experiment.params]
inner_diameter = "19 mm"
outer_diameter = "25 mm"
count = 40
tube_height = "30 mm"

[targets.angle_silhouette_deg]
value = "20.41 deg"

[parameters.X1]
path = "particle_particle.restitution"
low = 0.1
high = 0.6

[parameters.X2]
path = "particle_particle.static_friction"
low = 0.1
high = 0.6

[parameters.X5]
path = "particle_particle.surface_energy"
low = "0.01 J/m^2"
high = "0.2 J/m^2"
"""


def _write(tmp_path, text=PILE, replace=(), extra=""):
    for a, b in replace:
        assert a in text, a
        text = text.replace(a, b)
    p = tmp_path / "project.toml"
    p.write_text(textwrap.dedent(text) + textwrap.dedent(extra), encoding="utf-8")
    return p


def _error(tmp_path, **kw) -> str:
    with pytest.raises(ConfigError) as e:
        load(_write(tmp_path, **kw))
    msg = str(e.value)
    # plain sentences: no validation-library wording
    assert "Input should be" not in msg and "validation error" not in msg and "Value error" not in msg
    return msg


def test_the_pile_project_loads(tmp_path):
    p = load(_write(tmp_path))
    assert p.interactions["particle_particle"].surface_energy == pytest.approx(0.05)
    assert p.parameters["X5"].high == pytest.approx(0.2)


@pytest.mark.parametrize("replace,extra,expected", [
    # count <= 0
    ((("count = 40", "count = 0"),), "", "experiment.params.count = 0 is not allowed: expected an integer >= 1"),
    ((("count = 40", "count = -5"),), "", "experiment.params.count = -5 is not allowed"),
    # Poisson's ratio 0.5 (incompressible: the Hertz modulus diverges)
    ((("poisson_ratio = 0.25", "poisson_ratio = 0.5"),), "",
     "materials.particle.poisson_ratio = 0.5 is not allowed: expected 0 <= poisson_ratio < 0.5"),
    # restitution 1.5 as a fixed value
    ((("restitution = 0.35\nstatic_friction = 0.35", "restitution = 1.5\nstatic_friction = 0.35"),), "",
     "interactions.particle_particle.restitution = 1.5 is not allowed: expected 0 < restitution <= 1"),
    # a design range up to 1.6 for a friction (the schema's design range ends at 1.2)
    ((("low = 0.1\nhigh = 0.6\n\n[parameters.X5]", "low = 0.1\nhigh = 1.6\n\n[parameters.X5]"),), "",
     "parameters.X2.high = 1.6 is not allowed: expected a value within the design range of "
     "particle_particle.static_friction: 0 <= static_friction <= 1.2"),
    # a restitution range beyond the physics
    ((("low = 0.1\nhigh = 0.6\n\n[parameters.X2]", "low = 0.1\nhigh = 1.5\n\n[parameters.X2]"),), "",
     "parameters.X1.high = 1.5 is not allowed"),
    # inner diameter above outer
    ((('inner_diameter = "19 mm"', 'inner_diameter = "30 mm"'),), "",
     "experiment.params.outer_diameter = 0.025 is not allowed: expected outer_diameter > inner_diameter"),
    # a length without a unit
    ((('inner_diameter = "19 mm"', "inner_diameter = 19"),), "",
     "experiment.params.inner_diameter = 19 is not allowed: a length needs a unit (e.g. '19 mm'"),
    ((('tube_height = "30 mm"', "tube_height = 0.03"),), "",
     "experiment.params.tube_height = 0.03 is not allowed: a length needs a unit"),
    # a fixed value inside the physics but outside its design range
    ((("static_friction = 0.38", "static_friction = 1.5"),), "",
     "interactions.particle_wall.static_friction = 1.5 is not allowed: expected a value within the design "
     "range 0 <= static_friction <= 1.2"),
    ((('youngs_modulus = "52 MPa"', "youngs_modulus = 52"),), "",
     "materials.particle.youngs_modulus = '52 Pa' is not allowed: expected a value within the design range"),
    # a hold value outside the parameter's own range
    ((), "hold = \"0.9 J/m^2\"\n",
     "parameters.X5.hold = '0.9 J/m^2' is not allowed: expected a value within the parameter's range"),
    # an optimisation value held outside its range
    ((), "[stages.optimisation]\nfixed = { X1 = 0.9 }\n",
     "stages.optimisation.fixed.X1 = 0.9 is not allowed: expected a value within the range of parameter X1"),
    # a run profile that cannot be right
    ((("kind = \"lifted_cylinder\"", "kind = \"lifted_cylinder\"\nprofile = { stiffness_factor = 2.0 }"),), "",
     "experiment.profile.stiffness_factor = 2.0 is not allowed: expected 0 < factor <= 1"),
])
def test_values_that_cannot_be_right_stop_at_load(tmp_path, replace, extra, expected):
    assert expected in _error(tmp_path, replace=replace, extra=extra)


@pytest.mark.parametrize("replace,expected", [
    ((('name = "pile"', 'name = "pile"\non_failure = "maybe"'),),
     "project.on_failure = 'maybe' is not allowed: expected one of 'continue' or 'stop'"),
    ((('name = "pile"', 'name = "pile"\nseed = -1'),), "project.seed = -1 is not allowed: expected a value >= 0"),
    ((('name = "pile"', 'name = "pile"\nseed = "one"'),), "project.seed = 'one' is not allowed: expected an integer"),
    ((('kind = "lifted_cylinder"', 'kind = "lifted_cylindre"'),), "experiment.kind = 'lifted_cylindre' is not "
     "allowed: expected one of"),
])
def test_messages_are_plain_sentences(tmp_path, replace, expected):
    assert expected in _error(tmp_path, replace=replace)


def test_default_value_in_a_cross_check_says_so(tmp_path):
    msg = _error(tmp_path, replace=(('outer_diameter = "25 mm"\n', ""), ('inner_diameter = "19 mm"',
                                                                         'inner_diameter = "26 mm"')))
    assert "experiment.params.outer_diameter = 0.025 is not allowed" in msg and "(its default value)" in msg


def test_silhouette_views_from_toml_reach_the_pile_experiment(tmp_path):
    from demcal.experiments import lifted_cylinder
    from demcal.workflow.plan import base_experiment

    project = load(_write(tmp_path, replace=(("count = 40", "count = 40\nsilhouette_views = 6"),)))
    job = base_experiment(project)
    assert job["settings"]["silhouette_views"] == 6
    assert lifted_cylinder.LiftedCylinder(**job["settings"]).silhouette_views == 6
    # not given: the experiment's default (2 views), the job unchanged (stores keep their keys)
    assert "silhouette_views" not in base_experiment(load(_write(tmp_path)))["settings"]


@pytest.mark.parametrize("value", ["0", "2.5", '"4"'])
def test_silhouette_views_must_be_a_whole_number(tmp_path, value):
    msg = _error(tmp_path, replace=(("count = 40", f"count = 40\nsilhouette_views = {value}"),))
    assert "experiment.params.silhouette_views" in msg and "an integer >= 1" in msg


def test_surface_energy_from_toml_reaches_the_kernel_pair_table(tmp_path):
    """One value, one name, from the project file to the engine's table column."""
    from demcal.experiments import lifted_cylinder
    from demcal.experiments._common import FULL, as_interaction
    from demcal.materials.params import Material
    from demcal.workflow.experiments import apply_parameters
    from demcal.workflow.plan import base_experiment, parameter_vector

    project = load(_write(tmp_path, extra="hold = \"0.123 J/m^2\"\n"))
    job = dict(base_experiment(project), parameters=parameter_vector(project, {"X1": 0.3, "X2": 0.4}), seed=0)
    mats, pairs = apply_parameters(job)
    assert pairs["particle_particle"]["surface_energy"] == pytest.approx(0.123)
    params = lifted_cylinder.LiftedCylinder(**job["settings"])
    scene, _, seedm = lifted_cylinder._build(params, Material(**mats["particle"]), Material(**mats["wall"]),
                                             as_interaction("pp", pairs["particle_particle"]),
                                             as_interaction("pw", pairs["particle_wall"]), 0, FULL)
    import demcal as dc

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = dc.Simulation(scene)
    i = scene.material_index(seedm)
    w = scene.material_index(scene.walls[0].material)
    table = _pair_table(sim)
    assert table["surface_energy"][i, i] == pytest.approx(0.123, rel=0, abs=0)
    assert table["surface_energy"][i, w] == 0.0  # particle_wall gave none: no cohesion
    assert table["static_friction"][i, i] == 0.4 and table["static_friction"][i, w] == 0.38


def _pair_table(sim) -> dict:
    """The pair coefficients the kernels receive (the stacked array), by schema column name."""
    from demcal.contact.tables import COLUMN

    return {name: sim._coef[:, :, c] for name, c in COLUMN.items()}


def test_rolling_spring_from_toml_reaches_the_kernel_pair_table(tmp_path):
    """The epsd rolling spring and dashpot (LAMMPS sds units) travel from the project file, with
    units, into the kernels' coefficient array; a pair that gives none keeps 0 (Ai et al.'s rule)."""
    from demcal.materials.params import Interaction, Material
    from demcal.workflow.experiments import apply_parameters
    from demcal.workflow.plan import base_experiment, parameter_vector

    pp = "rolling_friction = 0.0155\n"
    project = load(_write(tmp_path, replace=((pp, pp + 'rolling_stiffness = "1 kN/m"\n'
                                                   'rolling_damping_coefficient = "0.0347 N*s/m"\n'),)))
    assert project.interactions["particle_particle"].rolling_stiffness == pytest.approx(1000.0)
    job = dict(base_experiment(project), parameters=parameter_vector(project, {"X1": 0.3, "X2": 0.4}), seed=0)
    mats, pairs = apply_parameters(job)
    import demcal as dc

    seed = Material(**mats["particle"])
    s = dc.Scene()
    s.interaction(seed, seed, **Interaction(**pairs["particle_particle"]).as_dict())
    s.add_spheres([[0.0, 0.0, 0.0], [0.0, 0.0, 0.003]], [1e-3, 1e-3], material=seed)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = dc.Simulation(s, rolling_model="epsd")
    table = _pair_table(sim)
    assert table["rolling_stiffness"][0, 0] == 1000.0
    assert table["rolling_damping_coefficient"][0, 0] == pytest.approx(0.0347, rel=0, abs=1e-15)
    assert "rolling_stiffness" not in pairs["particle_wall"]  # not given: the derived stiffness (0)
    assert Interaction(**pairs["particle_wall"]).rolling_stiffness == 0.0
