"""Pile protocol benchmarks (issue 15 §2): cross-code lifted cylinder, Zhou et al. 2002, pile size.

    python benchmarks/bench_pile_protocol.py zhou                       # Table 6: EDEM, Zhou 2002, demcal
    python benchmarks/bench_pile_protocol.py crosscode --codes lammps,standard_limited,epsd_k \\
        --points 25,8,21 --lift-speed 0.01 --count 2000 --stiffness-factor 0.01
    python benchmarks/bench_pile_protocol.py size --masses 1,3,10      # profile vs silhouette vs pile size
    python benchmarks/bench_pile_protocol.py deck --count 2000 --out /tmp/deck   # write the LAMMPS deck only
    python benchmarks/bench_pile_protocol.py probe                      # static tube forces, both codes
    python benchmarks/bench_pile_protocol.py few --codes standard_limited,epsd_k --points 8   # few spheres

Run with ``nice``; each run prints one JSON line (angle from 8 flank profiles +- SD, silhouette
angle, height, particles lost, wall time, the command's settings).

**crosscode** runs the same lifted-cylinder deck in demcal (``demcal.experiments.lifted_cylinder``
with the rolling model named) and in LAMMPS GRANULAR (the deck written here): the same radii and
start positions (demcal's own fill, written to a LAMMPS data file), the same tube (inner and
outer shell with their end rings and the bottom annulus, moving together; ``tube_lines``), plate,
domain, time step, contact law (Hertz with EDEM's restitution damping, Mindlin tangential with
EDEM's tangential damping), the same settle / lift / relax criteria (rms speed of the total
kinetic energy < 2 mm/s on three checks 0.01 s apart; lift until the rim is one largest diameter
above the highest sphere top) and the same measurement (demcal's ``measure_pile`` and
``measure_silhouette`` on LAMMPS's final positions). ``probe`` (static wall forces) and ``few``
(restitution, rolling, a collapsing tetrahedron, a 32-sphere heap) check the deck's pieces.
LAMMPS's rolling law is ``rolling sds`` (spring-dashpot-slider) with k_roll = 1000 N/m and
0.3 of critical damping (shared/bench/lammps/RESULTS.md); its torque cap is mu F_n R_eff with
R_eff = R_i R_j / (R_i + R_j) ~ R/2 between particles where EDEM type A uses R_i, so the deck
gives LAMMPS mu_r,pp = 2 x demcal's (at the wall R_eff = R_i: the same mu_r). demcal ``epsd_k``
is demcal's epsd (type C, relative rolling, cap mu_r R* F_n as LAMMPS) with LAMMPS's k_roll and
gamma_roll set per pair (rolling_stiffness, rolling_damping_coefficient) and LAMMPS's mu_r,pp:
the same law as the LAMMPS deck up to the two cap details of engine.kernels.rolling. Plain
``epsd`` keeps Ai et al.'s stiffness 2.25 k_n mu_r^2 R*^2. Nothing is tuned.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import demcal as dc  # noqa: E402
from demcal.core.errors import MeasurementError  # noqa: E402
from demcal.engine.simulation import ContactOptions  # noqa: E402
from demcal.experiments import _common as common  # noqa: E402
from demcal.experiments import funnel  # noqa: E402
from demcal.experiments import lifted_cylinder as lc  # noqa: E402
from demcal.experiments.pile import measure_pile, measure_silhouette, zhou2002_angle_deg  # noqa: E402

SEED = dc.Material("rapeseed", density=1058.0, youngs_modulus=52e6, poisson_ratio=0.25)
AL = dc.Material("aluminium", density=2780.0, youngs_modulus=26e9, poisson_ratio=0.33)
E_PP, E_AL, MU_AL = 0.35, 0.35, 0.38  # restitution pp (X1 centre) / pw and pw static friction, Table 4
TABLE6_CSV = HERE.parent / "tests/reference/seed002/table6_bbd.csv"
#: demcal's earlier Table 6 runs (benchmarks/README.md, 5 000 spheres, 150 mm tube, E x 0.1,
#: ``standard``, 0.01 m/s and 0.002 m/s): profiles (deg), None = no heap (no fittable flank)
DEMCAL_0P01 = {25: 6.84, 5: None, 8: 16.35, 13: None, 16: 20.03, 21: None, 24: 16.21}
DEMCAL_0P002 = {25: 20.70, 5: None, 8: 16.59, 16: 23.71, 24: 22.27}
K_ROLL = 1000.0  # N/m, LAMMPS rolling sds spring (RESULTS.md)
ZETA_ROLL = 0.3
SNAPSHOT_INTERVAL = 0.05  # s: positions saved this often during the lift (lift.dump, demcal lift_*.npz)


def table6() -> list[dict]:
    with open(TABLE6_CSV) as fh:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(fh)]


def point(run: int) -> tuple[float, float, float]:
    """(mu_s pp, mu_r pp, mu_r pw) of a Table 6 run."""
    r = next(r for r in table6() if int(r["Run"]) == run)
    return r["X2"], r["X3"], r["X4"]


# --------------------------------------------------------------------------------------------
# Zhou et al. 2002 beside EDEM and demcal


def bench_zhou(diameter=1.96e-3) -> None:
    rows = table6()
    dev_edem, dev_demcal = [], []
    for r in rows:
        run = int(r["Run"])
        z = zhou2002_angle_deg(r["X2"], MU_AL, r["X3"], r["X4"], diameter)
        dev_edem.append(z - r["alpha1"])
        row = dict(run=run, mu_s_pp=r["X2"], mu_r_pp=r["X3"], mu_r_pw=r["X4"], edem_alpha1=r["alpha1"],
                   zhou2002=round(z, 2), zhou_minus_edem=round(z - r["alpha1"], 2),
                   demcal_0p01=DEMCAL_0P01.get(run, "not run"), demcal_0p002=DEMCAL_0P002.get(run, "not run"))
        for key in ("demcal_0p01", "demcal_0p002"):
            v = row[key]
            if isinstance(v, float):
                dev_demcal.append((key, v - z))
        print(json.dumps(row), flush=True)
    summary = dict(mean_zhou_minus_edem=round(float(np.mean(dev_edem)), 2),
                   sd_zhou_minus_edem=round(float(np.std(dev_edem, ddof=1)), 2), n=len(dev_edem))
    for key in ("demcal_0p01", "demcal_0p002"):
        d = [v for k, v in dev_demcal if k == key]
        summary[f"mean_{key}_minus_zhou"] = round(float(np.mean(d)), 2) if d else None
        summary[f"n_{key}"] = len(d)
    print(json.dumps(summary), flush=True)


# --------------------------------------------------------------------------------------------
# the lifted-cylinder deck, shared by both codes


def deck_params(count: int, tube_height: float, lift_speed: float) -> lc.LiftedCylinder:
    return lc.LiftedCylinder(count=count, tube_height=tube_height, lift_speed=lift_speed)


def demcal_start(p: lc.LiftedCylinder, mu_s, mu_r_pp, mu_r_pw, seed: int, stiffness_factor: float):
    """The radii, start positions and time step demcal's experiment uses for this deck."""
    prof = common.Profile("deck", stiffness_factor=stiffness_factor)
    pp = common.as_interaction("pp", dict(restitution=E_PP, static_friction=mu_s, rolling_friction=mu_r_pp))
    pw = common.as_interaction("pw", dict(restitution=E_AL, static_friction=MU_AL, rolling_friction=mu_r_pw))
    scene, _, _ = lc._build(p, SEED, AL, pp, pw, seed, prof)
    sim = dc.Simulation(scene, rolling_model="standard_limited", on_lost="remove", threads=1)
    st = sim.state()
    return st.positions.copy(), st.radii.copy(), float(sim.time_step)


