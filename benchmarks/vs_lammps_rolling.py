"""Rolling resistance against LAMMPS: spheres rolling and sliding on a flat wall with ``rolling sds``.

    python benchmarks/vs_lammps_rolling.py                  # 100 spheres, 20,000 steps (2 sqrt(d/g))
    python benchmarks/vs_lammps_rolling.py --steps 50000 --mu-roll 0.2

The same start in both codes (reduced units d = m = g = 1, in.chute's kn = 2e5, gamma_n = 50, kt = 2/7 kn,
gamma_t = 25, mu = 0.5, dt = 1e-4, 26 degrees): ``--n`` spheres on a grid 12 d apart (they never meet),
each touching the plane z = 0 with a random velocity (down-slope 0..2 sqrt(gd), across +-0.5) and spin
(+-2 sqrt(g/d) about each axis), so that some roll, some slide and some spin about the normal.  chuteflow:
``linear`` + ``linear-history`` + ``rolling = "sds"`` (k_rolling, damping_rolling, rolling_friction) on its
flat base.  LAMMPS: ``fix wall/gran granular hooke kn gamma_n tangential linear_history kt 0.5 mu damping
mass_velocity rolling sds kR gammaR muR zplane 0.0 NULL`` (on a plane the normal never turns, so LAMMPS's
rotate-and-rescale of the histories is chuteflow's projection; pair contacts are not compared: LAMMPS's
``pair granular`` applies torques at r - delta/2 and rotates the shear history, where chuteflow follows
``gran/hooke/history``).  After ``--steps`` steps each sphere's position, velocity and angular velocity
are compared: the largest difference, in units of d, sqrt(gd) and sqrt(g/d), is printed with the largest
change the run made (what a wrong sign or factor would have moved).
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

INPUT_TAIL = """\
read_data       data.rolling
pair_style      gran/hooke/history {kn!r} NULL {gn!r} NULL {mu!r} 1
pair_coeff      * *
neighbor        0.1 bin
neigh_modify    every 1 delay 0 check yes
timestep        {dt!r}
fix             1 all gravity 1.0 chute {angle!r}
fix             3 all nve/sphere
fix             4 all wall/gran granular hooke {kn!r} {gn!r} tangential linear_history {kt!r} 0.5 {mu!r} &
                damping mass_velocity rolling sds {kr!r} {gr!r} {mur!r} zplane 0.0 NULL
"""
DUMP = "write_dump      all custom final.dump id x y z vx vy vz omegax omegay omegaz modify format float %.17g\n"


def start(n: int, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    side = math.ceil(math.sqrt(n))
    spacing = 12.0  # d: the spheres drift apart by at most ~5 d in the default run, never meeting
    lx = ly = side * spacing
    k = np.arange(n)
    pos = np.stack([(k % side + 0.5) * spacing, (k // side + 0.5) * spacing, np.full(n, 0.5)], axis=1)
    vel = np.stack([rng.uniform(0.0, 2.0, n), rng.uniform(-0.5, 0.5, n), np.zeros(n)], axis=1)
    omg = rng.uniform(-2.0, 2.0, (n, 3))
    return dict(pos=pos, vel=vel, omg=omg, frozen=np.zeros(n, dtype=bool), lx=lx, ly=ly)


def read_dump(path: Path) -> np.ndarray:
    lines = path.read_text().splitlines()
    i = next(k for k, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
    rows = np.array([[float(x) for x in line.split()] for line in lines[i + 1:] if line.strip()])
    return rows[np.argsort(rows[:, 0])][:, 1:]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=100)
    ap.add_argument("--steps", type=int, default=20_000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--k-roll", type=float, default=2e5 * 2 / 7)
    ap.add_argument("--gamma-roll", type=float, default=10.0)
    ap.add_argument("--mu-roll", type=float, default=0.1)
    ap.add_argument("--lmp", default=None)
    args = ap.parse_args(argv)

    import _beds
    import _lammps

    from chuteflow import Config

    lmp = _lammps.require_lmp(args.lmp)
    if lmp is None:
        return 2
    kn, gn, mu, dt, angle = _beds.KN, _beds.GAMMA_N, _beds.MU, _beds.DT, _beds.ANGLE
    bed = start(args.n, args.seed)
    cfg = Config.from_dict(dict(
        particles=dict(diameter=1.0, mass=1.0, per_area=args.n / (bed["lx"] * bed["ly"])),
        contact=dict(normal="linear", tangential="linear-history", k_load=kn, k_tangential=kn * 2 / 7, friction=mu,
                     damping_normal=gn, damping_tangential=0.5 * gn, rolling="sds", k_rolling=args.k_roll,
                     damping_rolling=args.gamma_roll, rolling_friction=args.mu_roll),
        base=dict(kind="flat", friction=mu),
        chute=dict(angle=angle, length=bed["lx"], width=bed["ly"], gravity=1.0),
        run=dict(dt=dt, threads=1), neighbors=dict(skin=0.1)))
    sim = _beds.start(cfg, bed)
    ids = sim.ids.copy()
    sim.run(steps=args.steps)
    st = sim.state
    ours = np.concatenate([st.unwrapped_positions, st.velocities, st.angular_velocities], axis=1)
    del ids

    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        _lammps.write_data(work / "data.rolling", bed)
        head = "# chuteflow rolling-resistance cross-check: spheres on a granular wall with rolling sds\n"
        body = INPUT_TAIL.format(kn=kn, gn=gn, mu=mu, kt=kn * 2 / 7, dt=dt, angle=angle, kr=args.k_roll,
                                 gr=args.gamma_roll, mur=args.mu_roll)
        thermo = _lammps.THERMO.replace("{mobile}", "all").format(steps=args.steps)
        (work / "in.rolling").write_text(head + _lammps.PREAMBLE + body + thermo + DUMP)
        _lammps.run(work, work / "in.rolling", lmp=lmp)
        theirs = read_dump(work / "final.dump")
    # LAMMPS wraps x, y into the box: compare positions modulo the periodic cell
    box = np.array([bed["lx"], bed["ly"]])
    dpos = ours[:, :3] - theirs[:, :3]
    dpos[:, :2] -= box * np.rint(dpos[:, :2] / box)
    start_state = np.concatenate([bed["pos"], bed["vel"], bed["omg"]], axis=1)
    moved = np.abs(ours - start_state)
    moved[:, :2] = np.minimum(moved[:, :2], np.abs(moved[:, :2] - box))
    print(f"{args.n} spheres on the plane, {args.steps} steps (t = {args.steps * dt:g} sqrt(d/g)), rolling sds "
          f"k_r = {args.k_roll:g}, gamma_r = {args.gamma_roll:g}, mu_r = {args.mu_roll:g}; LAMMPS {lmp}")
    for name, cols, diff in (("position (d)", slice(0, 3), dpos), ("velocity (sqrt(gd))", slice(3, 6), None),
                             ("angular velocity (sqrt(g/d))", slice(6, 9), None)):
        d = diff if diff is not None else ours[:, cols] - theirs[:, cols]
        print(f"  {name:<30} max |chuteflow - LAMMPS| = {np.abs(d).max():.3e}   (largest change in the run: "
              f"{moved[:, cols].max():.3g})")
    spin = np.abs(ours[:, 6:8]).max(axis=1)
    rolling = np.abs(ours[:, 3] - 0.5 * ours[:, 7]) < 1e-3
    print(f"  at the end: {int(rolling.sum())} of {args.n} roll without slip down-slope, largest |omega_xy| "
          f"{spin.max():.3g}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
