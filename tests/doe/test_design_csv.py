"""Design CSV round trip keeps the factor coding."""

import numpy as np
import pytest

from demcal.core.errors import ConfigError
from demcal.doe import central_composite, read_design_csv


def test_csv_round_trip_keeps_coding(tmp_path):
    d = central_composite({"A": (0.43, 0.57), "B": (0.091, 0.107)}, levels="axial").randomised(3)
    path = d.to_csv(tmp_path / "ccd.csv")
    df, space, meta = read_design_csv(path)
    assert space == d.space and meta["kind"] == "central-composite-rotatable"
    assert df.Run.tolist() == list(range(1, 14))
    coded = space.to_coded(df[["A", "B"]].to_numpy())
    assert np.abs(coded).max() == pytest.approx(2**0.5)


def test_plain_csv_and_missing_file(tmp_path):
    p = tmp_path / "plain.csv"
    p.write_text("A,B,y\n0,1,2\n1,0,3\n")
    df, space, meta = read_design_csv(p)
    assert space is None and meta == {} and len(df) == 2
    with pytest.raises(ConfigError, match="existing CSV"):
        read_design_csv(tmp_path / "nope.csv")
