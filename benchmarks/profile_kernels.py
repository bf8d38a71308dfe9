"""Where chuteflow's time goes: each per-step kernel timed on its own, rebuild cost and frequency, and
measured gains of candidate optimisations (``_variants.py``; the engine is not changed).

    python benchmarks/profile_kernels.py                    # 10^4-sphere dense chute bed, 1 thread
    python benchmarks/profile_kernels.py --size 1e5 --threads 2 --json prof.json
    python benchmarks/profile_kernels.py --no-variants      # only the engine's own kernels (no compiling)

numba code is opaque to Python profilers (cProfile sees one call of ``run_steps``), so each compiled
kernel is called directly, on the arrays of a real Simulation of the benchmark bed (``_beds.py``), ``--reps``
times; the figure is the median time per call.  A separate real run of ``--steps`` steps gives the rebuild
frequency and the end-to-end rate that the parts must add up to.
"""

from __future__ import annotations

import argparse
import copy
import json
import statistics
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))


def timeit(fn, reps: int) -> float:
    fn()
    times = []
    for _ in range(reps):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def clone(sim):
    """A copy of a Simulation with its own arrays (the compiled kernels shared)."""
    import dataclasses

    import numpy as np

    new = copy.copy(sim)
    for name, value in vars(sim).items():
        if isinstance(value, np.ndarray):
            setattr(new, name, value.copy())
    pl = sim.pairs
    new.pairs = dataclasses.replace(pl, **{f.name: getattr(pl, f.name).copy() for f in dataclasses.fields(pl)})
    return new


def kernel_args(sim):
    """Argument tuples of the engine's kernels for this simulation's current arrays."""
    p, pl = sim.params, sim.pairs
    m = sim.model
    ids = (m.normal.id, m.tangential.id, m.normal.history, m.history)
    gx, gy, gz = p.gravity
    kd = (sim.pos, sim.vel, sim.omg, sim.quat, sim.force, sim.torque, sim.mass, sim.inertia, sim.frozen, gx, gy, gz,
          sim.dt, sim.x_ref, 0.0, 0.0, 0.0, sim.energy)
    pf = ids + (sim.pos, sim.vel, sim.omg, sim.radius, sim.mass, sim.frozen, pl.pair_i, pl.pair_j, pl.history,
                sim.pn, sim.pt, p.length, p.width, sim.dt, sim.dt, pl.pair_force, pl.pair_couple,
                pl.pair_dissipation)
    ga = ids + (sim.pos, sim.vel, sim.omg, sim.radius, sim.mass, sim.frozen, pl.pair_i, pl.pair_j, pl.row_start,
                pl.col_start,
                pl.col_pairs, pl.pair_force, pl.pair_couple, pl.pair_dissipation, sim.base_plane, sim.base_hist,
                sim.pn, sim.pt, sim.dt, sim.dt, sim.force, sim.torque, sim.energy)
    return ids, kd, pf, ga