def _estar(e1, n1, e2, n2):
    return 1.0 / ((1 - n1**2) / e1 + (1 - n2**2) / e2)


def _gstar(e1, n1, e2, n2):
    g1, g2 = e1 / (2 * (1 + n1)), e2 / (2 * (1 + n2))
    return 1.0 / ((2 - n1) / g1 + (2 - n2) / g2)


def wall_line(stiffness_factor: float) -> tuple[float, float]:
    """(E, nu) for LAMMPS's wall line: the material that gives the true particle-wall E* and G*."""
    E, nu = SEED.youngs_modulus * stiffness_factor, SEED.poisson_ratio
    Ew, nuw = AL.youngs_modulus, AL.poisson_ratio
    es_pw, gs_pw = _estar(E, nu, Ew, nuw), _gstar(E, nu, Ew, nuw)
    q = gs_pw / es_pw
    nu_line = (1.0 - 4.0 * q) / (1.0 - 2.0 * q)
    return 2.0 * (1.0 - nu_line**2) * es_pw, nu_line


def rolling_gammas(d_mean: float = 1.96e-3) -> tuple[float, float]:
    """sds rolling damping (N s/m), ZETA_ROLL of critical for two mean spheres / a sphere on a wall."""
    inertia = 0.1 * SEED.density * math.pi / 6 * d_mean**3 * d_mean**2
    return (ZETA_ROLL * math.sqrt(2 * K_ROLL * inertia) / (0.25 * d_mean),
            ZETA_ROLL * 2 * math.sqrt(K_ROLL * inertia) / (0.5 * d_mean))


def contact_lines(stiffness_factor, mu_s, mu_r_pp, mu_r_pw, *, mur_pp_factor=2.0, d_mean=1.96e-3) -> tuple[str, str]:
    """LAMMPS ``pair_coeff`` model text and wall model text of the deck (rolling sds, RESULTS.md)."""
    E, nu = SEED.youngs_modulus * stiffness_factor, SEED.poisson_ratio
    Ew, nuw = AL.youngs_modulus, AL.poisson_ratio
    e_line, nu_line = wall_line(stiffness_factor)
    xgt_pp = math.sqrt(4 * _gstar(E, nu, E, nu) / _estar(E, nu, E, nu))
    xgt_pw = math.sqrt(4 * _gstar(E, nu, Ew, nuw) / _estar(E, nu, Ew, nuw))
    g_pp, g_pw = rolling_gammas(d_mean)
    pair = (f"hertz/material {E:.10g} {E_PP:.10g} {nu:.10g} tangential mindlin NULL {xgt_pp:.10g} {mu_s:.10g} "
            f"damping coeff_restitution rolling sds {K_ROLL:.10g} {g_pp:.10g} {mur_pp_factor * mu_r_pp:.10g}")
    wall = (f"granular hertz/material {e_line:.10g} {E_AL:.10g} {nu_line:.10g} tangential mindlin NULL "
            f"{xgt_pw:.10g} {MU_AL:.10g} damping coeff_restitution rolling sds {K_ROLL:.10g} {g_pw:.10g} "
            f"{mu_r_pw:.10g}")
    return pair, wall


def tube_lines(ri: float, ro: float, height: float, wall: str, *, old: bool = False, inner_ring: bool = True) -> str:
    """LAMMPS regions and wall fixes of demcal's tube, lifted by the equal-style variable zlift.

    demcal's tube is three walls, each contact found by its own closest point: the inner and
    the outer cylinder shell (two-sided, closest point clamped to the shell: faces and both end
    rings) and the bottom annulus (two-sided: faces for ri <= r <= ro, its inner and outer edge
    rings beyond). In this LAMMPS build an open-ended cylinder region acts as such a two-sided
    shell with its end rings (``probe`` measures it), so each shell is one open cylinder; the
    annulus is the intersection of a closed 1 nm slab of radius ro with the outside of r = ri
    (faces and the outer ring) plus a 1 nm open cylinder at ri for its inner ring. Residual,
    stated: that ring also touches a grain under the rim within one radius of the inner edge,
    where demcal's annulus gives the face only (``probe``: "under rim near inner edge").
    ``inner_ring=False`` (code ``lammps_noring``, a diagnostic) leaves that ring region out: then
    the grain under the rim matches demcal, and a grain at the inner corner gets one ring (the
    inner shell's) where demcal's gets two; the pile angle's change bounds what the residual does.
    ``old=True`` writes the first deck's tube, one solid annulus as an intersection: LAMMPS's
    compound regions report contacts with the faces of their parts only, so a grain touching
    only the bottom inner edge feels nothing there and slips under the rim (the first cross-code
    runs lost 84 grains that way: squeezed between rim and plate, shot out at the outer edge).
    """
    mv = "move NULL NULL v_zlift units box"
    if old:
        return (f"region tubeout cylinder z 0 0 {ro:.10g} 0.0 {height:.10g} side in {mv}\n"
                f"region tubein cylinder z 0 0 {ri:.10g} -1.0 1.0 side out {mv}\n"
                "region free intersect 2 tubeout tubein side out units box\n"
                f"fix tube all wall/gran/region {wall} region free\n")
    eps = 1e-9  # m: thickness of the annulus slab and of its inner ring (both start at the rim height)
    return "\n".join([
        f"region shell_in cylinder z 0 0 {ri:.10g} 0.0 {height:.10g} side in open 1 open 2 {mv}",
        f"fix shell_in all wall/gran/region {wall} region shell_in",
        f"region shell_out cylinder z 0 0 {ro:.10g} 0.0 {height:.10g} side in open 1 open 2 {mv}",
        f"fix shell_out all wall/gran/region {wall} region shell_out",
        f"region rim_slab cylinder z 0 0 {ro:.10g} 0.0 {eps:.3g} side in {mv}",
        f"region rim_hole cylinder z 0 0 {ri:.10g} -1.0 1.0 side out {mv}",
        "region rim intersect 2 rim_slab rim_hole side out units box",
        f"fix rim all wall/gran/region {wall} region rim"]
        + ([f"region rim_ring cylinder z 0 0 {ri:.10g} 0.0 {eps:.3g} side in open 1 open 2 {mv}",
            f"fix rim_ring all wall/gran/region {wall} region rim_ring"] if inner_ring else [])) + "\n"


