"""Hertz-Mindlin against LAMMPS, trajectory by trajectory: spheres on a plane, oblique pair collisions, a chute bed.

    python benchmarks/vs_lammps_hertz.py                   # all three, the bed 2,140 spheres for 2,000 steps
    python benchmarks/vs_lammps_hertz.py --parts plane --steps 50000

Reduced units (d = m = g = 1, dt = 1e-4, mu = 0.5), the material chosen so that k_h = 4/3 E* = 2e5 = in.chute's
kn (nu = 0.3, E = 2e5 (3/4) 2 (1 - nu^2)), k_t = 8 G* (LAMMPS ``mindlin NULL``), e = 0.88, x_t = 0.5.  chuteflow:
``contact.normal = "hertz"``, ``contact.tangential = "mindlin"``; what LAMMPS runs:

* ``plane``: ``--n`` spheres 12 d apart (they never meet) on the plane z = 0 with random velocities and spins
  (as benchmarks/vs_lammps_rolling.py), 26 degrees, the tsuji dashpot with the restitution's c:
  ``fix wall/gran granular hertz/material E e nu damping coeff_restitution tangential mindlin NULL x_t mu``
  (LAMMPS's own c(e), the closed form chuteflow uses); ``bounce``: the same, each sphere also falling onto
  the plane (up to 0.3 sqrt(gd)), so that it bounces (a contact's first step has a = sqrt(R* delta) of a tiny
  delta, where a round-off difference in delta is a large one in a: the differences grow with each bounce);
* ``pairs``: ``--n`` pairs of spheres in free space (no gravity, no base contact), each meeting obliquely with
  random offsets, speeds and spins: ``pair_style gran/hertz/history kn kt gamma_n gamma_t mu 1``, the classic
  Hertz-Mindlin with LAMMPS's viscoelastic dashpot (eta = gamma_n m* a, eta_t = gamma_t m* a), which chuteflow
  runs as ``damping_model = "viscoelastic"``, ``damping_normal = gamma_n``, ``damping_tangential = gamma_t /
  gamma_n`` (``pair granular`` is not used: it applies torques at r - delta/2, chuteflow and gran/hertz/history
  at r, and it rotates and rescales the shear history);
* ``bed``: the benchmark chute's settled bed (benchmarks/_beds.py, frozen random base on the plane z = 0,
  10 d x 10 d tiles, ``--per-area``) with those pair forces, and the plane as
  ``fix wall/gran granular hertz/material E gamma_n nu damping viscoelastic tangential mindlin NULL x_t mu``.

Each part prints the largest difference of the positions, velocities and angular velocities after ``--steps``
steps (units d, sqrt(gd), sqrt(g/d)) beside the largest change the run made; in the dense bed differences of
round-off grow with time (a chaotic system summed in two orders), so its figure is printed with the number of
contacts, the mean down-slope velocity and the kinetic energy of both codes.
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

K_H, NU, E_REST, X_T, MU, DT, ANGLE = 2.0e5, 0.3, 0.88, 0.5, 0.5, 1.0e-4, 26.0
YOUNG = K_H * 0.75 * 2.0 * (1.0 - NU**2)
#: gran/hertz/history's gamma_n (1/(d t)) for the viscoelastic parts: eta = gamma_n m* a
GAMMA_N = 2000.0
DUMP = "write_dump      all custom final.dump id x y z vx vy vz omegax omegay omegaz modify format float %.17g\n"


def shear_modulus_term() -> float:
    """k_t = 8 G* of one material (LAMMPS mindlin NULL: 8 E / (4 (2 - nu)(1 + nu)))."""
    return 8.0 * YOUNG / (4.0 * (2.0 - NU) * (1.0 + NU))


def plane_start(n: int, rng: np.random.Generator, bounce: bool = False) -> dict:
    """n spheres touching the plane; with ``bounce`` each also falls onto it at up to 0.3 sqrt(gd)."""
    side = math.ceil(math.sqrt(n))
    spacing = 12.0
    k = np.arange(n)
    pos = np.stack([(k % side + 0.5) * spacing, (k // side + 0.5) * spacing, np.full(n, 0.5)], axis=1)
    vz = rng.uniform(-0.3, 0.0, n) if bounce else np.zeros(n)
    vel = np.stack([rng.uniform(0.0, 2.0, n), rng.uniform(-0.5, 0.5, n), vz], axis=1)
    omg = rng.uniform(-2.0, 2.0, (n, 3))
    return dict(pos=pos, vel=vel, omg=omg, frozen=np.zeros(n, dtype=bool), lx=side * spacing, ly=side * spacing)


def pair_start(n: int, rng: np.random.Generator) -> dict:
    """n pairs 8 d apart at z = 5 d, each pair 1.3 d apart along x, approaching with an offset in y and z."""
    side = math.ceil(math.sqrt(n))
    spacing = 8.0
    pos, vel = [], []
    for k in range(n):
        c = np.array([(k % side + 0.5) * spacing, (k // side + 0.5) * spacing, 5.0])
        off = rng.uniform(-0.6, 0.6, 2)
        pos += [c - [0.65, 0.0, 0.0], c + [0.65, off[0], off[1]]]
        v = rng.uniform(0.2, 2.0)
        vel += [[v, 0.0, 0.0], [-v, 0.0, 0.0]]
    omg = rng.uniform(-3.0, 3.0, (2 * n, 3))
    return dict(pos=np.array(pos), vel=np.array(vel), omg=omg, frozen=np.zeros(2 * n, dtype=bool),
                lx=side * spacing, ly=side * spacing)


def chuteflow_config(bed: dict, *, viscoelastic: bool, gravity: float, base: str) -> object:
    from chuteflow import Config

    n_mobile = int((~bed["frozen"]).sum())
    contact = dict(normal="hertz", tangential="mindlin", youngs_modulus=YOUNG, poisson=NU, friction=MU,
                   damping_tangential=X_T, impact_speed=10.0)
    if viscoelastic:
        contact.update(damping_model="viscoelastic", damping_normal=GAMMA_N)
    else:
        contact.update(restitution=E_REST)
    return Config.from_dict(dict(
        particles=dict(diameter=1.0, mass=1.0, per_area=n_mobile / (bed["lx"] * bed["ly"])),
        contact=contact, base=dict(kind=base, friction=MU),
        chute=dict(angle=ANGLE, length=float(bed["lx"]), width=float(bed["ly"]), gravity=gravity),
        run=dict(dt=DT, threads=1), neighbors=dict(skin=0.1)))


def lammps_input(part: str, steps: int) -> str:
    import _lammps

    kt = shear_modulus_term()
    if part in ("plane", "bounce"):
        pair = f"pair_style      gran/hooke/history {K_H!r} NULL 0.0 NULL {MU!r} 0\npair_coeff      * *\n"
        wall = (f"fix             4 all wall/gran granular hertz/material {YOUNG!r} {E_REST!r} {NU!r} damping "
                f"coeff_restitution tangential mindlin NULL {X_T!r} {MU!r} zplane 0.0 NULL\n")
    else:
        pair = (f"pair_style      gran/hertz/history {K_H!r} {kt!r} {GAMMA_N!r} {X_T * GAMMA_N!r} {MU!r} 1\n"
                "pair_coeff      * *\n")
        wall = (f"fix             4 active wall/gran granular hertz/material {YOUNG!r} {GAMMA_N!r} {NU!r} damping "
                f"viscoelastic tangential mindlin NULL {X_T!r} {MU!r} zplane 0.0 NULL\n")
    if part == "bed":
        groups = ("group           bottom type 2\ngroup           active subtract all bottom\n"
                  "neigh_modify    exclude group bottom bottom\nfix             2 bottom freeze\n")
        gravity = f"fix             1 all gravity 1.0 chute {ANGLE!r}\n"
        mobile = "active"
    else:
        groups = "group           active type 1\n"
        gravity = f"fix             1 all gravity 1.0 chute {ANGLE!r}\n" if part != "pairs" else ""
        mobile = "all"
        if part == "pairs":
            wall = ""
    head = f"# chuteflow Hertz-Mindlin cross-check: {part}\n" + _lammps.PREAMBLE
    body = (f"read_data       data.{part}\n{pair}neighbor        0.1 bin\nneigh_modify    every 1 delay 0 check yes\n"
            f"timestep        {DT!r}\n{groups}{gravity}fix             3 active nve/sphere\n{wall}")
    return head + body + _lammps.THERMO.replace("{mobile}", mobile).format(steps=steps) + DUMP


def read_dump(path: Path) -> np.ndarray:
    lines = path.read_text().splitlines()
    i = next(k for k, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
    rows = np.array([[float(x) for x in line.split()] for line in lines[i + 1:] if line.strip()])
    return rows[np.argsort(rows[:, 0])][:, 1:]


def compare(part: str, bed: dict, steps: int, lmp: str) -> dict:
    import _beds
    import _lammps

    cfg = chuteflow_config(bed, viscoelastic=part not in ("plane", "bounce"), gravity=0.0 if part == "pairs" else 1.0,
                           base="frozen" if part == "bed" else "flat")
    sim = _beds.start(cfg, bed)
    sim.run(steps=steps)
    st = sim.state
    ours = np.concatenate([st.unwrapped_positions, st.velocities, st.angular_velocities], axis=1)  # by id
    mobile = ~np.asarray(bed["frozen"])
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        _lammps.write_data(work / f"data.{part}", bed)
        (work / f"in.{part}").write_text(lammps_input(part, steps))
        lr = _lammps.run(work, work / f"in.{part}", lmp=lmp)
        theirs = read_dump(work / "final.dump")
    box = np.array([bed["lx"], bed["ly"]])
    diff = ours - theirs
    diff[:, :2] -= box * np.rint(diff[:, :2] / box)
    start = np.concatenate([bed["pos"], bed["vel"], bed["omg"]], axis=1)
    moved = np.abs(ours - start)
    moved[:, :2] = np.minimum(moved[:, :2], np.abs(moved[:, :2] - box))
    out = dict(part=part, n=len(ours), steps=steps, lammps=lr)
    for name, cols in (("position", slice(0, 3)), ("velocity", slice(3, 6)), ("angular_velocity", slice(6, 9))):
        out[name] = (float(np.abs(diff[mobile, cols]).max()), float(moved[mobile, cols].max()))
    worst = np.abs(diff[mobile]).max(axis=1)
    out["median"] = float(np.median(worst))
    out["within"] = int((worst < 1e-12).sum())
    v = ours[mobile, 3:6]
    out["ours"] = dict(mean_vx=float(v[:, 0].mean()), contacts=int(sim.contact_count()),
                       ke_trans=float(0.5 * (v * v).sum()))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--parts", type=lambda s: s.split(","), default=["plane", "bounce", "pairs", "bed"])
    ap.add_argument("--n", type=int, default=100, help="spheres on the plane / colliding pairs")
    ap.add_argument("--steps", type=int, default=None, help="steps (default: plane 20,000, pairs 20,000, bed 2,000)")
    ap.add_argument("--per-area", type=float, default=10.0, help="the bed's mobile spheres per d^2")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--lmp", default=None)
    args = ap.parse_args(argv)

    import _beds
    import _lammps

    lmp = _lammps.require_lmp(args.lmp)
    if lmp is None:
        return 2
    rng = np.random.default_rng(args.seed)
    print(f"Hertz-Mindlin vs LAMMPS ({lmp}): E = {YOUNG:.6g}, nu = {NU}, k_h = 4/3 E* = {K_H:g}, k_t = 8 G* = "
          f"{shear_modulus_term():.6g}, mu = {MU}, x_t = {X_T}, dt = {DT:g}")
    for part in args.parts:
        if part in ("plane", "bounce"):
            bed, steps = plane_start(args.n, rng, bounce=part == "bounce"), args.steps or 20_000
            what = (f"{args.n} spheres {'bouncing ' if part == 'bounce' else ''}on the plane, tsuji dashpot for "
                    f"e = {E_REST} (coeff_restitution)")
        elif part == "pairs":
            bed, steps = pair_start(args.n, rng), args.steps or 20_000
            what = (f"{args.n} oblique pair collisions in free space, viscoelastic gamma_n = {GAMMA_N:g} "
                    "(gran/hertz/history)")
        else:
            unit = _beds.developed_tile(10.0, 10.0, args.per_area, base="frozen", threads=1, log=lambda *a: None)
            bed, steps = _beds.tile(unit, 2, 1, order="random"), args.steps or 2_000
            what = (f"chute bed, {int((~bed['frozen']).sum())} mobile + {int(bed['frozen'].sum())} frozen spheres, "
                    "gran/hertz/history + wall/gran hertz/material viscoelastic")
        r = compare(part, bed, steps, lmp)
        print(f"\n{part}: {what}; {steps} steps (t = {steps * DT:g} sqrt(d/g))")
        for name, unit in (("position", "d"), ("velocity", "sqrt(gd)"), ("angular_velocity", "sqrt(g/d)")):
            d, m = r[name]
            print(f"  {name + ' (' + unit + ')':<32} max |chuteflow - LAMMPS| = {d:.3e}   (largest change: {m:.3g})")
        print(f"  per sphere, the largest of its 9 differences: median {r['median']:.2e}; {r['within']} of "
              f"{int((~bed['frozen']).sum())} below 1e-12")
        lm = r["lammps"]
        print(f"  end: contacts {r['ours']['contacts']} (LAMMPS {lm.get('contacts', float('nan')):.0f}), mean vx "
              f"{r['ours']['mean_vx']:.12g} (LAMMPS {lm.get('mean_vx', float('nan')):.12g})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
