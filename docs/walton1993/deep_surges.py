"""Surges of a deep bed: how often and how far its mean velocity leaves its usual level (issue 11).

    python docs/walton1993/deep_surges.py RUN... [--from 10] [--rise 0.3]

For each run directory, over [t_from, end] of ``timeseries.nc``: the median of the mean velocity U, the share of
the time U spends more than ``rise`` m/s above it, the number of such excursions (surges: U crossing
median + rise upwards, each ending when U falls back below median + rise / 2) and their peaks, and the mean
velocity's correlation time and effective samples (``measure.correlation.integrated_time``: a bound where the
record does not measure it), as a Markdown table.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import xarray as xr

from chuteflow.measure.correlation import integrated_time


def surges(t: np.ndarray, u: np.ndarray, rise: float) -> dict:
    med = float(np.median(u))
    up, down = med + rise, med + 0.5 * rise
    peaks, inside, peak = [], False, 0.0
    for x in u:
        if not inside and x > up:
            inside, peak = True, x
        elif inside:
            peak = max(peak, x)
            if x < down:
                peaks.append(peak)
                inside = False
    if inside:
        peaks.append(peak)
    dt = float(t[1] - t[0])
    ct = integrated_time(u, dt)
    # tau_int as a value only where the window measures it, else as its lower bound
    return {"median": med, "share": float(np.mean(u > up)), "count": len(peaks), "peaks": peaks,
            "window": float(t[-1] - t[0]), "tau": ct.tau_int, "tau_bound": ct.bound, "n_eff": ct.n_eff}


def _tau(s: dict) -> str:
    return f"{s['tau']:.2f}" if s["tau"] is not None else f">= {s['tau_bound']:.2f} (not measured)"


def _neff(s: dict) -> str:
    return f"{s['n_eff']:.1f}" if s["n_eff"] is not None else "< 30"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--from", dest="t_from", type=float, default=10.0)
    ap.add_argument("--rise", type=float, default=0.3, help="a surge: U above its median by this much (m/s)")
    args = ap.parse_args(argv)
    print(f"**Surges** over [{args.t_from:g} s, end]: U more than {args.rise:g} m/s above its median\n")
    print("| run (start) | window (s) | median U (m/s) | time above (%) | surges | their peaks (m/s) | "
          "correlation time of U (s) | effective samples |")
    print("|---|---|---|---|---|---|---|---|")
    for run in args.runs:
        with xr.open_dataset(run / "timeseries.nc") as ds:
            t, u = ds["time"].values, ds["mean_velocity"].values
        sel = t >= args.t_from - 1e-12
        s = surges(t[sel], u[sel], args.rise)
        v0 = run.name
        peaks = ", ".join(f"{p:.2f}" for p in s["peaks"]) or "-"
        print(f"| {v0} | {s['window']:.1f} | {s['median']:.3f} | {100 * s['share']:.1f} | {s['count']} | {peaks} | "
              f"{_tau(s)} | {_neff(s)} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
