"""Model reduction: backward elimination or an explicit term list, then refit."""

from __future__ import annotations

from collections.abc import Sequence

from demcal.core.errors import ConfigError, bad_value
from demcal.rsm.results import ResponseSurface
from demcal.rsm.terms import _parents, parse_term

__all__ = ["backward_elimination", "refit"]


def refit(fit: ResponseSurface, terms: Sequence) -> ResponseSurface:
    """The same data refitted with ``terms`` (names like ``"X2*X3"`` or exponent tuples).

    >>> # refit(fit, ["X2", "X3", "X4", "X2*X3", "X2^2"])  -> seed 002's alpha_3 of Eq. 5
    """
    names = fit.space.names
    ts = [parse_term(t, names) if isinstance(t, str) else tuple(t) for t in terms]
    if not ts:
        raise ConfigError("a reduced model needs at least one term")
    if len(ts) + 1 >= fit.n:
        raise ConfigError(f"{fit.n} runs cannot fit {len(ts) + 1} coefficients")
    return ResponseSurface(fit.space, ts, fit.coded_settings, fit.y, name=fit.name, model="reduced")


def backward_elimination(
    fit: ResponseSurface, alpha: float = 0.05, *, hierarchy: bool = True, keep: Sequence[str] = ()
) -> ResponseSurface:
    """Remove the term with the largest p-value above ``alpha`` until none is left, refitting
    after each removal (Design-Expert's "Backward" selection, alpha out).

    hierarchy=True never removes a term while a higher-order term containing it remains, so
    the reduced model stays hierarchical (a main effect such as X4 in seed 002's alpha_1 is kept
    because X3*X4 is significant). ``keep`` names terms that must stay.
    """
    if not 0 < alpha < 1:
        raise bad_value("alpha", alpha, "0 < alpha < 1")
    names = fit.space.names
    kept = {parse_term(k, names) for k in keep}
    current = fit
    while True:
        pvals = dict(zip(current.terms, current.ols.pvalues[1:], strict=True))
        terms = set(current.terms)
        candidates = []
        for t, p in pvals.items():
            if t in kept or p <= alpha:
                continue
            if hierarchy and any(t in _parents(u) for u in terms if u != t):
                continue
            candidates.append((p, t))
        if not candidates or len(current.terms) == 1:
            break
        _, worst = max(candidates)
        remaining = [t for t in current.terms if t != worst]
        current = ResponseSurface(
            fit.space, remaining, fit.coded_settings, fit.y, name=fit.name, model="reduced"
        )
    return current
