"""The GPU check's results judged, one line each (``benchmarks/gpu_check.sh`` step 5):

    python benchmarks/gpu_verdict.py OUT          # reads OUT/*.json, writes OUT/verdict.json; exit 1 on a failure

- **agreement** (``agreement-*.json``): every state array of the GPU engine within 1e-11 of its largest
  magnitude of the CPU engine's (``tests/gpu/test_engine.py``'s stated tolerance: the engines sum each sphere's
  contacts in different orders), with touching pairs to compare and the same rebuilds; the largest ratio is
  printed beside 5e-13, the most the simulator gave;
- **rebuild** (``rebuild.json``): the device rebuild gives the host rebuild's bits and contact table;
- **ensemble** (``ensemble.json``): each system of the ensemble has the bits it has alone, after the same steps;
- **speed** (``gpu.json``): particle-steps/s at each size, the CPU engine's on the same bed, the Walton
  study's ensemble rate (reported, not judged: the targets are issue 15's, >= 5e8 at 1e6 spheres).

A missing or unreadable file is a failure named as such (its step timed out or crashed: see log.txt).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from chuteflow.gpu.agreement import ARRAYS  # what the agreement runs compare

TOL = 1e-11  # tests/gpu/test_engine.py
SIMULATOR = 5e-13  # the largest ratio the simulator gave (linear + rolling + walls)


def load(path: Path) -> tuple[dict | None, str]:
    try:
        text = path.read_text().strip()
        try:
            return json.loads(text), ""
        except ValueError:  # a line printed before the JSON object: the object is the last line
            return json.loads(text.splitlines()[-1]), ""
    except (OSError, ValueError, IndexError) as exc:
        return None, f"{path.name}: none or unreadable ({type(exc).__name__}); its step failed or ran out of time"


def agreement(d: dict) -> tuple[bool, str]:
    worst, name = 0.0, ""
    for a in ARRAYS:
        v = d[a]
        if v["diff"] is None:
            return False, f"{a}: the engines' arrays differ in shape"
        r = v["diff"] / v["scale"] if v["scale"] else (0.0 if v["diff"] == 0.0 else float("inf"))
        if r > worst:
            worst, name = r, a
    ok = worst <= TOL and d["most_touching_pairs"] >= 4 and d["rebuilds"][0] == d["rebuilds"][1]
    return ok, (f"largest |gpu - cpu| / scale {worst:.2g} ({name}; tolerance {TOL:g}, simulator <= {SIMULATOR:g}); "
                f"{d['most_touching_pairs']} touching pairs, rebuilds {d['rebuilds']}, {d['steps']} steps on "
                f"{d['device']}")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    out = Path(argv[0] if argv else "/tmp/gpu-check")
    rows: list[dict] = []

    def row(check: str, ok: bool | None, text: str) -> None:
        rows.append({"check": check, "ok": ok, "text": text})
        print(f"{'PASS' if ok else 'report' if ok is None else 'FAIL':6} {check}: {text}")

    for case in ("walton", "linear-rolling-walls"):
        d, why = load(out / f"agreement-{case}.json")
        row(f"agreement {case}", *(agreement(d) if d else (False, why)))
    d, why = load(out / "rebuild.json")
    if d:
        diff = max(d["largest_difference"].values())
        ok = diff == 0.0 and d["same_table"] and d["same_rows"] and d["wrap_same"] and d["same_image"]
        row("device rebuild", ok, f"largest difference from the host rebuild {diff:g}, same table {d['same_table']}, "
            f"same wrap {d['wrap_same']}; rebuilds {d['rebuilds']}, on the device {d['device_rebuilds']}")
    else:
        row("device rebuild", False, why)
    d, why = load(out / "ensemble.json")
    if d:
        diff = max(d["largest_difference"].values())
        same_steps = all(a == b for a, b in d["steps"])
        row("ensemble", diff == 0.0 and same_steps, f"largest difference from the systems alone {diff:g} over "
            f"{len(d['steps'])} systems, {d['batches']} batches, same steps {same_steps}")
    else:
        row("ensemble", False, why)
    d, why = load(out / "gpu.json")
    if d:
        for r in d["sizes"]:
            row(f"speed N={r['spheres']:,}", None, f"{r['rate']:.3g} particle-steps/s ({r['steps']} steps, "
                f"{r['rebuilds']} rebuilds, {r['wall_s']:.2f} s)")
        if d.get("cpu"):
            c = d["cpu"]
            big = max(d["sizes"], key=lambda r: r["spheres"])
            row("speed CPU engine", None, f"N={c['spheres']:,} on {c['threads']} threads: {c['rate']:.3g} "
                f"particle-steps/s; the GPU engine {big['rate'] / c['rate']:.3g}x")
        if d.get("ensemble"):
            e = d["ensemble"]
            row("speed Walton ensemble", None, f"{e['cases']} cases, {e['spheres']:,} spheres: {e['rate']:.3g} "
                f"particle-steps/s; the study at that rate {e['study_wall_s'] / 60:.3g} min")
    else:
        row("speed", False, why)
    failed = [r["check"] for r in rows if r["ok"] is False]
    (out / "verdict.json").write_text(json.dumps({"rows": rows, "failed": failed}, indent=1))
    print(f"gpu_verdict: {len(failed)} failed" + (f" ({', '.join(failed)})" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    raise SystemExit(main())
