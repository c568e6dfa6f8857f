"""Virtual calibration experiments: materials and pair parameters in, a measured response out.

Each experiment module has typed parameters with the papers' defaults and
``run(...) -> Result`` (:mod:`demcal.experiments.result`): responses, their uncertainty, timings,
the final state and pictures; ``replicates=n`` runs n seeds and reports mean and SD.

* :mod:`~demcal.experiments.lifted_cylinder` — hollow cylinder lifted off a plate (seed 002).
* :mod:`~demcal.experiments.funnel` — particles poured through a funnel onto a base disc (seed 000).
* :mod:`~demcal.experiments.drop` — one sphere dropped on a plate or on a bed; rebound height.
* :mod:`~demcal.experiments.incline` — sliding angle on a tilted plate; ramp roll-out (Eq. 10).
* :mod:`~demcal.experiments.pile` — angle of a simulated pile: particle profiles in several
  planes fitted with :func:`demcal.measurements.repose.fit_flank`, and a rendered silhouette
  measured by the photo pipeline.

>>> from demcal.experiments import QUICK
>>> QUICK.stiffness_factor
0.1
"""

from demcal.experiments._common import FULL, PROFILES, QUICK, Profile
from demcal.experiments.result import Result, combine_replicates

__all__ = ["FULL", "PROFILES", "QUICK", "Profile", "Result", "combine_replicates"]
