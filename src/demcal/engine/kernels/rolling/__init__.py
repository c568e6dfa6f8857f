"""Rolling-resistance sub-models: one module each in this package, registered by itself.

A model module defines its kernel (``njit(cache=True, inline="always")``, the signature below)
and ``MODEL = RollingModel(...)`` (name, code, the pair coefficients it reads, history columns,
summary). This package finds every module here, so adding a rolling model is one file plus its
test: the registry (:data:`ROLLING`), ``Simulation(rolling_model=...)``, the project file's
``experiment.rolling_model``, the history width and the kernels' dispatch
(:func:`rolling_dispatch`, compiled from the registry) all follow from it.

Kernel signature (every model the same):

    (hist, k, dt_hist, n, wi, wj, rci, rcj, r_star, i_roll, coef, ma, mb, a, mu_r, f_rep,
     damping, wall, ti, tj) -> (ti, tj, budget_i, budget_j)

n: unit normal from j to i; wi, wj: angular velocities (rad/s); rci, rcj: lever arms (m);
r_star (m), i_roll (kg m^2): effective radius and rolling inertia (0 unless the model sets
``needs_inertia``); coef[ma, mb, :]: the pair's coefficients (contact.tables.stacked, columns
contact.tables.COLUMN); a: contact radius (m); mu_r: rolling friction; f_rep: repulsive normal
force (N); damping: ContactOptions.rolling_damping; wall: j is a wall (no torque on j); hist[k]:
the contact's history row (the model's columns start at 3, after the tangential spring); ti, tj:
torques on i and j so far (N m), returned with the rolling torque added; budget_i, budget_j:
limited type-A budgets (N m) that the integrator applies implicitly (0 for other models).

>>> sorted(ROLLING)
['epsd', 'none', 'standard', 'standard_limited']
>>> rolling_model("epsd").history
3
>>> try:
...     rolling_model("type_b")
... except ValueError as e:
...     print(e)
rolling_model = 'type_b' is not allowed: expected one of ['epsd', 'none', 'standard', 'standard_limited']
"""

from __future__ import annotations

import importlib
import pkgutil
from collections.abc import Callable
from dataclasses import dataclass, field

from numba import literally, types
from numba.extending import overload

from demcal.core.errors import bad_value


@dataclass(frozen=True)
class RollingModel:
    """One rolling sub-model. code: the integer the kernels dispatch on (unique); coefficients:
    the pair fields it reads (contact.tables.PAIR_FIELDS names); history: float columns of
    per-contact history it keeps; needs_inertia: the kernels pass the rolling inertia i_roll."""

    name: str
    code: int
    coefficients: tuple[str, ...]
    history: int
    summary: str
    kernel: Callable = field(compare=False, repr=False)
    needs_inertia: bool = False
    kind: str = "rolling"


def _discover() -> dict[str, RollingModel]:
    found: dict[str, RollingModel] = {}
    codes: dict[int, str] = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda m: m.name):
        if info.name.startswith("_"):
            continue
        model = importlib.import_module(f"{__name__}.{info.name}").MODEL
        if model.name in found or model.code in codes:
            raise RuntimeError(f"rolling model {info.name}: name {model.name!r} or code {model.code} is taken "
                               f"(codes in use: {codes})")
        found[model.name] = model
        codes[model.code] = model.name
    return found


ROLLING: dict[str, RollingModel] = _discover()
_BY_CODE = tuple(sorted(ROLLING.values(), key=lambda m: m.code))
HISTORY = max(m.history for m in ROLLING.values())  # widest rolling history (columns after the tangential 3)
NEEDS_INERTIA = tuple(m.code for m in _BY_CODE if m.needs_inertia)
CODES = tuple(m.code for m in _BY_CODE)  # every registered model's code, in code order


def rolling_model(name: str) -> RollingModel:
    """The rolling sub-model called ``name``; unknown names are answered with the choices."""
    if name not in ROLLING:
        raise bad_value("rolling_model", name, f"one of {sorted(ROLLING)}")
    return ROLLING[name]


def needs_inertia(code):
    """Whether the model with this code uses the rolling inertia (compiled from the registry)."""
    return code in NEEDS_INERTIA


@overload(needs_inertia, inline="always")
def _needs_inertia(code):
    codes = NEEDS_INERTIA

    def impl(code):
        for c in codes:
            if code == c:
                return True
        return False
    return impl


def rolling_dispatch(model, start, hist, k, dt_hist, n, wi, wj, rci, rcj, r_star, i_roll, coef, ma, mb, a, mu_r,
                     f_rep, damping, wall, ti, tj):
    """The kernel of the model with code ``model`` (start: 0); in compiled code a chain of
    branches generated from the registry and inlined; unknown codes add nothing."""
    for m in _BY_CODE[start:]:
        if m.code == model:  # plain Python here (CUDA simulator, NUMBA_DISABLE_JIT): the model's Python source
            fn = getattr(m.kernel, "py_func", m.kernel)
            return fn(hist, k, dt_hist, n, wi, wj, rci, rcj, r_star, i_roll, coef, ma, mb, a, mu_r, f_rep, damping,
                      wall, ti, tj)
    return ti, tj, 0.0, 0.0


@overload(rolling_dispatch, inline="always")
def _rolling_dispatch(model, start, hist, k, dt_hist, n, wi, wj, rci, rcj, r_star, i_roll, coef, ma, mb, a, mu_r,
                      f_rep, damping, wall, ti, tj):
    if not isinstance(start, types.IntegerLiteral):
        return (lambda model, start, hist, k, dt_hist, n, wi, wj, rci, rcj, r_star, i_roll, coef, ma, mb, a, mu_r,
                f_rep, damping, wall, ti, tj: literally(start))
    s = start.literal_value
    if s >= len(_BY_CODE):
        return (lambda model, start, hist, k, dt_hist, n, wi, wj, rci, rcj, r_star, i_roll, coef, ma, mb, a, mu_r,
                f_rep, damping, wall, ti, tj: (ti, tj, 0.0, 0.0))
    code, fn, nxt = _BY_CODE[s].code, _BY_CODE[s].kernel, s + 1

    def impl(model, start, hist, k, dt_hist, n, wi, wj, rci, rcj, r_star, i_roll, coef, ma, mb, a, mu_r, f_rep,
             damping, wall, ti, tj):
        if model == code:
            return fn(hist, k, dt_hist, n, wi, wj, rci, rcj, r_star, i_roll, coef, ma, mb, a, mu_r, f_rep, damping,
                      wall, ti, tj)
        return rolling_dispatch(model, nxt, hist, k, dt_hist, n, wi, wj, rci, rcj, r_star, i_roll, coef, ma, mb, a,
                                mu_r, f_rep, damping, wall, ti, tj)
    return impl
