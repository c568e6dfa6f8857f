"""Seed 002 (rapeseed) Table 1 computed the paper's way, and the full CSV -> summary path."""

import numpy as np
import pytest

from demcal.core.errors import MeasurementError
from demcal.measurements import calc
from demcal.measurements.properties import measure_properties


def _table1_sample(seed):
    """200 seeds whose sample means/SDs equal Table 1 exactly, dimensions uncorrelated.

    The paper gives only means and SDs, so the per-seed data are synthetic: normal draws,
    centred and orthonormalised (QR) so that mean, SD and zero correlation hold exactly.
    """
    rng = np.random.default_rng(seed)
    z = rng.standard_normal((200, 3))
    z -= z.mean(axis=0)
    q, _ = np.linalg.qr(z)
    z = q * np.sqrt(199)
    mean, sd = np.array([2.11, 1.95, 1.85]), np.array([0.16, 0.12, 0.15])
    return mean + sd * z  # mm


def _write(path, header, rows):
    path.write_text(header + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    return path


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_rapeseed_table1_means_of_per_seed_values(tmp_path, seed):
    dims = _table1_sample(seed)
    _write(tmp_path / "dims.csv", "seed_id,length_mm,width_mm,thickness_mm",
           [(i + 1, *np.round(d, 6)) for i, d in enumerate(dims)])
    p = measure_properties([tmp_path], name="rapeseed")
    q = p.quantities
    assert q["length"].n == 200
    assert q["length"].mean * 1e3 == pytest.approx(2.11, abs=1e-6)
    assert q["length"].sd * 1e3 == pytest.approx(0.16, abs=1e-5)
    # Table 1: geometric mean size 1.96 mm and sphericity 93.42 %. Means of per-seed values
    # reproduce both (spread over these samples is +-0.005 %, tolerance 0.02 %); the values
    # of the *mean* seed would be 1.97 mm and 93.23 %, so the order of operations matters.
    assert round(q["equivalent_diameter"].mean * 1e3, 2) == 1.96
    assert 100 * q["sphericity"].mean == pytest.approx(93.42, abs=0.02)
    mean_seed = calc.sphericity(2.11, 1.95, 1.85)
    assert 100 * mean_seed == pytest.approx(93.23, abs=0.01)
    # Table 1's sphericity SD "0.05" is a fraction (5.7 % here), not percentage points.
    assert q["sphericity"].sd == pytest.approx(0.057, abs=0.002)
    # Table 1's SD of the geometric mean size (0.12 mm) is NOT reproduced with uncorrelated
    # dimensions (0.083 mm here); it implies correlated L, W, T, which the paper does not give.
    assert q["equivalent_diameter"].sd * 1e3 == pytest.approx(0.083, abs=0.002)
    assert q["length"].looks_normal() is not None


def test_all_templates_to_summaries(tmp_path, rng):
    _write(tmp_path / "mass.csv", "sample_id,seed_count,mass_g",
           [(i, 1000, m) for i, m in enumerate(rng.normal(4.66, 0.31, 10))])
    _write(tmp_path / "density.csv", "sample_id,mass_g,volume_before_ml,volume_after_ml",
           [(1, 10.0, 40.0, 49.242), (2, 10.0, 40.0, 49.25)])
    _write(tmp_path / "moist.csv", "sample_id,moisture_pct", [(1, 4.9), (2, 5.1)])
    _write(tmp_path / "comp.csv", "seed_id,max_stress_mpa,strain", [(1, 4.56, 0.1), (2, 4.5, 0.1)])
    _write(tmp_path / "poisson.csv",
           "seed_id,length_before_mm,length_after_mm,thickness_before_mm,thickness_after_mm",
           [(1, 2.0, 2.0342, 1.5, 1.425), (2, 2.0, 2.0342, 1.5, 1.425)])
    _write(tmp_path / "slide.csv", "trial,surface,angle_deg",
           [(1, "PLA", 24.0), (2, "PLA", 25.0), (3, "seed", 27.0), (4, "seed", 28.0)])
    _write(tmp_path / "roll.csv", "trial,surface,ramp_length_mm,ramp_angle_deg,roll_distance_mm",
           [(1, "PLA", 75, 30, 165), (2, "PLA", 75, 30, 160)])
    _write(tmp_path / "drop.csv", "trial,surface,drop_height_mm,rebound_height_mm",
           [(1, "PLA", 250, 56), (2, "PLA", 250, 56), (3, "seed", 250, 22)])
    _write(tmp_path / "repose.csv", "trial,angle_deg", [(1, 24.1), (2, 24.5)])
    p = measure_properties([tmp_path], name="pak-choi")
    q = p.quantities
    assert q["thousand_seed_mass"].n == 10
    assert q["density"].mean == pytest.approx(1081.7, abs=0.5)
    assert q["moisture_wet_basis"].mean == pytest.approx(0.05)
    assert q["youngs_modulus"].mean == pytest.approx(4.53e7)
    assert q["poisson_ratio"].mean == pytest.approx(0.342)
    assert q["shear_modulus"].mean == pytest.approx(4.53e7 / (2 * 1.342))
    assert np.degrees(q["repose_angle"].mean) == pytest.approx(24.3)
    assert set(p.pairs) == {"PLA", "seed"}
    assert p.pairs["PLA"]["restitution"].mean == pytest.approx(0.473, abs=5e-4)
    assert p.pairs["seed"]["restitution"].mean == pytest.approx(0.297, abs=5e-4)
    assert p.pairs["PLA"]["static_friction"].n == 2
    assert "rolling_friction" in p.pairs["PLA"]
    assert p.sources["pair:PLA:restitution"] == ["drop.csv"]
    assert len(p.files) == 9


def test_non_physical_rows_named(tmp_path):
    _write(tmp_path / "poisson.csv",
           "seed_id,length_before_mm,length_after_mm,thickness_before_mm,thickness_after_mm",
           [(1, 2.0, 2.03, 1.5, 1.425), (2, 2.0, 2.2, 1.5, 1.425)])
    with pytest.raises(MeasurementError, match="poisson.csv line 3: poisson_ratio = 2 "):
        measure_properties([tmp_path / "poisson.csv"])
    _write(tmp_path / "drop.csv", "trial,surface,drop_height_mm,rebound_height_mm",
           [(1, "PLA", 250, 300)])
    with pytest.raises(MeasurementError, match="drop.csv line 2: rebound_height"):
        measure_properties([tmp_path / "drop.csv"])


def test_missing_paths(tmp_path):
    with pytest.raises(MeasurementError, match="no such file"):
        measure_properties([tmp_path / "missing.csv"])
    (tmp_path / "empty").mkdir()
    with pytest.raises(MeasurementError, match="holds no .csv"):
        measure_properties([tmp_path / "empty"])
