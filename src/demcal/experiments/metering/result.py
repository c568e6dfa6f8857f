"""The responses of a metering run: cell-count rates, release spacings, what is doubtful."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["RATES", "SPACING", "summarise"]

RATES = ("qualified_rate", "multiple_rate", "missed_rate")
SPACING = ("quality_of_feed_index", "multiple_index", "miss_index", "precision_cv")


def summarise(sim, counter, *, cells_to_count: int, t_end: float, belt_speed: float, belt_spacing: float,
              period: float, n_seeds: int, last_seen, release_plane: str,
              release_times: dict | None = None) -> tuple[dict, dict, dict, list]:
    """(responses, uncertainty, details, flags) of a counted run (rates in %).

    Released seeds are the counted ones that crossed the release plane (their removal
    times, or the crossing times in ``release_times`` (id -> s) of the seeds a
    :class:`~.counting.ReleaseCatch` took out before the plane); a seed removed before the last
    count that no cell carried left the device
    elsewhere (lost). Uncertainty: the binomial standard error of each rate.
    """
    from demcal.measurements.spacing import cell_count_rates, spacing_indices, spacings_from_times

    flags = []
    counts = counter.counts
    details = {"cells_counted": int(len(counts)), "counts": counts.tolist(),
               "recirculated_seeds": len(counter.recirculated), "belt_speed_m_s": belt_speed,
               "reference_spacing_m": belt_spacing, "period_s": period}
    if len(counts) < cells_to_count:
        flags.append(f"only {len(counts)} cells counted of cells_to_count = {cells_to_count} within "
                     f"{t_end:.3g} s simulated")
    if counter.recirculated:
        flags.append(f"{len(counter.recirculated)} counted seed(s) stayed in their cell and came round "
                     "again (not counted twice)")
    crossing = release_times or {}
    released = {pid: crossing.get(pid, t) for t, pid, _ in sim.removed if pid in counter.counted}
    # seeds of cells after the last counted one may fall during the tail: not lost, not counted
    t_last = counter.passes[-1].time if counter.passes else math.inf
    lost = [pid for t, pid, _ in sim.removed if pid not in counter.counted and t <= t_last]
    details.update(seeds_released=len(released), seeds_lost=len(lost),
                   lost_last_seen_m=last_seen[np.array(lost[:10], dtype=np.int64)].round(5).tolist())
    if len(lost) > 0.01 * n_seeds:
        flags.append(f"{len(lost)} seeds left the device elsewhere than through a counted cell")
    resp, unc = {}, {}
    if len(counts):
        rates = cell_count_rates(counts)
        details["cell_rates"] = rates.to_dict()
        for key in RATES:
            v = getattr(rates, key)
            resp[key] = v
            unc[key] = math.sqrt(max(v * (100 - v), 0.0) / rates.n)
    else:
        flags.append("no cell passed the counting point")
        resp.update({k: math.nan for k in RATES})
    times = np.sort(np.array(list(released.values()), float))
    if len(times) >= 2:
        si = spacing_indices(spacings_from_times(times, belt_speed), belt_spacing)
        details["spacing"] = si.to_dict()
        resp.update({k: getattr(si, k) for k in SPACING})
    else:
        flags.append(f"{len(times)} counted seed(s) crossed the release plane {release_plane}: no spacings, "
                     "the spacing indices are not defined")
        resp.update({k: math.nan for k in SPACING})
    return resp, unc, details, flags
