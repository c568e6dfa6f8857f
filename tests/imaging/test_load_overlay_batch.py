"""Image loading errors, overlays on disk, and batch statistics."""

import imageio.v3 as iio
import numpy as np
import pytest

from demcal.core.errors import MeasurementError
from demcal.imaging.angle import measure_repose_angle
from demcal.imaging.batch import measure_repose_batch
from demcal.imaging.load import load_image, to_grey
from demcal.imaging.overlay import repose_overlay


def test_load_png_and_rgb(tmp_path, make_pile):
    img = (make_pile(30.0, seed=1) * 255).astype(np.uint8)
    p = tmp_path / "pile.png"
    iio.imwrite(p, np.dstack([img, img, img]))
    g = load_image(p)
    assert g.shape == img.shape and g.dtype == float and 0 <= g.min() <= g.max() <= 1
    assert measure_repose_angle(p).angle_deg == pytest.approx(30.0, abs=0.5)
    assert to_grey(np.uint16([[0] * 8] * 7 + [[65535] * 8])).max() == 1.0


def test_bad_image_files(tmp_path):
    with pytest.raises(MeasurementError, match="no such image"):
        load_image(tmp_path / "missing.png")
    empty = tmp_path / "empty.png"
    empty.write_bytes(b"")
    with pytest.raises(MeasurementError, match="empty.png: empty file"):
        load_image(empty)
    junk = tmp_path / "junk.png"
    junk.write_bytes(b"not an image at all" * 10)
    with pytest.raises(MeasurementError, match="junk.png: cannot read as an image"):
        load_image(junk)
    with pytest.raises(MeasurementError, match="no pixels"):
        to_grey(np.zeros((0, 5)))
    with pytest.raises(MeasurementError, match="2-D grey or RGB"):
        to_grey(np.zeros((4, 4, 4, 4)))
    with pytest.raises(MeasurementError, match="NaN"):
        to_grey(np.full((10, 10), np.nan))


def test_overlay_marks_points_and_lines(make_pile):
    r = measure_repose_angle(make_pile(28.0, seed=2))
    ov = repose_overlay(r)
    assert ov.shape == r.grey.shape + (3,) and ov.dtype == np.uint8
    red = (ov[..., 0] > 200) & (ov[..., 1] < 80)
    yellow = (ov[..., 0] > 200) & (ov[..., 1] > 200) & (ov[..., 2] < 50)
    assert red.sum() > 100 and yellow.sum() > 100
    # the red line lies on the flank: at the mid-height of the left fit it is near the boundary
    fl = r.fit.left
    zm = 0.5 * (fl.z_range[0] + fl.z_range[1])
    row = int(round(r.profile.base_row - zm))
    col = r.profile.axis_col - (zm - fl.intercept) / fl.slope
    assert np.any(red[row, int(col) - 3 : int(col) + 4])


def test_batch_mean_sd_and_overlays(tmp_path, make_pile):
    angles = [24.0, 25.0, 26.0]
    paths = []
    for i, a in enumerate(angles):
        p = tmp_path / f"p{i}.png"
        iio.imwrite(p, (make_pile(a, seed=10 + i) * 255).astype(np.uint8))
        paths.append(p)
    b = measure_repose_batch(paths, overlay_dir=tmp_path / "ov")
    assert b.summary.n == 3
    assert b.mean_deg == pytest.approx(25.0, abs=0.3)
    assert b.sd_deg == pytest.approx(1.0, abs=0.3)
    assert sorted(f.name for f in (tmp_path / "ov").iterdir()) == [
        "p0_overlay.png", "p1_overlay.png", "p2_overlay.png"]
    d = b.to_dict()
    assert len(d["photos"]) == 3 and {"left_deg", "right_deg", "angle_deg"} <= set(d["photos"][0])
