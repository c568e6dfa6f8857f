"""Seed-metering benchmark (slow; not part of the test suite): Pak Choi seeds (seed 000's
measured properties and calibrated seed-seed friction) through the horizontal cell disc.
Run with ``nice`` in the background:

    .venv/bin/python benchmarks/bench_metering.py                      # 800 seeds, 18 s, quick
    .venv/bin/python benchmarks/bench_metering.py --sim-time 0.5       # a short speed sample
    .venv/bin/python benchmarks/bench_metering.py --seeds 300 --box-length 16mm --box-width 12mm \
        --cells 36 --sim-time 0                                        # count 36 cells

``--device wheel``: rapeseed (seed 002: Table 4 materials, its calibrated seed-seed pair) through
:class:`demcal.experiments.metering.wheel.SeedWheel` (aluminium hopper, acrylic wheel, HDPE
board), compared with its Table 8 bench and simulation at ``--speed`` (10-30 r/min).

One JSON line: wall time (s), steps, particle-steps/s, the load average before/after (the
host is shared), the cell-count rates with Wilson 95 % intervals, the ISO 7256-1 indices,
and seed 000's published simulation (85.33 / 8.17 / 6.5 %) and bench (84.67 / 8.5 / 6.83 %)
with the relative errors (Eq. 15). Nothing is tuned: the device's dimensions are the
documented assumptions of :class:`demcal.experiments.metering.CellDisc`, the seed-nylon
pair is taken equal to the measured seed-PLA pair (the paper's Table 8 values are not in
its text), nylon's elastic data are handbook values.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import demcal as dc
from demcal.experiments import Profile, metering
from demcal.measurements.units import parse_quantity
from demcal.workflow.validation import relative_error_percent

SEED = dc.Material("Pak Choi", density=1082.0, youngs_modulus=45.6e6, poisson_ratio=0.342)
PLA = dc.Material("PLA", density=1240.0, youngs_modulus=3.5e9, poisson_ratio=0.35)
NYLON = dc.Material("nylon", density=1150.0, youngs_modulus=2.7e9, poisson_ratio=0.39)
PP = dict(restitution=0.297, static_friction=0.486, rolling_friction=0.104)  # calibrated mu_s, mu_r
PW = dict(restitution=0.473, static_friction=0.46, rolling_friction=0.163)   # measured on PLA
PUBLISHED = {"simulation": dict(qualified_rate=85.33, multiple_rate=8.17, missed_rate=6.5),
             "bench": dict(qualified_rate=84.67, multiple_rate=8.5, missed_rate=6.83)}
# seed 002 (rapeseed): Table 4 materials, the seed-part pairs of the rapeseed example, Table 8
RAPESEED = dc.Material("rapeseed", density=1058, youngs_modulus=52e6, poisson_ratio=0.25)
WHEEL_PARTS = {"hopper": dc.Material("aluminium alloy", density=2780, youngs_modulus=26e9, poisson_ratio=0.33),
               "wheel": dc.Material("acrylic", density=1385, youngs_modulus=160e6, poisson_ratio=0.40),
               "board": dc.Material("HDPE", density=945, youngs_modulus=7.2e9, poisson_ratio=0.46)}
WHEEL_PAIRS = {"particle_particle": dict(restitution=0.35, static_friction=0.377, rolling_friction=0.017),
               "particle_hopper": dict(restitution=0.35, static_friction=0.38, rolling_friction=0.016),
               "particle_wheel": dict(restitution=0.39, static_friction=0.36, rolling_friction=0.011),
               "particle_board": dict(restitution=0.55, static_friction=0.43, rolling_friction=0.019)}
TABLE8 = {10: ((95.32, 2.39, 2.29), (95.46, 2.33, 2.21)), 15: ((96.53, 1.57, 1.90), (96.72, 1.46, 1.82)),
          20: ((98.22, 0.80, 0.98), (98.35, 0.74, 0.91)), 25: ((94.23, 2.02, 3.75), (94.36, 1.91, 3.73)),
          30: ((89.99, 0.68, 9.33), (90.12, 0.65, 9.23))}   # (bench, sim): qualified, multiple, missed %


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--device", default="disc", choices=("disc", "wheel"))
    ap.add_argument("--seeds", type=int, default=None, help="seeds (default: 800 disc, 450 wheel)")
    ap.add_argument("--sim-time", type=float, default=18.0, help="simulated s (0: until --cells are counted)")
    ap.add_argument("--cells", type=int, default=200, help="cells to count")
    ap.add_argument("--speed", type=float, default=30.0, help="disc speed, r/min")
    ap.add_argument("--stiffness", type=float, default=0.01, help="profile stiffness factor (quick: 0.01)")
    ap.add_argument("--box-length", default="24mm")
    ap.add_argument("--box-width", default="16mm")
    ap.add_argument("--settle", type=float, default=0.5, help="settling time before the disc turns, s")
    ap.add_argument("--brush-gap", default="0.5mm", help="gap under the bristle tips")
    ap.add_argument("--brush", default="bristles", choices=("bristles", "rigid"),
                    help="compliant bristle flaps (default) or the rigid rows")
    ap.add_argument("--skin", type=float, default=None,
                    help="neighbour skin / largest seed radius (default: the meter's skin_factor)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--output-dir", default=None)
    ap.add_argument("--target-min", type=float, default=None,
                    help="print the wall time against this target (min) with a verdict (the issue's 5 min)")
    a = ap.parse_args(argv)
    if a.seeds is None:
        a.seeds = 450 if a.device == "wheel" else 800
    load0 = os.getloadavg()
    t0, c0 = time.perf_counter(), time.process_time()
    prof = Profile("quick" if a.stiffness == 0.01 else "custom", stiffness_factor=a.stiffness)
    published = PUBLISHED
    if a.device == "wheel":
        from demcal.experiments.metering import wheel

        p = wheel.SeedWheel(seed_count=a.seeds, speed_rpm=a.speed, cells_to_count=a.cells,
                            time_max=a.sim_time or None, settle_time=a.settle)
        r = wheel.run(RAPESEED, *WHEEL_PARTS.values(), **WHEEL_PAIRS, params=p, profile=prof, seed=a.seed,
                      threads=a.threads, output_dir=a.output_dir)
        keys = ("qualified_rate", "multiple_rate", "missed_rate")
        bench, sim = TABLE8.get(int(a.speed), (None, None))
        published = {"simulation": dict(zip(keys, sim, strict=True)) if sim else {},
                     "bench": dict(zip(keys, bench, strict=True)) if bench else {}}
    else:
        p = metering.CellDisc(seed_count=a.seeds, speed_rpm=a.speed, cells_to_count=a.cells,
                              time_max=a.sim_time or None, box_length=parse_quantity(a.box_length, "length"),
                              box_width=parse_quantity(a.box_width, "length"), settle_time=a.settle,
                              brush_gap=parse_quantity(a.brush_gap, "length"), brush_model=a.brush,
                              **({} if a.skin is None else {"skin_factor": a.skin}))
        r = metering.run(SEED, PLA, brush=NYLON, particle_particle=PP, particle_wall=PW, params=p, profile=prof,
                         seed=a.seed, threads=a.threads, output_dir=a.output_dir)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    out = {"device": a.device, "seeds": a.seeds, "speed_rpm": a.speed, "stiffness_factor": a.stiffness,
           "wall_s": wall, "cpu_s": cpu,
           "particle_steps_per_cpu_s": r.timings["particle_steps"] / cpu if cpu > 0 else None,
           "load_avg_before": load0, "load_avg_after": os.getloadavg(), "timings": r.timings,
           "responses": r.responses, "flags": r.flags,
           "cells_counted": r.details["cells_counted"], "counts": r.details["counts"],
           "intervals_95": r.details.get("cell_rates", {}).get("intervals_95"),
           "seeds_released": r.details["seeds_released"], "seeds_lost": r.details["seeds_lost"],
           "driving_torque_Nm": r.details.get("driving_torque_Nm"),
           "driving_torque_sd_Nm": r.details.get("driving_torque_sd_Nm"), "brush": r.details.get("brush"),
           "published": published,
           "relative_error_vs_bench_percent": {k: relative_error_percent(r.responses[k], v)
                                               for k, v in published["bench"].items()},
           "pictures": r.pictures}
    print(json.dumps(out, default=float), flush=True)
    if a.target_min is not None:
        ok = wall <= 60 * a.target_min
        print(f"wall time {wall:.0f} s = {wall / 60:.2f} min for {r.timings['simulated_time_s']:.2f} s simulated, "
              f"{a.seeds} seeds, {a.threads} thread(s), {r.timings['particle_steps'] / wall:,.0f} particle-steps/s; "
              f"target <= {a.target_min:g} min: {'WITHIN' if ok else 'OUTSIDE'} (load average before "
              f"{load0[0]:.1f}, after {os.getloadavg()[0]:.1f})", flush=True)
    return out


if __name__ == "__main__":
    main()