def lammps_deck(out: Path, p: lc.LiftedCylinder, mu_s, mu_r_pp, mu_r_pw, *, seed=0, stiffness_factor=0.1,
                mur_pp_factor=2.0, inner_ring=True, settle_only=False) -> dict:
    """Write ``data.pile`` and ``in.pile.lmp`` into ``out``; returns the deck's numbers."""
    out.mkdir(parents=True, exist_ok=True)
    pos, rad, dt = demcal_start(p, mu_s, mu_r_pp, mu_r_pw, seed, stiffness_factor)
    rho = SEED.density
    e_line, nu_line = wall_line(stiffness_factor)
    pair, wall = contact_lines(stiffness_factor, mu_s, mu_r_pp, mu_r_pw, mur_pp_factor=mur_pp_factor,
                               d_mean=p.mean_diameter)
    h = p.plate_half_size
    ztop = 4 * p.tube_height + 0.05
    n = len(rad)
    with open(out / "data.pile", "w") as fh:
        fh.write(f"demcal bench_pile_protocol deck\n\n{n} atoms\n1 atom types\n\n{-h:.10e} {h:.10e} xlo xhi\n"
                 f"{-h:.10e} {h:.10e} ylo yhi\n{-0.01:.10e} {ztop:.10e} zlo zhi\n\nAtoms # sphere\n\n")
        np.savetxt(fh, np.column_stack([np.arange(1, n + 1), np.ones(n), 2 * rad, np.full(n, rho), pos]),
                   fmt=["%d", "%d", "%.12e", "%.6f", "%.12e", "%.12e", "%.12e"])
    ri, ro = p.inner_diameter / 2, p.outer_diameter / 2
    check = max(1, int(round(p.check_interval / dt)))
    clearance = p.mean_diameter + 3 * p.std_diameter
    skin = 0.1 * 2 * float(rad.max())
    settle_chunks = int(math.ceil(p.settle_time_max / p.check_interval))
    relax_chunks = int(math.ceil(p.relax_time_max / p.check_interval))
    snap = max(1, int(round(SNAPSHOT_INTERVAL / dt)))  # lift.dump: positions every ~0.05 s of the lift
    text = f"""# generated by demcal benchmarks/bench_pile_protocol.py -- the lifted-cylinder deck of demcal
units        si
atom_style   sphere
atom_modify  map array
boundary     f f f
newton       on
comm_modify  vel yes
read_data    data.pile
neighbor     {skin:.10g} bin
neigh_modify delay 0 every 1 check yes
timestep     {dt:.12g}
pair_style   granular
pair_coeff   * * {pair}
fix          floor all wall/gran {wall} zplane 0.0 NULL
# the tube (see bench_pile_protocol.tube_lines): inner and outer shell with their end rings,
# and the bottom annulus, lifted by v_zlift
variable     zlift equal 0.0
{tube_lines(ri, ro, p.tube_height, wall, inner_ring=inner_ring)}fix          integ all nve/sphere
fix          grav all gravity 9.81 vector 0.0 0.0 -1.0
compute      ket all ke
compute      ker all erotate/sphere
# rest criterion as demcal's: the rms speed of the total (translational + rotational) kinetic
# energy (the first deck used the translation only, because grains that slipped through the
# tube's missing edge kept spinning at ~700 rad/s on the plate; see tube_lines)
variable     vrms equal sqrt(2.0*(c_ket+c_ker)/mass(all))
variable     vtra equal sqrt(2.0*c_ket/mass(all))
variable     vrot equal sqrt(2.0*c_ker/mass(all))
variable     top atom z+radius
compute      topmax all reduce max v_top
thermo_style custom step time atoms v_vrms v_vtra v_vrot c_topmax v_zlift cpu
thermo_modify lost ignore norm no flush yes
thermo       {10 * check}
# ---- 1) settle: rms speed < {p.rest_speed:g} m/s on 3 checks {p.check_interval:g} s apart
variable     nq equal 0
variable     ks loop {settle_chunks}
label        settle
run          {check} post no
if "${{vrms}} < {p.rest_speed:.6g}" then "variable nq equal $(v_nq+1)" else "variable nq equal 0"
if "${{nq}} >= 3" then "jump SELF settled"
next         ks
jump         SELF settle
label        settled
variable     coltop equal $(c_topmax)
print        "DECK settled t $(time:%.5f) column_top $(v_coltop:%.6e) vrms $(v_vrms:%.4e)"
write_dump   all custom settled.dump id radius x y z modify format float %.12e
{"quit" if settle_only else ""}
dump         lift all custom {snap} lift.dump id radius x y z
dump_modify  lift format float %.9e
# ---- 2) lift at {p.lift_speed:g} m/s until the rim is {clearance * 1e3:.3f} mm above the highest sphere top
variable     t0 equal $(time)
variable     zlift equal {p.lift_speed:.10g}*(time-v_t0)
variable     kl loop $(ceil(((v_coltop+{clearance:.10g})/{p.lift_speed:.10g}+0.05)/{p.check_interval:.10g}))
label        lift
run          {check} post no
if "$(v_zlift) >= $(c_topmax+{clearance:.10g})" then "jump SELF lifted"
next         kl
jump         SELF lift
label        lifted
variable     zstop equal $(v_zlift)
variable     zlift equal v_zstop
print        "DECK lifted t $(time:%.5f) rim $(v_zstop:%.6e) atoms $(atoms)"
undump       lift
# ---- 3) relax until at rest (same criterion)
variable     nq equal 0
variable     kr loop {relax_chunks}
label        relax
run          {check} post no
if "${{vrms}} < {p.rest_speed:.6g}" then "variable nq equal $(v_nq+1)" else "variable nq equal 0"
if "${{nq}} >= 3" then "jump SELF relaxed"
next         kr
jump         SELF relax
label        relaxed
print        "DECK done t $(time:%.5f) atoms $(atoms) vrms $(v_vrms:%.4e) vrot $(v_vrot:%.4e) at_rest ${{nq}}"
write_dump   all custom final.dump id radius x y z modify format float %.12e
"""
    (out / "in.pile.lmp").write_text(text)
    g_pp, g_pw = rolling_gammas(p.mean_diameter)
    return dict(n=n, dt=dt, check_steps=check, mur_pp_lammps=mur_pp_factor * mu_r_pp, mur_pw_lammps=mu_r_pw,
                k_roll=K_ROLL, gamma_roll_pp=g_pp, gamma_roll_pw=g_pw, e_line=e_line, nu_line=nu_line)


