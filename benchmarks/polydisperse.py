"""Throughput of a polydisperse bed against the monodisperse one of the same count (issue 13's target:
within 1.3x), in one process, alternating the two.

    python benchmarks/polydisperse.py                       # 20 per d^2 in Walton's 10 d cell (2,000 spheres)
    python benchmarks/polydisperse.py --per-area 5 --spread 0.3 --rounds 5

Each bed starts from chuteflow's own random initial state, runs ``--warm`` s of simulated time (the loose
column collapses onto the plane and flows), then the two are timed in turn for ``--steps`` steps, ``--rounds``
times; rebuilds included (particle-steps per second of wall time, the figure a run's log prints).  The
polydisperse bed (uniform diameters in [d (1 - spread), d (1 + spread)]) has more neighbours per sphere
around its large spheres, its cells are sized by the largest diameter, and its dt is shorter (its smallest
pair), which the per-step rate does not count.
"""

from __future__ import annotations

import argparse
import statistics
import time


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--per-area", type=float, default=20.0)
    ap.add_argument("--spread", type=float, default=0.2)
    ap.add_argument("--warm", type=float, default=0.2, help="simulated seconds before timing")
    ap.add_argument("--steps", type=int, default=20_000)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args(argv)

    from chuteflow import Config, Simulation

    beds = {}
    for name, sizes in (("monodisperse", {}), ("polydisperse", {"distribution": "uniform", "spread": args.spread})):
        cfg = Config.from_dict({"particles": {"per_area": args.per_area, **sizes},
                                "run": {"threads": args.threads}})
        sim = Simulation(cfg)
        sim.run(duration=args.warm)
        beds[name] = sim
    rates: dict[str, list[float]] = {k: [] for k in beds}
    for _ in range(args.rounds):
        for name, sim in beds.items():
            r0 = sim.rebuilds
            t = time.perf_counter()
            sim.run(steps=args.steps)
            wall = time.perf_counter() - t
            rates[name].append(sim.n_mobile * args.steps / wall)
            print(f"  {name:<13} {sim.n_mobile * args.steps / wall:10.3g} particle-steps/s  "
                  f"({sim.rebuilds - r0} rebuilds, {sim.pairs.size / sim.n_mobile:.2f} listed pairs and "
                  f"{sim.contact_count() / sim.n_mobile:.2f} contacts per sphere, dt = {sim.dt:.3g} s)")
    mono, poly = (statistics.median(rates[k]) for k in ("monodisperse", "polydisperse"))
    n = beds["monodisperse"].n_mobile
    print(f"\n{n} spheres, {args.per_area:g} per d^2, uniform spread {args.spread:g}, {args.threads} thread(s), "
          f"median of {args.rounds} rounds of {args.steps} steps after {args.warm:g} s:")
    print(f"monodisperse {mono:.3g}, polydisperse {poly:.3g} particle-steps/s: the polydisperse bed costs "
          f"{mono / poly:.2f}x per particle-step (target <= 1.3x); per simulated second "
          f"{mono / poly * beds['monodisperse'].dt / beds['polydisperse'].dt:.2f}x (its dt is shorter)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
