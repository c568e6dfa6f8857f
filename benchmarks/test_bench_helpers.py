"""Checks of the benchmark's helpers (not in the default suite: run ``pytest benchmarks``).

They pin the parts a wrong number could hide in: the bed construction (no overlaps, the
contact structure kept), the LAMMPS coefficients (equal to demcal's model), and log parsing.
"""

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bed as bedlib  # noqa: E402
import lammps_runner as lr  # noqa: E402
from bench_engine import DEFAULT_BED, summarise, timed_steps  # noqa: E402

needs_bed = pytest.mark.skipif(not DEFAULT_BED.exists(), reason=f"no shared bed at {DEFAULT_BED}")


@needs_bed
def test_shared_bed_reads_as_documented():
    pos, rad = bedlib.read_dump(DEFAULT_BED)
    assert pos.shape == (5000, 3) and rad.shape == (5000,)
    assert 0.80e-3 <= rad.min() and rad.max() <= 1.16e-3
    assert np.hypot(pos[:, 0], pos[:, 1]).max() + rad.min() < bedlib.CYLINDER_RADIUS + 1e-5
    stats = bedlib.bed_stats(bedlib.build_bed(DEFAULT_BED, 5000))
    assert stats["pp_contacts"] == 10799 and stats["settled"]


@needs_bed
def test_stacked_bed_has_no_overlap_across_copies():
    b = bedlib.build_bed(DEFAULT_BED, 20000)
    assert b.n == 20000 and not b.settled
    # every contact is one of a copy's own: 4 x the base bed's, none across an interface
    assert len(bedlib.contact_overlaps(b.positions, b.radii)) == 4 * 10799
    small = bedlib.build_bed(DEFAULT_BED, 12345)
    assert small.n == 12345 and small.top < b.top


@needs_bed
def test_partial_bed_is_the_lowest_spheres():
    b = bedlib.build_bed(DEFAULT_BED, 1000)
    pos, _ = bedlib.read_dump(DEFAULT_BED)
    assert b.positions[:, 2].max() <= np.sort(pos[:, 2])[999]


def test_dump_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    pos, rad = rng.random((10, 3)), rng.random(10) * 1e-3
    bedlib.write_dump(tmp_path / "b.dump", pos, rad)
    p2, r2 = bedlib.read_dump(tmp_path / "b.dump")
    np.testing.assert_allclose(p2, pos, rtol=1e-9)
    np.testing.assert_allclose(r2, rad, rtol=1e-9)


def test_time_step_is_a_fifth_of_rayleigh():
    assert lr.Model().time_step == pytest.approx(3.9078e-6, rel=1e-4)


def test_wall_line_reproduces_true_wall_moduli():
    m = lr.Model()
    e_line, nu_line = lr.wall_line_material(m)
    # what LAMMPS computes from a line material used on both sides of the contact
    estar = e_line / (2 * (1 - nu_line**2))
    g_line = e_line / (2 * (1 + nu_line))
    gstar = g_line / (2 * (2 - nu_line))
    assert estar == pytest.approx(m.estar_pw, rel=1e-12)
    assert gstar == pytest.approx(m.gstar_pw, rel=1e-12)


def test_legacy_coefficients_match_hertz_mindlin_at_the_overlap():
    m = lr.Model()
    delta = 1e-6
    kn, kt, gn, gt = (float(v) for v in lr.legacy_lines(m, delta)["pair_style"].split()[1:5])
    reff, meff = m.d_mean / 4, m.m_mean / 2
    # elastic force: LAMMPS sqrt(d R) Kn d against 4/3 E* sqrt(R) d^1.5
    f_lammps = math.sqrt(delta * reff) * kn * delta
    assert f_lammps == pytest.approx(4 / 3 * m.estar_pp * math.sqrt(reff) * delta**1.5, rel=1e-9)
    # damping coefficient: LAMMPS sqrt(d R) m* gn against EDEM 2 sqrt(5/6) |beta| sqrt(S_n m*)
    s_n = 2 * m.estar_pp * math.sqrt(reff * delta)
    c_edem = 2 * math.sqrt(5 / 6) * abs(m.beta) * math.sqrt(s_n * meff)
    assert math.sqrt(delta * reff) * meff * gn == pytest.approx(c_edem, rel=1e-9)
    assert kt == pytest.approx(8 * m.gstar_pp, rel=1e-9)
    assert gt / gn == pytest.approx(math.sqrt(8 * m.gstar_pp / s_n * math.sqrt(reff * delta)))


def test_parse_log_takes_the_timed_run():
    log = """LAMMPS (22 Jul 2025 - Update 4)
print "BENCH warmup 10"
BENCH warmup 10
Loop time of 1.0 on 2 procs for 10 steps with 5000 atoms
print "BENCH timed 100"
BENCH timed 100
Per MPI rank memory allocation (min/avg/max) = 16.1 | 16.2 | 16.3 Mbytes
Loop time of 4.0 on 2 procs for 100 steps with 5000 atoms
Pair    | 1.0        | 2.0        | 3.0        |  10.0 | 80.00
Neighbor list builds = 3
Dangerous builds = 0
print "BENCH end vrms $(v_vrms:%.6e) ztop $(v_ztop:%.6e)"
BENCH end vrms 2.0e-04 ztop 1.29e-01
"""
    rec = lr.parse_log(log)
    assert rec["loop_time_s"] == 4.0 and rec["steps"] == 100 and rec["ranks"] == 2
    assert rec["particle_steps_per_s"] == pytest.approx(5000 * 100 / 4.0)
    assert rec["memory_mb_per_rank_avg"] == 16.2 and rec["neighbor_builds"] == 3
    assert rec["time_share_pct"] == {"Pair": 80.0} and rec["vrms_end"] == 2.0e-4
    assert rec["lammps_version"] == "22 Jul 2025 - Update 4"


def test_summary_and_ratios():
    recs = [
        dict(n=5, engine="demcal", variant="standard", threads=2, steps=1, particle_steps_per_s=v)
        for v in (4.0, 6.0, 5.0)
    ] + [dict(n=5, engine="lammps", variant="granular", threads=2, steps=1, particle_steps_per_s=v) for v in (2.0, 2.5)]
    rows, ratios = summarise(recs)
    demcal = next(r for r in rows if r["engine"] == "demcal")
    assert (demcal["min"], demcal["median"], demcal["max"]) == (4.0, 5.0, 6.0)
    assert ratios == [
        {
            "n": 5,
            "threads": 2,
            "versus": "lammps granular",
            "ratio_median": 5.0 / 2.25,
            "ratio_worst": 4.0 / 2.5,
            "ratio_best": 6.0 / 2.0,
        }
    ]


def test_default_steps():
    class A:
        steps = None

    assert timed_steps(A, 5000) == 10000 and timed_steps(A, 50000) == 2000
