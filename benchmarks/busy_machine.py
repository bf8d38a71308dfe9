"""Threads on a shared machine: the default case's step rate with one core kept busy by another process.

    python benchmarks/busy_machine.py [--steps 4000]

Runs the default config (500 spheres) for ``--steps`` steps in fresh processes: 1 thread, 2 threads, and the
default thread count (``chuteflow.threads``: the cores idle at start), first on a quiet machine, then with a
busy-loop process pinned to the last core.  Prints each run's stepping time (``sim.wall_time``, set-up and
compilation excluded) and the ratios to the 1-thread time of the same condition.  Target (issue 12): the default
at most 1.3x the 1-thread time when one of two cores is busy.  Needs >= 2 cores; run it on an otherwise idle
machine.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

CHILD = """
import json, sys, numba
from chuteflow import Config, Simulation
threads = None if sys.argv[1] == "default" else int(sys.argv[1])
sim = Simulation(Config.from_dict({"run": {"threads": threads}}))
sim.run(steps=200)  # warm: compile and first neighbour lists
w0 = sim.wall_time
sim.run(steps=int(sys.argv[2]))
print(json.dumps({"threads": numba.get_num_threads(), "seconds": sim.wall_time - w0}))
"""


def measure(threads: str, steps: int) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, threads, str(steps)], capture_output=True, text=True,
                         check=True, timeout=3600)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=4000)
    args = ap.parse_args()
    cores = sorted(os.sched_getaffinity(0))
    if len(cores) < 2:
        sys.exit("needs >= 2 cores")
    for condition in ("quiet", "one core busy"):
        hog = None
        if condition != "quiet":
            hog = subprocess.Popen(["taskset", "-c", str(cores[-1]), sys.executable, "-c", "while True: pass"])
            time.sleep(1.0)
        try:
            base = measure("1", args.steps)
            for t in ("1", "2", "default"):
                r = base if t == "1" else measure(t, args.steps)
                print(f"{condition:14s} threads={t:8s} (ran {r['threads']}): {r['seconds']:8.2f} s, "
                      f"{500 * args.steps / r['seconds']:.3g} particle-steps/s, "
                      f"{r['seconds'] / base['seconds']:.2f}x the 1-thread time", flush=True)
        finally:
            if hog is not None:
                hog.kill()


if __name__ == "__main__":
    main()
