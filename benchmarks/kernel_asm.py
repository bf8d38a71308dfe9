"""Whether a change left the compiled kernels' machine code as it was: a speed check that timing noise cannot blur.

    NUMBA_CACHE_DIR=$(mktemp -d) PYTHONPATH=OLD/src python benchmarks/kernel_asm.py --json old.json
    NUMBA_CACHE_DIR=$(mktemp -d) PYTHONPATH=NEW/src python benchmarks/kernel_asm.py --json new.json
    python benchmarks/kernel_asm.py --compare old.json new.json

Compiles the kernels of three law sets on tiny beds (the default Walton-Braun + Walton; linear +
linear-history over a frozen base; Hertz-Mindlin with rolling resistance and side walls), serial
(``--threads 1``) or parallel (``--threads 2``), then hashes the machine code of every compiled chuteflow
dispatcher and signature, with the symbol names, local labels and addresses that differ from build to build
replaced.  An empty ``NUMBA_CACHE_DIR`` is needed: a kernel loaded from numba's cache has no assembly to show.
``--compare`` lists the kernels whose code differs (with their instruction counts) and those only one side
has.  Equal hashes mean the same instructions, so the same speed; a difference is then timed
(``throughput.py``, alternated).  The parallel builds' outlined loops get numbered names that the
normalisation does not always catch: a difference there at an equal instruction count is naming.
"""

from __future__ import annotations

import argparse
import gc
import hashlib
import json
import re
import sys
from pathlib import Path

BEDS = (
    {},
    {"contact": {"normal": "linear", "tangential": "linear-history"}, "base": {"kind": "frozen"}},
    {"contact": {"normal": "hertz", "tangential": "mindlin", "youngs_modulus": 1e7, "poisson": 0.3,
                 "rolling": "sds", "rolling_friction": 0.1, "k_rolling": 100.0},
     "walls": {"kind": "flat", "friction": 0.3}},
)
SKIP = (".file", ".loc", ".section", ".ident", ".Lfunc", ".Ltmp", ".Ldebug", ".cfi")
NAMES = re.compile(r"_ZN\S+|\.L\w+|cfunc\S+|\$\S+|__numba_parfor_gufunc\S*|\b0x[0-9a-f]+\b")


def dump(threads: int) -> dict[str, tuple[str, int]]:
    from numba.core.registry import CPUDispatcher

    from chuteflow import Config, Simulation

    for bed in BEDS:
        Simulation(Config.from_dict({"particles": {"per_area": 1.0}, "run": {"threads": threads}, **bed})).run(steps=3)
    out = {}
    for obj in gc.get_objects():
        if not isinstance(obj, CPUDispatcher) or not obj.signatures:
            continue
        module = getattr(obj.py_func, "__module__", "") or ""
        if not module.startswith("chuteflow"):
            continue
        for sig, asm in obj.inspect_asm().items():
            body = [NAMES.sub("SYM", line.split("#")[0].strip()) for line in asm.splitlines()]
            body = [line for line in body if line and not line.startswith(SKIP)]
            out[f"{module}.{obj.py_func.__qualname__}{sig}"] = (hashlib.sha1("\n".join(body).encode()).hexdigest(),
                                                                len(body))
    return out


def compare(a: dict, b: dict) -> int:
    same = [k for k in a if k in b and a[k][0] == b[k][0]]
    differ = [k for k in a if k in b and a[k][0] != b[k][0]]
    print(f"{len(same)} kernels the same machine code, {len(differ)} different, {len(set(a) - set(b))} only in the "
          f"first, {len(set(b) - set(a))} only in the second")
    empty = [k for k in same if a[k][1] == 0]
    if empty:
        print(f"  ({len(empty)} with no assembly: loaded from numba's cache; set an empty NUMBA_CACHE_DIR)")
    for k in differ:
        print(f"  differs: {k.split('(')[0]} ({a[k][1]} -> {b[k][1]} instructions)")
    for k in sorted(set(a) ^ set(b)):
        print(f"  only in the {'first' if k in a else 'second'}: {k[:150]}")
    return 0 if not differ and set(a) == set(b) else 1


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", type=Path, default=None, help="write the kernels' hashes here")
    ap.add_argument("--threads", type=int, default=1, help="1: the serial builds; 2: the parallel ones")
    ap.add_argument("--compare", nargs=2, type=Path, metavar=("FIRST", "SECOND"))
    args = ap.parse_args(argv)
    if args.compare:
        return compare(*(json.loads(p.read_text()) for p in args.compare))
    out = dump(args.threads)
    print(f"{len(out)} compiled kernels and signatures")
    if args.json:
        args.json.write_text(json.dumps(out, indent=0))
    return 0


if __name__ == "__main__":
    sys.exit(main())