def read_dump(path: Path, cols=(2, 5)) -> tuple[np.ndarray, np.ndarray]:
    """(columns cols[0]:cols[1] of every atom in id order, column 1) of a LAMMPS dump; the pile
    dumps are ``id radius x y z``, so column 1 is the radius (m).

    Bug fixed 2026-12-15 (pile-xcode): this returned half of column 1, so every LAMMPS pile was
    measured with half its grains' radii — heights 0.5 mm low, silhouettes 0-2 deg low, profile
    fits that failed (tests/benchmarks/test_bench_pile_protocol.py)."""
    lines = path.read_text().splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.startswith("ITEM: ATOMS"))
    a = np.loadtxt(lines[i + 1:], ndmin=2)
    a = a[np.argsort(a[:, 0])]
    return a[:, cols[0]:cols[1]], a[:, 1].copy()


def measure(pos, rad) -> dict:
    out = {}
    try:
        m = measure_pile(pos, rad)
        out.update(angle=round(m.angle_deg, 2), sd=round(m.sd_deg, 2), height_mm=round(1e3 * m.height, 2))
    except MeasurementError as exc:
        out.update(angle=None, sd=None, height_mm=round(1e3 * float(np.max(pos[:, 2] + rad)), 2),
                   why=str(exc)[:120])
    try:
        out["silhouette"] = round(measure_silhouette(pos, rad)[0], 2)
    except MeasurementError:
        out["silhouette"] = None
    return out


def bed_stats(pos, rad, ri: float) -> dict:
    """The settled column: top (mm), packing fraction of its core (5 mm above the plate to 8 mm
    below the top: away from the bottom and the free surface), mean coordination number
    (touching pairs), grains touching the inner face and the plate, mean / max pair overlap."""
    from scipy.spatial import cKDTree

    top = float(np.max(pos[:, 2] + rad))
    rho = np.hypot(pos[:, 0], pos[:, 1])
    pairs = cKDTree(pos).query_pairs(2 * float(rad.max()), output_type="ndarray")
    ov = rad[pairs[:, 0]] + rad[pairs[:, 1]] - np.linalg.norm(pos[pairs[:, 0]] - pos[pairs[:, 1]], axis=1)
    touch = ov > 0
    lo, hi = 0.005, top - 0.008
    core = (pos[:, 2] > lo) & (pos[:, 2] < hi)
    phi = float(np.sum(4 / 3 * np.pi * rad[core] ** 3) / (np.pi * ri**2 * (hi - lo)))
    return dict(column_top_mm=round(1e3 * top, 3), phi_core=round(phi, 4),
                coordination=round(2 * int(touch.sum()) / len(rad), 3),
                wall_grains=int(np.sum((rho < ri) & (ri - rho < rad))), plate_grains=int(np.sum(pos[:, 2] < rad)),
                overlap_mean_um=round(1e6 * float(ov[touch].mean()), 2),
                overlap_max_um=round(1e6 * float(ov[touch].max()), 2))


def run_lammps_deck(out: Path, p, mu_s, mu_r_pp, mu_r_pw, *, seed, stiffness_factor, timeout=7200,
                    inner_ring=True, settle_only=False) -> dict:
    import lammps_runner as lr

    info = lammps_deck(out, p, mu_s, mu_r_pp, mu_r_pw, seed=seed, stiffness_factor=stiffness_factor,
                       inner_ring=inner_ring, settle_only=settle_only)
    lmp = _lmp()
    wall = lr.run_lammps(lmp, 1, out / "in.pile.lmp", out / "log.lammps", timeout)
    log = (out / "log.lammps").read_text()
    if settle_only:
        pos, rad = read_dump(out / "settled.dump")
        return dict(code="lammps" if inner_ring else "lammps_noring", wall_s=round(wall, 1),
                    marks=[ln for ln in log.splitlines() if ln.startswith("DECK")],
                    **bed_stats(pos, rad, p.inner_diameter / 2))
    pos, rad = read_dump(out / "final.dump")
    marks = [ln for ln in log.splitlines() if ln.startswith("DECK")]
    return dict(code="lammps" if inner_ring else "lammps_noring", wall_s=round(wall, 1), lost=info["n"] - len(rad),
                marks=marks, mur_pp_lammps=info["mur_pp_lammps"], dt=info["dt"], **measure(pos, rad))


def demcal_pairs(model: str, mu_s, mu_r_pp, mu_r_pw, d_mean=1.96e-3) -> tuple[str, dict, dict]:
    """(demcal rolling model, particle-particle and particle-wall fields) of a crosscode code name.

    ``epsd_k`` is demcal's epsd with LAMMPS's spring and dashpot (rolling_stiffness = k_roll,
    rolling_damping_coefficient = gamma_roll) and LAMMPS's limit: both cap the moment at
    mu_r R* F_n, so mu_r,pp is the deck's LAMMPS value, 2 x the type-A value (same limit torque
    as ``standard_limited`` at mu_r,pp, R_i ~ 2 R*); at the wall R* = R_i and mu_r,pw is kept."""
    pp = dict(restitution=E_PP, static_friction=mu_s, rolling_friction=mu_r_pp)
    pw = dict(restitution=E_AL, static_friction=MU_AL, rolling_friction=mu_r_pw)
    if model not in ("epsd_k", "epsd_kt"):
        return model, pp, pw
    g_pp, g_pw = rolling_gammas(d_mean)
    pp.update(rolling_friction=2.0 * mu_r_pp, rolling_stiffness=K_ROLL, rolling_damping_coefficient=g_pp)
    pw.update(rolling_stiffness=K_ROLL, rolling_damping_coefficient=g_pw)
    return "epsd", pp, pw


def demcal_contact(model: str) -> ContactOptions:
    """``epsd_kt`` = ``epsd_k`` with the rolling cap on |F_n| incl. damping, as LAMMPS's Fncrit
    (ContactOptions.rolling_on_total; ``few --cases spin`` with reduced_lever_arm off as well
    reproduces LAMMPS's landing to 1e-4 mm/s); every other code: the engine's defaults."""
    return ContactOptions(rolling_on_total=model == "epsd_kt")


