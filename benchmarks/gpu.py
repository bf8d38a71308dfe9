"""The GPU engine (``run.engine = "gpu"``, issue 15 item 2): particle-steps/s on the chute bench bed, and its
agreement with the CPU engine.

    python benchmarks/gpu.py                               # 1e5, 1e6 and 1e7 spheres, linear model, 200 steps
    python benchmarks/gpu.py --sizes 1e5 --steps 500 --json gpu.json
    NUMBA_ENABLE_CUDASIM=1 python benchmarks/gpu.py --sizes 1e3 --steps 5 --agree-steps 5   # smoke test, no GPU

The bed is ``throughput.py``'s (``_beds.py``: LAMMPS ``bench/in.chute``'s model in reduced units, a settled
flowing 10 d x 5 d tile of 1,033 spheres tiled to the size; particle-steps/s counts every sphere, as LAMMPS
counts atoms).  Each size: the Simulation is built (host), ``--warm`` steps run (device compile and first
transfers), then ``--steps`` steps are timed in one chunk, rebuilds included (on the device,
``chuteflow.gpu.rebuild``; the state goes up once and comes back once).  Agreement: the smallest size is also
run by the CPU engine from the same start for ``--agree-steps`` steps, and the largest difference of positions
and velocities over their scale is printed (the engines sum in different orders: round-off, ~1e-13 in ``tests/gpu``).

``--cpu-steps K``: the CPU engine (every numba thread of the machine) timed for K steps on the largest bed,
and the GPU engine's rate over it: the same bed, machine and day.

Ensemble mode (``--ensemble-steps``, default 200; 0 skips it): the cases of the full Walton study
(``reproduce/walton1993``, 37 cases of 124-4,000 spheres, their own angles, materials and time steps) built from
their starts and stepped together as one :class:`chuteflow.gpu.ensemble.Ensemble`; prints the ensemble's
particle-steps/s and the study's wall time at that rate (every case's spheres x its steps, over the rate: a lower
bound, since the ensemble thins as cases finish).  ``--ensemble-cases K`` takes the first K (a smoke test on the
simulator).  Targets (issue 15): >= 5e8 particle-steps/s at 1e6 spheres on one H100, the full Walton study in
under 10 minutes.  Without a GPU (and without the simulator) it says so and exits 2.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))


def bed_of(n: int):
    import _beds

    unit = _beds.developed_tile()
    tx, ty = _beds.grid_for(n, unit)
    return _beds.tile(unit, tx, ty)


def simulation(bed: dict, engine: str):
    import _beds

    cfg = _beds.bed_config(bed, model="linear").with_overrides([f"run.engine={engine}"])
    return _beds.start(cfg, bed)


def ensemble(steps: int, warm: int, cases: int | None) -> dict:
    """The full Walton study's cases in one ensemble: its rate, and the study's wall time at that rate."""
    from chuteflow import Simulation
    from chuteflow.gpu.ensemble import Ensemble
    from chuteflow.reproduce.walton1993.study import FULL, study_spec

    todo = [c for c in study_spec(FULL).expand() if c.ok][:cases]
    t0 = time.perf_counter()
    sims = [Simulation(c.config.with_overrides(["run.engine=gpu"])) for c in todo]
    built = time.perf_counter() - t0
    ens = Ensemble(sims)
    ens.advance([warm] * len(sims))
    t0 = time.perf_counter()
    ens.advance([steps] * len(sims))
    wall = time.perf_counter() - t0
    spheres = sum(s.pos.shape[0] for s in sims)
    rate = spheres * steps / wall
    work = sum(s.pos.shape[0] * round(c.config.run.duration / s.dt) for s, c in zip(sims, todo, strict=True))
    out = dict(cases=len(sims), spheres=spheres, steps=steps, wall_s=wall, rate=rate,
               rebuilds=sum(s.rebuilds for s in sims), study_particle_steps=work, study_wall_s=work / rate,
               build_s=built)
    print(f"ensemble of {len(sims)} Walton study cases ({spheres:,} spheres): {rate:.3g} particle-steps/s "
          f"({wall:.2f} s for {steps} steps); their runs' {work:.3g} particle-steps at this rate: "
          f"{work / rate / 60:.3g} min (a lower bound: the ensemble thins as cases finish)", flush=True)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=lambda s: [int(float(x)) for x in s.split(",")], default=[10**5, 10**6, 10**7])
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--warm", type=int, default=20)
    ap.add_argument("--agree-steps", type=int, default=100)
    ap.add_argument("--ensemble-steps", type=int, default=200)
    ap.add_argument("--ensemble-cases", type=int, default=None)
    ap.add_argument("--cpu-steps", type=int, default=0,
                    help="also time the CPU engine (all numba threads) on the largest bed for this many steps")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)

    from chuteflow.gpu.engine import available

    ok, device = available()
    if not ok:
        print(f"benchmarks/gpu.py: {device}; run it on a machine with an NVIDIA GPU "
              "(or with NUMBA_ENABLE_CUDASIM=1 as a smoke test)")
        return 2
    print(f"GPU engine on {device}; linear model, chute bench bed")
    rows = []
    cpu = agreement = ens = None

    def save() -> None:  # after every part: a part cut off by a time limit leaves the ones before it
        if args.json:
            args.json.write_text(json.dumps(dict(device=device, sizes=rows, cpu=cpu, agreement=agreement,
                                                 ensemble=ens), indent=1))

    beds = {}  # each size's bed, built once: the CPU engine's timing and the agreement reuse them
    for n in args.sizes:
        bed = beds[n] = bed_of(n)
        t0 = time.perf_counter()
        sim = simulation(bed, "gpu")
        built = time.perf_counter() - t0
        sim.run(steps=args.warm)
        r0, t0 = sim.rebuilds, time.perf_counter()
        sim.run(steps=args.steps)
        wall = time.perf_counter() - t0
        count = sim.pos.shape[0]
        rate = count * args.steps / wall
        row = dict(spheres=count, steps=args.steps, wall_s=wall, rate=rate, rebuilds=sim.rebuilds - r0,
                   build_s=built)
        rows.append(row)
        save()
        print(f"N = {count:>9,}: {rate:.3g} particle-steps/s ({wall:.2f} s for {args.steps} steps, "
              f"{row['rebuilds']} rebuilds on the device; built in {built:.1f} s)", flush=True)
    if args.cpu_steps > 0:  # the CPU engine on the same machine, the same bed and the same day: the ratio
        import numba

        sim = simulation(beds[max(args.sizes)], "cpu")
        sim.run(steps=min(args.warm, 5))
        t0 = time.perf_counter()
        sim.run(steps=args.cpu_steps)
        wall = time.perf_counter() - t0
        cpu = dict(spheres=sim.pos.shape[0], steps=args.cpu_steps, wall_s=wall, threads=numba.get_num_threads(),
                   rate=sim.pos.shape[0] * args.cpu_steps / wall)
        gpu_rate = max(rows, key=lambda r: r["spheres"])["rate"]
        print(f"CPU engine, N = {cpu['spheres']:,} on {cpu['threads']} numba threads: {cpu['rate']:.3g} "
              f"particle-steps/s ({wall:.2f} s for {args.cpu_steps} steps); the GPU engine "
              f"{gpu_rate / cpu['rate']:.3g}x",
              flush=True)
        save()
    if args.agree_steps > 0:
        import numpy as np

        bed = beds[min(args.sizes)]
        a, b = simulation(bed, "cpu"), simulation(bed, "gpu")
        a.run(steps=args.agree_steps)
        b.run(steps=args.agree_steps)
        agreement = {name: float(np.abs(getattr(a, name) - getattr(b, name)).max() / np.abs(getattr(a, name)).max())
                     for name in ("pos", "vel", "omg")}
        print(f"agreement with the CPU engine after {args.agree_steps} steps (N = {a.pos.shape[0]:,}), largest "
              "difference / scale: " + ", ".join(f"{k} {v:.1e}" for k, v in agreement.items()))
        save()
    ens = ensemble(args.ensemble_steps, args.warm, args.ensemble_cases) if args.ensemble_steps > 0 else None
    save()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
