"""Exception and warning hierarchy shared by every layer.

Every error demcal raises for bad input names the field, the value and what is allowed.
"""

from __future__ import annotations


class DemcalError(Exception):
    """Base class of all demcal errors."""


class ConfigError(DemcalError, ValueError):
    """Bad input: a field has a value outside what is allowed."""


class MeasurementError(DemcalError, ValueError):
    """Lab data or an image that cannot be analysed as asked."""


class SimulationError(DemcalError, RuntimeError):
    """A simulation stopped because it cannot continue safely."""


class SimulationDivergedError(SimulationError):
    """NaN, excessive overlap or a particle that left the domain."""


class CapacityOverflowError(SimulationError):
    """A preallocated buffer (neighbour list, contacts) was too small."""


class DemcalWarning(UserWarning):
    """Base class of demcal warnings."""


class TimeStepWarning(DemcalWarning):
    """The chosen time step is larger than the documented safe fraction."""


class ConvergenceWarning(DemcalWarning):
    """An iterative method or a settling criterion did not converge."""


def bad_value(field: str, value: object, allowed: str) -> ConfigError:
    """Build the standard bad-input error.

    >>> str(bad_value("poisson_ratio", 0.6, "0 <= poisson_ratio < 0.5"))
    'poisson_ratio = 0.6 is not allowed: expected 0 <= poisson_ratio < 0.5'
    """
    return ConfigError(f"{field} = {value!r} is not allowed: expected {allowed}")