class Snapshots:
    """lifted_cylinder observer: saves ``settled.npz``, ``lift.npz`` (every SNAPSHOT_INTERVAL of
    the lift) and ``final.npz`` (ids = the particles' original indices, radii, positions,
    velocities, rim height) into ``out``, as the LAMMPS deck writes settled.dump, lift.dump and
    final.dump, so the two codes can be compared grain by grain."""

    def __init__(self, out: Path):
        self.out, self.frames, self.next_t = out, [], None
        out.mkdir(parents=True, exist_ok=True)

    @staticmethod
    def _frame(sim) -> dict:
        st = sim.state()
        ids = st.ids if getattr(st, "ids", None) is not None else np.arange(st.count)
        return dict(t=sim.time, ids=np.asarray(ids), radii=st.radii.copy(), positions=st.positions.copy(),
                    velocities=st.velocities.copy(), omega=st.angular_velocities.copy(),
                    rim=float(sim.wall_origin(next(k for k, w in enumerate(sim.scene.walls)
                                                   if w.name == "tube.inner"))[2]))

    def __call__(self, stage, sim) -> None:
        if stage == "settled":
            np.savez(self.out / "settled.npz", **self._frame(sim))
            self.next_t = sim.time
        elif stage == "lift":
            if sim.time >= self.next_t - 1e-9:
                self.frames.append(self._frame(sim))
                self.next_t += SNAPSHOT_INTERVAL
        else:
            np.savez(self.out / "final.npz", **self._frame(sim))
            with open(self.out / "lift.pkl", "wb") as fh:
                import pickle

                pickle.dump(self.frames, fh)


class _Settled(Exception):  # noqa: N818 (a stop signal, not an error)
    pass


def run_demcal_deck(p, mu_s, mu_r_pp, mu_r_pw, *, model, seed, stiffness_factor, out: Path | None = None,
                    settle_only=False) -> dict:
    t = time.perf_counter()
    engine_model, pp, pw = demcal_pairs(model, mu_s, mu_r_pp, mu_r_pw, p.mean_diameter)
    if settle_only:
        snaps = Snapshots(out) if out is not None else None

        def stop(stage, sim):
            if snaps is not None:
                snaps(stage, sim)
            st = sim.state()
            raise _Settled(dict(time=sim.time, **bed_stats(st.positions, st.radii, p.inner_diameter / 2)))

        try:
            lc.run(SEED, AL, particle_particle=pp, particle_wall=pw,
                   params=p, profile=common.Profile("deck", stiffness_factor=stiffness_factor),
                   rolling_model=engine_model, seed=seed, threads=1, contact=demcal_contact(model), observer=stop)
        except _Settled as done:
            b = done.args[0]
            return dict(code=f"demcal/{model}", wall_s=round(time.perf_counter() - t, 1),
                        marks=[f"settled t {b.pop('time'):.5f}"], **b)
        raise RuntimeError("the lifted cylinder ran past its settle stage without calling the observer")
    r = lc.run(SEED, AL, particle_particle=pp, particle_wall=pw,
               params=p, profile=common.Profile("deck", stiffness_factor=stiffness_factor),
               rolling_model=engine_model, seed=seed, threads=1, contact=demcal_contact(model),
               observer=None if out is None else Snapshots(out))
    d = r.details
    res = dict(code=f"demcal/{model}", wall_s=round(time.perf_counter() - t, 1), lost=d.get("particles_lost"),
               marks=[f"settled t {d['settle_time_s']:.4f} column_top {d['column_height_m']:.5e}",
                      f"lifted {d['lift_time_s']:.4f} s rim {d['rim_height_at_free_m']:.5e}",
                      f"relax {d['relax_time_s']:.4f} s at_rest {d['at_rest']}"],
               dt=r.timings["time_step_s"], flags=r.flags)
    res.update(measure(r.state.positions, r.state.radii))
    return res


PROBE_CASES = {  # name: (r, z - rim height) in m, for one 0.98 mm sphere; the rim 5 mm above the plate
    "inner face": (-0.9e-3, 5e-3), "inner face near bottom": (-0.9e-3, 0.5e-3),
    "inner corner (edge only)": (-0.3e-3, -0.6e-3), "under rim near inner edge": (0.4e-3, -0.7e-3),
    "under rim middle": (1.5e-3, -0.9e-3), "under rim near outer edge": (2.6e-3, -0.7e-3),
    "outer face": (3.9e-3, 5e-3), "outer corner (edge only)": (3.3e-3, -0.6e-3), "plate": (40e-3, -4.1e-3),
}


def _lmp():
    import lammps_runner as lr

    return lr.find_lammps(Path(os.environ.get("LMP_VENV", Path.home() / ".venvs/lammps")), install=False)


