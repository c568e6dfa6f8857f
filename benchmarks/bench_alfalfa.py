"""Seed 001 (coated alfalfa): the powder's scale factor made visible, and what a 7-sphere seed costs.

``scaling``: the same bulk mass of coating powder poured through the same small funnel at scale
factors k = 4, 6, 8 of an assumed 0.25 mm real grain (demcal.particles.scaling.powder_scaling:
d k, E k, surface energy k — adhesion ~ R^2, the paper's Eq. 6 — with gamma = 0.162 J/m^2 at
k = 6, the paper's calibrated value). Printed per k: grains, angle of repose (silhouette and
profiles), steps, wall time. The grain count falls as k^-3, the time step grows as k^0.5.

``clumps``: N alfalfa seeds settled in the same box, (a) as spheres of the seed's volume-equivalent
diameter, (b) as the 7-sphere kidney template fitted to 2.356 x 1.390 x 1.071 mm; both start
from the same jittered lattice, settle for ``--settle`` simulated seconds (untimed), then
``--steps`` steps are timed. Both use the same time step (the clump's sub-sphere Rayleigh
step). Configurations interleaved, ``--repeats`` each; printed: body-steps/s, row-steps/s,
contacts per body, the clump/sphere ratio of the medians.

    python benchmarks/bench_alfalfa.py clumps --n 300 --steps 2000 --repeats 3
    python benchmarks/bench_alfalfa.py scaling --mass 0.66e-3
    python benchmarks/bench_alfalfa.py scaling --setup quick --mass 3.2e-3 --time-max 1.6 \
        --rolling standard_limited --gamma6 0.00928 --mu-s 0.8 --mu-r 0.0762 --mu-r-wall 0.278 --factors 8
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import demcal as dc  # noqa: E402
from demcal.experiments import Profile, funnel  # noqa: E402
from demcal.particles.scaling import powder_scaling  # noqa: E402
from demcal.particles.seed_shape import fit_seed_template  # noqa: E402
from demcal.particles.shapes import random_orientations  # noqa: E402

STEEL = dc.Material("steel", density=7850.0, youngs_modulus=2.1e11, poisson_ratio=0.3)
SEED = dc.Material("alfalfa", density=1200.0, youngs_modulus=2.8e5, poisson_ratio=0.4)  # 28 MPa x 0.01
DIMS = (2.356e-3, 1.390e-3, 1.071e-3)  # iiste JBAH 43338, 7.98 % d.b.
D_REAL, E_REAL, GAMMA_6 = 0.25e-3, 7.78e7, 0.162


#: the pour set-ups: "small" the 0.66 g funnel of 2026-12-15; "quick" examples/alfalfa/powder.toml's
#: quick heap (16 -> 12 mm nozzle 22 mm above a 30 mm disc, 3.2 g in 0.8 s)
SETUPS = {
    "small": dict(fill_time=0.3, top_diameter=0.03, outlet_diameter=0.010, cone_height=0.02, outlet_height=0.02,
                  base_diameter=0.04),
    "quick": dict(fill_time=0.8, top_diameter=0.016, outlet_diameter=0.012, cone_height=0.004, outlet_height=0.022,
                  base_diameter=0.03, rest_speed=5e-3, clog_window=0.1),
}


def scaling(args) -> list[dict]:
    out = []
    for k in args.factors:
        s = powder_scaling(k, diameter=D_REAL, youngs_modulus=E_REAL, surface_energy=args.gamma6 / 6,
                           density=1500.0, poisson_ratio=0.296)
        powder = dc.Material("powder", density=1500.0, youngs_modulus=s["youngs_modulus"], poisson_ratio=0.296)
        t0 = time.perf_counter()
        r = funnel.run(powder, STEEL, particle_particle=dict(restitution=0.15, static_friction=args.mu_s,
                                                             rolling_friction=args.mu_r,
                                                             surface_energy=s["surface_energy"]),
                       particle_wall=dict(restitution=0.15, static_friction=0.72, rolling_friction=args.mu_r_wall),
                       params=funnel.Funnel(mass=args.mass, mean_diameter=s["diameter"],
                                            std_diameter=0.03 * s["diameter"], time_max=args.time_max,
                                            **SETUPS[args.setup]),
                       profile=Profile("bench", stiffness_factor=args.stiffness), rolling_model=args.rolling,
                       seed=args.seed, threads=1)
        row = {"factor": k, "diameter_mm": s["diameter"] * 1e3, "surface_energy_J_m2": s["surface_energy"],
               "youngs_modulus_Pa": s["youngs_modulus"], "grains": r.details["particles_generated"],
               "angle_silhouette_deg": r.responses["angle_silhouette_deg"], "angle_deg": r.responses["angle_deg"],
               "pile_height_mm": r.responses["pile_height_m"] * 1e3, "steps": r.timings["steps"],
               "time_step_s": r.timings["time_step_s"], "wall_s": time.perf_counter() - t0, "flags": r.flags}
        print(f"x{k:g}: d {row['diameter_mm']:.2f} mm, gamma {row['surface_energy_J_m2']:.3f} J/m^2, "
              f"{row['grains']} grains, silhouette {row['angle_silhouette_deg']:.2f} deg, profiles "
              f"{row['angle_deg']:.2f} deg, height {row['pile_height_mm']:.1f} mm, {row['steps']} steps, "
              f"{row['wall_s']:.0f} s wall; flags: {'; '.join(r.flags)[:200] or 'none'}", flush=True)
        out.append(row)
    return out


def _lattice(n: int, pitch: float):
    side = int(math.ceil(math.sqrt(n / 4)))
    k = np.arange(n)
    pts = np.column_stack([k % side, (k // side) % side, k // (side * side)]).astype(float) * pitch + 0.5 * pitch
    return pts, side * pitch


def clump_run(kind: str, n: int, settle: float, steps: int, seed: int = 0) -> dict:
    tpl = fit_seed_template(*DIMS, count=7, outline="kidney").template
    props = tpl.mass_properties(SEED.density)
    reach = float(np.max(np.linalg.norm(props.offsets, axis=1) + props.radii))
    r_eq = (3 * props.volume / (4 * math.pi)) ** (1 / 3)
    pos, width = _lattice(n, 2.1 * reach)
    pos[:, :2] += np.random.default_rng(seed + 1).uniform(-0.02, 0.02, (n, 2)) * reach
    s = dc.Scene()
    s.interaction(SEED, SEED, restitution=0.19, static_friction=0.67, rolling_friction=0.1)
    s.interaction(SEED, STEEL, restitution=0.5, static_friction=0.3, rolling_friction=0.1)
    s.add_box((0, 0, 0), (width, width, 10 * width), STEEL)
    if kind == "spheres":
        s.add_spheres(pos, np.full(n, r_eq), SEED)
    else:
        s.add_clumps(tpl, pos, SEED, orientations=random_orientations(n, np.random.default_rng(seed)))
    from demcal.contact.timestep import rayleigh_time_step

    dt = 0.2 * rayleigh_time_step(float(props.radii.min()), SEED.density, SEED.shear_modulus, SEED.poisson_ratio)
    sim = dc.Simulation(s, time_step=dt, threads=1)
    sim.run(duration=settle)
    t0 = time.perf_counter()
    sim.run(steps=steps)
    wall = time.perf_counter() - t0
    st = sim.state()
    body_contacts = (float(np.sum(st.contacts)) / n)  # contacts per body (clump rows summed)
    return {"kind": kind, "n": n, "rows": st.count, "steps": steps, "wall_s": wall,
            "body_steps_per_s": n * steps / wall, "row_steps_per_s": st.count * steps / wall,
            "contacts_per_body": body_contacts, "time_step_s": dt,
            "rms_speed_m_s": float(np.sqrt(np.mean(np.sum(st.velocities ** 2, axis=1))))}


def clumps(args) -> dict:
    clump_run("spheres", 20, 1e-4, 5)
    clump_run("clumps", 20, 1e-4, 5)  # compile outside the timings
    runs = []
    for rep in range(args.repeats):
        for kind in ("spheres", "clumps"):
            r = clump_run(kind, args.n, args.settle, args.steps)
            r["repeat"] = rep
            runs.append(r)
            print(f"{kind:8s} repeat {rep}: {r['body_steps_per_s'] / 1e6:.3f} M body-steps/s, "
                  f"{r['row_steps_per_s'] / 1e6:.3f} M row-steps/s ({r['rows']} rows, "
                  f"{r['contacts_per_body']:.2f} contacts/body, rms {r['rms_speed_m_s']:.3g} m/s)", flush=True)
    med = {k: {m: statistics.median(x[m] for x in runs if x["kind"] == k)
               for m in ("body_steps_per_s", "row_steps_per_s", "contacts_per_body")} for k in ("spheres", "clumps")}
    ratio = med["clumps"]["body_steps_per_s"] / med["spheres"]["body_steps_per_s"]
    print(f"median: spheres {med['spheres']['body_steps_per_s'] / 1e6:.3f} M, 7-sphere clumps "
          f"{med['clumps']['body_steps_per_s'] / 1e6:.3f} M body-steps/s: clump / sphere = {ratio:.3f} "
          f"(a seed costs {1 / ratio:.2f} spheres); contacts/body {med['spheres']['contacts_per_body']:.2f} vs "
          f"{med['clumps']['contacts_per_body']:.2f}")
    return {"runs": runs, "median": med, "clump_over_sphere": ratio}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    a1 = sub.add_parser("scaling", help="powder pile angle at scale factors 4, 6, 8")
    a1.add_argument("--factors", type=float, nargs="+", default=[4.0, 6.0, 8.0])
    a1.add_argument("--mass", type=float, default=0.66e-3, help="powder poured (kg), the same at every factor")
    a1.add_argument("--stiffness", type=float, default=0.1, help="profile stiffness factor")
    a1.add_argument("--time-max", type=float, default=2.5, help="simulated-time limit of a pile (s)")
    a1.add_argument("--seed", type=int, default=0)
    a1.add_argument("--setup", choices=sorted(SETUPS), default="small", help="the pour (SETUPS)")
    a1.add_argument("--rolling", default="standard", help="rolling model (standard_limited: a heap that rests)")
    a1.add_argument("--gamma6", type=float, default=GAMMA_6, help="powder surface energy at x6 (J/m^2)")
    a1.add_argument("--mu-s", type=float, default=0.887, help="powder-powder static friction")
    a1.add_argument("--mu-r", type=float, default=0.319, help="powder-powder rolling friction")
    a1.add_argument("--mu-r-wall", type=float, default=0.29, help="powder-steel rolling friction")
    a2 = sub.add_parser("clumps", help="7-sphere seeds vs spheres, same bodies, same box")
    a2.add_argument("--n", type=int, default=300)
    a2.add_argument("--settle", type=float, default=0.15, help="untimed settling (simulated s)")
    a2.add_argument("--steps", type=int, default=2000)
    a2.add_argument("--repeats", type=int, default=3)
    for a in (a1, a2):
        a.add_argument("--json", type=Path, help="write the results here")
    args = ap.parse_args(argv)
    res = scaling(args) if args.cmd == "scaling" else clumps(args)
    if args.json:
        args.json.write_text(json.dumps(res, indent=2, default=str))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
