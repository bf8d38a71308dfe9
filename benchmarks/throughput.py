"""Throughput of chuteflow on dense chute beds: particle-steps per second and peak memory per particle.

    python benchmarks/throughput.py                      # 10^3, 10^4, 10^5 spheres; both models; 1 and 2 threads
    python benchmarks/throughput.py --huge               # also 10^6 (~1.3 GB, ~15 min more on 2 cores)
    python benchmarks/throughput.py --quick              # smoke test: 10^3 and 10^4, 50 steps
    python benchmarks/throughput.py --sizes 1e4 --threads 1 --models linear --steps 1000 --json out.json

The bed (see ``_beds.py``): reduced units, LAMMPS ``bench/in.chute`` parameters (kn = 2e5, gamma_n = 50,
mu = 0.5, dt = 1e-4, skin = 0.1, 26 degrees), a frozen random monolayer base, ~20 spheres per d^2 (about
17 d deep), settled and flowing (mean velocity ~1 sqrt(g d)); a bed of N spheres is a grid of copies of one
settled 10 d x 5 d tile of 1,033 spheres.  Each (size, model, threads) runs in a fresh process: kernels are
loaded from numba's cache on a small bed, then the bed is built, ``--warm`` steps run, and ``--steps`` steps
are timed.  particle-steps/s counts every sphere (mobile and frozen), as LAMMPS counts atoms.  Memory is
the growth of the process's peak RSS (ru_maxrss) over its RSS just before the Simulation is built, divided by
the number of spheres: the Simulation's arrays, the contact table and every temporary of the run (it
resolves only beds much larger than the 1,033-sphere warm-up bed: the 10^3 row is not a measurement).
``--repeat R`` runs each configuration in R fresh processes and keeps the fastest (for a busy machine).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import platform
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import _child  # noqa: E402

MODEL_NAMES = {"linear": "linear + linear-history", "walton": "walton-braun + walton", "hertz": "hertz + mindlin"}


def machine() -> dict:
    """CPU model and core count (lscpu), date, commit, load average."""
    info = {"date": time.strftime("%Y-%m-%d %H:%M %Z"), "python": platform.python_version()}
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True).stdout
        for line in out.splitlines():
            key, _, value = line.partition(":")
            if key.strip() in ("Model name", "CPU(s)", "Core(s) per socket", "Thread(s) per core"):
                info[key.strip()] = value.strip()
    except OSError:
        pass
    try:
        info["commit"] = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                                        cwd=HERE).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "src"], capture_output=True, text=True,
                               cwd=HERE).stdout.strip()
        if dirty:
            info["commit"] += " (src modified)"
    except OSError:
        pass
    try:
        import os

        info["load_average"] = [round(x, 2) for x in os.getloadavg()]
    except OSError:
        pass
    try:
        import numba

        info["numba"] = numba.__version__
    except ImportError:
        pass
    return info


def prepare_beds(sizes: list[int], base: str, order: str, log=print) -> tuple[Path, dict[int, Path]]:
    """The settled unit tile and, per size, a tiled bed saved to benchmarks/.cache (built once)."""
    import _beds
    import numpy as np

    unit = _beds.developed_tile(base=base, threads=1, log=log)
    unit_path = _beds.CACHE / f"unit-{base}.npz"
    np.savez(unit_path, **unit)
    paths = {}
    for n in sizes:
        tx, ty = _beds.grid_for(n, unit)
        key = hashlib.sha1(unit["pos"].tobytes()).hexdigest()[:10]
        path = _beds.CACHE / f"bed-{base}-{key}-{tx}x{ty}-{order}.npz"
        if not path.exists():
            bed = _beds.tile(unit, tx, ty, order=order)
            tmp = path.with_suffix(".tmp.npz")
            np.savez(tmp, **bed)
            tmp.replace(path)
        paths[n] = path
    return unit_path, paths


def print_table(rows: list[dict], file=sys.stdout) -> None:
    head = (f"{'N':>9} {'model':<24} {'thr':>3} {'steps':>6} {'wall s':>8} {'p-steps/s':>10} {'ns/p-step':>9} "
            f"{'rebuilds':>8} {'pairs/N':>7} {'bytes/N':>8}")
    print(head, file=file)
    print("-" * len(head), file=file)
    for r in rows:
        print(f"{r['particles']:>9} {MODEL_NAMES[r['model']]:<24} {r['threads']:>3} {r['steps']:>6} {r['wall']:>8.2f} "
              f"{r['rate']:>10.3g} {r['ns_per_particle_step']:>9.0f} {r['rebuilds']:>8} "
              f"{r['pairs'] / r['particles']:>7.2f} {r['bytes_per_particle']:>8.0f}", file=file)


def summarize(rows: list[dict]) -> list[str]:
    """The issue-6 ratios: walton/linear cost, scaling 10^4 -> largest, 2-thread speed-up, memory."""
    lines = []
    by = {(r["size"], r["model"], r["threads"]): r for r in rows}
    sizes = sorted({r["size"] for r in rows})
    threads = sorted({r["threads"] for r in rows})
    for n in sizes:
        for t in threads:
            a, b = by.get((n, "walton", t)), by.get((n, "linear", t))
            if a and b:
                ratio = a["ns_per_particle_step"] / b["ns_per_particle_step"]
                lines.append(f"walton/linear cost, N~{n:.0e}, {t} thr: {ratio:.2f} (target <= 1.5)")
    if len(sizes) > 1:
        lo = 10_000 if 10_000 in sizes else sizes[0]
        hi = sizes[-1]
        for m in ("linear", "walton"):
            for t in threads:
                a, b = by.get((hi, m, t)), by.get((lo, m, t))
                if a and b and hi != lo:
                    lines.append(f"scaling {m}, {t} thr: cost(N~{hi:.0e}) / cost(N~{lo:.0e}) = "
                                 f"{a['ns_per_particle_step'] / b['ns_per_particle_step']:.2f} (target < 1.3 to 1e6)")
    if 1 in threads and 2 in threads:
        for n in sizes:
            for m in ("linear", "walton"):
                a, b = by.get((n, m, 2)), by.get((n, m, 1))
                if a and b:
                    lines.append(f"2-thread speed-up {m}, N~{n:.0e}: {a['rate'] / b['rate']:.2f}")
    big = [r for r in rows if r["size"] == sizes[-1]]
    if big:
        worst = max(big, key=lambda r: r["bytes_per_particle"])
        lines.append(f"peak memory at N = {worst['particles']}: {worst['bytes_per_particle']:.0f} bytes/particle "
                     f"(target <= 1000 at 1e6)")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=lambda s: [int(float(x)) for x in s.split(",")], default=None,
                    help="comma-separated sphere counts (default 1e3,1e4,1e5)")
    ap.add_argument("--huge", action="store_true", help="add 1e6 spheres (needs ~1.5 GB and ~20 min on 2 cores)")
    ap.add_argument("--threads", type=lambda s: [int(x) for x in s.split(",")], default=[1, 2],
                    help="comma-separated numba thread counts (default 1,2)")
    ap.add_argument("--models", type=lambda s: s.split(","), default=["linear", "walton"],
                    help="comma-separated: linear (linear + linear-history), walton (walton-braun + walton), "
                         "hertz (hertz + mindlin)")
    ap.add_argument("--steps", type=int, default=None, help="timed steps per configuration (default 400)")
    ap.add_argument("--warm", type=int, default=20, help="steps run before the clock starts (default 20)")
    ap.add_argument("--base", choices=["frozen", "flat"], default="frozen")
    ap.add_argument("--order", choices=["random", "tiled", "sorted"], default="random",
                    help="particle order in memory: random (as chuteflow's own initial state), tiled, sorted")
    ap.add_argument("--repeat", type=int, default=1,
                    help="fresh processes per configuration; the fastest is reported (default 1)")
    ap.add_argument("--quick", action="store_true", help="smoke test: sizes 1e3,1e4 and 50 steps")
    ap.add_argument("--json", type=Path, default=None, help="also write the results to this file")
    args = ap.parse_args(argv)
    for m in args.models:
        if m not in MODEL_NAMES:
            ap.error(f"--models: unknown model {m!r} (use linear, walton, hertz)")
    sizes = args.sizes or ([1_000, 10_000] if args.quick else [1_000, 10_000, 100_000])
    if args.huge and 1_000_000 not in sizes:
        sizes.append(1_000_000)
    steps = args.steps or (50 if args.quick else 400)

    info = machine()
    print(f"chuteflow throughput: {info.get('Model name', '?')}, {info.get('CPU(s)', '?')} CPUs, "
          f"load average {info.get('load_average')}, commit {info.get('commit', '?')}, {info['date']}", flush=True)
    unit_path, beds = prepare_beds(sizes, args.base, args.order)
    rows = []
    for n in sizes:
        for model in args.models:
            for t in args.threads:
                spec = dict(bed=str(beds[n]), unit=str(unit_path), model=model, threads=t, steps=steps,
                            warm=args.warm, base=args.base, size=n)
                tries = [_child.launch(spec) for _ in range(max(1, args.repeat))]
                r = max(tries, key=lambda x: x["rate"])
                r["rates_all"] = [x["rate"] for x in tries]
                rows.append(r)
                print(f"  N={r['particles']:>8} {model:<7} {t} thr: {r['rate']:.3g} particle-steps/s, "
                      f"{r['bytes_per_particle']:.0f} B/particle, {r['rebuilds']} rebuilds", flush=True)
    print()
    print_table(rows)
    print()
    for line in summarize(rows):
        print(line)
    info["load_average_end"] = machine().get("load_average")
    if args.json:
        args.json.write_text(json.dumps(dict(machine=info, order=args.order, base=args.base, results=rows,
                                             summary=summarize(rows)), indent=1))
        print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
