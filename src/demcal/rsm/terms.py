"""Model terms as exponent tuples, their names and the model matrix.

A term is a tuple of non-negative exponents, one per factor: for factors (A, B, C),
``(1, 1, 0)`` is A*B and ``(0, 2, 0)`` is B^2. Names use the factors' own names joined by
``*`` with ``^`` powers, e.g. ``"X2*X3"``, ``"X2^2"``.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence

import numpy as np

from demcal.core.errors import ConfigError, bad_value

__all__ = [
    "MODEL_ORDERS",
    "model_terms",
    "term_name",
    "parse_term",
    "model_matrix",
    "is_hierarchical",
    "hierarchy_closure",
]

Term = tuple[int, ...]
MODEL_ORDERS = {"mean": 0, "linear": 1, "2fi": 2, "quadratic": 2, "cubic": 3}


def model_terms(k: int, model: str = "quadratic") -> list[Term]:
    """Terms (without the intercept) of a standard model, in Design-Expert order.

    >>> [term_name(t, "AB") for t in model_terms(2, "quadratic")]
    ['A', 'B', 'A*B', 'A^2', 'B^2']
    """
    if model not in MODEL_ORDERS:
        raise bad_value("model", model, f"one of {', '.join(MODEL_ORDERS)}")
    deg = MODEL_ORDERS[model]
    all_terms = [t for d in range(1, deg + 1) for t in _degree_terms(k, d)]
    if model == "2fi":
        all_terms = [t for t in all_terms if max(t) <= 1]
    return all_terms


def _degree_terms(k: int, d: int) -> list[Term]:
    # Design-Expert order within a degree: interactions (all exponents 1) first, then powers.
    out = []
    for combo in itertools.combinations_with_replacement(range(k), d):
        t = [0] * k
        for i in combo:
            t[i] += 1
        out.append(tuple(t))
    return sorted(out, key=lambda t: (max(t), [-e for e in t]))


def term_name(term: Term, names: Sequence[str]) -> str:
    """Readable name of a term; the intercept is ``"Intercept"``."""
    parts = [n if e == 1 else f"{n}^{e}" for n, e in zip(names, term, strict=True) if e]
    return "*".join(parts) if parts else "Intercept"


def parse_term(text: str, names: Sequence[str]) -> Term:
    """Inverse of :func:`term_name`; also accepts ``A*A`` and ``A2`` is *not* read as A^2.

    >>> parse_term("X2*X3", ["X1", "X2", "X3"])
    (0, 1, 1)
    """
    t = [0] * len(names)
    for part in text.replace(" ", "").split("*"):
        base, _, power = part.partition("^")
        if base not in names:
            raise bad_value("term", text, f"products of factor names {', '.join(names)}")
        try:
            p = int(power) if power else 1
        except ValueError:
            raise bad_value("term", text, "integer powers such as A^2") from None
        t[list(names).index(base)] += p
    if sum(t) == 0:
        raise bad_value("term", text, "a term that contains at least one factor")
    return tuple(t)


def model_matrix(coded: np.ndarray, terms: Iterable[Term]) -> np.ndarray:
    """Columns: intercept, then each term evaluated at the coded settings."""
    coded = np.atleast_2d(np.asarray(coded, dtype=float))
    cols = [np.ones(coded.shape[0])]
    for t in terms:
        cols.append(np.prod(coded ** np.asarray(t, dtype=float), axis=1))
    return np.column_stack(cols)


def _parents(term: Term) -> list[Term]:
    ranges = [range(e + 1) for e in term]
    return [p for p in itertools.product(*ranges) if 0 < sum(p) < sum(term)]


def is_hierarchical(terms: Iterable[Term]) -> bool:
    """True when every lower-order part of every term is also in the model."""
    s = set(terms)
    return all(p in s for t in s for p in _parents(t))


def hierarchy_closure(terms: Iterable[Term]) -> list[Term]:
    """Add the missing parents so the model is hierarchical (order by degree)."""
    s = set(terms)
    for t in list(s):
        s.update(_parents(t))
    return sorted(s, key=lambda t: (sum(t), max(t), [-e for e in t]))


def check_terms(terms: Sequence[Term], k: int) -> None:
    for t in terms:
        if len(t) != k or min(t) < 0 or sum(t) == 0:
            raise ConfigError(f"term {t} is not a valid term for {k} factors")
    if len(set(terms)) != len(terms):
        raise ConfigError("a model term is listed twice")
