"""Materials and interactions: derived moduli and bad-input errors."""

import pytest

from demcal.core.errors import ConfigError
from demcal.materials import Interaction, Material, mix_interactions


def test_shear_modulus_from_youngs():
    m = Material("rapeseed", density=1058.0, youngs_modulus=52e6, poisson_ratio=0.25)
    assert m.shear_modulus == pytest.approx(52e6 / 2.5)


def test_youngs_from_shear():
    m = Material("pla", density=1240.0, shear_modulus=1e8, poisson_ratio=0.35)
    assert m.youngs_modulus == pytest.approx(2.7e8)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(density=-1.0, youngs_modulus=1e7), "density"),
        (dict(density=1000.0, youngs_modulus=1e7, poisson_ratio=0.5), "poisson_ratio"),
        (dict(density=1000.0), "youngs_modulus"),
        (dict(density=1000.0, youngs_modulus=-5.0), "youngs_modulus"),
    ],
)
def test_bad_material_names_field(kwargs, field):
    with pytest.raises(ConfigError, match=field):
        Material("x", **kwargs)


@pytest.mark.parametrize("e", [0.0, -0.1, 1.2])
def test_restitution_range(e):
    with pytest.raises(ConfigError, match="restitution"):
        Interaction(restitution=e, static_friction=0.3)


def test_negative_friction():
    with pytest.raises(ConfigError, match="rolling_friction"):
        Interaction(restitution=0.5, static_friction=0.3, rolling_friction=-0.01)


def test_mixing_rule_mean_and_unknown():
    a, b = Interaction(0.2, 0.4, 0.01), Interaction(0.4, 0.6, 0.03)
    assert mix_interactions(a, b, "mean").rolling_friction == pytest.approx(0.02)
    with pytest.raises(ConfigError, match="mixing_rule"):
        mix_interactions(a, b, "average")
