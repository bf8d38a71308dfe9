"""One chuteflow measurement in a fresh process: ``python benchmarks/_child.py '<json spec>'``.

Every configuration (size, model, threads) runs in its own process so that the thread count, the
numba thread pool and the memory high-water mark belong to that configuration alone.  The process
prints one JSON line (prefixed ``RESULT``) with the timing, the memory and the end-state observables.

Spec keys: ``bed`` (npz from :mod:`_beds`), ``model``, ``threads``, ``steps``, ``warm`` (steps before the
clock starts), ``base`` ("frozen"/"flat"), ``perturb`` ([seed, eps]: add eps * N(0, 1) to the mobile
velocities), ``unit`` (small npz used to load the compiled kernels before the memory baseline),
``orientations`` (integrate the quaternions, default true), ``skin`` (neighbour skin, default the beds' 0.1 d).
"""

from __future__ import annotations

import gc
import json
import resource
import sys
import time
from pathlib import Path


def _rss() -> int:
    try:
        import psutil

        return int(psutil.Process().memory_info().rss)
    except ImportError:  # Linux fallback
        with open("/proc/self/statm") as f:
            import os

            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


def _peak() -> int:
    return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss) * 1024  # Linux: kB


def observables(sim) -> dict:
    """Mean down-slope velocity of the mobile spheres, kinetic energies, pair contacts, at the current step."""
    import numpy as np

    v, w = sim.synchronous_velocities()
    mob = ~sim.frozen
    ke_t, ke_r = sim.kinetic_energy()
    return dict(mean_vx=float(v[mob, 0].mean()), ke_trans=ke_t, ke_rot=ke_r, contacts=sim.contact_count(),
                mean_vz=float(v[mob, 2].mean()), max_z=float(np.max(sim.pos[:, 2])))


def main(spec: dict) -> dict:
    t_start = time.perf_counter()
    import numba
    import numpy as np

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import _beds

    threads = int(spec.get("threads", 1))
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    base = spec.get("base", "frozen")
    model = spec.get("model", "linear")
    # load (or compile) every kernel on a small bed first, so that the memory baseline excludes the code
    if spec.get("unit"):
        z = np.load(spec["unit"])
        unit = {k: z[k] for k in z.files}
        small = _beds.start(_beds.bed_config(unit, model=model, threads=threads, base=base), unit)
        small.run(steps=3)
        if hasattr(small, "_sort"):  # the spatial re-ordering runs only for big beds: load its kernels too
            small._sort()
        small._rebuild()
        small._compute_forces(small.dt)
        small.run(steps=2)
        del small, unit
    t_warm = time.perf_counter() - t_start
    z = np.load(spec["bed"])
    bed = {k: z[k] for k in z.files}
    del z
    if spec.get("perturb"):
        seed, eps = spec["perturb"]
        if eps > 0:
            rng = np.random.default_rng(int(seed))
            mob = ~bed["frozen"]
            bed["vel"] = bed["vel"].copy()
            bed["vel"][mob] += eps * rng.normal(0.0, 1.0, (int(mob.sum()), 3))
    cfg = _beds.bed_config(bed, model=model, threads=threads, base=base,
                           orientations=bool(spec.get("orientations", True)), skin=float(spec.get("skin", _beds.SKIN)))
    gc.collect()
    rss0 = _rss()
    peak0 = _peak()
    t0 = time.perf_counter()
    sim = _beds.start(cfg, bed)
    t_build = time.perf_counter() - t0
    n = int(sim.pos.shape[0])
    warm = int(spec.get("warm", 20))
    sim.run(steps=warm)
    steps = int(spec["steps"])
    r0 = sim.rebuilds
    t0 = time.perf_counter()
    sim.run(steps=steps)
    wall = time.perf_counter() - t0
    peak1 = _peak()
    out = dict(spec)
    out.update(
        particles=n, mobile=int((~sim.frozen).sum()), steps=steps, warm=warm, wall=wall,
        rate=n * steps / wall, ns_per_particle_step=1e9 * wall / (n * steps), rebuilds=sim.rebuilds - r0,
        pairs=int(sim.pairs.size), build_s=t_build, warm_s=t_warm, threads_used=numba.get_num_threads(),
        rss_baseline=rss0, peak_before=peak0, peak_after=peak1,
        bytes_per_particle=(peak1 - rss0) / n, simulated_steps=warm + steps,
    )
    out.update(observables(sim))
    return out


def launch(spec: dict, env: dict | None = None, timeout: float | None = None) -> dict:
    """Run :func:`main` on ``spec`` in a fresh Python process; return its result dict."""
    import os
    import subprocess

    full_env = dict(os.environ)
    full_env.update(env or {})
    proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), json.dumps(spec)], capture_output=True,
                          text=True, env=full_env, timeout=timeout)
    for line in reversed(proc.stdout.splitlines()):
        if line.startswith("RESULT "):
            return json.loads(line[len("RESULT "):])
    raise RuntimeError(f"chuteflow child failed (exit {proc.returncode}):\n{proc.stdout[-2000:]}\n"
                       f"{proc.stderr[-4000:]}")


if __name__ == "__main__":
    result = main(json.loads(sys.argv[1]))
    print("RESULT " + json.dumps(result), flush=True)
