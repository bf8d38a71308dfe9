"""The study table: one row per case, the steady flows' measures and the tilt runs' stops, with intervals."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ...config import Config
from ...measure.profiles import flow_top
from ...sweep import read_profile, read_profile_blocks
from ..common import with_columns
from ..walton1993.table import _num
from .measures import profile_measures

COLUMNS = ("case", "dir", "label", "kind", "status", "regime", "error", "N", "angle", "seed", "u", "u_lo", "u_hi",
           "u_final",
           "h", "steady_from", "simulated_time", "wall_time", "particles", "theta_stop", "theta_stop_se",
           "h_stop", "slip", "basal_phi", "outcome", "hold_verdict", "h_final", "cell")


def hold_outcome(regime: str | None, simulated: float, duration: float, dt: float) -> tuple[str | None, str]:
    """A layer held at a fixed angle: ("stopped" | "flowed" | None, what decided it).  Arrested: stopped.
    Steady or accelerating: flowed.  Run to its t_max (``duration``) without arresting: flowed, "moving at
    t_max", as MercuryDPM's SilbertHstop driver counts a layer that did not subside within t_max = 500
    sqrt(d/g) (a flowing layer needs windows of tens of correlation times for a steady verdict, which a thin,
    slow layer near h_stop may not reach within t_max).  Anything else (pending, failed, interrupted
    early): None."""
    if regime == "arrested":
        return "stopped", "arrested"
    if regime in ("steady", "accelerating"):
        return "flowed", str(regime)
    if regime == "undecided" and math.isfinite(simulated) and simulated >= duration - 2.0 * dt:
        return "flowed", "moving at t_max"
    return None, str(regime)


def stop_uncertainty(cfg: Config, hold: float) -> float:
    """The uncertainty (deg) given to a tilt run's stop angle: the angle the ramp covers while the stop is
    being confirmed (``hold``, sqrt(d/g), :data:`chuteflow.tilt.HOLD`), halved, and at least one record's
    worth of ramp (the angle is known per time-series interval)."""
    ch = cfg.chute
    rate = abs(ch.tilt_rate) if ch.tilt_rate is not None else abs(ch.tilt_step or 0.0) / (ch.tilt_every or 1.0)
    return max(0.5 * rate * hold, rate * cfg.output.timeseries_interval)


def study_table(sweep: pd.DataFrame, out: Path) -> pd.DataFrame:
    """One row per case: N (spheres per d^2), angle, seed; for a flow its final mean velocity u_final and,
    once steady, its mean velocity u with its 95 % interval, the flow height h (d) and the profile measures
    (:func:`profile_measures`); for a tilt run the stop angle theta_stop (deg) with its uncertainty and the
    deposit's height h_stop (d); for a fixed-angle run (kind "hold") its ``outcome`` (:func:`hold_outcome`:
    "stopped", "flowed", or None while it has none), what decided it (``hold_verdict``), its final mean velocity
    ``u_final`` and final height ``h_final`` (d)."""
    from ... import tilt

    rows = []
    for _, r in sweep.iterrows():
        row: dict[str, Any] = {k: r.get(k) for k in ("case", "dir", "label", "status", "regime", "error",
                                                     "steady_from", "simulated_time", "wall_time", "particles")}
        try:
            cfg = Config.from_dict(json.loads((out / r["dir"] / "case.json").read_text())["config"])
        except (OSError, KeyError, ValueError):
            rows.append(row)
            continue
        d = cfg.particles.diameter
        tilted = cfg.chute.tilted
        label = str(r.get("label") or "")
        hold = label.startswith("hold ")
        # a flow of the cell check (another cell than the study's): kind "check", kept out of the series
        check = not tilted and not hold and " cell=" in label
        row.update(kind="stop" if tilted else "hold" if hold else "check" if check else "flow",
                   N=cfg.particles.per_area, angle=cfg.chute.angle, seed=cfg.init.seed,
                   cell=f"{cfg.chute.length / d:g} x {cfg.chute.width / d:g}")
        try:
            summary = json.loads((out / r["dir"] / "summary.json").read_text())
            base_top = float(summary["base"]["basal_slab"][0])
        except (OSError, KeyError, ValueError, TypeError, IndexError):
            summary = None
        if summary is None:
            rows.append(row)
            continue
        row.update(slip=_num(summary["base"].get("slip_velocity")),
                   basal_phi=_num(summary["base"].get("basal_solids_fraction")))
        prof = read_profile(out / r["dir"])
        if hold:
            # a layer held at its angle: it stopped or flowed (hold_outcome); its final height above the base's
            # top, h = 2 <z> - 2 z_b of the mobile spheres (a uniform layer's)
            row["outcome"], row["hold_verdict"] = hold_outcome(r.get("regime"), _num(summary.get("simulated_time")),
                                                               cfg.run.duration, cfg.run.dt)
            row["u_final"] = _num(summary.get("final_mean_velocity")) / math.sqrt(cfg.chute.gravity * d)
            fh = _num((summary.get("final") or {}).get("flow_height"))
            row["h_final"] = (fh - 2.0 * base_top) / d
            rows.append(row)
            continue
        if tilted:
            t = summary.get("tilt") or {}
            row["regime"] = f"stopped at {t['angle']:.4g} deg" if t.get("event") == "stopped" else \
                f"not stopped ({summary.get('regime')})"
            if t.get("event") == "stopped":
                row["theta_stop"] = float(t["angle"])
                row["theta_stop_se"] = stop_uncertainty(cfg, tilt.HOLD * math.sqrt(d / cfg.chute.gravity))
                if prof is not None:
                    row["h_stop"] = (flow_top(prof.z, np.nan_to_num(prof.phi)) - base_top) / d
        else:
            iv = (summary.get("intervals") or {}).get("mean_velocity") or {}
            g = math.sqrt(cfg.chute.gravity * d)
            row.update(u=_num(iv.get("mean")) / g, u_lo=_num(iv.get("low")) / g, u_hi=_num(iv.get("high")) / g,
                       u_final=_num(summary.get("final_mean_velocity")) / g, slip=row["slip"] / g)
            if r.get("regime") == "steady" and prof is not None:
                avg = summary.get("averaging") or {}
                m = profile_measures(prof, read_profile_blocks(out / r["dir"]), base_top,
                                     widening=_num(avg.get("widening")), n_eff=_num(avg.get("n_eff_velocity")))
                for k in ("v_surface", "v_surface_lo", "v_surface_hi", "v_b", "A", "A_lo", "A_hi"):
                    if k in m:
                        m[k] = m[k] / g
                row.update(m)
        rows.append(row)
    t = pd.DataFrame(rows)
    return with_columns(t, COLUMNS)
