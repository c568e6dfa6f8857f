"""LAMMPS side of the engine benchmark: install, model coefficients, input files, timing.

LAMMPS comes from the PyPI wheels (``lammps``, ``mpich``) in a venv outside the repository
(default ``~/.venvs/lammps``). The wheel's ``bin/lmp`` is a Python shim; the real executable
is ``site-packages/lammps/lmp``, and it needs ``<venv>/lib`` on ``LD_LIBRARY_PATH`` to find
``libmpi.so.12``.

Two contact models are timed:

``granular``  the model equivalent to demcal's (EDEM Hertz-Mindlin no-slip):
    ``pair_style granular`` with ``hertz/material`` (F = 4/3 E* sqrt(R*) d^1.5),
    ``damping coeff_restitution`` (the same viscous law as EDEM's, from e), ``tangential
    mindlin`` (k_t = 8 G* a, Coulomb cap) with tangential damping ratio sqrt(S_t/S_n), and
    ``rolling sds``. LAMMPS has no constant-torque rolling model (EDEM type A, demcal
    "standard"); a stiff spring-dashpot-slider is the nearest -- once a contact rolls, it
    sits on its Coulomb-type cap, which is a constant torque. Its lever arm is R_i R_j /
    (R_i + R_j) instead of R_i, so for the same mu_r its particle-particle torque is about
    half of demcal's; that does not change the cost, which is what is measured here.
``legacy``    ``pair_style gran/hertz/history``: Hertz normal + history tangential spring
    with constant damping coefficients matched to the model above at the bed's median
    overlap, no rolling friction. Cheaper per pair; the issue's second reference figure.

LAMMPS's ``wall/gran`` takes the wall to be the *same* material as the one on its line, so
the line gets the modulus and Poisson ratio that reproduce the true particle-wall E* and G*
(see :func:`wall_line_material`).
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from bed import CYLINDER_RADIUS, Bed

# --------------------------------------------------------------------------------------------
# the model (rapeseed on aluminium), in one place for both engines


@dataclass(frozen=True)
class Model:
    """Rapeseed spheres in an aluminium cylinder on an aluminium plate (SI units)."""

    rho: float = 1058.0
    E: float = 52e6
    nu: float = 0.25
    E_wall: float = 26e9
    nu_wall: float = 0.33
    rho_wall: float = 2780.0
    restitution: float = 0.35
    friction: float = 0.35
    rolling_friction: float = 0.0155
    r_min: float = 0.80e-3  # truncation bound of d = 1.96 +- 3 x 0.12 mm
    dt_fraction: float = 0.20
    skin: float = 0.2e-3
    cylinder_radius: float = CYLINDER_RADIUS
    gravity: float = 9.81
    # rolling spring of LAMMPS's sds model (no counterpart in demcal's constant torque):
    # of the order of the normal contact stiffness 2 E* sqrt(R* d) ~ 1.2 kN/m at the bed's
    # median overlap, so the elastic range is a few nm and the model behaves as a slider
    k_roll: float = 1000.0
    zeta_roll: float = 0.3  # fraction of critical damping of the rolling spring
    d_mean: float = 1.96e-3

    @property
    def G(self) -> float:
        return self.E / (2.0 * (1.0 + self.nu))

    @property
    def time_step(self) -> float:
        """dt_fraction x the Rayleigh time step of the smallest sphere."""
        rayleigh = math.pi * self.r_min * math.sqrt(self.rho / self.G) / (0.1631 * self.nu + 0.8766)
        return self.dt_fraction * rayleigh

    # effective moduli ----------------------------------------------------------------------
    @property
    def estar_pp(self) -> float:
        return self.E / (2.0 * (1.0 - self.nu**2))

    @property
    def gstar_pp(self) -> float:
        return self.G / (2.0 * (2.0 - self.nu))

    @property
    def estar_pw(self) -> float:
        return 1.0 / ((1 - self.nu**2) / self.E + (1 - self.nu_wall**2) / self.E_wall)

    @property
    def gstar_pw(self) -> float:
        G_w = self.E_wall / (2.0 * (1.0 + self.nu_wall))
        return 1.0 / ((2.0 - self.nu) / self.G + (2.0 - self.nu_wall) / G_w)

    @property
    def beta(self) -> float:
        ln_e = math.log(self.restitution)
        return ln_e / math.sqrt(ln_e**2 + math.pi**2)

    @property
    def m_mean(self) -> float:
        return self.rho * math.pi / 6.0 * self.d_mean**3

    def rolling_damping(self, wall: bool) -> float:
        """zeta x critical damping (N s/m) of the sds rolling spring for mean spheres.

        Relative rolling angle theta, arm R_eff: stiffness k R_eff^2 on an inertia I/2
        (pair, R_eff = d/4) or I (wall, R_eff = d/2); critical gamma = 2 sqrt(K m)/R_eff^2.
        """
        inertia = 0.1 * self.m_mean * self.d_mean**2
        if wall:
            crit = 2.0 * math.sqrt(self.k_roll * inertia) / (0.5 * self.d_mean)
        else:
            crit = math.sqrt(2.0 * self.k_roll * inertia) / (0.25 * self.d_mean)
        return self.zeta_roll * crit


def wall_line_material(model: Model) -> tuple[float, float]:
    """(E, nu) to put on a LAMMPS ``wall/gran`` line so that E* and G* equal the true
    particle-wall mixture.

    LAMMPS evaluates the wall contact as between two bodies of the line's material:
    E* = E / (2 (1 - nu^2)) and G* = E / (4 (2 - nu)(1 + nu)), so
    G*/E* = (1 - nu) / (2 (2 - nu)) fixes nu and then E* fixes E.
    """
    q = model.gstar_pw / model.estar_pw
    nu = (1.0 - 4.0 * q) / (1.0 - 2.0 * q)
    return 2.0 * (1.0 - nu**2) * model.estar_pw, nu


def granular_lines(model: Model) -> dict[str, str]:
    """``pair_coeff`` and wall model text of the ``granular`` variant."""
    m = model
    xgt_pp = math.sqrt(4.0 * m.gstar_pp / m.estar_pp)  # sqrt(S_t / S_n), S_t = 8G*a, S_n = 2E*a
    xgt_pw = math.sqrt(4.0 * m.gstar_pw / m.estar_pw)
    e_line, nu_line = wall_line_material(m)
    pair = (
        f"hertz/material {m.E:.10g} {m.restitution:.10g} {m.nu:.10g} "
        f"tangential mindlin NULL {xgt_pp:.10g} {m.friction:.10g} damping coeff_restitution "
        f"rolling sds {m.k_roll:.10g} {m.rolling_damping(False):.10g} {m.rolling_friction:.10g}"
    )
    wall = (
        f"granular hertz/material {e_line:.10g} {m.restitution:.10g} {nu_line:.10g} "
        f"tangential mindlin NULL {xgt_pw:.10g} {m.friction:.10g} damping coeff_restitution "
        f"rolling sds {m.k_roll:.10g} {m.rolling_damping(True):.10g} {m.rolling_friction:.10g}"
    )
    return {"pair_style": "granular", "pair_coeff": pair, "wall": wall}


def legacy_lines(model: Model, overlap: float) -> dict[str, str]:
    """``gran/hertz/history`` coefficients matched to the granular model at ``overlap`` (m).

    LAMMPS: F = sqrt(d R*) [(Kn d - m* gn v_n) - (Kt s + m* gt v_t)]. Matching
    F_el = 4/3 E* sqrt(R*) d^1.5 gives Kn = 4/3 E*, S_t = 8 G* sqrt(R* d) gives Kt = 8 G*,
    and the EDEM damping c_n = 2 sqrt(5/6) |beta| sqrt(S_n m*) gives
    gn = c_n / (m* sqrt(R* d)); gt = gn sqrt(S_t / S_n). The damping of a Hertz contact
    varies as d^(1/4), so it is matched at the bed's median overlap, for mean spheres.
    """
    m = model
    r_mean = 0.5 * m.d_mean

    def coeffs(estar: float, gstar: float, reff: float, meff: float) -> tuple[float, ...]:
        s_n = 2.0 * estar * math.sqrt(reff * overlap)
        c_n = 2.0 * math.sqrt(5.0 / 6.0) * abs(m.beta) * math.sqrt(s_n * meff)
        gn = c_n / (meff * math.sqrt(reff * overlap))
        gt = gn * math.sqrt(4.0 * gstar / estar)
        return 4.0 / 3.0 * estar, 8.0 * gstar, gn, gt

    pp = coeffs(m.estar_pp, m.gstar_pp, 0.5 * r_mean, 0.5 * m.m_mean)
    pw = coeffs(m.estar_pw, m.gstar_pw, r_mean, m.m_mean)
    fmt = " ".join(["{:.10g}"] * 4)
    return {
        "pair_style": "gran/hertz/history " + fmt.format(*pp) + f" {m.friction:.10g} 1",
        "pair_coeff": "",
        "wall": "hertz/history " + fmt.format(*pw) + f" {m.friction:.10g} 1",
    }


# --------------------------------------------------------------------------------------------
# installation and process running


@dataclass
class Lammps:
    """Paths of a LAMMPS wheel install and the environment to run it in."""

    venv: Path
    lmp: Path
    mpirun: Path
    env: dict = field(repr=False, default_factory=dict)

    def command(self, ranks: int, infile: Path, log: Path, variables: dict) -> list[str]:
        cmd = [str(self.mpirun), "-np", str(ranks), str(self.lmp), "-in", str(infile)]
        cmd += ["-log", str(log), "-screen", "none", "-nocite"]
        for k, v in variables.items():
            cmd += ["-var", k, str(v)]
        return cmd


def find_lammps(venv: Path, install: bool = True) -> Lammps:
    """Locate (and on first use install) the LAMMPS + MPICH wheels in ``venv``."""
    venv = venv.expanduser()
    exe = sorted(venv.glob("lib/python3*/site-packages/lammps/lmp"))
    if not exe:
        if not install:
            raise FileNotFoundError(f"no LAMMPS in {venv} (run without --no-install)")
        print(f"[lammps] installing lammps + mpich into {venv} (one-off, a few minutes)")
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        subprocess.run([str(venv / "bin/pip"), "install", "-q", "lammps", "mpich"], check=True)
        exe = sorted(venv.glob("lib/python3*/site-packages/lammps/lmp"))
        if not exe:
            raise FileNotFoundError(f"installed, but no site-packages/lammps/lmp in {venv}")
    mpirun = venv / "bin/mpirun"
    if not mpirun.exists():
        raise FileNotFoundError(f"{mpirun} is missing: pip install mpich into {venv}")
    env = dict(os.environ)
    env["LD_LIBRARY_PATH"] = os.pathsep.join(p for p in (str(venv / "lib"), env.get("LD_LIBRARY_PATH", "")) if p)
    env["OMP_NUM_THREADS"] = "1"  # pure MPI: pair granular has no OpenMP variant anyway
    return Lammps(venv=venv, lmp=exe[0], mpirun=mpirun, env=env)


def write_data(path: Path, bed: Bed, model: Model, box_top: float) -> None:
    """A LAMMPS ``atom_style sphere`` data file of the bed (diameter, density, x y z)."""
    half = model.cylinder_radius + 1e-3
    head = (
        "LAMMPS data file: demcal engine benchmark bed\n\n"
        f"{bed.n} atoms\n1 atom types\n\n"
        f"{-half:.10e} {half:.10e} xlo xhi\n{-half:.10e} {half:.10e} ylo yhi\n"
        f"{-2e-3:.10e} {box_top:.10e} zlo zhi\n\nAtoms # sphere\n\n"
    )
    table = np.column_stack(
        [np.arange(1, bed.n + 1), np.ones(bed.n), 2.0 * bed.radii, np.full(bed.n, model.rho), bed.positions]
    )
    with open(path, "w") as fh:
        fh.write(head)
        np.savetxt(fh, table, fmt=["%d", "%d", "%.10e", "%.6f", "%.10e", "%.10e", "%.10e"])


def _common_input(model: Model, lines: dict, data_file: str) -> str:
    return f"""# generated by demcal benchmarks/lammps_runner.py -- do not edit