def bench_probe(a) -> None:
    """Static wall-contact probe: one sphere at each PROBE_CASES position (r measured from the
    inner wall), zero velocity, no gravity, one 0.1 us step; |F| in demcal and in LAMMPS with the
    deck's tube and with the first deck's (``old``) tube. Both must agree where the geometry is
    the same."""
    import lammps_runner as lr

    p = lc.LiftedCylinder(count=1)
    ri, ro, rad, zb = p.inner_diameter / 2, p.outer_diameter / 2, 0.98e-3, 5e-3
    names = list(PROBE_CASES)
    ang = np.linspace(0, 2 * np.pi, len(names), endpoint=False) + 0.3
    pos = np.array([[(ri + PROBE_CASES[k][0]) * math.cos(t), (ri + PROBE_CASES[k][0]) * math.sin(t),
                     zb + PROBE_CASES[k][1]] for k, t in zip(names, ang, strict=True)])
    seedm = common.soften(SEED, a.stiffness_factor)
    h = p.plate_half_size
    sc = dc.Scene(gravity=(0, 0, 0), domain=[(-h, -h, -0.01), (h, h, 0.2)])
    sc.interaction(seedm, seedm, restitution=E_PP, static_friction=0.35, rolling_friction=0.0155)
    sc.interaction(seedm, AL, restitution=E_AL, static_friction=MU_AL, rolling_friction=0.0155)
    sc.add_plane(point=(0, 0, 0), normal=(0, 0, 1), material=AL)
    sc.add_cylinder(base=(0, 0, zb), axis=(0, 0, 1), radius=ri, height=p.tube_height, material=AL)
    sc.add_cylinder(base=(0, 0, zb), axis=(0, 0, 1), radius=ro, height=p.tube_height, material=AL)
    sc.add_disc(center=(0, 0, zb), normal=(0, 0, 1), radius=ro, inner_radius=ri, material=AL)
    sc.add_spheres(pos, np.full(len(names), rad), material=seedm)
    sim = dc.Simulation(sc, time_step=1e-7, rolling_model="standard_limited", max_overlap_fraction=0.9, threads=1)
    sim.run(steps=1)
    res = {"demcal": np.linalg.norm(sim.state().forces, axis=1)}
    pair, wall = contact_lines(a.stiffness_factor, 0.35, 0.0155, 0.0155)
    lmp = _lmp()
    for variant in ("deck", "noring", "old"):
        out = Path(a.work) / f"probe_{variant}"
        out.mkdir(parents=True, exist_ok=True)
        with open(out / "data.probe", "w") as fh:
            fh.write(f"probe\n\n{len(names)} atoms\n1 atom types\n\n{-h} {h} xlo xhi\n{-h} {h} ylo yhi\n"
                     "-0.01 0.2 zlo zhi\n\nAtoms # sphere\n\n")
            for k in range(len(names)):
                x, y, z = pos[k]
                fh.write(f"{k + 1} 1 {2 * rad:.12e} {SEED.density} {x:.12e} {y:.12e} {z:.12e}\n")
        (out / "in.probe.lmp").write_text(
            "units si\natom_style sphere\natom_modify map array\nboundary f f f\ncomm_modify vel yes\n"
            "read_data data.probe\nneighbor 0.2e-3 bin\ntimestep 1e-7\npair_style granular\n"
            f"pair_coeff * * {pair}\nfix floor all wall/gran {wall} zplane 0.0 NULL\nvariable zlift equal {zb}\n"
            f"{tube_lines(ri, ro, p.tube_height, wall, old=variant == 'old', inner_ring=variant != 'noring')}"
            "fix integ all nve/sphere\nrun 1\n"
            "write_dump all custom f.dump id fx fy fz\n")
        lr.run_lammps(lmp, 1, out / "in.probe.lmp", out / "log.lammps", 120)
        f, _ = read_dump(out / "f.dump", cols=(1, 4))
        res[f"lammps_{variant}"] = np.linalg.norm(f, axis=1)
    for k, nm in enumerate(names):
        d = res["demcal"][k]
        row = {key: round(1e3 * float(v[k]), 4) for key, v in res.items()}
        print(json.dumps(dict(position=nm, unit="mN", **row,
                              deck_over_demcal=round(float(res["lammps_deck"][k] / d), 4) if d else None)))


