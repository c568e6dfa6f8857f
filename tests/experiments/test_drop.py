"""Drop test against the rigid-plate theory h = e^2 H."""

import pytest

import demcal as dc
from demcal.core.errors import ConfigError
from demcal.experiments import drop

SEED = dc.Material("seed", density=1058.0, youngs_modulus=52e6, poisson_ratio=0.25)
AL = dc.Material("aluminium", density=2780.0, youngs_modulus=26e9, poisson_ratio=0.33)


@pytest.mark.parametrize("e", [0.3, 0.6, 0.9])
def test_rebound_height_is_e_squared_h(e):
    H = 0.05
    r = drop.run(SEED, AL, particle_wall=dict(restitution=e, static_friction=0.3),
                 params=drop.Drop(height=H))
    # the EDEM damping law returns e exactly in theory; the plate (26 GPa) is not rigid, so
    # a little energy goes into it, and the contact is resolved in ~70 steps: 2 % on e
    assert r.responses["restitution"] == pytest.approx(e, rel=0.02)
    assert r.responses["rebound_height"] == pytest.approx(e * e * H, rel=0.04)


def test_bad_height_names_the_field():
    with pytest.raises(ConfigError, match="Drop.height"):
        drop.Drop(height=-1.0)