units        si
atom_style   sphere
boundary     f f f
newton       on
processors   1 1 *
comm_modify  vel yes
read_data    {data_file}
neighbor     {model.skin:.10g} bin
neigh_modify delay 0 every 1 check yes
timestep     {model.time_step:.10g}
pair_style   {lines["pair_style"]}
pair_coeff   * * {lines["pair_coeff"]}
fix          floor all wall/gran {lines["wall"]} zplane 0.0 NULL
fix          cylwall all wall/gran {lines["wall"]} zcylinder {model.cylinder_radius:.10g}
fix          integ all nve/sphere
fix          grav all gravity {model.gravity:.10g} vector 0.0 0.0 -1.0
compute      ket all ke
variable     vrms equal sqrt(2.0*c_ket/mass(all))
variable     ztop equal bound(all,zmax)
thermo_style custom step time c_ket v_vrms v_ztop cpu
thermo_modify lost error norm no flush yes
# split the bed, not the empty box, evenly between the z slabs
balance      1.0 shift z 20 1.0
"""


def bench_input(model: Model, lines: dict, data_file: str, warmup: int, steps: int) -> str:
    """Warm-up (builds contact history, not timed) then the timed run."""
    return (
        _common_input(model, lines, data_file)
        + f"""thermo       1000000000