def _few_start(case: str, rng_seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(positions, radii, velocities, angular velocities) of a few-sphere test on the plate z = 0."""
    r = 0.98e-3
    gap = 1e-7
    if case == "roll":  # one sphere launched along x without spin: slides, then rolls to rest
        return np.array([[0.0, 0.0, r]]), np.array([r]), np.array([[0.1, 0.0, 0.0]]), np.zeros((1, 3))
    if case == "bounce":  # one sphere hits the plate at 0.5 m/s: normal restitution at the wall
        return np.array([[0.0, 0.0, r + 1e-5]]), np.array([r]), np.array([[0.0, 0.0, -0.5]]), np.zeros((1, 3))
    if case == "spin":  # a sphere rolling at 0.1 m/s without slip (w = v/R) lands on the plate at 0.5 m/s: the
        # rolling cap acts while the normal damping force is large, where the codes' caps differ (LAMMPS caps
        # with |F_n| incl. damping, demcal's rolling models with the elastic F_n)
        vel, om = np.array([[0.1, 0.0, -0.5]]), np.array([[0.0, 0.1 / r, 0.0]])
        return np.array([[0.0, 0.0, r + 1e-5]]), np.array([r]), vel, om
    if case == "pair":  # two spheres collide head-on at 0.5 m/s each, above the plate: pair restitution
        pos = np.array([[-r - 1e-5, 0.0, 0.01], [r + 1e-5, 0.0, 0.01]])
        return pos, np.full(2, r), np.array([[0.5, 0.0, 0.0], [-0.5, 0.0, 0.0]]), np.zeros((2, 3))
    if case == "tetra":  # three touching spheres on the plate, a fourth dropped into their groove
        c = (2 * r + gap) / math.sqrt(3.0)
        base = [[c * math.cos(t), c * math.sin(t), r] for t in (0.1, 0.1 + 2 * math.pi / 3, 0.1 + 4 * math.pi / 3)]
        top = [0.0, 0.0, r + math.sqrt((2 * r + gap) ** 2 - c * c) + 0.3e-3]  # dropped 0.3 mm
        pos = np.array(base + [top])
        return pos, np.full(4, r), np.zeros((4, 3)), np.zeros((4, 3))
    if case == "heap":  # a small hcp heap of 3 layers (19 + 12 + 7... in a cone) dropped 0.1 mm
        rng = np.random.default_rng(rng_seed)
        a = 2 * r + 2 * gap
        pts = []
        for layer, rings in enumerate((2, 1, 0)):
            z = r + 1e-4 + layer * a * math.sqrt(2.0 / 3.0)
            sx, sy = (0.5 * a * (layer % 2), a * math.sqrt(3) / 6 * (layer % 2))
            for i in range(-rings - 1, rings + 2):
                for j in range(-rings - 1, rings + 2):
                    x = (i + 0.5 * (j % 2)) * a + sx
                    y = j * a * math.sqrt(3) / 2 + sy
                    if math.hypot(x, y) <= (rings + 0.6) * a:
                        pts.append([x, y, z])
        pos = np.array(pts)
        n = len(pos)
        rad = rng.uniform(0.95, 1.0, n) * r
        return pos, rad, np.zeros((n, 3)), np.zeros((n, 3))
    raise bad_case(case)


def bad_case(case):
    return ValueError(f"few-sphere case {case!r}: expected bounce, spin, pair, roll, tetra or heap")


def _few_demcal(case, model, duration, sf, mu_s, mu_r_pp, mu_r_pw):
    pos, rad, vel, om = _few_start(case)
    seedm = common.soften(SEED, sf)
    engine_model, pp, pw = demcal_pairs(model, mu_s, mu_r_pp, mu_r_pw)
    sc = dc.Scene(gravity=(0, 0, -9.81), domain=[(-0.1, -0.1, -0.01), (0.1, 0.1, 0.1)])
    sc.interaction(seedm, seedm, **pp)
    sc.interaction(seedm, AL, **pw)
    sc.add_plane(point=(0, 0, 0), normal=(0, 0, 1), material=AL)
    sc.add_spheres(pos, rad, material=seedm, velocities=vel, angular_velocities=om)
    sim = dc.Simulation(sc, rolling_model=engine_model, threads=1, on_lost="remove", contact=demcal_contact(model))
    sim.run(duration=duration)
    st = sim.state()
    return st.positions, st.velocities, st.angular_velocities, sim.time_step


def _few_lammps(case, duration, dt, sf, mu_s, mu_r_pp, mu_r_pw, work, mur_pp_factor):
    import lammps_runner as lr

    pos, rad, vel, om = _few_start(case)
    pair, wall = contact_lines(sf, mu_s, mu_r_pp, mu_r_pw, mur_pp_factor=mur_pp_factor)
    out = Path(work) / f"few_{case}_x{mur_pp_factor:g}"
    out.mkdir(parents=True, exist_ok=True)
    n = len(rad)
    with open(out / "data.few", "w") as fh:
        fh.write(f"few\n\n{n} atoms\n1 atom types\n\n-0.1 0.1 xlo xhi\n-0.1 0.1 ylo yhi\n-0.01 0.1 zlo zhi\n\n"
                 "Atoms # sphere\n\n")
        for k in range(n):
            fh.write(f"{k + 1} 1 {2 * rad[k]:.12e} {SEED.density} {pos[k, 0]:.12e} {pos[k, 1]:.12e} {pos[k, 2]:.12e}\n")
        fh.write("\nVelocities\n\n")
        for k in range(n):
            fh.write(f"{k + 1} " + " ".join(f"{v:.12e}" for v in (*vel[k], *om[k])) + "\n")
    steps = int(round(duration / dt))
    (out / "in.few.lmp").write_text(
        "units si\natom_style sphere\natom_modify map array\nboundary f f f\ncomm_modify vel yes\n"
        f"read_data data.few\nneighbor {0.2 * float(rad.max()):.6g} bin\nneigh_modify delay 0 every 1 check yes\n"
        f"timestep {dt:.12g}\npair_style granular\npair_coeff * * {pair}\n"
        f"fix floor all wall/gran {wall} zplane 0.0 NULL\nfix integ all nve/sphere\n"
        f"fix grav all gravity 9.81 vector 0.0 0.0 -1.0\nthermo_modify lost ignore\nrun {steps}\n"
        "write_dump all custom final.dump id radius x y z vx vy vz omegax omegay omegaz "
        "modify format float %.12e\n")
    lr.run_lammps(_lmp(), 1, out / "in.few.lmp", out / "log.lammps", 600)
    cols, _ = read_dump(out / "final.dump", cols=(2, 11))
    return cols[:, 0:3], cols[:, 3:6], cols[:, 6:9]


def bench_few(a) -> None:
    """Few-sphere tests on the plate, both codes, the deck's contact law at a Table 6 point:
    ``bounce`` / ``pair`` (normal restitution at the wall / between spheres, --duration 0.002),
    ``roll`` (one sphere: sliding then rolling friction, analytic stop distance), ``tetra`` (a
    4-sphere tetrahedron collapsing: sliding and rolling at pairs and plate), ``heap`` (a small
    3-layer heap settling). LAMMPS sds with mu_r,pp x2 is compared with demcal standard_limited
    and epsd_k (LAMMPS's spring, dashpot and limit), LAMMPS sds with mu_r,pp x1 with demcal epsd
    (Ai's spring; both cap mu_r R* F_n)."""
    mu_s, mu_r_pp, mu_r_pw = point(int(a.points.split(",")[0]))
    for case in a.cases.split(","):
        for model in a.codes.split(","):
            if model == "lammps":
                continue
            t = time.perf_counter()
            p_d, v_d, w_d, dt = _few_demcal(case, model, a.duration, a.stiffness_factor, mu_s, mu_r_pp, mu_r_pw)
            wd = time.perf_counter() - t
            factor = 1.0 if model == "epsd" else 2.0  # epsd (Ai's spring) caps with R* as LAMMPS
            p_l, v_l, w_l = _few_lammps(case, a.duration, dt, a.stiffness_factor, mu_s, mu_r_pp, mu_r_pw, a.work,
                                        factor)
            p0 = _few_start(case)[0]
            dd, dl = np.linalg.norm(p_d - p0, axis=1), np.linalg.norm(p_l - p0, axis=1)
            row = dict(case=case, demcal=model, lammps=f"sds mu_r,pp x{factor:g}", duration_s=a.duration, dt=dt,
                       n=len(p0), displacement_demcal_mm=np.round(1e3 * dd, 3).tolist()[:8],
                       displacement_lammps_mm=np.round(1e3 * dl, 3).tolist()[:8],
                       max_position_difference_mm=round(1e3 * float(np.max(np.linalg.norm(p_d - p_l, axis=1))), 4),
                       mean_displacement_demcal_mm=round(1e3 * float(dd.mean()), 4),
                       mean_displacement_lammps_mm=round(1e3 * float(dl.mean()), 4),
                       speed_demcal_mm_s=round(1e3 * float(np.abs(v_d).max()), 4),
                       speed_lammps_mm_s=round(1e3 * float(np.abs(v_l).max()), 4), demcal_wall_s=round(wd, 1))
            if case in ("bounce", "pair"):
                row["restitution_demcal"] = round(float(abs(v_d[0, 2 if case == "bounce" else 0])) / 0.5, 4)
                row["restitution_lammps"] = round(float(abs(v_l[0, 2 if case == "bounce" else 0])) / 0.5, 4)
                row["restitution_set"] = E_AL if case == "bounce" else E_PP
            if case == "spin":
                for code, v, w in (("demcal", v_d, w_d), ("lammps", v_l, w_l)):
                    row.update({f"vx_{code}_mm_s": round(1e3 * float(v[0, 0]), 4),
                                f"vz_{code}_mm_s": round(1e3 * float(v[0, 2]), 4),
                                f"wy_{code}_rad_s": round(float(w[0, 1]), 4)})
            if case == "roll":
                v0 = 0.1
                row["analytic_stop_mm"] = round(1e3 * _roll_stop(v0, MU_AL, mu_r_pw), 3)
            print(json.dumps(row), flush=True)


def _roll_stop(v0, mu_s, mu_r, g=9.81):
    """Distance (m) a sphere launched at v0 without spin travels: sliding at mu_s g until v = 5/7 v0
    (rolling), then decelerating at 5/7 mu_r g (type A torque mu_r m g R; I = 2/5 m R^2)."""
    v1 = 5.0 / 7.0 * v0
    slide = (v0**2 - v1**2) / (2 * mu_s * g)
    return slide + v1**2 / (2 * 5.0 / 7.0 * mu_r * g)


def bench_crosscode(a) -> None:
    codes = a.codes.split(",")
    for v in (float(x) for x in a.lift_speed.split(",")):
        p = deck_params(a.count, a.tube_height, v)
        for run in (int(x) for x in a.points.split(",")):
            mu_s, mu_r_pp, mu_r_pw = point(run)
            if a.mu_r is not None:  # a diagnostic: the point's sliding friction, other rolling friction
                mu_r_pp, mu_r_pw = (float(x) for x in a.mu_r.split(","))
            for code in codes:
                head = dict(run=run, lift=v, count=a.count, stiffness_factor=a.stiffness_factor, seed=a.seed,
                            mu_s=mu_s, mu_r_pp=mu_r_pp, mu_r_pw=mu_r_pw)
                if code in ("lammps", "lammps_noring"):
                    tag = "" if code == "lammps" else "_noring"
                    out = Path(a.work) / f"r{run}_v{v:g}_n{a.count}_s{a.seed}{tag}{'_settle' if a.settle_only else ''}"
                    out = out.with_name(out.name + ("" if a.mu_r is None else f"_mur{a.mu_r.replace(',', '_')}"))
                    res = run_lammps_deck(out, p, mu_s, mu_r_pp, mu_r_pw, seed=a.seed,
                                          stiffness_factor=a.stiffness_factor, inner_ring=code == "lammps",
                                          settle_only=a.settle_only)
                else:
                    out = (Path(a.work) / f"r{run}_v{v:g}_n{a.count}_s{a.seed}_demcal_{code}"
                           f"{'_settle' if a.settle_only else ''}"
                           f"{'' if a.mu_r is None else '_mur' + a.mu_r.replace(',', '_')}")
                    res = run_demcal_deck(p, mu_s, mu_r_pp, mu_r_pw, model=code, seed=a.seed,
                                          stiffness_factor=a.stiffness_factor, out=out, settle_only=a.settle_only)
                print(json.dumps(dict(head, **res)), flush=True)


# --------------------------------------------------------------------------------------------
# profile fit vs silhouette against pile size (the example's funnel)


PAK = dc.Material("pakchoi", density=1082.0, youngs_modulus=45.6e6, poisson_ratio=0.342)
PLA = dc.Material("PLA", density=1240.0, youngs_modulus=3.5e9, poisson_ratio=0.35)


def bench_size(a) -> None:
    """The quick funnel of examples/pakchoi_ccd at the paper's calibrated values, its charge (and
    the base disc, outlet height, fill time with it) scaled from 3 g: disc diameter ~ mass^(1/3).
    The 8 mm outlet is kept, so the drain time grows with the charge: time_max ~ mass (a 3.5 s
    limit left 711 of 10 g in the funnel)."""
    pp = dict(restitution=0.297, static_friction=0.486, rolling_friction=0.104)
    pw = dict(restitution=0.473, static_friction=0.46, rolling_friction=0.163)
    for m_g in (float(x) for x in a.masses.split(",")):
        s = (m_g / 3.0) ** (1.0 / 3.0)
        par = funnel.Funnel(mass=m_g * 1e-3, fill_time=0.3 * m_g / 3.0, top_diameter=0.030 * max(s, 1.0),
                            outlet_diameter=0.008, cone_height=0.020 * max(s, 1.0), outlet_height=0.020 * s,
                            base_diameter=0.040 * s, time_max=1.0 + 1.5 * m_g / 3.0)
        t = time.perf_counter()
        r = funnel.run(PAK, PLA, particle_particle=pp, particle_wall=pw, params=par,
                       profile=common.Profile("quick", stiffness_factor=a.stiffness_factor), seed=a.seed)
        row = dict(mass_g=m_g, base_mm=round(par.base_diameter * 1e3, 1), n=r.details.get("particles_generated"),
                   lost=r.details.get("particles_lost"), wall_s=round(time.perf_counter() - t, 1), flags=r.flags,
                   seed=a.seed, stiffness_factor=a.stiffness_factor)
        row.update(measure(r.state.positions, r.state.radii))
        if row["angle"] is not None and row["silhouette"] is not None:
            row["silhouette_minus_profiles"] = round(row["silhouette"] - row["angle"], 2)
        row["height_in_diameters"] = round(row["height_mm"] / 1.63, 1)
        print(json.dumps(row), flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("what", choices=["zhou", "crosscode", "size", "deck", "probe", "few"])
    ap.add_argument("--codes", default="lammps,standard_limited",
                    help="lammps | lammps_noring (deck without the annulus's inner-ring region, a diagnostic) | "
                    "standard | standard_limited | epsd | epsd_k (epsd with LAMMPS's k_roll, gamma_roll) | epsd_kt "
                    "(epsd_k with the rolling cap on |F_n| incl. damping, as LAMMPS)")
    ap.add_argument("--points", default="25", help="Table 6 runs (25 = the centre point)")
    ap.add_argument("--lift-speed", default="0.01", help="m/s; comma-separated for several")
    ap.add_argument("--count", type=int, default=2000)
    ap.add_argument("--tube-height", type=float, default=0.10, help="m")
    ap.add_argument("--stiffness-factor", type=float, default=0.01, help="particle E x this in both codes")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--seeds", default=None, help="crosscode: comma-separated seeds (overrides --seed)")
    ap.add_argument("--mu-r", default=None,
                    help="crosscode: 'pp,pw' type-A rolling friction instead of the point's (a diagnostic, e.g. 0,0)")
    ap.add_argument("--settle-only", action="store_true",
                    help="crosscode: stop both codes after the settle stage and compare the beds (bed_stats)")
    ap.add_argument("--cases", default="bounce,pair,roll,tetra,heap",
                    help="few: bounce | spin | pair | roll | tetra | heap")
    ap.add_argument("--duration", type=float, default=1.0, help="few: simulated time (s)")
    ap.add_argument("--masses", default="1,3,10", help="size: funnel charges in g")
    ap.add_argument("--work", default="bench_pile_work", help="LAMMPS decks, logs and dumps go here")
    ap.add_argument("--out", default="bench_pile_deck")
    a = ap.parse_args()
    if a.what == "zhou":
        bench_zhou()
    elif a.what == "crosscode":
        for sd in ([a.seed] if a.seeds is None else [int(x) for x in a.seeds.split(",")]):
            a.seed = sd
            bench_crosscode(a)
    elif a.what == "size":
        bench_size(a)
    elif a.what == "probe":
        bench_probe(a)
    elif a.what == "few":
        bench_few(a)
    else:
        mu_s, mu_r_pp, mu_r_pw = point(int(a.points.split(",")[0]))
        info = lammps_deck(Path(a.out), deck_params(a.count, a.tube_height, float(a.lift_speed.split(",")[0])),
                           mu_s, mu_r_pp, mu_r_pw, seed=a.seed, stiffness_factor=a.stiffness_factor)
        print(json.dumps(info))


if __name__ == "__main__":
    main()
