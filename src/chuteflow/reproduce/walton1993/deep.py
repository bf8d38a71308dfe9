"""Walton's deep beds run long (``docs/walton1993/deep/``): each run's verdict as the runner would reach it,
and the run as a case of the study table, so that the report decides the deep-flow claims on settled runs.

The deep runs go on past their verdict (``run.stop_early = false``) and keep their whole record: the time
series (``timeseries.nc``) and a snapshot (LAMMPS dump) every 0.25 s.

- :func:`verdict` shows the record again to ``runner.look``, one sample at a time, with the run's own settings
  (its ``config.toml``): the verdict the run would have ended with had it stopped early, with its averaging
  window [detected_at, end] and the averages over it (``measure.averages.steady_averages``, the bound on the
  relaxation still to come included).
- :func:`export` writes the run as a study case over that window: ``case.json`` (the config), ``summary.json``
  (the verdict and the averages with their 95 % intervals under the keys ``summary.build`` uses),
  ``profiles.nc`` (the window's snapshots' profiles, averaged as the runner averages its own:
  ``ProfileAccumulator``) and ``profile_blocks.nc`` (the same in as many consecutive blocks as the window's
  scalar intervals use), so that :func:`.table.study_table` reads it like any case of the study.
- :func:`deep_sweep` gives the exported runs as rows of a sweep table.

A run whose verdict is not steady is exported without averages (the claims that need it steady are then
inconclusive), with the mean velocity over the later half of its record and, for the figures only, the mean
profile of that half's snapshots.  The two starts of a bed (1.25 x the expected speed, and 1 m/s) are two cases (their
``init.mean_velocity`` differs), and where they settle in different states the report gives each claim's
verdict in each (``claims.evaluate_by_state``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ...config import Config
from ...io.atomic import write_text
from ...io.dump import dump_step, list_dumps, read_dump
from ...io.netcdf import write_dataset
from ...jsonable import strict as strict_json
from ...summary import AVERAGING, INTERVALS

#: the profile fields an exported case keeps (what ``sweep.read_profile`` and the claims read)
PROFILE_FIELDS = ("velocity", "solids_fraction", "crystalline_fraction")
#: blocks of the averaging window where its scalars give none (``runner.PROFILE_BLOCKS``)
DEFAULT_BLOCKS = 8
#: how the exported cases name the two starts of a bed: the study's 1.25 x the expected speed, or 1 m/s
STATES = {"fast": "started at 1.25 x the expected speed", "v1": "started at 1 m/s"}
#: the same, short (figure labels)
STATE_LABELS = {"fast": "1.25x start", "v1": "1 m/s start"}


def state_of(name: str) -> str:
    """The start a deep run's name gives (``N20-fast`` -> ``fast``, ``N20-K10-v1`` -> ``v1``)."""
    for s in STATES:
        if name.endswith(f"-{s}"):
            return s
    raise ValueError(f"deep run {name!r}: its name must end in one of {', '.join('-' + s for s in STATES)}")


def _record(run: Path) -> tuple[Config, np.ndarray, dict[str, np.ndarray]]:
    import xarray as xr

    from ...measure.timeseries import SERIES

    cfg = Config.from_toml(run / "config.toml")
    ds = xr.load_dataset(run / "timeseries.nc", engine="h5netcdf")
    t = np.asarray(ds["time"].values, dtype=float)
    data = {name: np.asarray(ds[name].values) for name in ds.data_vars}
    for name in SERIES:  # a series an older record lacks (overlap_p99) is NaN, as a resumed run's is
        data.setdefault(name, np.full(t.size, np.nan))
    return cfg, t, data


def _mobile(run: Path) -> int:
    s = run / "summary.json"
    if s.is_file():
        return int(json.loads(s.read_text())["particles"])
    dumps = list_dumps(run)
    if not dumps:
        raise ValueError(f"{run}: neither summary.json nor a snapshot gives the number of spheres")
    f = read_dump(dumps[0])[0]
    return int(np.count_nonzero(~f.frozen))


#: the most phases ``verdict`` reads from one record (an early stop, then the record after it as a run from there)
MAX_PHASES = 20