print        "BENCH warmup {warmup}"
run          {warmup}
print        "BENCH timed {steps}"
run          {steps}
print        "BENCH end vrms $(v_vrms:%.6e) ztop $(v_ztop:%.6e)"
"""
    )


def settle_input(
    model: Model,
    data_file: str,
    out_dump: str,
    chunk: int,
    min_chunks: int,
    max_chunks: int,
    vrms_target: float,
) -> str:
    """Run the granular model in chunks until v_rms < target (after min_chunks), then dump."""
    lines = granular_lines(model)
    return (
        _common_input(model, lines, data_file)
        + f"""thermo       {chunk}
variable     k loop {max_chunks}
label        chunks
run          {chunk}
print        "SETTLE chunk $k vrms $(v_vrms:%.6e) ztop $(v_ztop:%.6e)"
if "$k >= {min_chunks} && ${{vrms}} < {vrms_target:.6g}" then "jump SELF done"
next         k
jump         SELF chunks
label        done
write_dump   all custom {out_dump} id radius x y z modify format float %.10e
print        "SETTLE done"
"""
    )


_LOOP = re.compile(r"Loop time of ([\d.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
_MEM = re.compile(r"Per MPI rank memory allocation \(min/avg/max\) = ([\d.]+) \| ([\d.]+) \| ([\d.]+)")
_SECTION = re.compile(r"^(Pair|Neigh|Comm|Output|Modify|Other)\s*\|.*\|\s*([\d.]+)\s*$", re.M)


def parse_log(text: str) -> dict:
    """The timed run's figures from a LAMMPS log (after the 'BENCH timed' marker)."""
    version = re.search(r"^LAMMPS \((.*)\)", text, re.M)
    start = text.find("BENCH timed")
    if start < 0:
        raise ValueError("no 'BENCH timed' marker in the LAMMPS log")
    part = text[start:]
    loop = _LOOP.search(part)
    if loop is None:
        raise ValueError("no 'Loop time' after the timed run in the LAMMPS log")
    loop_time, procs, steps, atoms = (float(loop[1]), int(loop[2]), int(loop[3]), int(loop[4]))
    mem = _MEM.search(part)
    builds = re.search(r"Neighbor list builds = (\d+)", part)
    dangerous = re.search(r"Dangerous builds = (\d+)", part)
    # the input echo repeats the print command with "$(...)": match numbers only
    end = re.search(r"^BENCH end vrms ([-+\d.eE]+) ztop ([-+\d.eE]+)", part, re.M)
    return {
        "lammps_version": version[1] if version else None,
        "loop_time_s": loop_time,
        "ranks": procs,
        "steps": steps,
        "n": atoms,
        "particle_steps_per_s": atoms * steps / loop_time,
        "memory_mb_per_rank_avg": float(mem[2]) if mem else None,
        "neighbor_builds": int(builds[1]) if builds else None,
        "dangerous_builds": int(dangerous[1]) if dangerous else None,
        "time_share_pct": {m[1]: float(m[2]) for m in _SECTION.finditer(part)},
        "vrms_end": float(end[1]) if end else None,
    }


def run_lammps(lmp: Lammps, ranks: int, infile: Path, log: Path, timeout: float) -> float:
    """Run one LAMMPS input; returns the process wall time. Raises with the log tail on error."""
    t0 = time.perf_counter()
    proc = subprocess.run(
        lmp.command(ranks, infile, log, {}),
        cwd=infile.parent,
        env=lmp.env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        tail = log.read_text()[-3000:] if log.exists() else ""
        raise RuntimeError(f"LAMMPS failed (exit {proc.returncode}) on {infile.name}:\n{proc.stderr[-2000:]}\n{tail}")
    return wall
