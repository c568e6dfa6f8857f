"""Steepest ascent / descent paths and the relative-error response the papers use."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from demcal.core.errors import ConfigError, bad_value
from demcal.doe.factors import FactorSpace

__all__ = ["steepest_path", "path_from_model", "relative_error", "best_step"]


def steepest_path(
    start: Mapping[str, float], step: Mapping[str, float], n_steps: int
) -> pd.DataFrame:
    """Path in actual units from a start point and signed step sizes given by the user.

    The papers' steepest-climb tables are built this way (seed 001 Table 4: start at the low
    levels, step = range / 5, a negative step for a factor that should decrease).

    >>> steepest_path({"C": 0.1, "D": 0.5}, {"C": 0.04, "D": 0.08}, 3)["D"].round(2).tolist()
    [0.5, 0.58, 0.66]
    """
    if set(start) != set(step):
        raise ConfigError(f"start names {sorted(start)} and step names {sorted(step)} differ")
    if n_steps < 2:
        raise bad_value("n_steps", n_steps, "an integer >= 2")
    i = np.arange(n_steps)
    df = pd.DataFrame({n: start[n] + i * step[n] for n in start})
    df.insert(0, "Step", i + 1)
    return df


def path_from_model(
    space: FactorSpace,
    coefficients: Mapping[str, float],
    *,
    key: str,
    key_step: float,
    n_steps: int,
    maximise: bool = True,
) -> pd.DataFrame:
    """Path of steepest ascent (or descent) from a first-order model in coded units.

    Each factor moves ``b_j / |b_key| * key_step`` coded units per step (Montgomery §11.2),
    starting at the centre; the table is in actual units.
    """
    if key not in coefficients:
        raise bad_value("key", key, f"one of {', '.join(coefficients)}")
    unknown = set(coefficients) - set(space.names)
    if unknown:
        raise ConfigError(f"coefficients name unknown factors: {', '.join(sorted(unknown))}")
    if coefficients[key] == 0:
        raise bad_value(f"coefficient of {key}", 0, "a non-zero key coefficient")
    sign = 1.0 if maximise else -1.0
    start = {}
    step = {}
    for f in space:
        b = coefficients.get(f.name, 0.0)
        start[f.name] = f.centre
        step[f.name] = sign * b / abs(coefficients[key]) * key_step * f.half_range
    return steepest_path(start, step, n_steps)


def relative_error(value, target: float):
    """|value - target| / |target| in percent."""
    if target == 0:
        raise bad_value("target", target, "a non-zero target for a relative error")
    return np.abs(np.asarray(value, dtype=float) - target) / abs(target) * 100.0


def best_step(errors) -> int:
    """1-based step with the smallest error; its neighbours become the next design's +-1."""
    e = np.asarray(errors, dtype=float)
    if e.size == 0 or np.isnan(e).any():
        raise ConfigError("errors along the path must be present for every step")
    return int(np.argmin(e)) + 1
