"""The basal slip and the basal layer's density against base roughness (issue 14), from a roughness sweep.

    python docs/roughness/roughness.py ~/chuteflow-studies/roughness > docs/roughness/README.md

Every case of ``examples/sweeps/roughness.toml`` runs its whole ``run.duration`` (its averaging window is as
long as the run and ``run.stop_early`` is off), started on the flowing branch, so that each is measured over
the same window, whatever its regime: the snapshots (``output.snapshot_interval`` apart) from ``WINDOW`` of
the run on.  For each snapshot: the mean velocity of the free spheres, the basal slip (the mean u_x of the
free spheres whose centres lie in the 1 d slab above the base's top, ``summary.json``'s ``basal_slab``; all
spheres have one mass) and that slab's solids fraction by count (their volume over the slab's, L W d).  Each
series' mean has a 95 % interval from batch means (``chuteflow.measure.steady``: the batches hold about two
statistical inefficiencies of the series, ``measure.correlation.integrated_time``, at least 4), so a
drifting series gets a wide interval rather than a false one; each case's regime verdict is listed beside it.

The verdict on "the basal slip decreases as the base gets rougher" compares neighbours in roughness (d_base
= d, coverage 0 -> 25 -> 50 -> 100 %) with ``chuteflow.reproduce.evidence.order``: it holds when every step up
lowers the slip with disjoint intervals, fails when one raises it with disjoint intervals, and is
inconclusive otherwise.  The fully covered bases of other sphere sizes are compared the same way (an
observation: no claim is tested on them).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from chuteflow.io.dump import list_dumps, read_dump_frame
from chuteflow.measure.correlation import integrated_time
from chuteflow.measure.steady import block_interval, blocks_for
from chuteflow.reproduce.evidence import FAILS, HOLDS, INCONCLUSIVE, order

#: the measured window starts at this fraction of the run (the rest is the start's transient)
WINDOW = 0.2


def snapshot_series(case: Path, top: float, d: float, area: float, t0: float) -> dict[str, np.ndarray]:
    """Per snapshot at t >= t0 (s): time, mean velocity of the free spheres, basal slip and basal solids
    fraction (count) of the slab [top, top + d) (m)."""
    rows = []
    for path in list_dumps(case):
        f = read_dump_frame(path, 0)
        if f.time is None or f.time < t0 - 1e-9:
            continue
        free = ~f.frozen
        z = f.positions[:, 2]
        vx = f.velocities[:, 0]
        slab = free & (z >= top) & (z < top + d)
        vol = float(np.sum(4.0 / 3.0 * math.pi * f.radii[slab] ** 3))
        rows.append((f.time, float(vx[free].mean()), float(vx[slab].mean()) if slab.any() else math.nan,
                     vol / (area * d)))
    a = np.array(rows, dtype=float).reshape(-1, 4)
    return {"t": a[:, 0], "u": a[:, 1], "slip": a[:, 2], "phi": a[:, 3]}


def interval(y: np.ndarray) -> dict:
    """Mean and 95 % interval of a series from batch means of about two statistical inefficiencies each."""
    y = y[np.isfinite(y)]
    ct = integrated_time(y)
    g = ct.g_bound  # an unmeasured correlation: its lower bound (at most TRUST effective samples), flagged
    out = block_interval(y, blocks_for(y.size / g))
    out["n_eff"] = y.size / g
    out["n_eff_measured"] = ct.measured
    return out


def row(case: Path) -> dict:
    s = json.loads((case / "summary.json").read_text())
    c = json.loads((case / "case.json").read_text())
    cfg = c["config"]
    b = s["base"]
    top, top_d = b["basal_slab"]
    d = top_d - top
    chute = cfg["chute"]
    t_end = s["simulated_time"]
    ser = snapshot_series(case, top, d, chute["length"] * chute["width"], WINDOW * t_end)
    r = {"label": c.get("label", case.name), "ratio": b["diameter_ratio"] or 0.0,
         "areal": b["areal_fraction"] if b["spheres"] else 0.0, "regime": s["regime"], "t": t_end,
         "t0": WINDOW * t_end, "snapshots": int(ser["t"].size),
         "coverage": cfg["base"]["coverage"] if b["spheres"] else 0.0}
    for k in ("u", "slip", "phi"):
        iv = interval(ser[k])
        r[k], r[f"{k}_lo"], r[f"{k}_hi"], r[f"{k}_neff"] = iv["mean"], iv["low"], iv["high"], iv["n_eff"]
    return r


def g(x) -> str:
    return f"{x:.3g}" if isinstance(x, int | float) and x is not None and math.isfinite(x) else "n/a"


def iv(r: dict, k: str) -> str:
    lo, hi = r.get(f"{k}_lo"), r.get(f"{k}_hi")
    return f"{g(r[k])} [{g(lo)}, {g(hi)}]" if lo is not None and math.isfinite(lo) else g(r[k])


#: a step's outcome (``evidence.order``) in words
WORDS = {-1: "lower", 1: "higher", 0: "not resolved at 95 %"}


def slip_steps(series: list[dict]) -> list[int]:
    """``evidence.order`` of the slip at each step from one case of ``series`` to the next."""
    return [order(b["slip_lo"], b["slip_hi"], a["slip_lo"], a["slip_hi"]) for a, b in
            zip(series, series[1:], strict=False)]


def verdict(series: list[dict]) -> tuple[str, str]:
    """Does the slip fall at each step up in roughness (areal fraction)?"""
    steps = slip_steps(series)
    if steps and all(o < 0 for o in steps):
        v = HOLDS
    elif any(o > 0 for o in steps):
        v = FAILS
    else:
        v = INCONCLUSIVE
    return v, "; ".join(f"{a['label']} -> {b['label']}: {WORDS[o]}" for a, b, o in
                        zip(series, series[1:], steps, strict=False))


def main(out: Path) -> None:
    rows = [row(c) for c in sorted((out / "cases").iterdir()) if (c / "summary.json").is_file()]
    rows.sort(key=lambda r: (r["ratio"] not in (0.0, 1.0), r["ratio"], r["areal"]))
    print("# Basal slip against base roughness (issue 14)\n")
    cfg = json.loads((sorted((out / "cases").iterdir())[0] / "case.json").read_text())["config"]
    ch, pa, run = cfg["chute"], cfg["particles"], cfg["run"]
    print(f"Sweep `examples/sweeps/roughness.toml` ({len(rows)} cases finished): the rough-base chute of Silbert et "
          "al. (2001) in reduced units (d = m = g = 1; k_n = 2e5, gamma_n = 50, mu = 0.5 for spheres and base, "
          f"dt = {run['dt']:g}), {pa['per_area']:g} spheres per d^2 at {ch['angle']:g} deg in a {ch['length']:g} d x "
          f"{ch['width']:g} d cell, started as a plug at {cfg['init']['mean_velocity']:g} sqrt(g d) (the "
          "flowing branch), on the flat plane and on frozen bases; velocities in sqrt(g d), times in sqrt(d/g). "
          "Built by `python docs/roughness/roughness.py DIR` (this page is its output). Every case runs its "
          "whole duration and is measured over the same window, from "
          f"{WINDOW:g} of its run to its end, on its snapshots: means with 95 % batch-means intervals "
          "(n_eff: effective samples of the series), whatever the regime (listed: a drifting series gets a "
          "wide interval).\n")
    print("| case | d_base / d | areal fraction covered | regime | window | snapshots | mean velocity [95 %] | "
          "basal slip [95 %] (n_eff) | slip / mean velocity | basal solids fraction [95 %] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        ratio = r["slip"] / r["u"] if r["u"] else math.nan
        print(f"| {r['label']} | {g(r['ratio'])} | {g(r['areal'])} | {r['regime']} | {g(r['t0'])}-{g(r['t'])} | "
              f"{r['snapshots']} | {iv(r, 'u')} | {iv(r, 'slip')} ({r['slip_neff']:.1f}) | {g(ratio)} | "
              f"{iv(r, 'phi')} |")
    series = [r for r in rows if r["ratio"] in (0.0, 1.0)]
    v, why = verdict(series)
    print(f"\n**The basal slip decreases as the base gets rougher** (d_base = d, coverage 0 -> 25 -> 50 -> 100 %): "
          f"**{v}** ({why}).")
    sizes = sorted((r for r in rows if r["ratio"] > 0.0 and r["coverage"] == 1.0), key=lambda r: r["ratio"])
    if len(sizes) > 1:
        steps = slip_steps(sizes)
        print("\nBy the base spheres' size at full coverage (an observation, no claim of the paper): the basal "
              "slip " + " -> ".join(f"{iv(r, 'slip')} (d_base / d = {g(r['ratio'])})" for r in sizes) + ": "
              + "; ".join(f"{g(a['ratio'])} -> {g(b['ratio'])}: {WORDS[o]}" for a, b, o in
                          zip(sizes, sizes[1:], steps, strict=False)) + ".")


if __name__ == "__main__":
    main(Path(sys.argv[1]).expanduser())
