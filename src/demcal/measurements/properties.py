"""Measurement tables -> summarised seed properties (per seed first, then statistics).

Derived quantities are computed for every seed or trial and then summarised (the mean of
per-seed sphericities, not the sphericity of the mean seed), as seed 002's Table 1 is.
Contact quantities (restitution, static and rolling friction) are grouped by the ``surface``
column into pairs; the surface ``seed`` (or the material's own name) is the seed-seed pair.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from demcal.core.errors import MeasurementError
from demcal.measurements import calc
from demcal.measurements.io import MeasurementTable, read_measurements
from demcal.measurements.stats import Summary, summarize

__all__ = ["MeasuredProperties", "analyse_tables", "measure_properties", "collect_csv_files",
           "QUANTITY_UNITS"]

#: SI unit of every quantity this module reports
QUANTITY_UNITS = {
    "length": "m", "width": "m", "thickness": "m", "equivalent_diameter": "m",
    "sphericity": "1", "volume": "m^3", "seed_mass": "kg", "thousand_seed_mass": "kg",
    "density": "kg/m^3", "moisture_wet_basis": "1", "youngs_modulus": "Pa",
    "poisson_ratio": "1", "shear_modulus": "Pa", "repose_angle": "rad",
    "restitution": "1", "static_friction": "1", "rolling_friction": "1",
}


@dataclass(frozen=True)
class MeasuredProperties:
    """Everything measured for one seed lot, SI units.

    quantities: material-level summaries (``density``, ``youngs_modulus``, ``sphericity``...).
    pairs: ``surface -> {"restitution" | "static_friction" | "rolling_friction": Summary}``.
    per_seed: per-seed or per-trial values behind each material-level summary.
    sources: quantity (or ``"pair:<surface>:<quantity>"``) -> file names it came from.
    files: ``[{"path", "sha256", "template", "rows"}]`` of every file read.
    """

    name: str
    quantities: dict[str, Summary]
    pairs: dict[str, dict[str, Summary]]
    per_seed: dict[str, np.ndarray] = field(repr=False)
    sources: dict[str, list[str]]
    files: list[dict]


def _shear_summary(E: Summary, nu: Summary) -> Summary:
    # G from the mean E and mean nu (seed 000 Eq. 8); its SD by first-order propagation,
    # treating E and nu as independent (they are measured on different seeds).
    g = calc.shear_modulus(E.mean, nu.mean)
    dG_dE = 1.0 / (2.0 * (1.0 + nu.mean))
    dG_dnu = -E.mean / (2.0 * (1.0 + nu.mean) ** 2)
    sd = None
    lo = hi = None
    n = min(E.n, nu.n)
    if E.sd is not None and nu.sd is not None:
        from scipy import stats

        sd = math.hypot(dG_dE * E.sd, dG_dnu * nu.sd)
        half = float(stats.t.ppf(0.975, n - 1)) * sd / math.sqrt(n)
        lo, hi = g - half, g + half
    return Summary("shear_modulus", "Pa", n, g, sd, lo, hi, minimum=math.nan, maximum=math.nan)


def analyse_tables(tables: Iterable[MeasurementTable], *, name: str = "seed") -> MeasuredProperties:
    """Compute per-seed values from each table and summarise them.

    >>> import numpy as np
    >>> props = analyse_tables([], name="empty")
    >>> props.quantities
    {}
    """
    tables = list(tables)
    per: dict[str, list[np.ndarray]] = {}
    pair_vals: dict[tuple[str, str], list[np.ndarray]] = {}
    sources: dict[str, list[str]] = {}

    def add(q: str, v, t: MeasurementTable) -> None:
        per.setdefault(q, []).append(np.atleast_1d(np.asarray(v, dtype=float)))
        src = sources.setdefault(q, [])
        if t.path.name not in src:
            src.append(t.path.name)

    def add_pair(surface: str, q: str, v, t: MeasurementTable) -> None:
        pair_vals.setdefault((surface, q), []).append(np.atleast_1d(np.asarray(v, dtype=float)))
        src = sources.setdefault(f"pair:{surface}:{q}", [])
        if t.path.name not in src:
            src.append(t.path.name)

    for t in tables:
        v, lab = t.values, t.labels()
        if t.template == "dimensions":
            L, W, T = v["length"], v["width"], v["thickness"]
            add("length", L, t)
            add("width", W, t)
            add("thickness", T, t)
            add("equivalent_diameter", calc.equivalent_diameter(L, W, T, labels=lab), t)
            add("sphericity", calc.sphericity(L, W, T, labels=lab), t)
            add("volume", calc.ellipsoid_volume(L, W, T, labels=lab), t)
        elif t.template == "mass":
            m1 = v["mass"] / v["seed_count"]
            add("seed_mass", m1, t)
            add("thousand_seed_mass", 1000.0 * m1, t)
        elif t.template == "density":
            add("density", calc.density_liquid_displacement(
                v["mass"], v["volume_before"], v["volume_after"], labels=lab), t)
        elif t.template == "moisture":
            add("moisture_wet_basis", calc.moisture_wet_basis(
                v["mass_wet"], v["mass_dry"], labels=lab), t)
        elif t.template == "moisture_reading":
            add("moisture_wet_basis", v["moisture"], t)
        elif t.template == "compression":
            add("youngs_modulus", calc.youngs_modulus_from_stress_strain(
                v["max_stress"], v["strain"], labels=lab), t)
        elif t.template == "poisson":
            add("poisson_ratio", calc.poisson_ratio(
                v["length_before"], v["length_after"], v["thickness_before"],
                v["thickness_after"], labels=lab), t)
        elif t.template == "repose":
            add("repose_angle", v["angle"], t)
        elif t.template in ("sliding", "rolling", "drop"):
            for surface in dict.fromkeys(t.text["surface"]):
                s = t.select("surface", surface)
                sv, sl = s.values, s.labels()
                if t.template == "sliding":
                    add_pair(surface, "static_friction", calc.static_friction(
                        sv["angle"], labels=sl), s)
                elif t.template == "rolling":
                    add_pair(surface, "rolling_friction", calc.rolling_friction_incline(
                        sv["ramp_length"], sv["ramp_angle"], sv["roll_distance"], labels=sl), s)
                else:
                    add_pair(surface, "restitution", calc.restitution_from_heights(
                        sv["drop_height"], sv["rebound_height"], labels=sl), s)
        else:  # pragma: no cover - io.TEMPLATES and this dispatch are kept in step
            raise MeasurementError(f"{t.path}: template {t.template!r} has no analysis")

    per_seed = {q: np.concatenate(vs) for q, vs in per.items()}
    quantities = {q: summarize(x, name=q, unit=QUANTITY_UNITS[q]) for q, x in per_seed.items()}
    if "youngs_modulus" in quantities and "poisson_ratio" in quantities:
        quantities["shear_modulus"] = _shear_summary(
            quantities["youngs_modulus"], quantities["poisson_ratio"])
        sources["shear_modulus"] = sources["youngs_modulus"] + sources["poisson_ratio"]
    pairs: dict[str, dict[str, Summary]] = {}
    for (surface, q), vs in pair_vals.items():
        pairs.setdefault(surface, {})[q] = summarize(
            np.concatenate(vs), name=f"{name}-{surface} {q}", unit="1")
    files = [{"path": str(t.path), "sha256": t.sha256, "template": t.template, "rows": t.n_rows}
             for t in tables]
    return MeasuredProperties(name, quantities, pairs, per_seed, sources, files)


def collect_csv_files(paths: Iterable[str | os.PathLike]) -> list[Path]:
    """Expand folders to their ``*.csv`` files (sorted); keep files as given."""
    out: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            found = sorted(p.glob("*.csv"))
            if not found:
                raise MeasurementError(f"{p}: folder holds no .csv files")
            out.extend(found)
        elif p.is_file():
            out.append(p)
        else:
            raise MeasurementError(f"{p}: no such file or folder")
    return out


def measure_properties(paths: Iterable[str | os.PathLike], *, name: str = "seed"
                       ) -> MeasuredProperties:
    """Read every CSV under ``paths`` (files or folders) and summarise the properties."""
    return analyse_tables([read_measurements(p) for p in collect_csv_files(paths)], name=name)
