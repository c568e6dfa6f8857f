"""Space-filling designs for surrogate work: Latin hypercube and Sobol.

Points fill the box low..high; coded values therefore lie in [-1, 1].
"""

from __future__ import annotations

import numpy as np
import pyDOE3
from scipy.stats import qmc

from demcal.core.errors import bad_value
from demcal.doe.design import Design
from demcal.doe.screening import as_space

__all__ = ["latin_hypercube", "sobol"]


def latin_hypercube(
    factors, n_runs: int, *, seed: int | None = None, criterion: str | None = "maximin"
) -> Design:
    """Latin hypercube (pyDOE3 ``lhs``) with a reproducible seed.

    >>> latin_hypercube(3, 10, seed=1).n_runs
    10
    """
    space = as_space(factors)
    if n_runs < 2:
        raise bad_value("n_runs", n_runs, "an integer >= 2")
    u = pyDOE3.lhs(len(space), samples=n_runs, criterion=criterion,
                   seed=np.random.default_rng(seed))
    return Design(space, 2.0 * u - 1.0, ("space-filling",) * n_runs, "latin-hypercube", seed=seed)


def sobol(factors, n_runs: int, *, seed: int | None = None, scramble: bool = True) -> Design:
    """Sobol sequence (scipy ``qmc.Sobol``); ``n_runs`` should be a power of two for balance."""
    space = as_space(factors)
    if n_runs < 2:
        raise bad_value("n_runs", n_runs, "an integer >= 2")
    u = qmc.Sobol(len(space), scramble=scramble, seed=seed).random(n_runs)
    return Design(space, 2.0 * np.asarray(u) - 1.0, ("space-filling",) * n_runs, "sobol", seed=seed)
