"""Averages over a run's steady window, each with its 95 % interval, and the base traction check.

Over the window [t_0, t_end] of the time series (``TimeSeries``):

- every averaged quantity x (mean velocity U, mass flux Q, flow height, largest overlap, kinetic energy,
  contacts) is given as its time mean with a 95 % interval of half-width the larger of two estimates: the
  autocorrelation-corrected standard error, t_{0.975, max(n_eff - 1, 1)} sd(x) / sqrt(n_eff) (Sokal 1996,
  Chodera 2016, as in ``steady``), and that of B block means, t_{0.975, B-1} sd / sqrt(B)
  (``steady.block_interval``), B = n_eff / 2 within [4, 20] (``steady.blocks_for``).  n_eff = T / (2 tau_int)
  over the window's length T, with ``correlation_time`` tau_int measured over the whole steady span (a window
  spanning fewer than 30 inefficiencies does not measure its own: ``correlation.integrated_time``); without
  it, the estimate of U's in the window itself (``correlation_from`` says which, and whether measured).  On
  AR(1) noise with a known tau_int the first covers the mean in 94-96 % of realisations at n_eff = 10-30,
  batch means of two effective samples in 90-93 % (adjacent blocks are correlated); a window of 3-5 effective
  samples with its own, unmeasured, estimate in ~88 %, and with the relaxation bound below added in >= 95 %
  (``tests/measure/test_averages.py``).  A window with n_eff < 2 B = 8 (a run cut by ``run.duration`` before
  its averaging was long enough) is ``resolved = False``;
- to each half-width is added the relaxation the series still had to make at the window's start, its
  upper 95 % bound from a fit of c + A exp(-t / tau) over the whole run (``steady.relaxation_bound``):
  the interval is then that of the settled value, not only of the window's mean (``statistical_half_width``
  and ``relaxation_bound`` give the two parts; ``n_eff`` the effective samples it rests on);
- the energy shares D_n / (D_n + D_t) and D_t / (D_n + D_t) from the increments of the cumulative
  dissipation over the window, with the interval of the same blocks' shares (for a window that is not
  resolved, widened by the factor by which U's autocorrelation-corrected half-width exceeds U's block one);
- the base traction ratio r = -<F_b,x> / <F_b,z> (``timeseries``: the base's force on the bed) and the mean
  acceleration it implies, a_r = g (sin theta - cos theta r) (m/s^2): by the bed's momentum balance
  M dU/dt = M g sin(theta) + F_b,x with <F_b,z> = M g cos(theta), a steady state has r = tan(theta) and
  a_r = 0, so it checks every "steady" independently of the velocity fit; given beside the measured
  mean acceleration (U(t_end) - U(t_0)) / (t_end - t_0) and r's block interval (widened as the shares').
"""

from __future__ import annotations

import math

import numpy as np

from .steady import (
    block_interval,
    blocks_for,
    interval_of_blocks,
    relaxation_bound,
    t_quantile,
    trend,
    widen,
    with_half_width,
)

AVERAGED = ("mean_velocity", "mass_flux", "flow_height", "height_99", "max_overlap", "overlap_p99", "kinetic",
            "kinetic_translational", "kinetic_rotational", "contacts_per_particle")


def _edges(n: int, blocks: int) -> list[tuple[int, int]]:
    parts = np.array_split(np.arange(n), blocks)
    return [(int(p[0]), int(p[-1])) for p in parts if len(p)]


