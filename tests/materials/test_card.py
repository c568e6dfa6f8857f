"""Material card: properties -> TOML -> Material / Interaction, and bad cards named."""

import pytest

from demcal.core.errors import MeasurementError
from demcal.materials.card import (
    CardValue,
    MaterialCard,
    card_from_properties,
    card_interactions,
    card_material,
    read_card,
    write_card,
)
from demcal.measurements.properties import measure_properties


def _write(path, header, rows):
    path.write_text(header + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")


@pytest.fixture
def props(tmp_path):
    d = tmp_path / "lab"
    d.mkdir()
    _write(d / "dims.csv", "seed_id,length_mm,width_mm,thickness_mm",
           [(1, 1.74, 1.63, 1.53), (2, 1.70, 1.60, 1.50), (3, 1.78, 1.66, 1.56)])
    _write(d / "density.csv", "sample_id,mass_g,volume_before_ml,volume_after_ml",
           [(1, 10.0, 40.0, 49.242), (2, 10.0, 40.0, 49.25)])
    _write(d / "comp.csv", "seed_id,max_stress_mpa,strain", [(1, 4.56, 0.1), (2, 4.56, 0.1)])
    _write(d / "poisson.csv",
           "seed_id,length_before_mm,length_after_mm,thickness_before_mm,thickness_after_mm",
           [(1, 2.0, 2.0342, 1.5, 1.425), (2, 2.0, 2.0342, 1.5, 1.425)])
    _write(d / "slide.csv", "trial,surface,angle_deg", [(1, "PLA", 24.0), (2, "PLA", 25.0)])
    _write(d / "drop.csv", "trial,surface,drop_height_mm,rebound_height_mm",
           [(1, "PLA", 250, 56), (2, "PLA", 250, 55), (3, "seed", 250, 22)])
    return measure_properties([d], name="pak-choi")


def test_round_trip_and_engine_objects(props, tmp_path):
    card = card_from_properties(props)
    path = write_card(card, tmp_path / "out" / "material.toml")
    text = path.read_text()
    assert "[material.density]" in text and 'sources = [\n    "density.csv",' in text
    back = read_card(path)
    assert back.name == "pak-choi"
    assert back.material["density"].value == pytest.approx(card.material["density"].value)
    assert back.material["density"].n == 2 and back.material["density"].ci95 is not None
    assert back.geometry["sphericity"].unit == "1"
    assert len(back.files) == 6 and len(back.files[0]["sha256"]) == 64
    m = card_material(back)
    assert m.density == pytest.approx(card.material["density"].value)
    assert m.youngs_modulus == pytest.approx(4.56e7)
    assert m.poisson_ratio == pytest.approx(0.342)
    # G on the card is the one Eq. 8 gives, and the Material agrees with it
    assert m.shear_modulus == pytest.approx(back.material["shear_modulus"].value)
    # the seed-seed pair has restitution only -> an error naming it, or skipped on request
    with pytest.raises(MeasurementError, match="pair 'seed' has no static_friction"):
        card_interactions(back)
    inter = card_interactions(back, complete_only=True)
    assert set(inter) == {"PLA"}
    assert inter["PLA"].rolling_friction == 0.0
    assert inter["PLA"].restitution == pytest.approx(0.47, abs=0.01)


def _card_text(tmp_path, body):
    p = tmp_path / "c.toml"
    p.write_text('[card]\nformat = "demcal-material-card"\nversion = 1\nname = "x"\n' + body)
    return p


@pytest.mark.parametrize(
    "body, msg",
    [
        ('[material.density]\nvalue = 1.0\nunit = "g/cm^3"\n', r"cards are SI, expected 'kg/m\^3'"),
        ("[material.colour]\nvalue = 1.0\n", r"\[material\] has unknown key\(s\) \['colour'\]"),
        ('[material.density]\nvalue = "heavy"\n', "is not a finite number"),
        ("[pairs.PLA.friction]\nvalue = 0.3\n", r"\[pairs.PLA\] has unknown key"),
        ("[extras]\na = 1\n", "unknown table"),
        ("[material]\ndensity = 3\n", "needs a 'value'"),
    ],
)
def test_bad_cards_named(tmp_path, body, msg):
    with pytest.raises(MeasurementError, match=msg):
        read_card(_card_text(tmp_path, body))


def test_bad_files(tmp_path):
    with pytest.raises(MeasurementError, match="cannot read"):
        read_card(tmp_path / "none.toml")
    p = tmp_path / "b.toml"
    p.write_text("this is = = not toml")
    with pytest.raises(MeasurementError, match="not valid TOML"):
        read_card(p)
    p.write_text('[card]\nformat = "other"\n')
    with pytest.raises(MeasurementError, match="format must be"):
        read_card(p)


def test_material_needs_values():
    with pytest.raises(MeasurementError, match="no \\[material.density\\]"):
        card_material(MaterialCard("x"))
    c = MaterialCard("x", {"density": CardValue(1000.0, "kg/m^3"),
                           "shear_modulus": CardValue(1e7, "Pa")})
    with pytest.raises(MeasurementError, match="poisson_ratio"):
        card_material(c)
    assert card_material(c, poisson_ratio=0.25).youngs_modulus == pytest.approx(2.5e7)
