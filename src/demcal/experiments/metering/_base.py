"""What the cell disc and the seed wheel share: the seed size range, the speed / cell period /
belt properties, the run length, the parameter checks and the counting part of a run.

A plain mixin, not a dataclass base: dataclass fields of a base would come first, which would
change both meters' field order (positional arguments, ``asdict``), so each meter keeps its own
fields and only takes the derived properties from here.
"""

from __future__ import annotations

import math

from demcal.core.errors import SimulationDivergedError, bad_value
from demcal.experiments.metering.counting import count_cells, driving_torque
from demcal.experiments.metering.result import summarise

__all__ = ["BULK_PACKING_FRACTION", "SKIN_FACTOR", "Meter", "check_counts", "check_gaps", "check_positive",
           "check_seed_size", "count_run", "neighbour_skin", "too_small_flag"]

#: Packing fraction of the seeds at rest in the box (random packing of spheres): only used
#: to say before a run whether ``seed_count`` fits the box.
BULK_PACKING_FRACTION = 0.6

#: Neighbour-list skin of a meter run under a softened profile (stiffness_factor < 1), as a
#: multiple of the largest seed radius (the engine's default, used at full stiffness, is 0.2).
#: The seeds riding the cells move with the rotor, so the list is rebuilt every skin / 2 of their
#: travel (every ~26 steps at 0.2 for the 800-seed disc at 30 r/min, quick profile), and a rebuild
#: costs ~11 steps' work; a wider skin makes rebuilds rarer for more pair checks a step. Numerical
#: only: the engine rebuilds before any pair or wall can be missed, whatever the skin. Measured
#: (800-seed disc, one thread, CPU s): quick profile, 1.6 s: 0.2 -> 24.8, 0.4 -> 21.2, 0.7 -> 20.3,
#: 1.0 -> 22.6; full stiffness (steps 10x shorter, rebuilds already rare), 0.32 s: 0.2 -> 24.3,
#: 0.7 -> 27.6 (benchmarks/README.md, "Seed metering III").
SKIN_FACTOR = 0.7


def neighbour_skin(owner: str, p, stiffness_factor: float, r_max: float) -> float:
    """The run's neighbour-list skin (m): ``p.skin_factor`` x ``r_max`` (m); None: SKIN_FACTOR
    under a softened profile, the engine's 0.2 at full stiffness."""
    f = p.skin_factor
    if f is None:
        f = SKIN_FACTOR if stiffness_factor < 1 else 0.2
    if not (isinstance(f, int | float) and math.isfinite(f) and f > 0):
        raise bad_value(f"{owner}.skin_factor", f, "skin_factor > 0 (x the largest seed radius) or None")
    return float(f) * r_max


def check_positive(owner: str, params, names) -> None:
    """Raise unless every field in ``names`` is a finite number > 0."""
    for name in names:
        v = getattr(params, name)
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise bad_value(f"{owner}.{name}", v, f"{name} > 0 (SI units; speed in r/min)")


def check_counts(owner: str, params, names) -> None:
    """Raise unless every field in ``names`` is an integer >= 1."""
    for name in names:
        v = getattr(params, name)
        if int(v) != v or v < 1:
            raise bad_value(f"{owner}.{name}", v, "an integer >= 1")


def check_seed_size(owner: str, p) -> None:
    """Raise unless the seed size distribution stays positive to three SDs."""
    if p.std_diameter < 0 or p.mean_diameter - 3 * p.std_diameter <= 0:
        raise bad_value(f"{owner}.std_diameter", p.std_diameter, "0 <= std < mean_diameter / 3")


def check_gaps(owner: str, p, scraper: str, notes: tuple[str, str] = ("", "")) -> None:
    """Raise unless ``wall_clearance`` is under the smallest seed radius (no seed escapes under
    the walls) and the gap of the scraper (field ``scraper``) under its diameter (none passes);
    ``notes`` end the two messages."""
    if p.wall_clearance >= p.min_diameter / 2:
        raise bad_value(f"{owner}.wall_clearance", p.wall_clearance,
                        f"< the smallest seed radius {p.min_diameter / 2:.4g} m{notes[0]}")
    gap = getattr(p, scraper)
    if gap >= p.min_diameter:
        raise bad_value(f"{owner}.{scraper}", gap, f"< the smallest seed diameter {p.min_diameter:.4g} m{notes[1]}")


