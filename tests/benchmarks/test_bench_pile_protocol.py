"""benchmarks/bench_pile_protocol.py: the LAMMPS dump reader that feeds demcal's pile measurement."""

import importlib.util
from pathlib import Path

import numpy as np

BENCH = Path(__file__).resolve().parents[2] / "benchmarks" / "bench_pile_protocol.py"


def _bench():
    spec = importlib.util.spec_from_file_location("bench_pile_protocol", BENCH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_read_dump_returns_the_radius_column_in_id_order(tmp_path):
    # the deck's ``write_dump all custom final.dump id radius x y z``: column 1 is the radius
    dump = tmp_path / "final.dump"
    dump.write_text("ITEM: TIMESTEP\n10\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n-1 1\n-1 1\n-1 1\n"
                    "ITEM: ATOMS id radius x y z\n"
                    "2 1.1e-03 4.0e-03 5.0e-03 6.0e-03\n"
                    "1 0.9e-03 1.0e-03 2.0e-03 3.0e-03\n")
    pos, rad = _bench().read_dump(dump)
    assert np.array_equal(rad, [0.9e-3, 1.1e-3])  # the first version returned half of it
    assert np.array_equal(pos, [[1e-3, 2e-3, 3e-3], [4e-3, 5e-3, 6e-3]])


def test_bed_stats_counts_touching_pairs_and_wall_grains():
    # three 1 mm spheres on the plate: two overlap by 10 um, one apart; one touches the 9.5 mm wall
    rad = np.full(3, 1e-3)
    pos = np.array([[0.0, 0.0, 1e-3], [1.99e-3, 0.0, 1e-3], [-8.6e-3, 0.0, 1e-3]])
    b = _bench().bed_stats(pos, rad, 9.5e-3)
    assert b["coordination"] == round(2 / 3, 3)
    assert b["overlap_mean_um"] == 10.0 and b["overlap_max_um"] == 10.0
    assert b["wall_grains"] == 1 and b["plate_grains"] == 0  # centres at z = R: not below it
    assert b["column_top_mm"] == 2.0
