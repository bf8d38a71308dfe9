"""The deep study's progress report (issue 38): ``report.md`` and ``series/<case>.csv`` from the runs so far.

    python docs/walton1993/deep/report.py [STUDY]      # STUDY: default ~/chuteflow-studies/walton1993-deep

For each case of ``make_cases.RUNS``: how far it has run, its mean velocity U in 5 s blocks, and a fit of the
relaxation U(t) = U_inf + A exp(-t / tau_r) over the whole record (least squares on the 0.1 s means; the
intervals are the fit's 95 % from its covariance, which treats the 0.1 s means as independent and so is too
narrow where U wanders slowly: a description of the record, not yet a verdict).  The verdicts (steady, the
claims) wait for the statistics of the audit issue, and are computed from these records once the runs reach
their caps.  ``series/<case>.csv`` keeps the 0.1 s means of the record (U, flow height, largest overlap,
the base plane's force F_x and F_z, the four layer velocities) so that the report can be rebuilt, and read,
without the run directories: where a run's directory is missing, or holds a shorter record (a run started
again on another machine), the kept series stands.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import make_cases  # noqa: E402

COLUMNS = ("mean_velocity", "flow_height", "max_overlap", "base_force_x", "base_force_z", "velocity_layer_1",
           "velocity_layer_2", "velocity_layer_3", "velocity_layer_4")


def series(run: Path) -> dict | None:
    """The 0.1 s means of a run's time series (None before its first checkpoint)."""
    import xarray as xr

    path = run / "timeseries.nc"
    if not path.is_file():
        return None
    ds = xr.load_dataset(path, engine="h5netcdf")
    t = ds["time"].values
    n = int(len(t) // 10) * 10
    if n < 10:
        return None
    out = {"time": t[:n].reshape(-1, 10).mean(axis=1)}
    for name in COLUMNS:
        out[name] = ds[name].values[:n].reshape(-1, 10).mean(axis=1)
    out["diameter"] = 1e-3
    return out


def carried(name: str) -> dict | None:
    """The 0.1 s means this report kept of a run (``series/<name>.csv``), None where it kept none: the record
    of a run whose directory is not on this machine, or is shorter here (started again after a move)."""
    path = HERE / "series" / f"{name}.csv"
    if not path.is_file():
        return None
    data = np.atleast_2d(np.loadtxt(path, delimiter=",", skiprows=1))
    return {"time": data[:, 0], **{c: data[:, i + 1] for i, c in enumerate(COLUMNS)}, "diameter": 1e-3}


def relaxation(t: np.ndarray, u: np.ndarray) -> dict:
    """Least-squares U_inf + A exp(-t / tau_r) (the fit's 95 % intervals; see the module docstring)."""
    from scipy.optimize import curve_fit

    def f(x, c, a, tau):
        return c + a * np.exp(-x / tau)

    try:
        p, cov = curve_fit(f, t, u, p0=(u[-len(u) // 4:].mean(), u[0] - u[-1], max(t[-1] / 5, 0.5)),
                           bounds=([0, -20, 0.05], [20, 20, 500]), maxfev=20000)
    except (RuntimeError, ValueError):
        return {}
    se = np.sqrt(np.diag(cov))
    return {"u_inf": p[0], "u_inf_hw": 1.96 * se[0], "a": p[1], "tau": p[2], "tau_hw": 1.96 * se[2]}


def main(argv: list[str]) -> int:
    study = Path(argv[0]) if argv else Path.home() / "chuteflow-studies" / "walton1993-deep"
    (HERE / "series").mkdir(exist_ok=True)
    rows = []
    blocks_md = []
    shape_md = []
    for name, n, k, _start, spread in make_cases.RUNS:
        cap = make_cases.EXTENDED.get(name, make_cases.CAP[n])  # the case's own cap (cases/<name>/config.toml)
        run = study / name
        s, kept = series(run), carried(name)
        # done: its summary is of a run to its duration, and that duration is the cap (a raised cap goes on)
        summary = json.loads((run / "summary.json").read_text()) if (run / "summary.json").is_file() else {}
        done = summary.get("stop_reason") == "duration" and \
            float((summary.get("config") or {}).get("run", {}).get("duration") or 0.0) >= cap - 1e-9
        if kept is not None and (s is None or kept["time"][-1] > s["time"][-1]):
            s, done = kept, bool(kept["time"][-1] >= cap - 1.0)  # the longer record is the one kept here
        elif s is not None:
            header = ",".join(("time_s",) + COLUMNS)
            np.savetxt(HERE / "series" / f"{name}.csv", np.column_stack([s["time"]] + [s[c] for c in COLUMNS]),
                       delimiter=",", header=header, comments="", fmt="%.6g")
        if s is None:
            rows.append(f"| {name} | {n:g} | x{k:g} | {spread:g} | 0 / {cap:g} s | not started | | | | | |")
            continue
        t, u = s["time"], s["mean_velocity"]
        fit = relaxation(t, u)
        last = t >= t[-1] - 10.0
        state = "done" if done else "running"
        fit_text = (f"{fit['u_inf']:.3f} +- {fit['u_inf_hw']:.3f} | {fit['a']:+.2f} | {fit['tau']:.2f} +- "
                    f"{fit['tau_hw']:.2f}" if fit else " | | ")
        left = abs(fit["a"]) * math.exp(-t[-1] / fit["tau"]) if fit else math.nan
        rows.append(f"| {name} | {n:g} | x{k:g} | {spread:g} | {t[-1]:.1f} / {cap:g} s | {state} | "
                    f"{u[last].mean():.3f} | {fit_text} | {left:.2g} |")
        layers = ", ".join(f"{s[f'velocity_layer_{i}'][last].mean():.2f}" for i in range(1, 5))
        d = s["diameter"]
        shape_md.append(f"| {name} | {layers} | {s['flow_height'][last].mean() / d:.1f} | "
                        f"{s['max_overlap'][last].mean() / d:.4f} | "
                        f"{-s['base_force_x'][last].sum() / s['base_force_z'][last].sum():.4f} |")
        edges = np.arange(0.0, t[-1] + 1e-9, 5.0)
        means = [u[(t >= a) & (t < a + 5.0)].mean() for a in edges if ((t >= a) & (t < a + 5.0)).sum() >= 25]
        blocks_md.append(f"| {name} | " + ", ".join(f"{m:.2f}" for m in means) + " |")
    md = ["# Walton (1993) deep flows: the long runs (issue 38), progress", "",
          "Built by `python docs/walton1993/deep/report.py` from the runs of `run_study.sh` (configs in `cases/`, "
          "written by `make_cases.py`: the full study's cases run to a cap per depth with `run.stop_early = false`, "
          "a snapshot every 0.25 s). 17 deg, e = 0.85, mu = 0.4, K1 = 100 N/m unless `K1 x` says otherwise; 10 "
          "per d^2 in the 10 d cell, 20 and 40 per d^2 in the 5 d cell; `-fast` starts at 1.25 x the expected "
          "speed, `-v1` at 1 m/s; `spread` 0.1: diameters uniform in [0.9 d, 1.1 d].", "",
          "The relaxation fit U(t) = U_inf + A exp(-t/tau_r) is a description of the record, with the fit's own "
          "95 % intervals (too narrow where U wanders: they treat the 0.1 s means as independent); "
          "`left at end` is |A| exp(-t_end/tau_r) (m/s), what the fit says remains of the relaxation. No verdict "
          "is drawn here: the claims are decided from these records with the statistics of the audit issue once "
          "the runs reach their caps.", "",
          "| case | N/d^2 | K1 | spread | simulated | state | U, last 10 s (m/s) | U_inf (m/s) | A (m/s) | "
          "tau_r (s) | left at end (m/s) |", "|---|---|---|---|---|---|---|---|---|---|---|", *rows, "",
          "U in consecutive 5 s blocks (m/s):", "", "| case | 0-5 s, 5-10 s, ... |", "|---|---|", *blocks_md, "",
          "Over the last 10 s of each record (means of the 0.1 s means; tan 17 deg = 0.3057 is the traction "
          "ratio -<F_x>/<F_z> of a bed at momentum balance):", "",
          "| case | layer velocities, bottom to top quarter (m/s) | flow height / d | largest overlap / d | "
          "base traction ratio |", "|---|---|---|---|---|", *shape_md, ""]
    (HERE / "report.md").write_text("\n".join(md))
    print("\n".join(md))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
