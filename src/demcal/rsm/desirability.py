"""Derringer-Suich desirability functions, as Design-Expert's numerical optimisation uses them."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from demcal.core.errors import bad_value

__all__ = ["Goal", "overall_desirability"]

_GOALS = ("target", "maximize", "minimize", "in_range", "none")


@dataclass(frozen=True)
class Goal:
    """What one response should do.

    goal: "target" (needs ``target``), "maximize", "minimize", "in_range" or "none".
    low/high: the limits where desirability falls to 0 (maximize: below ``low``; minimize:
    above ``high``) and is 1 beyond the other limit. weight_low/weight_high shape the ramps
    (1 = linear), importance (1..5) weighs this response in the overall desirability.

    >>> Goal("target", low=19, high=22, target=20.41).desirability(20.41)
    1.0
    """

    goal: str
    low: float | None = None
    high: float | None = None
    target: float | None = None
    weight_low: float = 1.0
    weight_high: float = 1.0
    importance: int = 3

    def __post_init__(self) -> None:
        if self.goal not in _GOALS:
            raise bad_value("goal", self.goal, f"one of {', '.join(_GOALS)}")
        if not 1 <= self.importance <= 5:
            raise bad_value("importance", self.importance, "an integer 1..5")
        if self.weight_low <= 0 or self.weight_high <= 0:
            raise bad_value("weight", (self.weight_low, self.weight_high), "positive weights")
        if self.goal == "none":
            return
        if self.low is None or self.high is None or not self.low < self.high:
            raise bad_value(f"{self.goal} limits", (self.low, self.high), "low < high")
        if self.goal == "target" and (self.target is None or not self.low <= self.target <= self.high):
            raise bad_value("target", self.target, f"a value within [{self.low}, {self.high}]")

    def desirability(self, y):
        """d(y) in [0, 1] (array in, array out; scalar in, float out)."""
        y_arr = np.asarray(y, dtype=float)
        lo, hi = self.low, self.high
        if self.goal == "none":
            d = np.ones_like(y_arr)
        elif self.goal == "maximize":
            d = np.clip((y_arr - lo) / (hi - lo), 0, 1) ** self.weight_low
        elif self.goal == "minimize":
            d = np.clip((hi - y_arr) / (hi - lo), 0, 1) ** self.weight_high
        elif self.goal == "in_range":
            d = ((y_arr >= lo) & (y_arr <= hi)).astype(float)
        else:
            t = self.target
            below = np.clip((y_arr - lo) / (t - lo), 0, 1) ** self.weight_low if t > lo else 1.0
            above = np.clip((hi - y_arr) / (hi - t), 0, 1) ** self.weight_high if hi > t else 1.0
            d = np.where(y_arr <= t, below, above)
        return float(d) if np.ndim(y) == 0 else d

    def shortfall(self, y) -> np.ndarray:
        """How far y is from the region where d > 0, in units of (high - low); 0 inside.

        Gives the optimiser a slope where desirability is flat at zero.
        """
        y = np.asarray(y, dtype=float)
        if self.goal == "none":
            return np.zeros_like(y)
        span = self.high - self.low
        if self.goal == "target":
            return np.abs(y - self.target) / span
        if self.goal == "maximize":
            return np.maximum(0, self.high - y) / span
        if self.goal == "minimize":
            return np.maximum(0, y - self.low) / span
        return (np.maximum(0, self.low - y) + np.maximum(0, y - self.high)) / span


def overall_desirability(ds, importances) -> float:
    """Weighted geometric mean (prod d_i^r_i)^(1/sum r_i); 0 if any d_i is 0."""
    ds = np.asarray(ds, dtype=float)
    r = np.asarray(importances, dtype=float)
    if np.any(ds <= 0):
        return 0.0
    return float(math.exp(np.sum(r * np.log(ds)) / r.sum()))
