"""Bundled examples, run by ``demcal example NAME --output DIR`` (``make run``).

``rapeseed-pile`` (issue 2 §5): 5 000 rapeseed spheres, d = 1.96 +- 0.12 mm (Table 4 of seed
002: rho = 1058 kg/m^3, E = 52 MPa, nu = 0.25), settled in a hollow cylinder of 19 mm inner
(25 mm outer) diameter on an aluminium plate, the cylinder lifted at 0.01 m/s until the pile
is free, the pile left to come to rest; the angle is measured from the particle positions
(4 planes, 8 flanks) and from a rendered side silhouette through the photo pipeline. Written
to the output folder: ``pile_seed0.png`` (side view with the fitted lines), ``result.json``
(all numbers), ``summary.txt``, ``final_state.npz`` and ``pile_seed0.vtp`` (ParaView).

Profile: ``quick`` by default (particle Young's modulus x0.1, so a ~3.2x larger time step;
everything else as above), so that ``make run`` takes minutes on 2 cores; set the environment
variable ``DEMCAL_EXAMPLE_PROFILE=full`` for the published stiffness. The profile that ran is
written in every output file. The tube is 150 mm tall, not seed 002's 100 mm: 5 000 spheres
of this size settle into a ~125 mm column (examples/rapeseed_pile/README.md).
"""

from __future__ import annotations

import os

from demcal.core.errors import bad_value

__all__ = ["EXAMPLES", "rapeseed_pile", "run_example"]


def rapeseed_pile(output: str, *, profile: str = "quick", count: int = 5000,
                  tube_height: float = 0.15, threads: int | None = None, seed: int = 0):
    """Run the bundled rapeseed lifted-cylinder example; returns the experiment Result."""
    import demcal as dc
    from demcal.engine.output import write_npz
    from demcal.experiments import lifted_cylinder as lc

    rapeseed = dc.Material("rapeseed", density=1058.0, youngs_modulus=52e6, poisson_ratio=0.25)
    aluminium = dc.Material("aluminium", density=2780.0, youngs_modulus=26e9, poisson_ratio=0.33)
    params = lc.LiftedCylinder(count=count, tube_height=tube_height)
    os.makedirs(output, exist_ok=True)
    print(f"rapeseed-pile: {count} spheres, tube {params.inner_diameter * 1e3:.0f} mm ID x "
          f"{tube_height * 1e3:.0f} mm, lift {params.lift_speed} m/s, profile '{profile}' ...",
          flush=True)
    res = lc.run(rapeseed, aluminium,
                 particle_particle=dict(restitution=0.35, static_friction=0.35, rolling_friction=0.0155),
                 particle_wall=dict(restitution=0.35, static_friction=0.38, rolling_friction=0.016),
                 params=params, profile=profile, seed=seed, threads=threads, output_dir=output,
                 vtk=True)
    st = res.state
    write_npz(os.path.join(output, "final_state.npz"), time=st.time, positions=st.positions,
              radii=st.radii, velocities=st.velocities)
    res.save_json(os.path.join(output, "result.json"))
    d, t = res.details, res.timings
    lines = [
        "demcal example rapeseed-pile",
        f"profile: {profile} (particle stiffness x{res.parameters['profile']['stiffness_factor']:g};"
        " set DEMCAL_EXAMPLE_PROFILE=full for the published stiffness)",
        f"particles: {count} generated, {d.get('particles_lost', 0)} rolled off the plate",
        f"settled column: {d['column_height_m'] * 1e3:.1f} mm (H/D = {d['column_aspect_H_over_D']:.2f})",
        f"lift: {d['lift_time_s']:.3f} s at {d['lift_speed_m_s']} m/s, pile free with the rim at "
        f"{d['rim_height_at_free_m'] * 1e3:.1f} mm; relax {d['relax_time_s']:.3f} s, at rest: {d['at_rest']}",
        f"pile height: {res.responses['pile_height_m'] * 1e3:.1f} mm",
        f"angle of repose (particle profiles, 8 flanks): {res.responses['angle_deg']:.2f} "
        f"+- {res.uncertainty['angle_deg']:.2f} deg",
        f"angle of repose (side silhouette, photo pipeline): {res.responses['angle_silhouette_deg']:.2f} deg",
        f"flags: {'; '.join(res.flags) if res.flags else 'none'}",
        f"time step {t['time_step_s']:.3g} s, {t['steps']} steps, {t['simulated_time_s']:.3f} s simulated",
        f"wall time {t['wall_time_s']:.0f} s, {t['particle_steps_per_s']:.3g} particle-steps/s",
    ]
    text = "\n".join(lines) + "\n"
    with open(os.path.join(output, "summary.txt"), "w", encoding="utf-8") as fh:
        fh.write(text)
    print(text, end="")
    return res


EXAMPLES = {"rapeseed-pile": rapeseed_pile}


def run_example(name: str, output: str):
    """Run bundled example ``name`` writing into ``output`` (profile from DEMCAL_EXAMPLE_PROFILE)."""
    if name not in EXAMPLES:
        raise bad_value("example", name, f"one of {sorted(EXAMPLES)}")
    profile = os.environ.get("DEMCAL_EXAMPLE_PROFILE", "quick")
    if profile not in ("quick", "full"):
        raise bad_value("DEMCAL_EXAMPLE_PROFILE", profile, "'quick' or 'full'")
    return EXAMPLES[name](output, profile=profile)
