"""Shared loaders for the papers' tables under tests/reference/."""

from pathlib import Path

import pandas as pd
import pytest

from demcal.doe import Factor, FactorSpace

REF = Path(__file__).resolve().parents[1] / "reference"


def printed_decimals(text: str) -> int:
    """Decimals shown in a printed number: '0.0127' -> 4, '276.38' -> 2."""
    return len(text.split(".")[1]) if "." in text else 0


def _assert_printed(value: float, printed: str, what: str) -> None:
    """value rounds to the printed digits; '<0.0001' means value < 1e-4."""
    printed = printed.strip()
    if printed.startswith("<"):
        assert value < float(printed[1:]), f"{what}: {value} not {printed}"
        return
    d = printed_decimals(printed)
    # Round half away from zero as the printing software does; allow 1e-9 for float noise.
    assert abs(value - float(printed)) <= 0.5 * 10**-d + 1e-9, (
        f"{what}: {value} prints as {printed}?"
    )


@pytest.fixture(scope="session")
def seed002():
    df = pd.read_csv(REF / "seed002" / "table6_bbd.csv")
    lv = pd.read_csv(REF / "seed002" / "table5_levels.csv")
    space = FactorSpace(Factor(r.factor, r.low, r.high) for r in lv.itertuples())
    return df, space


@pytest.fixture(scope="session")
def seed002_fits(seed002):
    from demcal.rsm import fit_response_surface

    df, space = seed002
    return {r: fit_response_surface(df, r, space=space) for r in ("alpha1", "alpha2", "alpha3")}


@pytest.fixture(scope="session")
def ref():
    """Folder of the papers' transcribed tables."""
    return REF


@pytest.fixture(scope="session")
def assert_printed():
    """assert_printed(value, printed_text, what): value rounds to the printed digits."""
    return _assert_printed
