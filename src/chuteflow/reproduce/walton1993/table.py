"""The study table: one row per case with its measures and the 95 % intervals they carry."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ...config import DEFAULT_K_LOAD, Config
from ...measure.steady import widened_interval_of_blocks, widening_factor
from ...sweep import (
    Profile,
    read_profile,
    read_profile_blocks,
)
from ..common import with_columns
from .profiles import profile_metrics
from .study import Settings, start_velocity

COLUMNS = ("case", "dir", "label", "status", "regime", "error", "N", "e", "mu", "mu_base", "angle", "k_factor",
           "v0", "seed", "v", "v_lo", "v_hi", "v_final", "steady_from", "simulated_time", "wall_time", "particles",
           "overlap_d", "overlap_d_lo", "overlap_d_hi", "overlap99_d", "overlap99_d_lo", "overlap99_d_hi",
           "overlapmax_d", "overlapmax_d_lo", "overlapmax_d_hi", "overlapmax_window_d", "normal_fraction",
           "normal_fraction_lo", "normal_fraction_hi", "tangential_fraction", "tangential_fraction_lo",
           "tangential_fraction_hi",
           "traction_ratio", "traction_deviation", "steady_confirmed", "cell", "tau_v", "n_eff", "test_window",
           "avg_window", "avg_n_eff", "avg_resolved", "profile_widening", "profile_n_eff")
#: profile measures that get a 95 % interval from the averaging window's blocks (<name>_lo, <name>_hi)
BLOCK_NUMBERS = ("shear_thickness_d", "shear_fraction", "upper_shear", "plug_phi", "plug_phi_cv", "shear_phi",
                 "top_d")
#: profile properties whose share of the blocks is recorded (<name>_blocks)
BLOCK_PROPERTIES = {
    "velocity_monotonic": lambda m: m.get("velocity_monotonic"),
    "plug": lambda m: m.get("plug"),
    "density_decreasing": lambda m: m.get("density_shape") == "decreasing",
    "density_interior_maximum": lambda m: m.get("density_shape") == "interior maximum",
    "uniform_plug": lambda m: _uniform_plug(m),
}


def _uniform_plug(m: dict) -> bool | None:
    """Walton's deepest-flow profile: a plug whose 1 d slabs vary by <= 10 % and are denser than the shear
    layer's."""
    if m.get("plug") is None:
        return None
    cv, pp, sp = (_num(m.get(k)) for k in ("plug_phi_cv", "plug_phi", "shear_phi"))
    return bool(m.get("plug") and cv <= 0.1 and pp > sp)


def block_measures(blocks: Sequence[Profile], widening: float = 1.0, n_eff: float = math.nan,
                   whole: dict[str, Any] | None = None) -> dict[str, Any]:
    """Intervals of the profile measures and shares of the profile properties over the blocks; the intervals
    widened as the averaging window's scalars are (``widening``), with the window's ``n_eff``, and centred on
    the whole window's measures (``whole``: :func:`profile_metrics` of the averaged profile) where given."""
    out: dict[str, Any] = {"profile_blocks": len(blocks), "profile_widening": widening_factor(widening),
                           "profile_n_eff": _num(n_eff)}
    if not blocks:
        return out
    ms = [profile_metrics(b) for b in blocks]
    # each block's density and plug margins, so that the density claims can be re-decided at another tolerance
    # and the plug at another fraction of the flow height
    out["density_blocks"] = [m["density_margins"] for m in ms]
    out["plug_margin_blocks"] = [m["plug_margins"] for m in ms if m.get("plug_margins") is not None]
    for name in BLOCK_NUMBERS:
        iv = widened_interval_of_blocks([_num(m.get(name)) for m in ms], widening, n_eff,
                                        centre=_num((whole or {}).get(name)))
        out[f"{name}_lo"], out[f"{name}_hi"] = iv["low"], iv["high"]
    for name, get in BLOCK_PROPERTIES.items():
        vals = [get(m) for m in ms]
        vals = [bool(v) for v in vals if v is not None]
        out[f"{name}_blocks"] = float(np.mean(vals)) if vals else math.nan
    return out


