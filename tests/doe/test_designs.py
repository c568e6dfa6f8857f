"""Generated designs: structure, counts, orthogonality; pyDOE3 compared where we replace it."""

import numpy as np
import pyDOE3
import pytest

from demcal.core.errors import ConfigError
from demcal.doe import (
    Factor,
    FactorSpace,
    box_behnken,
    central_composite,
    fold_over,
    fractional_factorial,
    full_factorial,
    latin_hypercube,
    path_from_model,
    plackett_burman,
    sobol,
)
from demcal.doe.screening import plackett_burman_matrix


@pytest.mark.parametrize("n", [12, 20, 24])
def test_plackett_burman_orthogonal_and_balanced(n):
    m = plackett_burman_matrix(n)
    assert m.shape == (n, n - 1)
    np.testing.assert_array_equal(m.T @ m, n * np.eye(n - 1))
    np.testing.assert_array_equal(m.sum(axis=0), np.zeros(n - 1))


def test_pydoe3_pb12_is_also_orthogonal_but_not_the_published_table():
    ours = plackett_burman_matrix(12)
    theirs = pyDOE3.pbdesign(11)
    np.testing.assert_array_equal(theirs.T @ theirs, 12 * np.eye(11))
    assert not np.array_equal(ours, theirs)
    # pyDOE3 cannot give 20 runs for 8 factors: it always picks the next multiple of 4
    assert pyDOE3.pbdesign(8).shape[0] == 12
    assert plackett_burman(8, n_runs=20).n_runs == 20


def test_plackett_burman_dummies_centres_and_fold_over():
    d = plackett_burman(8, centre_points=2)
    assert d.n_runs == 14 and d.dummy.shape == (14, 3)
    assert d.point_type.count("centre") == 2
    f = fold_over(d)
    assert f.n_runs == 26 and f.point_type.count("centre") == 2
    m = np.hstack([f.coded, f.dummy])[:24]
    np.testing.assert_array_equal(m[12:], -m[:12])
    with pytest.raises(ConfigError, match="at most 11"):
        plackett_burman(12, n_runs=12)


@pytest.mark.parametrize("k,runs", [(3, 12), (4, 24), (5, 40), (6, 48), (7, 56)])
def test_box_behnken_counts_and_structure(k, runs):
    d = box_behnken(k, centre_points=5)
    assert d.n_runs == runs + 5
    edge = d.coded[:runs]
    nonzero = (edge != 0).sum(axis=1)
    assert set(nonzero) == ({2} if k <= 5 else {3})  # pairs for k<=5, triples for 6 and 7
    assert set(np.unique(edge)) == {-1.0, 0.0, 1.0}
    # every main effect and two-factor interaction is estimable and balanced
    assert np.allclose(edge.sum(axis=0), 0)
    cols = [edge[:, i] * edge[:, j] for i in range(k) for j in range(i + 1, k)]
    assert np.linalg.matrix_rank(np.column_stack([edge, *cols])) == k + len(cols)
    # each factor at each level equally often (a balanced design)
    counts = {tuple((edge[:, j] == v).sum() for v in (-1, 0, 1)) for j in range(k)}
    assert len(counts) == 1


def test_box_behnken_default_centres_and_pydoe3_k6_differs():
    assert box_behnken(4).n_runs == 29 and box_behnken(6).n_runs == 54 and box_behnken(7).n_runs == 62
    assert pyDOE3.bbdesign(6, center=0).shape[0] == 60  # all pairs, not Box & Behnken's 48
    np.testing.assert_array_equal(box_behnken(4, centre_points=0).coded,
                                  pyDOE3.bbdesign(4, center=0))
    with pytest.raises(ConfigError, match="3 to 7"):
        box_behnken(2)


@pytest.mark.parametrize("k", [2, 3, 4, 5])
def test_ccd_rotatable_alpha_and_runs(k):
    d = central_composite(k, centre_points=5)
    alpha = (2**k) ** 0.25
    assert d.info["alpha"] == pytest.approx(alpha)
    assert d.n_runs == 2**k + 2 * k + 5
    axial = d.coded[np.array(d.point_type) == "axial"]
    np.testing.assert_allclose(np.abs(axial).max(axis=1), alpha)
    # rotatability: the fourth moment condition sum x_i^4 = 3 sum x_i^2 x_j^2
    x = d.coded
    assert (x[:, 0] ** 4).sum() == pytest.approx(3 * (x[:, 0] ** 2 * x[:, 1] ** 2).sum())


def test_ccd_face_centred_and_inscribed():
    fc = central_composite(3, kind="face-centred", centre_points=6)
    assert np.abs(fc.coded).max() == 1.0 and fc.n_runs == 20
    ins = central_composite(3, kind="inscribed", centre_points=6)
    assert np.abs(ins.coded).max() == pytest.approx(1.0)
    assert np.abs(ins.coded[0]).max() == pytest.approx(1 / 8 ** 0.25)


def test_factorials():
    assert full_factorial(3, centre_points=2).n_runs == 10
    ff = fractional_factorial(4, "a b c abc")
    np.testing.assert_array_equal(ff.coded[:, 3], np.prod(ff.coded[:, :3], axis=1))
    with pytest.raises(ConfigError, match="4 factors"):
        fractional_factorial(4, "a b c")


def test_space_filling_reproducible_and_in_range():
    a = latin_hypercube({"x": (0, 1), "y": (10, 20)}, 8, seed=4)
    b = latin_hypercube({"x": (0, 1), "y": (10, 20)}, 8, seed=4)
    np.testing.assert_array_equal(a.coded, b.coded)
    # one point per stratum in each column
    strata = np.floor((a.coded + 1) / 2 * 8)
    assert all(len(set(strata[:, j])) == 8 for j in range(2))
    s = sobol(3, 16, seed=1)
    assert s.coded.min() >= -1 and s.coded.max() <= 1


def test_coding_round_trip_and_descending_factor():
    f = Factor("B_s", 0.9, 0.82)  # seed 001 codes its powder friction descending
    assert float(f.to_coded(0.82)) == pytest.approx(1.0)
    space = FactorSpace([Factor("A", 0.1, 0.6), f])
    x = np.array([[0.35, 0.86], [0.6, 0.9]])
    np.testing.assert_allclose(space.to_actual(space.to_coded(x)), x)
    with pytest.raises(ConfigError, match="distinct"):
        FactorSpace([Factor("A", 0, 1), Factor("A", 0, 2)])
    with pytest.raises(ConfigError, match="different from low"):
        Factor("A", 1, 1)
    with pytest.raises(ConfigError, match="one of A, B_s"):
        space["Z"]


def test_randomised_run_order_is_seeded():
    d = box_behnken(3)
    r1, r2 = d.randomised(7), d.randomised(7)
    np.testing.assert_array_equal(r1.run_order, r2.run_order)
    assert sorted(r1.run_order) == list(range(1, 18))
    assert not np.array_equal(r1.run_order, d.run_order)
    frame = r1.to_frame()
    assert frame.Run.tolist() == list(range(1, 18))


def test_path_from_first_order_model():
    space = FactorSpace([Factor("A", 0, 2), Factor("B", 10, 20)])
    p = path_from_model(space, {"A": 2.0, "B": -1.0}, key="A", key_step=1.0, n_steps=3)
    np.testing.assert_allclose(p.A, [1, 2, 3])
    np.testing.assert_allclose(p.B, [15, 12.5, 10])