class Meter:
    """Derived properties of a meter whose fields include ``speed_rpm``, ``mean_diameter``,
    ``std_diameter``, ``seed_count``, ``cells_to_count``, ``settle_time``, ``time_max`` and
    ``belt_spacing``; a subclass names its cells per turn (``_cells_per_turn``) and the time
    a cell takes from filling to its counting point (``_travel_time``)."""

    @property
    def _cells_per_turn(self) -> int:
        raise NotImplementedError

    @property
    def _travel_time(self) -> float:
        raise NotImplementedError

    def _fill_height(self, length: float, width: float) -> float:
        """Estimated height (m) of the seeds at rest in a box of ``length`` x ``width``."""
        mu, s = self.mean_diameter, self.std_diameter
        vol = self.seed_count * math.pi / 6 * (mu**3 + 3 * mu * s * s)
        return vol / (BULK_PACKING_FRACTION * length * width)

    @property
    def min_diameter(self) -> float:
        return self.mean_diameter - 3 * self.std_diameter

    @property
    def max_diameter(self) -> float:
        return self.mean_diameter + 3 * self.std_diameter

    @property
    def omega(self) -> float:
        """Disc / wheel speed, rad/s."""
        return 2 * math.pi * self.speed_rpm / 60.0

    @property
    def period(self) -> float:
        """Time between two cells passing a point, s."""
        return 60.0 / (self.speed_rpm * self._cells_per_turn)

    @property
    def belt_speed(self) -> float:
        return self.belt_spacing / self.period

    @property
    def run_time(self) -> float:
        if self.time_max is not None:
            return float(self.time_max)
        return self.settle_time + self._travel_time + (self.cells_to_count + 1) * self.period + 0.5


def too_small_flag(part: str, diameter: float, min_diameter: float) -> list[str]:
    """The flag (as a list, empty if none) of a cell / hole no seed fits into."""
    if diameter >= min_diameter:
        return []
    return [f"{part}_diameter = {diameter * 1e3:.3g} mm is smaller than the smallest seed "
            f"({min_diameter * 1e3:.3g} mm): no seed can fill a {part}, every {part} is a miss"]


def count_run(sim, counter, p, watch, *, cell_walls, angle_of, count_angle: float, fill_from: float, inside,
              jam_flag, drop: float, part: str, describe, release_plane: str, moving: str, axis, hooks=None,
              cell_origins=None, release_times=None):
    """Count the cells of a settled run up to ``p.run_time`` and sum it up (the same steps for
    both meters); returns (responses, uncertainty, details, flags).

    jam_flag(exc): the flag of a run stopped by a squeezed seed. Otherwise the last counted cell
    empties onto the belt (``drop``: its height over the release plane); ``describe(exc)`` words
    a stop on the way. ``moving``, ``axis``: the parts whose driving torque is reported.
    ``hooks``: keyword arguments of every ``sim.run`` (a compliant part's callback, a release
    catch). ``release_times``: the crossing times (id -> s) of the seeds a release catch took.
    """
    hooks = hooks or {}
    t_end = p.run_time
    flags, last_seen, crushed = count_cells(
        sim, counter, cell_walls=cell_walls, angle_of=angle_of, count_angle=count_angle, fill_from=fill_from,
        inside=inside, start=p.settle_time, period=p.period, omega=p.omega, t_end=t_end,
        cells_to_count=p.cells_to_count, n_seeds=p.seed_count, hooks=hooks, cell_origins=cell_origins)
    if crushed is not None:
        flags.append(jam_flag(crushed))
    else:
        try:
            sim.run(duration=min(1.0, p.period + math.sqrt(2 * drop / 9.81) + 0.05), **hooks)
        except SimulationDivergedError as exc:
            flags.append(f"run stopped while the last {part}s emptied: {describe(exc)}")
    watch.lap("meter")
    resp, unc, details, more = summarise(
        sim, counter, cells_to_count=p.cells_to_count, t_end=t_end, belt_speed=p.belt_speed,
        belt_spacing=p.belt_spacing, period=p.period, n_seeds=p.seed_count, last_seen=last_seen,
        release_plane=release_plane, release_times=release_times)
    flags += more
    details.update(driving_torque(sim, moving, axis, p.settle_time))
    if "driving_torque_Nm" not in details:
        details["driving_torque"] = "not available: the engine records no wall loads"
    watch.lap("count")
    return resp, unc, details, flags
