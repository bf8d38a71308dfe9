"""The steady verdict of each deep run, as the runner would reach it with the statistics of issues 37 and 42,
and each finished run exported as a case of the Walton study.

    python docs/walton1993/deep/verdicts.py [STUDY]     # STUDY: default ~/chuteflow-studies/walton1993-deep

The runs of this study go on past an averaged steady state (``run.stop_early = false``) and keep their whole
record (``timeseries.nc``, a snapshot every 0.25 s).  ``chuteflow.reproduce.walton1993.deep.verdict`` shows
the record again to ``runner.look``, one sample at a time: the function the runner calls after every chunk,
with its verdict, averaging, confirmation and revocation, and the case's own settings (``config.toml`` of the
run).  This gives the verdict the run would have ended with had it stopped early, and its averages and
intervals as the summary builds them (``measure.averages``, with the bound on the relaxation still to come).

It writes ``verdicts.md`` (one row per finished run) and ``runs/<case>/`` (``deep.export``: the run as a case
of the study over its averaging window, with the profiles of that window's snapshots), which
``chuteflow reproduce walton1993 --report-only --deep docs/walton1993/deep/runs`` reads in place of the
study's own deep beds.  A run still going to its cap (one whose cap was raised) keeps its older row of
``verdicts.md``, marked as running, and its older export; a run not yet started has no row.  A finished run
whose directory is not on this machine keeps its row and export as they are (its export reached its cap).
"""

from __future__ import annotations

import datetime
import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _g(x) -> str:
    return f"{x:.4g}" if isinstance(x, float | int) and math.isfinite(x) else "-"


def finished(run: Path, cap: float) -> bool:
    """Whether the run in ``run`` has its record up to its case's cap (s)."""
    import xarray as xr

    if not all((run / f).is_file() for f in ("timeseries.nc", "config.toml", "summary.json")):
        return False  # not started, or not finished (its record still grows)
    with xr.open_dataset(run / "timeseries.nc", engine="h5netcdf") as ds:
        t = ds["time"].values
    return bool(t.size and float(t[-1]) >= cap - 1.0)  # a raised cap continues a finished run


RUNNING = " (running to its {cap:g} s cap: the row of its shorter record)"


def exported_to(name: str, cap: float) -> bool:
    """Whether ``runs/<name>/`` holds the export of a record up to the cap (s): its row stands as it is where
    the run's directory is not on this machine (or its run was started again, and is shorter here)."""
    import json

    path = HERE / "runs" / name / "summary.json"
    return path.is_file() and float(json.loads(path.read_text()).get("record") or 0.0) >= cap - 1.0


def older_rows(path: Path) -> dict[str, str]:
    """The rows of an earlier ``verdicts.md``'s verdict table by case, each with its case cell as ``row``
    writes it."""
    if not path.is_file():
        return {}
    out = {}
    for line in path.read_text().splitlines():
        if line.startswith("## "):  # the profiles' table follows: not verdict rows
            break
        cells = line.split(" | ")
        if line.startswith("| ") and len(cells) > 3 and not line.startswith("| case "):
            name = cells[0][2:].split(" (running")[0]
            out[name] = " | ".join([f"| {name}"] + cells[1:])
    return out


def row(name: str, v: dict) -> str:
    if v["stop_reason"] == "averaged":
        avg = v["averages"]
        iv = avg["intervals"]["mean_velocity"]
        said = "steady"
        if v.get("early"):  # the record after an early stop, looked at as a run from there (deep.verdict)
            said += (f" in the record from {_g(v['from'])} s, looked at as a run from there "
                     f"({v['early']['regime']} at {_g(v['early']['at'])} s, where a run with stop_early ends)")
        return (f"| {name} | {_g(v['record'])} | {said} | {_g(v['first'])} | {v['revoked']} | "
                f"{_g(v['steady_from'])} | {_g(v['detected_at'])} | {_g(v['end'])} | {_g(iv['mean'])} "
                f"[{_g(iv['low'])}, {_g(iv['high'])}] | {_g(avg['n_eff_velocity'])} | "
                f"{_g(avg['correlation_time'])}, {v['check'].get('slowest')} | {_g(iv['relaxation_bound'])} | "
                f"{_g(avg['base_traction']['ratio'])} |")
    if v["regime"] == "steady":  # declared, and the record ends before its averaging does
        return (f"| {name} | {_g(v['record'])} | declared steady, the record ends before its averaging | "
                f"{_g(v['first'])} | {v['revoked']} | {_g(v['steady_from'])} | {_g(v['detected_at'])} | - | - | - "
                "| - | - | - |")
    why = f"undecided (limiting: {v['limiting']})" if v["regime"] == "undecided" else v["regime"]
    if v.get("early"):  # the record after an early stop contradicts it (deep.verdict)
        why += (f" in the record from {_g(v['from'])} s, looked at as a run from there ({v['early']['regime']} at "
                f"{_g(v['early']['at'])} s before, where a run with stop_early ends)")
    elif v["stop_reason"] in ("accelerating", "arrested") and v["end"] < v["record"] - 1.0:
        # where a run with stop_early would have ended; the deep run's record goes on (stop_early = false)
        why += f" at {_g(v['end'])} s (a run with stop_early ends there; this record goes on)"
        later = [f"from {_g(ph['from'])} s: {ph['regime']}" + (f" at {_g(ph['at'])} s" if ph["stop_reason"] else "")
                 for ph in (v.get("phases") or [])[1:]]
        if later:
            why += "; the record after it, each part looked at as a run from its start: " + ", ".join(later)
    return (f"| {name} | {_g(v['record'])} | {why} | {_g(v['first'])} | {v['revoked']} | - | - | - | - | - | "
            f"{'>= ' + _g(v['tau_bound']) if v['tau_bound'] else '-'} | - | - |")