def steady_averages(times, series, t_start: float, *, angle: float, gravity: float,
                    correlation_time: float | None = None) -> dict:
    """Means and 95 % intervals over [t_start, end] of ``series`` (a mapping name -> array, as
    ``TimeSeries``), the energy shares and the base traction check (module docstring).  ``correlation_time``
    (s): tau_int of the slowest series, measured over a longer span than this window (None: U's in the
    window)."""
    t = np.asarray(times, dtype=float)
    sel = t >= t_start - 1e-12
    if not sel.any():
        sel = t >= t[-1]
    idx = np.nonzero(sel)[0]
    u = np.asarray(series["mean_velocity"], dtype=float)[idx]
    tr = trend(t[idx], u)
    n = idx.size
    if correlation_time is not None and math.isfinite(correlation_time) and correlation_time > 0 and n > 1:
        spacing = float(t[idx[-1]] - t[idx[0]]) / (n - 1)
        tau, n_eff, source = float(correlation_time), min(float(n), n * spacing / (2.0 * correlation_time)), \
            "steady span"
    else:
        # the window's own: a value only where it measures it (else tau_int None, the estimate's n_eff)
        tau, n_eff, source = tr["correlation_time"], tr["n_eff"], \
            "window" if tr["measured"] else "window, not measured"
    blocks = blocks_for(n_eff)
    resolved = bool(n_eff >= 2 * blocks)
    t975 = t_quantile(0.975, max(n_eff - 1.0, 1.0))
    intervals, block_half_width = {}, {}
    for name in AVERAGED:
        y = np.asarray(series[name], dtype=float)[idx]
        iv = block_interval(y, blocks)
        block_half_width[name] = iv["half_width"]
        y = y[np.isfinite(y)]
        if y.size >= 2 and n_eff > 0:
            hw = t975 * float(np.std(y, ddof=1)) / math.sqrt(n_eff)
            if not math.isfinite(iv["half_width"]) or hw > iv["half_width"]:
                iv = with_half_width(iv, hw)
        # the relaxation still to come at the window's start, bounded from the whole run (``steady.
        # relaxation_bound``), is added to the half-width: the average is then unbiased at its precision
        rel = relaxation_bound(t, np.asarray(series[name], dtype=float), float(t[idx[0]]))
        rb = rel["bound"] if math.isfinite(rel["bound"]) else math.nan
        stat_hw = iv["half_width"]
        if math.isfinite(rb):
            iv = with_half_width(iv, stat_hw + rb)
        intervals[name] = {**iv, "statistical_half_width": stat_hw, "relaxation_bound": rb, "n_eff": n_eff}
    # block-derived intervals of a window too short for its blocks to be independent: no narrower than U's
    u_block = block_half_width["mean_velocity"]
    factor = 1.0
    if not resolved and math.isfinite(u_block) and u_block > 0:
        factor = max(1.0, intervals["mean_velocity"]["statistical_half_width"] / u_block)
    out: dict = {"t_start": float(t[idx[0]]), "t_end": float(t[idx[-1]]), "samples": int(n),
                 "blocks": blocks, "n_eff_velocity": n_eff, "correlation_time": tau, "correlation_from": source,
                 "resolved": resolved, "widening": factor}
    # energy shares: increments of the cumulative books over each block
    dn = np.asarray(series["dissipation_normal"], dtype=float)
    dt_ = np.asarray(series["dissipation_tangential"], dtype=float)
    shares = []
    for a, b in _edges(idx.size, blocks):
        i0, i1 = idx[a] - 1 if idx[a] > 0 else idx[a], idx[b]
        n_, t_ = dn[i1] - dn[i0], dt_[i1] - dt_[i0]
        shares.append(n_ / (n_ + t_) if n_ + t_ > 0 else math.nan)
    i0 = idx[0] - 1 if idx[0] > 0 else idx[0]
    n_tot, t_tot = dn[idx[-1]] - dn[i0], dt_[idx[-1]] - dt_[i0]
    # the share over the whole window (not the mean of the blocks' shares), with the blocks' interval about it
    nf = widen(interval_of_blocks(shares), factor, n_tot / (n_tot + t_tot) if n_tot + t_tot > 0 else None)
    nf["n_eff"] = n_eff
    intervals["normal_fraction"] = nf
    intervals["tangential_fraction"] = {"mean": 1.0 - nf["mean"], "half_width": nf["half_width"],
                                        "low": 1.0 - nf["high"], "high": 1.0 - nf["low"], "blocks": nf["blocks"],
                                        "n_eff": n_eff}
    # the largest overlap over each block (Walton's "dynamic overlaps ... up to"): the blocks' maxima, their
    # mean with the blocks' interval, and the largest over the whole window beside it
    mo = np.asarray(series["max_overlap"], dtype=float)[idx]
    maxima = [float(np.nanmax(mo[a:b + 1])) if np.isfinite(mo[a:b + 1]).any() else math.nan
              for a, b in _edges(idx.size, blocks)]
    intervals["max_overlap_window"] = {**widen(interval_of_blocks(maxima), factor), "n_eff": n_eff,
                                       "window_max": float(np.nanmax(mo)) if np.isfinite(mo).any() else math.nan}
    out["intervals"] = intervals
    # base traction
    fx = np.asarray(series["base_force_x"], dtype=float)[idx]
    fz = np.asarray(series["base_force_z"], dtype=float)[idx]
    th = math.radians(angle)
    tan = math.tan(th)
    trac: dict = {"tan_theta": tan}
    if np.all(np.isfinite(fx)) and np.all(np.isfinite(fz)) and np.sum(fz) > 0:
        ratio = float(-np.sum(fx) / np.sum(fz))
        per_block = [float(-fx[a:b + 1].sum() / fz[a:b + 1].sum()) if fz[a:b + 1].sum() > 0 else math.nan
                     for a, b in _edges(idx.size, blocks)]
        ri = {**widen(interval_of_blocks(per_block), factor, ratio), "n_eff": n_eff}
        trac.update(ratio=ratio, ratio_interval=ri,
                    relative_deviation=(ratio - tan) / tan if tan > 0 else math.nan,
                    implied_acceleration=gravity * (math.sin(th) - math.cos(th) * ratio))
    else:
        trac.update(ratio=math.nan, ratio_interval=None, relative_deviation=math.nan, implied_acceleration=math.nan)
    span = float(t[idx[-1]] - t[idx[0]])
    trac["measured_acceleration"] = float((u[-1] - u[0]) / span) if span > 0 else math.nan
    trac["fitted_acceleration"] = tr["slope"]
    out["base_traction"] = trac
    return out
