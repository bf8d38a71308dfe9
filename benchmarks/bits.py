"""The bits of a set of runs: a SHA-256 of each run's state after a fixed number of steps.

    python benchmarks/bits.py                      # every case, on the numba threads the run chooses
    NUMBA_NUM_THREADS=2 python benchmarks/bits.py --threads 2
    python benchmarks/bits.py --json out.json      # also write the digests

Run it with two versions of the code (e.g. ``PYTHONPATH=/path/to/other/src``) and compare the lines: a change
that must keep the default configuration's bits (and the others') prints the same digests.  The cases cover
every kernel family: Walton's model on the plane and on a frozen base, ``linear`` on both, a polydisperse
``linear`` bed, Hertz-Mindlin with rolling resistance between side walls, Walton's model between side walls.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

CELL = {"chute": {"length": 0.005, "width": 0.005}}
CASES = {
    "default": {},
    "frozen-base": {"base": {"kind": "frozen"}},
    "linear": {"contact": {"normal": "linear", "tangential": "linear-history"}},
    "linear-frozen": {"contact": {"normal": "linear", "tangential": "linear-history"}, "base": {"kind": "frozen"}},
    "linear-poly": {"contact": {"normal": "linear", "tangential": "linear-history"},
                    "particles": {"distribution": "uniform", "spread": 0.2}},
    "hertz-rolling-walls": {"contact": {"normal": "hertz", "tangential": "mindlin", "youngs_modulus": 1e7,
                                        "rolling": "sds", "rolling_friction": 0.1,
                                        "k_rolling": 10.0}, "walls": {"kind": "flat"}},
    "walton-walls": {"walls": {"kind": "flat"}},
}


def digest(sim) -> str:
    h = hashlib.sha256()
    for name in ("pos", "vel", "omg", "quat", "force", "torque", "energy"):
        h.update(getattr(sim, name).tobytes())
    h.update(sim.pairs.history.tobytes())
    return h.hexdigest()[:16]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=4000)
    ap.add_argument("--threads", type=int, default=None, help="run.threads (default: the run's own choice)")
    ap.add_argument("--cases", default=",".join(CASES), help="comma-separated case names")
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    from chuteflow import Config, Simulation

    out = {}
    for name in args.cases.split(","):
        data = json.loads(json.dumps(CASES[name]))
        for sec, values in CELL.items():
            data.setdefault(sec, {}).update(values)
        data.setdefault("particles", {}).setdefault("per_area", 5.0)
        if args.threads is not None:
            data.setdefault("run", {})["threads"] = args.threads
        sim = Simulation(Config.from_dict(data))
        sim.run(steps=args.steps)
        out[name] = digest(sim)
        print(f"{name:22s} {out[name]}  ({sim.step} steps, {sim.rebuilds} rebuilds)", flush=True)
    if args.json is not None:
        args.json.write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
