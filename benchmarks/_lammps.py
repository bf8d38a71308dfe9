"""LAMMPS side of the benchmarks: data file from a chuteflow bed, the input script, running and parsing.

The input follows LAMMPS's ``bench/in.chute`` (units lj, atom_style sphere, boundary p p fs, newton off,
``pair_style gran/hooke/history``, neighbor 0.1 bin, neigh_modify every 1 delay 0, fix gravity ... chute,
fix freeze on the base, nve/sphere on the rest) with two changes that make it chuteflow's model:

* a granular wall at z = 0: chuteflow's frozen monolayer is glued on a flat plane at z = 0 (a sphere that
  finds a hole in the layer lands on the plane), and chuteflow's flat-wall bed is that plane alone.  The wall
  is written ``fix wall/gran granular hooke kn gamma_n tangential linear_history kt 0.5 mu damping
  mass_velocity``, which is gran/hooke/history's model for a flat wall (on a plane the normal never turns, so
  linear_history's rotate-and-rescale of the history is the classic projection).  The classic spelling
  ``fix wall/gran hooke/history ...`` is NOT used: in the PyPI LAMMPS (22 Jul 2025, update 4) it scales the
  tangential spring by the contact radius sqrt(R delta) (a single sphere sliding on the wall feels
  kt sqrt(R delta) s instead of kt s; see benchmarks/README.md), unlike pair gran/hooke/history;
* dampflag = 1 (``in.chute`` has 0): tangential damping gamma_t = gamma_n / 2 = 25, as chuteflow's
  ``damping_tangential = 25`` in the benchmark config (gran/hooke/history's default for gamma_t NULL).
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

#: the set-up shared by every input here (reduced units, spheres, periodic x y, a free top)
PREAMBLE = """\
units           lj
atom_style      sphere
atom_modify     map array
boundary        p p fs
newton          off
comm_modify     vel yes
"""

#: the thermo output ``parse_log`` reads (kinetic energies, mean vx of the group ``{mobile}``, contacts), then
#: the run
THERMO = """\
compute         ket all ke
compute         erot all erotate/sphere
compute         cpa all contact/atom
compute         ncon all reduce sum c_cpa
compute         vxa {mobile} reduce ave vx
variable        contacts equal c_ncon/2
thermo_style    custom step atoms c_ket c_erot c_vxa v_contacts
thermo_modify   norm no format float %.15g
thermo          {steps}
run             {steps}
"""

INPUT = """\
# chuteflow benchmark bed ({what}), after LAMMPS bench/in.chute
""" + PREAMBLE + """\
read_data       {data}
pair_style      gran/hooke/history {kn!r} NULL {gn!r} NULL {mu!r} 1
pair_coeff      * *
neighbor        {skin!r} bin
neigh_modify    every 1 delay 0 check yes
timestep        {dt!r}
{groups}
fix             1 all gravity 1.0 chute {angle!r}
{freeze}fix             3 active nve/sphere
fix             4 active wall/gran granular hooke {kn!r} {gn!r} tangential linear_history {kt!r} 0.5 {mu!r} &
                damping mass_velocity zplane 0.0 NULL