def _iv(r, name: str, scale: float = 1.0) -> str:
    lo, hi = getattr(r, f"{name}_lo", math.nan), getattr(r, f"{name}_hi", math.nan)
    mid = getattr(r, name, math.nan)
    return f"{_g(mid * scale)} [{_g(lo * scale)}, {_g(hi * scale)}]"


def measures() -> str:
    """The profile measures of the exported steady runs (the study table's columns, block intervals)."""
    from chuteflow.reproduce.walton1993 import FULL, deep_sweep, study_table

    sweep = deep_sweep(HERE / "runs")
    if not len(sweep):
        return ""
    t = study_table(sweep, HERE / "runs", FULL)
    t = t[t["regime"] == "steady"]
    head = ("## The steady runs' profiles over their averaging windows\n\n"
            "From `runs/<case>/` (the profiles of the window's snapshots, one every 0.25 s, and their blocks; "
            "95 % intervals from the blocks, widened as the window's scalars are). delta: the shear layer (height "
            "where v_x reaches 95 % of the surface speed); top: 99 % of the solids below it; plug: a non-shearing "
            "region above delta (share of the blocks); upper shear: the growth of v_x across the upper half of "
            "the bed, of the surface speed; solids fractions of the 1 d slabs above and below delta; crystal: "
            "the crystal-like fraction in the plug; overlaps: the 99th percentile of the contact overlaps and the "
            "largest over each averaging block, % of d.\n\n"
            "| case | U (m/s) | delta (d) | delta / top | top (d) | plug (blocks) | upper shear (%) | phi above, "
            "below delta | crystal | overlap p99, largest (% of d) |\n|---|---|---|---|---|---|---|---|---|---|")
    rows = [head]
    for r in t.itertuples():
        rows.append(f"| {r.case} | {_iv(r, 'v')} | {_iv(r, 'shear_thickness_d')} | {_iv(r, 'shear_fraction')} | "
                    f"{_g(r.top_d)} | {'yes' if r.plug else 'no'} ({_g(100 * r.plug_blocks)} %) | "
                    f"{_iv(r, 'upper_shear', 100)} | {_g(r.plug_phi)}, {_g(r.shear_phi)} | "
                    f"{_g(r.crystalline_plug)} | {_iv(r, 'overlap99_d', 100)}, {_iv(r, 'overlapmax_d', 100)} |")
    return "\n".join(rows) + "\n"


def main(argv: list[str] | None = None) -> int:
    from chuteflow.config import Config
    from chuteflow.reproduce.walton1993.deep import export, verdict

    args = sys.argv[1:] if argv is None else argv
    study = Path(args[0]) if args else Path.home() / "chuteflow-studies" / "walton1993-deep"
    sys.path.insert(0, str(HERE))
    import make_cases

    lines = ["| case | record (s) | verdict | first declared (s) | revoked | steady from (s) | shown at (s) | "
             "averaged to (s) | U (m/s) [95 %] | n_eff | tau_int (s), slowest | relaxation bound (m/s) | "
             "traction ratio |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    older = older_rows(HERE / "verdicts.md")
    for name, *_ in make_cases.RUNS:
        cap = Config.from_toml(HERE / "cases" / name / "config.toml").run.duration
        if not finished(study / name, cap):
            if name in older:
                lines.append(older[name] if exported_to(name, cap) else
                             older[name].replace(f"| {name} |", f"| {name}{RUNNING.format(cap=cap)} |", 1))
            continue
        v = verdict(study / name)
        try:
            export(study / name, HERE / "runs" / name, name, found=v)
        except ValueError as exc:  # e.g. a window with fewer snapshots than blocks: said, the others go on
            print(f"{name}: not exported: {exc}", file=sys.stderr)
        line = row(name, v)
        print(line, flush=True)
        lines.append(line)
    text = ("# The deep runs' verdicts under the statistics of issues 37 and 42\n\n"
            "Built by `python docs/walton1993/deep/verdicts.py` (its docstring says how) on "
            f"{datetime.date.today().isoformat()}: each record shown again to `runner.look`, one sample at a "
            "time; a run still going to a raised cap keeps the row of its shorter record, marked as running.\n\n"
            + "\n".join(lines) + "\n\n" + measures())
    (HERE / "verdicts.md").write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