def study_table(sweep: pd.DataFrame, out: Path, settings: Settings | None = None) -> pd.DataFrame:
    """One row per case with the study's variables (N, e, mu, theta, K1 factor, start, seed), the summary
    numbers with their 95 % intervals (NaN where a case has no steady average), and the profile measures
    (:func:`profile_metrics`) of the average with their block intervals (:func:`block_measures`)."""
    import json

    rows = []
    for _, r in sweep.iterrows():
        row: dict[str, Any] = {k: r.get(k) for k in ("case", "dir", "label", "status", "regime", "error",
                                                     "steady_from", "simulated_time", "wall_time", "particles",
                                                     "steady_confirmed")}
        if isinstance(r.get("state"), str):  # a deep run's start (deep.export)
            row["state"] = r["state"]
        if row["regime"] == "steady" and row["steady_confirmed"] is False:
            row["regime"] = "undecided"  # a summary written before unconfirmed verdicts were made undecided
        try:
            info = json.loads((out / r["dir"] / "case.json").read_text())
            cfg = Config.from_dict(info["config"])
        except (OSError, KeyError, ValueError):
            rows.append(row)
            continue
        res = cfg.resolved()
        d = res.diameter

        def g(key: str, r=r) -> float:
            return _num(r.get(key))

        tan = math.tan(math.radians(cfg.chute.angle))
        row.update(N=cfg.particles.per_area, e=cfg.contact.restitution, mu=cfg.contact.friction,
                   mu_base=res.base.friction, angle=cfg.chute.angle, k_factor=res.pair.k_load / DEFAULT_K_LOAD,
                   v0=cfg.init.mean_velocity, seed=cfg.init.seed, cell=res.length / d,
                   sizes=cfg.particles.distribution if cfg.particles.distribution == "monodisperse" else
                   f"{cfg.particles.distribution} {cfg.particles.spread:g}",
                   designated=settings is None or settings.name != "full"
                   or abs(cfg.init.mean_velocity - start_velocity(cfg.particles.per_area)) < 1e-6,
                   v=g("intervals.mean_velocity.mean"), v_lo=g("intervals.mean_velocity.low"),
                   v_hi=g("intervals.mean_velocity.high"), v_final=g("final_mean_velocity"),
                   overlap_d=g("intervals.max_overlap.mean") / d, overlap_d_lo=g("intervals.max_overlap.low") / d,
                   overlap_d_hi=g("intervals.max_overlap.high") / d,
                   # the distribution of the contact overlaps (claims 20-21): its 99th percentile (time mean)
                   # and the largest over each averaging block, with their intervals
                   overlap99_d=g("intervals.overlap_p99.mean") / d,
                   overlap99_d_lo=g("intervals.overlap_p99.low") / d,
                   overlap99_d_hi=g("intervals.overlap_p99.high") / d,
                   overlapmax_d=g("intervals.max_overlap_window.mean") / d,
                   overlapmax_d_lo=g("intervals.max_overlap_window.low") / d,
                   overlapmax_d_hi=g("intervals.max_overlap_window.high") / d,
                   overlapmax_window_d=g("intervals.max_overlap_window.window_max") / d,
                   traction_ratio=g("base_traction.ratio"),
                   # a run without a steady state: its mean velocity over the later half of its record (a
                   # deep run's export, deep.verdict), how fast it went (claim 12: not the slowest flow)
                   v_late=g("late.mean_velocity.mean"), v_late_lo=g("late.mean_velocity.low"),
                   v_late_hi=g("late.mean_velocity.high"),
                   # the averaging window: its length, effective samples of the slowest series, and whether
                   # they were enough for independent blocks (summaries before issue 11 item 3: NaN)
                   avg_window=g("averaging.t_end") - g("averaging.t_start"), avg_n_eff=g("averaging.n_eff_velocity"),
                   avg_resolved=g("averaging.resolved"),
                   traction_deviation=g("base_traction.ratio") / tan - 1.0 if tan > 0 else math.nan)
        try:  # the steady test's own statistics: why a case is undecided
            ev = json.loads((out / r["dir"] / "summary.json").read_text())["evidence"]["steady"]
            row.update(tau_v=_num(ev.get("correlation_time")), n_eff=_num(ev.get("n_eff")),
                       test_window=_num(ev.get("window")))
            # the test that kept it undecided, and whether it had its samples (then it drifted beyond its
            # tolerance: the bound of the drift, at 95 %, against the tolerance)
            lim = ev.get("limiting")
            test = (ev.get("tests") or {}).get(lim) or {}
            row.update(limiting=lim, limiting_drift_bound=_num(test.get("bound")),
                       limiting_tolerance=_num(test.get("tolerance")),
                       limiting_sampled=bool(test.get("measured") and test.get("enough_samples")))
            # the fastest slowing of U across the test's window that its drift allows at 95 % (one-sided, the
            # TOST's lower bound: drift - (bound - |drift|)), m/s^2, 0 where the bound allows no slowing; from
            # the velocity test or the acceleration test before it (they share U's fit); NaN where neither ran
            # (claim 14: how far a flowing bed is from stopping)
            tests = ev.get("tests") or {}
            vt = tests.get("velocity") or tests.get("acceleration") or {}
            drift, bound, width = _num(vt.get("drift")), _num(vt.get("bound")), _num(ev.get("window"))
            if math.isfinite(drift) and math.isfinite(bound) and width > 0:
                row["slowing_bound"] = max(0.0, -(drift - (bound - abs(drift))) / width)
        except (OSError, KeyError, ValueError, TypeError):
            pass
        for part in ("normal_fraction", "tangential_fraction"):
            row[part] = g(f"intervals.{part}.mean")
            row[f"{part}_lo"], row[f"{part}_hi"] = g(f"intervals.{part}.low"), g(f"intervals.{part}.high")
        if r["status"] == "done" and r.get("regime") == "steady":
            prof = read_profile(out / r["dir"])
            whole = profile_metrics(prof) if prof is not None else None
            if whole is not None:
                row.update(whole)
                row["uniform_plug"] = _uniform_plug(row)
                row["density_decreasing"] = row["density_shape"] == "decreasing"
                row["density_interior_maximum"] = row["density_shape"] == "interior maximum"
                row["density_each"] = [row.pop("density_margins")]
                margins = row.pop("plug_margins", None)
                row["plug_each"] = [margins] if margins is not None else []
            row.update(block_measures(read_profile_blocks(out / r["dir"]), g("averaging.widening"),
                                      g("averaging.n_eff_velocity"), whole))
        rows.append(row)
    t = pd.DataFrame(rows)
    return with_columns(t, COLUMNS)


def _num(x: Any) -> float:
    try:
        return float(x) if x is not None else math.nan
    except (TypeError, ValueError):
        return math.nan