def verdict(run: str | Path) -> dict[str, Any]:
    """The verdict of the run in ``run`` (``config.toml``, ``timeseries.nc``) as ``runner.look`` reaches it
    on its record, looked at after every sample with ``run.stop_early = true``: regime, stop_reason, the
    first declaration, the revocations, steady_from, detected_at, ``end`` (s: where the verdict stopped the
    run, else the record's end), and for an averaged steady state ``check`` (the test over the steady span)
    and ``averages`` (``steady_averages`` over [detected_at, end]), else ``late``: the mean velocity's interval
    over the later half of the record (how fast the bed went, not a steady average).

    A deep run goes on past a verdict that would have stopped it (accelerating, arrested).  The record after
    such a stop is then looked at as a run started from the state at the stop (a replica resumed there: its
    own MSER start, relaxation fit and, for an accelerating verdict, its own starting speed), and so on after
    each further stop.  ``phases`` lists them: ``{"from", "regime", "stop_reason", "at"}`` (s).  Where a later
    phase is an averaged steady state, the verdict is that phase's (its averages, window and evidence), and
    ``early`` names the first phase's stop (``{"regime", "at"}``): the bed was, say, accelerating at 10.7 s,
    and the record shows it steady after; the report says both.  Where a later phase contradicts the stop
    without a steady state (``_contradicts``: a bed that was accelerating at 10.7 s and is undecided over the
    139 s after, ending them slower than it began them), the verdict is that phase's, ``early`` again naming
    the stop.  Otherwise (every later part the same verdict, or none that contradicts it) the verdict is the
    first phase's, the runner's own.
    Without an averaged steady state, ``late`` is over the later half of the whole record (where the bed
    ended up, not where the runner would have stopped it)."""
    from ...runner import detector

    run = Path(run)
    cfg, t, data = _record(run)
    if t.size < 11:
        raise ValueError(f"{run}: a record of {t.size} samples is too short for a verdict")
    n = _mobile(run)
    det = detector(cfg)
    first = _phase(cfg, det, t, data, n, 0)
    phases = [first]
    while len(phases) < MAX_PHASES and phases[-1]["stop_reason"] in ("accelerating", "arrested") and \
            t.size - phases[-1]["_stop"] >= 11:
        phases.append(_phase(cfg, det, t, data, n, phases[-1]["_stop"]))
    later = next((ph for ph in phases[1:] if ph["stop_reason"] == "averaged"), None)
    if later is None:
        later = next((ph for ph in phases[1:] if _contradicts(ph, first)), None)
    out = dict(later if later is not None else first)
    out["record"] = float(t[-1])
    out["phases"] = [{"from": ph["from"], "regime": ph["regime"], "stop_reason": ph["stop_reason"],
                      "at": ph["end"]} for ph in phases]
    out["early"] = {"regime": first["regime"], "at": first["end"]} if later is not None else None
    if out["stop_reason"] != "averaged":  # how fast the bed went: over the later half of the record, or of the
        # part before the runner's stop where nothing came after it; after an early stop the fit from the last part
        last = t.size if len(phases) > 1 else first["_stop"]
        out["late"] = _late(cfg, t[:last], {k: v[:last] for k, v in data.items()}, 0.0,
                            phases[-1]["from"] if len(phases) > 1 else None)
    for ph in (out, *phases):
        ph.pop("_stop", None)
        ph.pop("speeds", None)
    return out


def _contradicts(ph: dict[str, Any], first: dict[str, Any]) -> bool:
    """Whether a later part of the record, ``ph``, contradicts the first part's stopping verdict: another
    stopping verdict (an accelerating bed that arrests); or none to the record's end where the bed, said to
    accelerate, ends that part no faster than it began it (the mean velocity over its last tenth against its
    first), or, said to be arrested, moves on for at least as long as the first verdict needed."""
    if ph["stop_reason"] in ("accelerating", "arrested"):
        return ph["regime"] != first["regime"]
    if ph["stop_reason"] is not None:
        return False
    if first["regime"] == "accelerating":
        return ph["speeds"][1] <= ph["speeds"][0]
    return ph["end"] - ph["from"] >= first["end"] - first["from"]


