"""Clump templates: voxel mass properties against closed forms."""

import math

import numpy as np
import pytest

from demcal.core.errors import ConfigError
from demcal.particles.shapes import ClumpTemplate, quaternion_to_matrix, random_orientations

R, RHO = 1e-3, 1000.0
V = 4 / 3 * math.pi * R**3


def test_single_sphere():
    p = ClumpTemplate([[0.3e-3, 0, 0]], [R]).mass_properties(RHO)
    assert p.volume == pytest.approx(V, rel=5e-3)  # the 0.5 % promised for R_min/20 voxels
    assert p.principal_inertia == pytest.approx(np.full(3, 0.4 * RHO * V * R**2), rel=1e-2)
    assert np.allclose(p.offsets, 0, atol=1e-6)  # re-centred on its COM


def test_overlapping_pair_union_volume_and_inertia_order():
    d = 1.2 * R  # overlap: lens volume pi (4R + d)(2R - d)^2 / 12
    p = ClumpTemplate([[0, 0, 0], [d, 0, 0]], [R, R]).mass_properties(RHO)
    lens = math.pi * (4 * R + d) * (2 * R - d) ** 2 / 12
    assert p.volume == pytest.approx(2 * V - lens, rel=5e-3)
    # principal frame: the smallest moment is about the line of centres
    i1, i2, i3 = p.principal_inertia
    assert i1 < i2 == pytest.approx(i3, rel=1e-3)
    assert abs(abs(p.offsets[0, 0] - p.offsets[1, 0]) - d) < 1e-9


def test_touching_pair_parallel_axis():
    p = ClumpTemplate([[0, 0, 0], [2 * R, 0, 0]], [R, R]).mass_properties(RHO, resolution=R / 40)
    m = RHO * V
    assert p.principal_inertia[0] == pytest.approx(2 * 0.4 * m * R**2, rel=1e-2)
    assert p.principal_inertia[2] == pytest.approx(2 * (0.4 * m * R**2 + m * R**2), rel=1e-2)


def test_along_axis_and_bad_input():
    t = ClumpTemplate.along_axis(2.2e-3, 1.2e-3, 7)
    assert t.count == 7 and np.ptp(t.centres[:, 0]) == pytest.approx(1.0e-3)
    with pytest.raises(ConfigError, match=r"radii\[1\]"):
        ClumpTemplate([[0, 0, 0], [1, 0, 0]], [1e-3, -1e-3])
    with pytest.raises(ConfigError, match="length"):
        ClumpTemplate.along_axis(1e-3, 2e-3, 3)


def test_quaternions_are_rotations(rng):
    q = random_orientations(50, rng)
    m = quaternion_to_matrix(q)
    assert np.allclose(np.einsum("nij,nkj->nik", m, m), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(m), 1.0)
