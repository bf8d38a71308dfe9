"""The steady verdict of each deep run, as the runner would reach it with the statistics of issues 37 and 42.

    python docs/walton1993/deep/verdicts.py [STUDY]     # STUDY: default ~/chuteflow-studies/walton1993-deep

The runs of this study go on past an averaged steady state (``run.stop_early = false``) and keep their whole
record (``timeseries.nc``). Here the record is shown again, one sample at a time, to ``runner.look``: the
function the runner calls after every chunk, with its verdict, averaging, confirmation and revocation, and
the case's own settings (``config.toml`` of the run). This gives the verdict the run would have ended with had
it stopped early, and its averages and intervals as the summary builds them (``measure.averages``, with the
bound on the relaxation still to come). It prints one markdown row per case, and writes ``verdicts.md``
beside this file.
"""

from __future__ import annotations

import datetime
import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def verdict(run: Path) -> dict | None:
    import json

    import numpy as np
    import xarray as xr

    from chuteflow import Config
    from chuteflow.measure import RegimeDetector
    from chuteflow.measure.averages import steady_averages
    from chuteflow.measure.timeseries import SERIES, layer_arrays
    from chuteflow.runner import look, look_state

    if not all((run / f).is_file() for f in ("timeseries.nc", "config.toml", "summary.json")):
        return None  # not started, or not finished (its record still grows)
    cfg = Config.from_toml(run / "config.toml")
    p = cfg.resolved()
    ds = xr.load_dataset(run / "timeseries.nc", engine="h5netcdf")
    t = ds["time"].values
    cap = Config.from_toml(HERE / "cases" / run.name / "config.toml").run.duration
    if t.size == 0 or float(t[-1]) < cap - 1.0:
        return None  # still running to its cap (a raised cap continues a finished run)
    data = {name: ds[name].values for name in ds.data_vars}
    for name in SERIES:  # a series an older record lacks (overlap_p99) is NaN, as a resumed run's is
        data.setdefault(name, np.full(t.size, np.nan))
    lay = layer_arrays(data)
    n = int(json.loads((run / "summary.json").read_text())["particles"])
    det = RegimeDetector(cfg.run.steady_window, diameter=p.diameter, mass=p.mass, gravity=cfg.chute.gravity,
                         angle=cfg.chute.angle, friction=cfg.base.friction if cfg.base.kind == "flat" else None)
    run_cfg = cfg.run.model_copy(update={"stop_early": True})
    dt = float(t[1] - t[0])
    st = look_state()
    revoked, first = 0, None
    for end in range(10, t.size + 1):
        event = look(det, st, t[:end], data["mean_velocity"][:end], data["kinetic"][:end], n,
                     {k: v[:end] for k, v in lay.items()}, step=end, time=float(t[end - 1]), dt=dt, run=run_cfg,
                     averaging_steps=int(round(cfg.run.averaging / dt)))
        if event == "declared" and first is None:
            first = st.detected_at
        revoked += event == "revoked"
        if st.finished:
            break
    out = {"case": run.name, "record": float(t[-1]), "regime": st.regime, "reason": st.stop_reason,
           "first": first, "revoked": revoked, "steady_from": st.steady_from, "detected_at": st.detected_at}
    ev = st.evidence.get("steady", {}) if isinstance(st.evidence, dict) else {}
    out["limiting"] = ev.get("limiting")
    out["tau_bound"] = ev.get("correlation_time_bound")
    if st.stop_reason == "averaged":
        check = det.confirm(t[:end], data["mean_velocity"][:end], data["kinetic"][:end], n, st.steady_from,
                            {k: v[:end] for k, v in lay.items()})
        avg = steady_averages(t[:end], {k: v[:end] for k, v in data.items()}, st.detected_at,
                              angle=cfg.chute.angle, gravity=cfg.chute.gravity,
                              correlation_time=check.get("slowest_correlation_time"))
        iv = avg["intervals"]["mean_velocity"]
        out.update(end=float(t[end - 1]), u=iv["mean"], u_lo=iv["low"], u_hi=iv["high"], n_eff=avg["n_eff_velocity"],
                   tau=avg["correlation_time"], slowest=check.get("slowest"),
                   relaxation=iv["relaxation_bound"], ratio=avg["base_traction"]["ratio"])
    return out


def _g(x) -> str:
    return f"{x:.4g}" if isinstance(x, float | int) and math.isfinite(x) else "-"


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    study = Path(args[0]) if args else Path.home() / "chuteflow-studies" / "walton1993-deep"
    sys.path.insert(0, str(HERE))
    import make_cases

    lines = ["| case | record (s) | verdict | first declared (s) | revoked | steady from (s) | shown at (s) | "
             "averaged to (s) | U (m/s) [95 %] | n_eff | tau_int (s), slowest | relaxation bound (m/s) | "
             "traction ratio |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, *_ in make_cases.RUNS:
        v = verdict(study / name)
        if v is None:
            continue
        if v["reason"] == "averaged":
            row = (f"| {name} | {_g(v['record'])} | steady | {_g(v['first'])} | {v['revoked']} | "
                   f"{_g(v['steady_from'])} | {_g(v['detected_at'])} | {_g(v['end'])} | {_g(v['u'])} "
                   f"[{_g(v['u_lo'])}, {_g(v['u_hi'])}] | {_g(v['n_eff'])} | {_g(v['tau'])}, {v['slowest']} | "
                   f"{_g(v['relaxation'])} | {_g(v['ratio'])} |")
        elif v["regime"] == "steady":  # declared, and the record ends before its averaging does
            row = (f"| {name} | {_g(v['record'])} | declared steady, the record ends before its averaging | "
                   f"{_g(v['first'])} | {v['revoked']} | {_g(v['steady_from'])} | {_g(v['detected_at'])} | - | - | - "
                   "| - | - | - |")
        else:
            why = f"undecided (limiting: {v['limiting']})" if v["regime"] == "undecided" else v["regime"]
            row = (f"| {name} | {_g(v['record'])} | {why} | {_g(v['first'])} | {v['revoked']} | - | - | - | - | - | "
                   f"{'>= ' + _g(v['tau_bound']) if v['tau_bound'] else '-'} | - | - |")
        print(row, flush=True)
        lines.append(row)
    text = ("# The deep runs' verdicts under the statistics of issues 37 and 42\n\n"
            "Built by `python docs/walton1993/deep/verdicts.py` (its docstring says how) on "
            f"{datetime.date.today().isoformat()}: each record shown again to `runner.look`, one sample at a "
            "time; a run still going (no summary.json of its current cap) is left out.\n\n" + "\n".join(lines)
            + "\n")
    (HERE / "verdicts.md").write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
