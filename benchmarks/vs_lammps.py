"""chuteflow against LAMMPS on the same chute, on this machine, back to back (issue 6).

    pip install -e '.[bench]'                    # LAMMPS from PyPI (lammps[mpi]: lmp, mpiexec) and psutil
    python benchmarks/vs_lammps.py               # the 32,000-sphere chute and the 4,000-sphere flat-wall bed
    python benchmarks/vs_lammps.py --quick       # smoke test: ~2,000 and 1,000 spheres, 200 steps, 2 seeds
    python benchmarks/vs_lammps.py --beds chute --steps 2000 --seeds 4 --omp --json vs.json

Two beds, both in reduced units (d = 1, m = 1, g = 1) with LAMMPS ``bench/in.chute``'s model
(``gran/hooke/history``: kn = 2e5, kt = 2/7 kn, gamma_n = 50, gamma_t = 25, mu = 0.5; dt = 1e-4, skin 0.1,
26 degrees) and chuteflow's ``linear`` + ``linear-history`` with the same numbers:

* ``chute``: 40 d x 20 d, a frozen random monolayer base glued on the plane z = 0, ~39 mobile spheres per
  d^2 (about 35 d deep): 32,000 spheres as in ``in.chute``;
* ``flat``: 10 d x 10 d, 4,000 spheres on the flat frictional plane z = 0 (LAMMPS: ``fix wall/gran``).

Each bed is settled and set flowing with chuteflow (``_beds.py``: a 10 d x 10 d tile, settled, run for
5 time units, tiled), then written as a LAMMPS data file with the same positions, velocities and angular
velocities (17 significant digits: the same doubles).  Both codes start from it without contact history and
run ``--steps`` steps in one go, all timed (LAMMPS: its "Loop time", which excludes its set-up; chuteflow: the
wall time of ``Simulation.run``, after the kernels were loaded on a small bed and the Simulation was built).
One LAMMPS ``run`` and not two: a second ``run`` re-computes the forces at its set-up with the synchronous
velocities v^n instead of v^(n-1/2) (and may rescale the shear history), a perturbation of ~1e-5 in the
velocities that is larger than the seeds' and biased by gravity.  LAMMPS runs on 1 MPI rank and on 2
(``mpiexec -n 2``; ``--omp`` adds 1 rank x 2 OpenMP threads), chuteflow on 1 and 2 numba threads, each in a
fresh process.  particle-steps/s counts all
spheres, frozen ones included, as LAMMPS counts atoms.

Physics cross-check: ``--seeds`` K copies of the start (seed 0 as built; seed s > 0 with eps * N(0, 1) added
to every mobile velocity component, eps = ``--eps`` sqrt(g d)) are run by both codes for the same number of
steps.  For each observable (mean down-slope velocity of the mobile spheres, translational and rotational
kinetic energy, number of sphere-sphere contacts) the spread is the standard deviation over the K seeds of
one code; the codes agree when |mean_chuteflow - mean_LAMMPS| <= 3 sqrt((s_c^2 + s_L^2) / K) (a 3-sigma
two-sample test), with a floor of one contact for the integer contact count.  The per-seed difference of
the two codes (same start) is printed next to the seed-to-seed spread.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import _child  # noqa: E402
import _lammps  # noqa: E402
from throughput import machine  # noqa: E402

BEDS = {
    # tile lx, ly, per_area, base, tiles (tx, ty)
    "chute": dict(lx=10.0, ly=10.0, per_area=39.3, base="frozen", tiles=(4, 2)),
    "flat": dict(lx=10.0, ly=10.0, per_area=40.0, base="flat", tiles=(1, 1)),
}
QUICK = {
    "chute": dict(lx=10.0, ly=10.0, per_area=10.0, base="frozen", tiles=(2, 1)),
    "flat": dict(lx=10.0, ly=10.0, per_area=10.0, base="flat", tiles=(1, 1)),
}
OBSERVABLES = ("mean_vx", "ke_trans", "ke_rot", "contacts")


def build_bed(name: str, spec: dict, order: str, log=print):
    import _beds
    import numpy as np

    unit = _beds.developed_tile(spec["lx"], spec["ly"], spec["per_area"], base=spec["base"], threads=1, log=log)
    tx, ty = spec["tiles"]
    bed = _beds.tile(unit, tx, ty, order=order)
    unit_path = _beds.CACHE / f"unit-{name}-{spec['base']}-{spec['per_area']:g}.npz"
    np.savez(unit_path, **unit)
    return bed, unit_path


def perturbed(bed: dict, seed: int, eps: float) -> dict:
    import numpy as np

    if seed == 0 or eps == 0:
        return bed
    out = dict(bed)
    rng = np.random.default_rng(1000 + seed)
    mob = ~bed["frozen"]
    out["vel"] = bed["vel"].copy()
    out["vel"][mob] += eps * rng.normal(0.0, 1.0, (int(mob.sum()), 3))
    return out


def check(cf: list[float], lm: list[float], integer: bool) -> dict:
    k = min(len(cf), len(lm))
    mc, ml = statistics.fmean(cf), statistics.fmean(lm)
    sc = statistics.stdev(cf) if len(cf) > 1 else 0.0
    sl = statistics.stdev(lm) if len(lm) > 1 else 0.0
    tol = 3.0 * math.sqrt((sc * sc + sl * sl) / max(k, 1))
    if integer:
        tol = max(tol, 1.0)
    diffs = [a - b for a, b in zip(cf, lm, strict=False)]
    return dict(chuteflow_mean=mc, chuteflow_sd=sc, lammps_mean=ml, lammps_sd=sl, diff=mc - ml, tol=tol,
                paired_diffs=diffs, agree=abs(mc - ml) <= tol)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--beds", type=lambda s: s.split(","), default=["chute", "flat"], help="chute,flat")
    ap.add_argument("--steps", type=int, default=None, help="timed steps (default 1000; --quick 200)")
    ap.add_argument("--seeds", type=int, default=None, help="copies of the start for the cross-check (default 3)")
    ap.add_argument("--eps", type=float, default=1e-6, help="velocity perturbation of seeds > 0 (sqrt(g d))")
    ap.add_argument("--threads", type=lambda s: [int(x) for x in s.split(",")], default=[1, 2],
                    help="chuteflow threads and LAMMPS MPI ranks to time (default 1,2)")
    ap.add_argument("--omp", action="store_true", help="also LAMMPS on 1 rank x 2 OpenMP threads (-sf omp)")
    ap.add_argument("--order", choices=["random", "tiled", "sorted"], default="random",
                    help="particle order of the start (default random, like chuteflow's own initial state)")
    ap.add_argument("--lmp", default=None, help="LAMMPS executable (default: lmp next to this Python, or PATH)")
    ap.add_argument("--mpiexec", default=None, help="mpiexec for multi-rank runs (default: next to lmp)")
    ap.add_argument("--workdir", type=Path, default=None, help="where data files and logs go "
                    "(default benchmarks/.cache/vs_lammps)")
    ap.add_argument("--quick", action="store_true", help="smoke test: small beds, 200 steps, 2 seeds")
    ap.add_argument("--json", type=Path, default=None, help="also write the results to this file")
    args = ap.parse_args(argv)

    import _beds
    import numpy as np

    lmp = _lammps.find_lmp(args.lmp)
    if lmp is None:
        print("vs_lammps: no LAMMPS executable 'lmp' found; install the bench extra: pip install -e '.[bench]'",
              file=sys.stderr)
        return 2
    mpiexec = _lammps.find_mpiexec(lmp, args.mpiexec)
    steps = args.steps or (200 if args.quick else 1000)
    seeds = args.seeds or (2 if args.quick else 3)
    workdir = args.workdir or (_beds.CACHE / "vs_lammps")
    workdir.mkdir(parents=True, exist_ok=True)
    table = QUICK if args.quick else BEDS
    info = machine()
    print(f"chuteflow vs LAMMPS: {info.get('Model name', '?')}, {info.get('CPU(s)', '?')} CPUs, load average "
          f"{info.get('load_average')}, commit {info.get('commit', '?')}, {info['date']}", flush=True)
    print(f"  LAMMPS: {lmp}" + (f", MPI: {mpiexec}" if mpiexec else ", no mpiexec"), flush=True)

    results: dict[str, dict] = {}
    for name in args.beds:
        spec = table[name]
        bed, unit_path = build_bed(name, spec, args.order)
        n = bed["pos"].shape[0]
        print(f"\n{name}: {n} spheres ({int(bed['frozen'].sum())} frozen), {float(bed['lx']):g} d x "
              f"{float(bed['ly']):g} d, {steps} steps, {seeds} seeds", flush=True)
        runs = []
        for seed in range(seeds):
            b = perturbed(bed, seed, args.eps)
            stem = f"{name}-{'q' if args.quick else 'f'}-s{seed}"
            npz = workdir / f"{stem}.npz"
            np.savez(npz, **b)
            data = workdir / f"data.{stem}"
            _lammps.write_data(data, b)
            inp = workdir / f"in.{stem}"
            _lammps.write_input(inp, data, frozen_base=spec["base"] == "frozen", steps=steps,
                                kn=_beds.KN, gn=_beds.GAMMA_N, mu=_beds.MU, skin=_beds.SKIN, dt=_beds.DT,
                                angle=_beds.ANGLE, what=f"{name}, seed {seed}")
            # back to back: each configuration of one code, then the same of the other
            for p in args.threads:
                lr = _lammps.run(workdir, inp, lmp=lmp, ranks=p, mpiexec=mpiexec)
                lr.update(code="LAMMPS", seed=seed, procs=p, label=f"LAMMPS {p} rank{'s' if p > 1 else ''}")
                runs.append(lr)
                cr = _child.launch(dict(bed=str(npz), unit=str(unit_path), model="linear", threads=p, steps=steps,
                                        warm=0, base=spec["base"]))
                cr.update(code="chuteflow", seed=seed, procs=p, label=f"chuteflow {p} thread{'s' if p > 1 else ''}")
                runs.append(cr)
                # LAMMPS's fix nve/sphere does not integrate orientations: the same work in chuteflow
                co = _child.launch(dict(bed=str(npz), unit=str(unit_path), model="linear", threads=p, steps=steps,
                                        warm=0, base=spec["base"], orientations=False))
                co.update(code="chuteflow", seed=seed, procs=p, orientations=False,
                          label=f"chuteflow {p} thread{'s' if p > 1 else ''}, no orient.")
                runs.append(co)
                print(f"  seed {seed}, {p} proc: LAMMPS {lr['rate']:.3g}, chuteflow {cr['rate']:.3g} particle-steps/s"
                      f" (ratio {cr['rate'] / lr['rate']:.2f}); without orientations {co['rate']:.3g}"
                      f" (ratio {co['rate'] / lr['rate']:.2f})", flush=True)
            if args.omp:
                lr = _lammps.run(workdir, inp, lmp=lmp, ranks=1, omp_threads=2)
                lr.update(code="LAMMPS", seed=seed, procs=2, label="LAMMPS 1 rank x 2 OpenMP")
                runs.append(lr)
        results[name] = dict(particles=n, frozen=int(bed["frozen"].sum()), steps=steps, runs=runs)

    print("\nThroughput (particle-steps/s; best and median over seeds)")
    head = f"{'bed':<6} {'N':>7} {'code':<36} {'best':>10} {'median':>10} {'ratio cf/LAMMPS':>16}"
    print(head)
    print("-" * len(head))
    for name, res in results.items():
        labels = list(dict.fromkeys(r["label"] for r in res["runs"]))
        best = {}
        for lab in labels:
            rates = [r["rate"] for r in res["runs"] if r["label"] == lab]
            best[lab] = (max(rates), statistics.median(rates))
        res["best"] = best
        for lab in labels:
            ratio = ""
            if lab.startswith("chuteflow"):
                p = int(lab.split()[1].rstrip(","))
                ref = f"LAMMPS {p} rank{'s' if p > 1 else ''}"
                if ref in best:
                    ratio = f"{best[lab][0] / best[ref][0]:.2f} (median {best[lab][1] / best[ref][1]:.2f})"
            print(f"{name:<6} {res['particles']:>7} {lab:<36} {best[lab][0]:>10.3g} {best[lab][1]:>10.3g} {ratio:>16}")

    print(f"\nPhysics after {steps} steps ({steps * _beds.DT:g} time units sqrt(d/g)), "
          f"1-proc runs, seeds 0..{seeds - 1} (eps = {args.eps:g} sqrt(g d)):")
    head = (f"{'bed':<6} {'observable':<9} {'chuteflow mean':>15} {'sd':>9} {'LAMMPS mean':>15} {'sd':>9} "
            f"{'diff':>10} {'3-sigma tol':>11} {'paired diffs':>24}  result")
    print(head)
    print("-" * len(head))
    all_ok = True
    for name, res in results.items():
        checks = {}
        for obs in OBSERVABLES:
            cf = [r[obs] for r in res["runs"] if r["code"] == "chuteflow" and r["procs"] == 1
                  and r.get("orientations", True)]
            lm = [r[obs] for r in res["runs"] if r["code"] == "LAMMPS" and r["procs"] == 1 and not r["omp_threads"]]
            c = check(cf, lm, obs == "contacts")
            checks[obs] = c
            all_ok &= c["agree"]
            pd = " ".join(f"{d:.2g}" for d in c["paired_diffs"])
            print(f"{name:<6} {obs:<9} {c['chuteflow_mean']:>15.8g} {c['chuteflow_sd']:>9.2g} "
                  f"{c['lammps_mean']:>15.8g} {c['lammps_sd']:>9.2g} {c['diff']:>10.2g} {c['tol']:>11.2g} "
                  f"{pd:>24}  {'agree' if c['agree'] else 'DIFFER'}")
        res["checks"] = checks
    print("\ncross-check: " + ("all observables agree within the seed spread" if all_ok else
                               "SOME OBSERVABLES DIFFER beyond the seed spread"))
    info["load_average_end"] = machine().get("load_average")
    if args.json:
        args.json.write_text(json.dumps(dict(machine=info, lammps=lmp, order=args.order, eps=args.eps,
                                             results=results), indent=1, default=float))
        print(f"wrote {args.json}")
    return 0 if all_ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
