"""Polynomial equations in coded and actual units.

A model is fitted in coded units; the actual-unit equation is the same polynomial with
x_coded = (x - centre) / half_range substituted and multiplied out, which is what
Design-Expert prints as "Final Equation in Terms of Actual Factors".
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from math import comb

import numpy as np

from demcal.core.errors import ConfigError
from demcal.doe.factors import FactorSpace
from demcal.rsm.terms import parse_term, term_name

__all__ = ["Polynomial", "Equation"]


@dataclass(frozen=True)
class Polynomial:
    """Sum of ``coef * prod(x_i ** e_i)`` per exponent tuple; the all-zero tuple is the constant."""

    names: tuple[str, ...]
    coefficients: dict[tuple[int, ...], float]

    def __call__(self, x) -> np.ndarray:
        x = np.atleast_2d(np.asarray(x, dtype=float))
        out = np.zeros(x.shape[0])
        for t, c in self.coefficients.items():
            out += c * np.prod(x ** np.asarray(t, dtype=float), axis=1)
        return out

    def coefficient(self, name: str) -> float:
        """Coefficient by term name (``"Intercept"``, ``"A*B"``, ``"A^2"``); 0 if absent."""
        t = (0,) * len(self.names) if name == "Intercept" else parse_term(name, self.names)
        return self.coefficients.get(t, 0.0)

    def as_dict(self) -> dict[str, float]:
        return {term_name(t, self.names): float(c) for t, c in self.coefficients.items()}

    def substitute(self, scale: Sequence[float], offset: Sequence[float]) -> Polynomial:
        """Polynomial in new variables z with x_i = scale_i * z_i + offset_i, multiplied out."""
        k = len(self.names)
        out: dict[tuple[int, ...], float] = {}
        for t, c in self.coefficients.items():
            acc = {(0,) * k: c}
            for i, e in enumerate(t):
                if e == 0:
                    continue
                # (s z + o)^e = sum_j C(e, j) s^j o^(e-j) z^j
                nxt: dict[tuple[int, ...], float] = {}
                for mono, v in acc.items():
                    for j in range(e + 1):
                        w = comb(e, j) * scale[i] ** j * offset[i] ** (e - j)
                        if w == 0.0:
                            continue
                        m = list(mono)
                        m[i] += j
                        nxt[tuple(m)] = nxt.get(tuple(m), 0.0) + v * w
                acc = nxt
            for mono, v in acc.items():
                out[mono] = out.get(mono, 0.0) + v
        return Polynomial(self.names, _ordered(out))

    def to_text(self, response: str = "y", digits: int = 6) -> str:
        """``y = +1.23 + 4.5 * A - ...`` with ``digits`` significant digits."""
        parts = []
        for t, c in self.coefficients.items():
            name = term_name(t, self.names)
            v = f"{abs(c):.{digits}g}"
            sign = "-" if c < 0 else "+"
            parts.append(f"{sign} {v}" if name == "Intercept" else f"{sign} {v} * {name}")
        return f"{response} = " + " ".join(parts).lstrip("+ ")


def _ordered(d: dict) -> dict:
    return dict(sorted(d.items(), key=lambda kv: (sum(kv[0]), max(kv[0]), [-e for e in kv[0]])))


class Equation:
    """A coded-unit polynomial with its factor space: predicts in actual units.

    Use it for a published equation as well as for a fitted one (seed 000 gives only Eq. 12).

    >>> from demcal.doe import FactorSpace, Factor
    >>> eq = Equation(FactorSpace([Factor("A", 0, 2)]), {"Intercept": 1.0, "A": 2.0})
    >>> eq.predict([[2.0]]).tolist(), eq.actual.as_dict()
    ([3.0], {'Intercept': -1.0, 'A': 2.0})
    """

    def __init__(self, space: FactorSpace, coefficients: Mapping):
        self.space = space
        names = tuple(space.names)
        coefs: dict[tuple[int, ...], float] = {}
        for key, c in coefficients.items():
            if isinstance(key, str):
                t = (0,) * len(names) if key in ("Intercept", "1", "") else parse_term(key, names)
            else:
                t = tuple(int(e) for e in key)
                if len(t) != len(names):
                    raise ConfigError(f"term {key} has {len(t)} exponents, expected {len(names)}")
            if not np.isfinite(c):
                raise ConfigError(f"coefficient of {term_name(t, names)} is not finite: {c!r}")
            coefs[t] = coefs.get(t, 0.0) + float(c)
        self.coded = Polynomial(names, _ordered(coefs))

    @property
    def actual(self) -> Polynomial:
        """The same equation in actual units."""
        h = self.space.half_range
        c = self.space.centre
        return self.coded.substitute(1.0 / h, -c / h)

    def predict_coded(self, coded) -> np.ndarray:
        return self.coded(coded)

    def predict(self, actual) -> np.ndarray:
        """Predictions at actual settings: (n, k) array, or a mapping / DataFrame by name."""
        return self.coded(self.space.to_coded(as_matrix(actual, self.space)))


def as_matrix(values, space: FactorSpace) -> np.ndarray:
    """(n, k) actual matrix from an array, a DataFrame or a mapping name -> value(s)."""
    if hasattr(values, "columns") or isinstance(values, Mapping):
        missing = [n for n in space.names if n not in values]
        if missing:
            raise ConfigError(f"values missing for factors: {', '.join(missing)}")
        return np.column_stack(
            [np.atleast_1d(np.asarray(values[n], dtype=float)) for n in space.names]
        )
    return np.atleast_2d(np.asarray(values, dtype=float))