def _phase(cfg: Config, det, t: np.ndarray, data: dict[str, np.ndarray], n: int, start: int) -> dict[str, Any]:
    """``verdict``'s look at the record from sample ``start`` on, as a run that starts there."""
    from ...measure.averages import steady_averages
    from ...measure.timeseries import layer_arrays
    from ...runner import look, look_state

    t = t[start:]
    data = {k: v[start:] for k, v in data.items()}
    lay = layer_arrays(data)
    run_cfg = cfg.run.model_copy(update={"stop_early": True})
    dt = float(t[1] - t[0])
    st = look_state()
    revoked, first, end = 0, None, t.size
    for end in range(10, t.size + 1):
        event = look(det, st, t[:end], data["mean_velocity"][:end], data["kinetic"][:end], n,
                     {k: v[:end] for k, v in lay.items()}, step=end, time=float(t[end - 1]), dt=dt, run=run_cfg,
                     averaging_steps=int(round(cfg.run.averaging / dt)))
        if event == "declared" and first is None:
            first = st.detected_at
        revoked += event == "revoked"
        if st.finished:
            break
    ev = st.evidence.get("steady", {}) if isinstance(st.evidence, dict) else {}
    out: dict[str, Any] = {
        "from": float(t[0]), "regime": st.regime, "stop_reason": st.stop_reason, "first": first,
        "revoked": revoked, "revocations": list(st.revoked), "steady_from": st.steady_from,
        "detected_at": st.detected_at, "particles": n, "evidence": st.evidence, "limiting": ev.get("limiting"),
        "tau_bound": ev.get("correlation_time_bound"), "_stop": start + t.size}
    tenth = max(10, t.size // 10)  # how fast the part began and ended (m/s: its first and last tenths)
    u = data["mean_velocity"]
    out["speeds"] = (float(np.mean(u[:tenth])), float(np.mean(u[-tenth:])))
    if st.stop_reason == "averaged":
        sub = {k: v[:end] for k, v in data.items()}
        check = det.confirm(t[:end], sub["mean_velocity"], sub["kinetic"], n, st.steady_from,
                            {k: v[:end] for k, v in lay.items()})
        avg = steady_averages(t[:end], sub, st.detected_at, angle=cfg.chute.angle, gravity=cfg.chute.gravity,
                              correlation_time=check.get("slowest_correlation_time"))
        out.update(end=float(t[end - 1]), check=check, averages=avg,
                   final_mean_velocity=float(data["mean_velocity"][end - 1]))
    else:  # a verdict that stops a run (accelerating, arrested) ends the record where it was reached
        last = end if st.finished else t.size
        out.update(end=float(t[last - 1]), final_mean_velocity=float(data["mean_velocity"][last - 1]),
                   _stop=start + last)
    return out


def _late(cfg: Config, t: np.ndarray, data: dict[str, np.ndarray], origin: float,
          fit_from: float | None = None) -> dict[str, Any]:
    """The mean velocity over the later half of [origin, t[-1]], with its interval (the window's own
    correlation, widened where unresolved, and the relaxation bound of a fit over the record from
    ``fit_from``, default its start): how fast the bed went, not a steady average.  After an early stop
    ``verdict`` starts the fit at the last part's start, so that a transient before it (a runaway to
    25 m/s) does not stand for the relaxation still to come."""
    from ...measure.averages import steady_averages

    start = 0.5 * (origin + float(t[-1]))
    if fit_from is not None:  # (never after the window's start)
        keep = t >= min(fit_from, start)
        t, data = t[keep], {k: v[keep] for k, v in data.items()}
    late = steady_averages(t, data, start, angle=cfg.chute.angle, gravity=cfg.chute.gravity)
    return {"window": [late["t_start"], late["t_end"]], "n_eff": late["n_eff_velocity"],
            "mean_velocity": late["intervals"]["mean_velocity"]}


def window_profiles(run: str | Path, t_start: float, t_end: float, blocks: int = DEFAULT_BLOCKS, cfg=None):
    """The profiles of the run's snapshots with t_start <= time <= t_end (s), computed as the runner computes
    its own (``Profiles`` with the run's slab width and order setting, masses from the config) and averaged
    by ``ProfileAccumulator``: (the window's accumulator, the accumulators of ``blocks`` consecutive groups of
    its snapshots).  Raises ValueError where the window holds fewer snapshots than ``blocks``."""
    from ... import sizes
    from ...measure.profiles import ProfileAccumulator, Profiles

    run = Path(run)
    cfg = cfg or Config.from_toml(run / "config.toml")
    p = cfg.resolved()
    frames = []
    # a snapshot's step is in its name: only those of the window (and a step either side) are read
    first, last = math.floor(t_start / p.dt) - 2, math.ceil(t_end / p.dt) + 2
    for path in list_dumps(run):
        if not first <= dump_step(path) <= last:
            continue
        for f in read_dump(path):
            if f.time is not None and t_start - 1e-9 <= f.time <= t_end + 1e-9:
                frames.append(f)
    frames.sort(key=lambda f: f.time)
    if len(frames) < max(blocks, 1):
        raise ValueError(f"{run}: {len(frames)} snapshots in [{t_start:g}, {t_end:g}] s, fewer than the "
                         f"{blocks} blocks asked for")
    every = cfg.output.snapshot_interval
    had = math.floor((t_end - t_start) / every + 1e-6) if every else 0
    if len(frames) < had:  # some are gone (a run carried without them): not this window's profiles
        raise ValueError(f"{run}: {len(frames)} snapshots in [{t_start:g}, {t_end:g}] s, of the "
                         f"{had} it had (one every {every:g} s)")
    top = max(float(np.max(f.positions[:, 2] + f.radii)) for f in frames)
    prof = Profiles(top + 2 * p.diameter, cfg.output.bin_width, diameter=p.diameter, order=cfg.output.order)
    whole = ProfileAccumulator()
    parts = [ProfileAccumulator() for _ in range(blocks)]
    index = np.array_split(np.arange(len(frames)), blocks)
    which = np.empty(len(frames), dtype=int)
    for b, ix in enumerate(index):
        which[ix] = b
    for k, f in enumerate(frames):
        radii = f.radii
        masses = sizes.masses(cfg.particles, 2.0 * radii, None, p.densities)
        prof.compute(f.positions, f.velocities, f.angular_velocities, radii, masses, f.frozen,
                     (f.length, f.width), area=p.length * p.width)
        whole.add(prof, f.time)
        parts[which[k]].add(prof, f.time)
    return whole, parts


def _profile_dataset(acc):
    ds = acc.average.to_dataset()
    return ds[[name for name in PROFILE_FIELDS if name in ds]]


def export(run: str | Path, dest: str | Path, name: str | None = None,
           found: dict[str, Any] | None = None) -> dict[str, Any]:
    """Write the run in ``run`` as a study case in ``dest`` (module docstring); returns its sweep row.
    ``found``: the run's :func:`verdict`, where already computed."""
    from ...measure.profiles import blocks_dataset

    run, dest = Path(run), Path(dest)
    name = name or run.name
    v = found if found is not None else verdict(run)
    cfg = Config.from_toml(run / "config.toml")
    p = cfg.resolved()
    dest.mkdir(parents=True, exist_ok=True)
    steady = v["stop_reason"] == "averaged"
    old = json.loads((run / "summary.json").read_text()) if (run / "summary.json").is_file() else {}
    summary: dict[str, Any] = {
        "regime": "steady" if steady else v["regime"],
        "steady_confirmed": bool(v["check"]["verdict"]) if steady else None,
        "stop_reason": "averaged" if steady else (v["stop_reason"] or "duration"),
        "steady_from": v["steady_from"] if steady else None,
        "steady_detected_at": v["detected_at"] if steady else None,
        "particles": v["particles"],
        "simulated_time": v["end"],
        "record": v["record"],
        "wall_time": old.get("wall_time"),
        "final_mean_velocity": v["final_mean_velocity"],
        "evidence": {**(v["evidence"] if isinstance(v["evidence"], dict) else {}),
                     "final_check": v.get("check"), "revoked": v["revocations"],
                     "first_declared_at": v["first"]},
        "reanalysed": "the run's record shown again to runner.look (chuteflow.reproduce.walton1993.deep): the "
                      "verdict and averages the run would have ended with had it stopped early",
        "phases": v.get("phases"),
        "early": v.get("early"),
    }
    if steady:
        avg = v["averages"]
        iv = avg["intervals"]
        summary["intervals"] = {k: iv[k] for k in INTERVALS if k in iv}
        summary["mean_velocity"] = iv["mean_velocity"]["mean"]
        summary["averaging"] = {k: avg[k] for k in AVERAGING if k in avg}
        summary["averaging"]["slowest"] = v["check"].get("slowest")
        summary["base_traction"] = {**avg["base_traction"], "window": [avg["t_start"], avg["t_end"]],
                                    "over": "averaging window"}
        blocks = int(avg.get("blocks") or DEFAULT_BLOCKS)
        try:
            whole, parts = window_profiles(run, avg["t_start"], avg["t_end"], blocks, cfg)
        except ValueError as exc:  # the window's snapshots are gone (a run carried without them): no profiles
            summary["profiles"] = f"none: {exc}"
            for f in ("profiles.nc", "profile_blocks.nc"):
                (dest / f).unlink(missing_ok=True)
        else:
            attrs = dict(diameter=p.diameter, steady_from=float(v["steady_from"]), regime="steady",
                         samples=whole.samples, t_start_s=whole.t_start, t_end_s=whole.t_end,
                         source="snapshots of the averaging window (chuteflow.reproduce.walton1993.deep)")
            ds = _profile_dataset(whole)
            ds.attrs.update(attrs)
            write_dataset(ds, dest / "profiles.nc")
            bds = blocks_dataset(parts, PROFILE_FIELDS)
            bds.attrs.update(diameter=p.diameter, steady_from=float(v["steady_from"]), regime="steady",
                             description="time-averaged profiles of consecutive blocks of the averaging window")
            write_dataset(bds, dest / "profile_blocks.nc")
    else:
        summary["intervals"] = {}
        summary["averaging"] = None
        summary["late"] = v.get("late")
        (dest / "profile_blocks.nc").unlink(missing_ok=True)
        late = v.get("late") or {}
        try:  # the later half's mean profile, for the figures only (steady_from NaN: not a steady average)
            whole, _ = window_profiles(run, *late["window"], 1, cfg)
        except (KeyError, TypeError, ValueError):  # no later half (an early verdict), or too few snapshots in it
            (dest / "profiles.nc").unlink(missing_ok=True)
        else:
            ds = _profile_dataset(whole)
            ds.attrs.update(diameter=p.diameter, steady_from=float("nan"), regime=summary["regime"],
                            samples=whole.samples, t_start_s=whole.t_start, t_end_s=whole.t_end,
                            source="snapshots of the later half of the record, no steady state "
                                   "(chuteflow.reproduce.walton1993.deep): for the figures, not the claims")
            write_dataset(ds, dest / "profiles.nc")
    write_text(dest / "summary.json", json.dumps(strict_json(summary), indent=1))
    write_text(dest / "case.json", json.dumps({"name": name, "config": cfg.model_dump(mode="json")}, indent=1))
    return sweep_row(name, summary)


def early_note(folder: str | Path) -> str | None:
    """The report's sentence on the exported runs in ``folder`` whose steady state follows an early stop
    (``verdict``'s ``early``): where a run with ``stop_early`` would have ended, and the later phase the
    case's averages come from; None where there is none."""
    said = []
    for case in sorted(Path(folder).glob("*/summary.json")):
        s = json.loads(case.read_text())
        early = s.get("early")
        if not early:
            continue
        head = (f"{case.parent.name} was {early['regime']} at {early['at']:.4g} s, where a run with stop_early "
                "ends; its record after that, looked at as a run from there, is ")
        if s.get("regime") == "steady":
            said.append(head + f"steady from {s['steady_from']:.4g} s (shown at {s['steady_detected_at']:.4g} "
                        "s), and its averages are that window's")
        else:
            said.append(head + f"{s.get('regime')} to its end ({s.get('record', math.nan):.4g} s), and so is the "
                        "case")
    if not said:
        return None
    return ("Deep runs whose record goes on past a verdict that would have stopped them: " + "; ".join(said) +
            ". The claims read the later verdict; the run's summary keeps every phase (phases).")


def sweep_row(name: str, summary: dict[str, Any]) -> dict[str, Any]:
    """The sweep-table row of an exported case (what ``study_table`` reads besides the case's files)."""
    flat = {"case": name, "dir": name, "label": name, "status": "done", "regime": summary["regime"],
            "error": "", "steady_from": summary.get("steady_from"), "simulated_time": summary.get("simulated_time"),
            "wall_time": summary.get("wall_time"), "particles": summary.get("particles"),
            "steady_confirmed": summary.get("steady_confirmed"), "state": state_of(name),
            "final_mean_velocity": summary.get("final_mean_velocity")}
    for key, iv in (summary.get("intervals") or {}).items():
        for part in ("mean", "low", "high"):
            flat[f"intervals.{key}.{part}"] = iv.get(part)
        if "window_max" in iv:
            flat[f"intervals.{key}.window_max"] = iv["window_max"]
    for key, value in (summary.get("averaging") or {}).items():
        flat[f"averaging.{key}"] = value
    late = (summary.get("late") or {}).get("mean_velocity") or {}
    for part in ("mean", "low", "high"):
        if part in late:
            flat[f"late.mean_velocity.{part}"] = late[part]
    bt = summary.get("base_traction") or {}
    if "ratio" in bt:
        flat["base_traction.ratio"] = bt["ratio"]
    return flat


def deep_sweep(folder: str | Path) -> pd.DataFrame:
    """The exported cases in ``folder`` (one sub-folder each, as :func:`export` writes) as sweep rows, their
    ``dir`` absolute; empty where there are none."""
    folder = Path(folder)
    rows = []
    for case in sorted(p for p in folder.iterdir() if (p / "case.json").is_file() and (p / "summary.json").is_file()):
        row = sweep_row(case.name, json.loads((case / "summary.json").read_text()))
        row["dir"] = str(case.resolve())
        rows.append(row)
    return pd.DataFrame(rows)


def split_control(deep: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(the deep runs of equal spheres, the polydisperse control runs) of study-table rows (column ``sizes``)."""
    if deep is None or not len(deep) or "sizes" not in deep.columns:
        return deep, deep.iloc[0:0] if deep is not None else deep
    mono = deep["sizes"].fillna("monodisperse") == "monodisperse"
    return deep[mono], deep[~mono]


def with_control(runs: pd.DataFrame, control: pd.DataFrame) -> pd.DataFrame:
    """``runs`` with each polydisperse control run in place of the run of equal spheres of its depth, stiffness
    and start (``state``), designated as it was."""
    out = runs
    for _, c in control.iterrows():
        same = (out["N"].astype(float).sub(float(c["N"])).abs() < 1e-9) & \
            (out["k_factor"].astype(float).sub(float(c["k_factor"])).abs() < 1e-9) & (out.get("state") == c["state"])
        out = pd.concat([out[~same], c.to_frame().T.assign(designated=True)], ignore_index=True)
    return out


def merge(runs: pd.DataFrame, deep: pd.DataFrame, deep_from: float = 10.0) -> pd.DataFrame:
    """The study's runs with those of >= ``deep_from`` spheres per d^2 replaced by the deep study's (``deep``:
    study-table rows of :func:`deep_sweep`'s cases), each of those designated (both starts are cases)."""
    if deep is None or not len(deep):
        return runs
    keep = runs[~(runs["N"].astype(float) >= deep_from - 1e-9)] if "N" in runs.columns else runs
    deep = deep.assign(designated=True)
    return pd.concat([keep, deep], ignore_index=True)
