"""Start independence of a bed (issue 11, item 2): the same bed from two starts, compared on the later part of
each run with the study's own statistics.

    python docs/walton1993/start_independence.py RUN_A RUN_B [--from 4.0] [--label "20 per d^2, equal spheres"]

For each run directory (finished or still running: ``timeseries.nc`` is rewritten at every checkpoint), over
[t_from, t_end]: the mean velocity U with its 95 % block interval (``measure.averages.steady_averages``: B
blocks of about two statistical inefficiencies each), its linear trend with the autocorrelation-corrected
95 % interval (``measure.steady.trend``), the base traction ratio -<F_x>/<F_z> with the mean acceleration it
implies (zero at a steady state), the flow height, and the mean velocity of the bed's four layers (bottom to
top).  Then the pair: the difference of the two mean velocities with the 95 % interval
+-sqrt(h_A^2 + h_B^2) of the two block intervals' half-widths.  The two starts reach the same state only if
that interval holds 0; two intervals that exclude each other while neither run drifts are two long-lived
states, not one.  Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import xarray as xr

from chuteflow.config import Config
from chuteflow.measure.averages import steady_averages
from chuteflow.measure.steady import block_interval, t_quantile, trend


def measure(run: Path, t_from: float) -> dict:
    cfg = Config.from_toml(run / "config.toml")
    with xr.open_dataset(run / "timeseries.nc") as ds:
        t = ds["time"].values
        series = {name: ds[name].values for name in ds.data_vars}
    avg = steady_averages(t, series, t_from, angle=cfg.chute.angle, gravity=cfg.chute.gravity)
    sel = t >= t_from - 1e-12
    tr = trend(t[sel], series["mean_velocity"][sel])
    slope_hw = t_quantile(0.975, max(tr["n_eff"] - 2.0, 1.0)) * tr["se"] if math.isfinite(tr["se"]) else math.nan
    layers = [block_interval(series[f"velocity_layer_{k}"][sel], avg["blocks"])["mean"] for k in range(1, 5)]
    summary = run / "summary.json"
    return {"run": str(run), "start": cfg.init.mean_velocity, "sizes": cfg.particles.distribution,
            "spread": cfg.particles.spread, "t_end": float(t[-1]), "window": (avg["t_start"], avg["t_end"]),
            "U": avg["intervals"]["mean_velocity"], "blocks": avg["blocks"], "n_eff": avg["n_eff_velocity"],
            "slope": tr["slope"], "slope_hw": slope_hw, "traction": avg["base_traction"],
            "height": avg["intervals"]["flow_height"]["mean"] / cfg.particles.diameter, "layers": layers,
            "regime": json.loads(summary.read_text())["regime"] if summary.is_file() else "(stopped early, no summary)"}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs=2, type=Path)
    ap.add_argument("--from", dest="t_from", type=float, default=4.0, help="start of the compared window (s)")
    ap.add_argument("--label", default="")
    ap.add_argument("--trace", type=float, default=None, help="also list U(t) of both runs every TRACE s")
    args = ap.parse_args(argv)
    rows = [measure(r, args.t_from) for r in args.runs]
    if args.trace:
        traces = []
        for r in args.runs:
            with xr.open_dataset(r / "timeseries.nc") as ds:
                traces.append((ds["time"].values, ds["mean_velocity"].values))
        end = min(t[-1] for t, _ in traces)
        grid = [k * args.trace for k in range(1, int(end / args.trace + 1e-9) + 1)]
        print("| t (s) | " + " | ".join(f"U from {r['start']:g} m/s" for r in rows) + " |")
        print("|---|" + "---|" * len(rows))
        for g in grid:
            vals = [float(u[min(int(round(g / (t[1] - t[0]))) - 1, len(u) - 1)]) for t, u in traces]
            print(f"| {g:g} | " + " | ".join(f"{v:.3f}" for v in vals) + " |")
        print()
    print(f"**{args.label or 'start independence'}**, window [{args.t_from:g} s, end]\n")
    print("| start | run to | U (m/s), 95 % | trend dU/dt (m/s^2), 95 % | traction ratio (tan theta) | implied "
          "accel. (m/s^2) | flow height / d | layer velocities, bottom to top (m/s) | regime |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        u, tr = r["U"], r["traction"]
        slope = f"{r['slope']:+.4f} +- {r['slope_hw']:.4f}" if math.isfinite(r["slope_hw"]) else \
            f"{r['slope']:+.4f} (no interval: n_eff = {r['n_eff']:.1f})"
        print(f"| {r['start']:g} m/s | {r['t_end']:.1f} s | {u['mean']:.3f} [{u['low']:.3f}, {u['high']:.3f}] "
              f"({r['blocks']} blocks, n_eff {r['n_eff']:.1f}) | {slope} | {tr['ratio']:.4f} "
              f"({tr['tan_theta']:.4f}) | {tr['implied_acceleration']:+.4f} | {r['height']:.1f} | "
              f"{', '.join(f'{v:.2f}' for v in r['layers'])} | {r['regime']} |")
    a, b = rows
    diff = a["U"]["mean"] - b["U"]["mean"]
    hw = math.hypot(a["U"]["half_width"], b["U"]["half_width"])
    same = abs(diff) <= hw
    print(f"\nU(start {a['start']:g}) - U(start {b['start']:g}) = {diff:+.3f} +- {hw:.3f} m/s (95 %): "
          + ("the interval holds 0 (the same state within the runs' resolution)." if same else
             "the interval excludes 0: the two starts are in different states over this window."))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
