"""Lifted-cylinder benchmarks (slow; not part of the test suite). Run with ``nice``:

    .venv/bin/python benchmarks/bench_experiments.py quick-vs-full   # stiffness effect
    .venv/bin/python benchmarks/bench_experiments.py sensitivity     # count, lift speed, rolling model
    .venv/bin/python benchmarks/bench_experiments.py table6          # seed 002 Table 6 runs (alpha1)

Each line printed is one run: angle from the particle profiles (mean +- SD over 8 flanks),
the silhouette angle, pile height, wall time and particle-steps/s; ``--profile`` picks the run
profile for ``sensitivity`` and ``table6`` (default quick). Nothing is tuned to hit the
published numbers: the material data are seed 002 Table 4 and the factors Table 6.
"""

from __future__ import annotations

import argparse
import json

import demcal as dc
from demcal.experiments import lifted_cylinder as lc

SEED = dc.Material("rapeseed", density=1058.0, youngs_modulus=52e6, poisson_ratio=0.25)
AL = dc.Material("aluminium", density=2780.0, youngs_modulus=26e9, poisson_ratio=0.33)
E_AL, MU_AL = 0.35, 0.38  # seed-aluminium restitution and static friction, Table 4
# run: (X1 e_pp, X2 mu_s pp, X3 mu_r pp, X4 mu_r pw, published alpha1 deg), Table 6
TABLE6 = {25: (0.35, 0.35, 0.0155, 0.0155, 19.49),  # mean of the 5 centre runs 25-29
          5: (0.35, 0.35, 0.001, 0.001, 11.37), 8: (0.35, 0.35, 0.03, 0.03, 25.27),
          13: (0.35, 0.1, 0.001, 0.0155, 11.31), 16: (0.35, 0.6, 0.03, 0.0155, 25.69),
          21: (0.35, 0.1, 0.0155, 0.001, 12.02), 24: (0.35, 0.6, 0.0155, 0.03, 25.59)}


def one(x1, x2, x3, x4, *, count=5000, tube_height=0.15, lift_speed=0.01, profile="quick",
        rolling_model="standard", seed=0):
    r = lc.run(SEED, AL, particle_particle=dict(restitution=x1, static_friction=x2, rolling_friction=x3),
               particle_wall=dict(restitution=E_AL, static_friction=MU_AL, rolling_friction=x4),
               params=lc.LiftedCylinder(count=count, tube_height=tube_height, lift_speed=lift_speed),
               profile=profile, rolling_model=rolling_model, seed=seed)
    t = r.timings
    row = dict(angle=r.responses["angle_deg"], sd=r.uncertainty["angle_deg"],
               silhouette=r.responses["angle_silhouette_deg"], height_mm=1e3 * r.responses["pile_height_m"],
               column_mm=1e3 * r.details["column_height_m"], wall_s=t["wall_time_s"],
               psps=t["particle_steps_per_s"], flags=r.flags)
    print(json.dumps(row), flush=True)
    return row


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=["quick-vs-full", "sensitivity", "table6"])
    ap.add_argument("--profile", default="quick")
    a = ap.parse_args()
    c = TABLE6[25][:4]
    if a.what == "quick-vs-full":
        for prof in ("quick", "full"):
            print(prof, end=" ")
            one(*c, profile=prof)
    elif a.what == "sensitivity":
        for count, tube in ((1500, 0.1), (3700, 0.1), (5000, 0.15)):
            print(f"count={count}", end=" ")
            one(*c, count=count, tube_height=tube, profile=a.profile)
        for v in (0.005, 0.02):
            print(f"lift={v}", end=" ")
            one(*c, lift_speed=v, profile=a.profile)
        for model in ("epsd", "none"):
            print(f"rolling={model}", end=" ")
            one(*c, rolling_model=model, profile=a.profile)
    else:
        for run, (x1, x2, x3, x4, pub) in TABLE6.items():
            print(f"run {run} published {pub}", end=" ")
            one(x1, x2, x3, x4, profile=a.profile)


if __name__ == "__main__":
    main()
