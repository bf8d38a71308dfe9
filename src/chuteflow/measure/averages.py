"""Averages over a run's steady window, each with its 95 % interval, and the base traction check.

Over the window [t_0, t_end] of the time series (``TimeSeries``):

- every averaged quantity x (mean velocity U, mass flux Q, flow height, largest overlap, kinetic energy,
  contacts) is given as its time mean with the 95 % interval of B block means,
  mean +- t_{0.975, B-1} sd / sqrt(B) (``steady.block_interval``), B = n_eff / 2 within [4, 20] blocks
  (about two statistical inefficiencies of U per block, ``steady.blocks_for``);
- the energy shares D_n / (D_n + D_t) and D_t / (D_n + D_t) from the increments of the cumulative
  dissipation over the window, with the interval of the same blocks' shares;
- the base traction ratio r = -<F_b,x> / <F_b,z> (``timeseries``: the base's force on the bed) and the mean
  acceleration it implies, a_r = g (sin theta - cos theta r) (m/s^2): by the bed's momentum balance
  M dU/dt = M g sin(theta) + F_b,x with <F_b,z> = M g cos(theta), a steady state has r = tan(theta) and
  a_r = 0, so it checks every "steady" independently of the velocity fit; given beside the measured
  mean acceleration (U(t_end) - U(t_0)) / (t_end - t_0) and r's block interval.
"""

from __future__ import annotations

import math

import numpy as np

from .steady import block_interval, blocks_for, interval_of_blocks, trend

AVERAGED = ("mean_velocity", "mass_flux", "flow_height", "height_99", "max_overlap", "kinetic",
            "kinetic_translational", "kinetic_rotational", "contacts_per_particle")


def _edges(n: int, blocks: int) -> list[tuple[int, int]]:
    parts = np.array_split(np.arange(n), blocks)
    return [(int(p[0]), int(p[-1])) for p in parts if len(p)]


def steady_averages(times, series, t_start: float, *, angle: float, gravity: float) -> dict:
    """Means and 95 % intervals over [t_start, end] of ``series`` (a mapping name -> array, as
    ``TimeSeries``), the energy shares and the base traction check (module docstring)."""
    t = np.asarray(times, dtype=float)
    sel = t >= t_start - 1e-12
    if not sel.any():
        sel = t >= t[-1]
    idx = np.nonzero(sel)[0]
    u = np.asarray(series["mean_velocity"], dtype=float)[idx]
    tr = trend(t[idx], u)
    blocks = blocks_for(tr["n_eff"])
    out: dict = {"t_start": float(t[idx[0]]), "t_end": float(t[idx[-1]]), "samples": int(idx.size),
                 "blocks": blocks, "n_eff_velocity": tr["n_eff"], "correlation_time": tr["correlation_time"]}
    intervals = {}
    for name in AVERAGED:
        intervals[name] = block_interval(np.asarray(series[name], dtype=float)[idx], blocks)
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
    nf = interval_of_blocks(shares)
    if n_tot + t_tot > 0:
        nf["mean"] = float(n_tot / (n_tot + t_tot))
    intervals["normal_fraction"] = nf
    intervals["tangential_fraction"] = {"mean": 1.0 - nf["mean"], "half_width": nf["half_width"],
                                        "low": 1.0 - nf["high"], "high": 1.0 - nf["low"], "blocks": nf["blocks"]}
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
        ri = interval_of_blocks(per_block)
        ri["mean"] = ratio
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