""" + THERMO.replace("{mobile}", "active")

FROZEN_GROUPS = """\
group           bottom type 2
group           active subtract all bottom
neigh_modify    exclude group bottom bottom"""

FLAT_GROUPS = "group           active type 1"


def find_lmp(path: str | None = None) -> str | None:
    """The ``lmp`` executable: the given path, next to this Python, or on PATH."""
    if path:
        return path
    here = Path(sys.executable).parent / "lmp"
    if here.exists():
        return str(here)
    return shutil.which("lmp")


def require_lmp(path: str | None = None) -> str | None:
    """``find_lmp``, saying how to install LAMMPS when there is none (the caller then exits with 2)."""
    lmp = find_lmp(path)
    if lmp is None:
        print("LAMMPS not found: pip install 'lammps[mpi]' (the bench extra)")
    return lmp


def find_mpiexec(lmp: str, path: str | None = None) -> str | None:
    if path:
        return path
    for name in ("mpiexec", "mpirun"):
        cand = Path(lmp).resolve().parent / name
        if cand.exists():
            return str(cand)
        cand = Path(sys.executable).parent / name
        if cand.exists():
            return str(cand)
    return shutil.which("mpiexec") or shutil.which("mpirun")


def write_data(path: Path, bed: dict, mass: float = 1.0, diameter: float = 1.0) -> None:
    """LAMMPS data file (atom_style sphere: id type diameter density x y z; Velocities: id v omega).

    Mobile spheres are type 1, frozen ones type 2.  Values are written with 17 significant digits, so
    LAMMPS reads exactly chuteflow's doubles.
    """
    pos, vel, omg, frozen = bed["pos"], bed["vel"], bed["omg"], bed["frozen"]
    n = pos.shape[0]
    rho = mass / (math.pi / 6.0 * diameter**3)
    zhi = float(pos[:, 2].max()) + diameter
    types = np.where(frozen, 2, 1)
    with open(path, "w") as f:
        f.write("LAMMPS data file: chuteflow benchmark bed\n\n")
        f.write(f"{n} atoms\n2 atom types\n\n")
        f.write(f"0 {float(bed['lx'])!r} xlo xhi\n0 {float(bed['ly'])!r} ylo yhi\n0 {zhi!r} zlo zhi\n\n")
        f.write("Atoms # sphere\n\n")
        head = f"{float(diameter)!r} {float(rho)!r}"
        for i, (x, y, z) in enumerate(pos.tolist()):
            f.write(f"{i + 1} {types[i]} {head} {x!r} {y!r} {z!r}\n")
        f.write("\nVelocities\n\n")
        for i, (v, w) in enumerate(zip(vel.tolist(), omg.tolist(), strict=True)):
            f.write(f"{i + 1} {v[0]!r} {v[1]!r} {v[2]!r} {w[0]!r} {w[1]!r} {w[2]!r}\n")


def write_input(path: Path, data: Path, *, frozen_base: bool, steps: int, kn: float, gn: float,
                mu: float, skin: float, dt: float, angle: float, what: str) -> None:
    groups = FROZEN_GROUPS if frozen_base else FLAT_GROUPS
    freeze = "fix             2 bottom freeze\n" if frozen_base else ""
    path.write_text(INPUT.format(data=data.name, kn=float(kn), kt=float(kn) * 2.0 / 7.0, gn=float(gn), mu=float(mu),
                                 skin=float(skin),
                                 dt=float(dt), angle=float(angle), groups=groups, freeze=freeze,
                                 steps=int(steps), what=what))


LOOP = re.compile(r"Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def parse_log(text: str) -> dict:
    """Loop time and atoms of the last run, its final thermo values and its timing breakdown."""
    loops = LOOP.findall(text)
    if not loops:
        raise RuntimeError("LAMMPS log has no 'Loop time' line:\n" + text[-3000:])
    wall, procs, steps, atoms = loops[-1]
    out = dict(wall=float(wall), procs=int(procs), steps=int(steps), particles=int(atoms))
    # the thermo block of the last run: header "Step Atoms c_ket ..." then rows, then "Loop time"
    last = text.rsplit("Step ", 1)[1]
    header, *rows = last.split("\n")
    cols = ["Step"] + header.split()
    values = None
    for row in rows:
        if row.startswith("Loop time"):
            break
        parts = row.split()
        if len(parts) == len(cols):
            values = parts
    if values is not None:
        rec = dict(zip(cols, values, strict=True))
        out.update(ke_trans=float(rec["c_ket"]), ke_rot=float(rec["c_erot"]), mean_vx=float(rec["c_vxa"]),
                   contacts=int(round(float(rec["v_contacts"]))))
    # timing breakdown of the last run
    tail = text.rsplit("Loop time of", 1)[1]
    sections = {}
    for name in ("Pair", "Neigh", "Comm", "Output", "Modify", "Other"):
        m = re.search(rf"^{name}\s*\|\s*(\S+)\s*\|\s*(\S+)\s*\|\s*(\S+)\s*\|\s*(\S+)?\s*\|\s*(\S+)", tail, re.M)
        if m:
            sections[name] = float(m.group(2))
    out["sections"] = sections
    m = re.search(r"Neighbor list builds = (\d+)", tail)
    if m:
        out["rebuilds"] = int(m.group(1))
    m = re.search(r"Total # of neighbors = (\d+)", tail)
    if m:
        out["pairs"] = int(m.group(1))
    return out


def run(workdir: Path, input_file: Path, *, lmp: str, ranks: int = 1, omp_threads: int = 0,
        mpiexec: str | None = None, timeout: float | None = None) -> dict:
    """Run LAMMPS on ``input_file`` in ``workdir``; returns :func:`parse_log` of its log."""
    tag = f"{input_file.name}.np{ranks}" + (f".omp{omp_threads}" if omp_threads else "")
    log = workdir / f"log.{tag}"
    cmd = [lmp, "-in", input_file.name, "-log", log.name, "-screen", "none", "-nocite"]
    env = dict(os.environ)
    if omp_threads:
        cmd += ["-sf", "omp", "-pk", "omp", str(omp_threads)]
        env["OMP_NUM_THREADS"] = str(omp_threads)
    else:
        env["OMP_NUM_THREADS"] = "1"
    if ranks > 1:
        if mpiexec is None:
            raise RuntimeError("no mpiexec found for a multi-rank LAMMPS run (pip install 'lammps[mpi]')")
        cmd = [mpiexec, "-n", str(ranks)] + cmd
    proc = subprocess.run(cmd, cwd=workdir, capture_output=True, text=True, env=env, timeout=timeout)
    text = log.read_text() if log.exists() else ""
    if proc.returncode != 0 or "Loop time" not in text:
        raise RuntimeError(f"LAMMPS failed ({' '.join(cmd)}, exit {proc.returncode}):\n{proc.stdout[-2000:]}\n"
                           f"{proc.stderr[-2000:]}\n{text[-3000:]}")
    out = parse_log(text)
    out.update(ranks=ranks, omp_threads=omp_threads, log=str(log))
    out["rate"] = out["particles"] * out["steps"] / out["wall"]
    return out