def build_parts(sim, reps: int) -> dict:
    """Time the pieces of a neighbour-list rebuild (neighbors.build and Simulation._rebuild)."""
    import numpy as np

    from chuteflow import neighbors as nb

    p = sim.params
    pos, rad, frozen = sim.pos, sim.radius, sim.frozen
    skin, lx, ly, nhist = p.skin, p.length, p.width, sim.model.history
    n = pos.shape[0]
    cell_size = 2.0 * float(rad.max()) + skin
    out = {}
    image = sim.image.copy()
    out["wrap_positions"] = timeit(lambda: nb.wrap_positions(pos, image, lx, ly), reps)
    out["cell_list"] = timeit(lambda: nb._cell_list(pos, cell_size, lx, ly), reps)
    cell, counts, members, ncx, ncy, ncz = nb._cell_list(pos, cell_size, lx, ly)
    row_start = np.zeros(n + 1, dtype=np.int64)
    dummy = np.empty(0, dtype=np.int32)
    out["scan_count"] = timeit(lambda: nb._scan(pos, rad, frozen, skin, lx, ly, cell, counts, members, ncx, ncy, ncz,
                                                row_start, dummy, False), reps)
    np.cumsum(row_start, out=row_start)
    pair_j = np.empty(int(row_start[-1]), dtype=np.int32)
    out["scan_fill"] = timeit(lambda: nb._scan(pos, rad, frozen, skin, lx, ly, cell, counts, members, ncx, ncy, ncz,
                                               row_start, pair_j, True), reps)
    old = sim.pairs
    pair_i = np.empty_like(pair_j)
    hist = np.zeros((pair_j.shape[0], nhist))
    out["transfer_history"] = timeit(lambda: nb._transfer(row_start, pair_j, old.row_start, old.pair_j, old.history,
                                                          hist, pair_i), reps)
    out["transpose"] = timeit(lambda: nb._transpose(n, pair_j), reps)
    npairs = pair_j.shape[0]
    out["allocate_pair_arrays"] = timeit(lambda: (np.zeros((npairs, 3)), np.zeros((npairs, 3)), np.zeros((npairs, 2)),
                                                  np.zeros((npairs, nhist))), reps)
    out["neighbors.build (all)"] = timeit(lambda: nb.build(pos, rad, frozen, skin, lx, ly, nhist, old), reps)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--size", type=lambda s: int(float(s)), default=10_000)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--model", choices=["linear", "walton"], default="linear")
    ap.add_argument("--reps", type=int, default=30, help="calls per kernel (median taken)")
    ap.add_argument("--steps", type=int, default=1000, help="steps of the real run (rebuild frequency)")
    ap.add_argument("--no-variants", action="store_true", help="skip the optimisation experiments")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)

    import _beds
    import numba
    import numpy as np
    from throughput import machine

    from chuteflow import forces, integrate

    numba.set_num_threads(min(args.threads, numba.config.NUMBA_NUM_THREADS))
    info = machine()
    unit = _beds.developed_tile(threads=1)
    tx, ty = _beds.grid_for(args.size, unit)
    bed = _beds.tile(unit, tx, ty, order="random")
    cfg = _beds.bed_config(bed, model=args.model, threads=args.threads)
    sim = _beds.start(cfg, bed)
    sim.run(steps=20)
    n = sim.pos.shape[0]
    print(f"chuteflow kernel profile: {n} spheres ({args.model}), {args.threads} thread(s), "
          f"{info.get('Model name', '?')}, load average {info.get('load_average')}, commit {info.get('commit')}")
    report: dict = dict(machine=info, particles=n, threads=args.threads, model=args.model)

    # -- end-to-end run: rate and rebuild frequency
    r0, s0 = sim.rebuilds, sim.step
    t = time.perf_counter()
    sim.run(steps=args.steps)
    wall = time.perf_counter() - t
    rebuilds = sim.rebuilds - r0
    rate = n * args.steps / wall
    pairs = sim.pairs.size
    contacts = sim.contact_count()
    print(f"\nreal run: {args.steps} steps in {wall:.2f} s = {rate:.3g} particle-steps/s "
          f"({1e9 / rate:.0f} ns/particle-step); {rebuilds} rebuilds (every {args.steps / max(rebuilds, 1):.0f} "
          f"steps); {pairs / n:.2f} listed pairs and {contacts / n:.2f} contacts per sphere "
          f"({100 * contacts / pairs:.0f}% of listed pairs touch)")
    report["run"] = dict(steps=args.steps, wall=wall, rate=rate, rebuilds=rebuilds, pairs=pairs, contacts=contacts)
    del s0

    # -- kernels one by one, on a copy of the state
    work = clone(sim)
    ids, kd, pf, ga = kernel_args(work)
    parts = {
        "kick_drift": timeit(lambda: integrate.kick_drift(*kd), args.reps),
        "pair_forces": timeit(lambda: forces.pair_forces(*pf), args.reps),
        "gather": timeit(lambda: forces.gather(*ga), args.reps),
    }
    t_rebuild = timeit(lambda: (work._rebuild(), work._compute_forces(work.dt)), max(5, args.reps // 3))
    ids, kd, pf, ga = kernel_args(work)
    bparts = build_parts(work, max(5, args.reps // 3))
    # one step of the compiled loop without a rebuild
    eng = work._eng
    p = work.params
    gx, gy, gz = p.gravity
    half_skin2 = 1e30  # never stop for a rebuild here

    def steps(k):
        pl = work.pairs
        eng.run_steps(k, work.pos, work.vel, work.omg, work.quat, work.radius, work.mass, work.inertia, work.frozen,
                      pl.pair_i, pl.pair_j, pl.row_start, pl.col_start, pl.col_pairs, pl.history, pl.pair_force,
                      pl.pair_couple, pl.pair_dissipation, work.base_plane, work.base_hist, work.pn, work.pt,
                      p.length, p.width, gx, gy, gz, work.dt, work.x_ref, work.drift, work.since, half_skin2,
                      work.force, work.torque, work.energy)

    t_step = timeit(lambda: steps(10), max(5, args.reps // 3)) / 10
    amort = t_rebuild * rebuilds / args.steps
    total = sum(parts.values()) + amort
    print(f"\n{'kernel':<34} {'ms/call':>9} {'ns/sphere':>10} {'share':>7}")
    print("-" * 63)
    for name, sec in parts.items():
        print(f"{name:<34} {1e3 * sec:>9.3f} {1e9 * sec / n:>10.1f} {100 * sec / total:>6.1f}%")
    print(f"{'rebuild, amortised per step':<34} {1e3 * amort:>9.3f} {1e9 * amort / n:>10.1f} "
          f"{100 * amort / total:>6.1f}%")
    print(f"{'sum of the parts':<34} {1e3 * total:>9.3f} {1e9 * total / n:>10.1f}")
    print(f"{'run_steps, one step (no rebuild)':<34} {1e3 * t_step:>9.3f} {1e9 * t_step / n:>10.1f}")
    print(f"{'real run, per step':<34} {1e3 * wall / args.steps:>9.3f} {1e9 * wall / args.steps / n:>10.1f}")
    print(f"\none rebuild (Simulation._rebuild + forces): {1e3 * t_rebuild:.2f} ms = "
          f"{t_rebuild / (sum(parts.values())):.1f} steps' worth; its parts:")
    for name, sec in bparts.items():
        print(f"  {name:<32} {1e3 * sec:>9.3f} ms")
    report.update(kernels=parts, rebuild=t_rebuild, rebuild_parts=bparts, step=t_step, amortised_rebuild=amort)

    if not args.no_variants:
        import _variants as V

        print("\noptimisation experiments (same arrays; each variant checked against the engine first):")
        var = {}
        ref = clone(work)
        _, _, pf_ref, _ = kernel_args(ref)
        base_pf = parts["pair_forces"]

        def check_pairs(kernel, extra=(), keys=("pair_force", "pair_couple")):
            a = clone(ref)
            b = clone(ref)
            forces.pair_forces(*kernel_args(a)[2])
            kernel(*kernel_args(b)[2], *extra)
            return all(np.array_equal(getattr(a.pairs, k), getattr(b.pairs, k)) for k in keys) and \
                np.array_equal(a.pairs.history, b.pairs.history)

        touching = np.any(work.pairs.pair_force != 0.0, axis=1).astype(np.uint8)
        knobs = [("control: a copy of the engine's pair_forces", {}),
                 ("min image by compare, not x - L rint(x/L)", dict(image="branch")),
                 ("idle pairs (out of contact twice) write nothing", dict(idle="skip")),
                 ("no per-pair dissipation output", dict(diss=False))]
        if args.model == "linear":
            knobs.append(("linear laws inlined, parameters via pn[s] views", dict(law="inline_view")))
            knobs.append(("linear laws inlined, scalar parameters", dict(law="inline")))
            knobs.append(("all four above", dict(image="branch", idle="skip", diss=False, law="inline")))
        for label, kw in knobs:
            kern = V.make_pair_forces(**kw)
            keys = ("pair_force", "pair_couple") + (("pair_dissipation",) if kw.get("diss", True) else ())
            ok = check_pairs(kern, (touching.copy(),), keys)
            t_new = timeit(lambda kern=kern: kern(*pf, touching), args.reps)
            var["pair_forces: " + label] = (t_new, base_pf, ok)
        var["kick_drift without quaternion"] = (timeit(lambda: V.kick_drift_no_quaternion(*kd), args.reps),
                                                parts["kick_drift"], True)
        wp = work.pairs
        gk = ids + (work.pos, work.vel, work.omg, work.quat, work.radius, work.mass, work.inertia, work.frozen,
                    wp.pair_i, wp.pair_j, wp.row_start, wp.col_start, wp.col_pairs, wp.pair_force, wp.pair_couple,
                    wp.pair_dissipation, work.base_hist, work.pn, work.pt, gx, gy, gz, work.dt, work.x_ref,
                    work.force, work.torque, work.energy)
        var["gather + kick_drift fused (2 regions/step)"] = (timeit(lambda: V.gather_kick_drift(*gk), args.reps),
                                                             parts["gather"] + parts["kick_drift"], True)
        x = np.zeros(n)
        fj = timeit(lambda: V.empty_region(x), args.reps * 3)
        print(f"  fork-join of one empty parallel region ({numba.get_num_threads()} threads): {1e6 * fj:.1f} us "
              f"(the engine has 3 per step: {3e6 * fj:.0f} us/step)")
        report["fork_join_us"] = 1e6 * fj
        print(f"  {'variant':<62} {'ms':>8} {'engine ms':>10} {'speed-up':>9}  same result")
        for name, (t_new, t_old, same) in var.items():
            print(f"  {name:<62} {1e3 * t_new:>8.3f} {1e3 * t_old:>10.3f} {t_old / t_new:>8.2f}x  {same}")
        report["variants"] = {k: dict(ms=1e3 * a, engine_ms=1e3 * b, same=c) for k, (a, b, c) in var.items()}

        # spatial order and skin: the engine as it is, on re-ordered / re-configured beds
        print("\n  engine on other beds (real runs of the same steps):")
        print(f"  {'bed':<28} {'pairs/N':>8} {'rebuilds':>8} {'ns/p-step':>10} {'vs default':>10}")
        rows = {}
        class NoSort(_beds.BenchSimulation):
            SORT_MIN = 1 << 62

        for label, order, skin, cls in (("default (skin 0.1)", "random", 0.1, _beds.BenchSimulation),
                                        ("random order, never sorted", "random", 0.1, NoSort),
                                        ("skin 0.05", "random", 0.05, _beds.BenchSimulation),
                                        ("skin 0.2", "random", 0.2, _beds.BenchSimulation),
                                        ("skin 0.3", "random", 0.3, _beds.BenchSimulation)):
            b = _beds.tile(unit, tx, ty, order=order)
            s = cls.from_bed(_beds.bed_config(b, model=args.model, threads=args.threads, skin=skin), b)
            s.run(steps=20)
            r0 = s.rebuilds
            t = time.perf_counter()
            s.run(steps=args.steps)
            w = time.perf_counter() - t
            rows[label] = dict(pairs=s.pairs.size / n, rebuilds=s.rebuilds - r0, ns=1e9 * w / (n * args.steps))
        for label, r in rows.items():
            print(f"  {label:<28} {r['pairs']:>8.2f} {r['rebuilds']:>8} {r['ns']:>10.0f} "
                  f"{rows['default (skin 0.1)']['ns'] / r['ns']:>9.2f}x")
        report["beds"] = rows
    if args.json:
        args.json.write_text(json.dumps(report, indent=1, default=float))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
