"""Synthetic pile photos of known angle (fixture ``make_pile``)."""

import math

import numpy as np
import pytest


def render_pile(
    angle_deg,
    *,
    shape=(320, 520),
    dark=True,
    noise=0.03,
    uneven=0.0,
    clutter=False,
    texture=0.04,
    right_angle_deg=None,
    cap_px=6.0,
    toe_px=10.0,
    seed=0,
):
    """A side view of a conical pile, anti-aliased, with optional nuisances.

    The silhouette is a straight flank of ``angle_deg`` (left) / ``right_angle_deg`` (right)
    with a rounded cap and a concave toe apron, the parts the exclusions must remove.
    ``uneven`` is the relative lighting fall-off across the frame (multiplicative, with a
    vertical component), ``clutter`` adds a strip of random bright and dark shapes at the top.
    """
    rng = np.random.default_rng(seed)
    rows, cols = shape
    base = rows - 25.0
    right_angle_deg = angle_deg if right_angle_deg is None else right_angle_deg
    tl, tr = math.tan(math.radians(angle_deg)), math.tan(math.radians(right_angle_deg))
    max_h = rows - 25 - (70 if clutter else 30)
    half = min(0.42 * cols, max_h / max(tl, tr))
    axis = cols / 2 + rng.uniform(-5, 5)
    height = half * min(tl, tr)

    def surface(x):  # height above base at column x (float array)
        d = x - axis
        t = np.where(d < 0, tl, tr)
        z = height - t * np.abs(d)
        z = np.minimum(z, height - cap_px + cap_px * np.exp(-np.maximum(height - z, 0) / cap_px))
        # toe apron: the flank bends into a thin exponential tail instead of a sharp corner
        return np.where(z > toe_px, z, toe_px * np.exp(np.minimum(z - toe_px, 0) / toe_px))

    sub = 4
    xs = (np.arange(cols * sub) + 0.5) / sub - 0.5
    surf_row = base - surface(xs)  # row of the surface (pixel centres at integers)
    r = np.arange(rows)[:, None]
    cov = np.clip((r + 0.5) - surf_row[None, :], 0, 1)
    cov = np.where(r <= base, cov, 0.0)
    cov = cov.reshape(rows, cols, sub).mean(axis=2)
    bg, fg = (0.85, 0.25) if dark else (0.15, 0.8)
    tex = 1 + texture * rng.standard_normal((rows, cols))
    img = bg * (1 - cov) + fg * tex * cov
    if clutter:
        for _ in range(25):
            r0, c0 = rng.integers(2, 38), rng.integers(0, cols)
            h, w = rng.integers(3, 18), rng.integers(5, 40)
            img[r0 : r0 + h, c0 : c0 + w] = rng.choice([0.05, 0.35, 0.6, 0.98])
    if uneven:
        R, C = np.mgrid[0:rows, 0:cols]
        light = 1 - uneven * (0.7 * C / cols + 0.3 * R / rows)
        img = img * light
    img = img + noise * rng.standard_normal(img.shape)
    return np.clip(img, 0, 1)


@pytest.fixture
def make_pile():
    return render_pile
