"""Walton (1993), section 3, as a sweep: ``chuteflow reproduce walton1993 [--quick]``.

O. R. Walton, *Numerical simulation of inclined chute flows of monodisperse, inelastic, frictional
spheres*, Mech. Mater. 16 (1993) 239-247.  The study (:func:`study_spec`):

- the depth series N/d^2 = 1.24, 2.5, 5, 10, 20, 40 at e = 0.85, mu = 0.4 (spheres and plane), 17 deg
  (Fig. 1.1-1.6 and Fig. 2);
- Fig. 2's variations of e (0.75, 0.85, 0.95) and mu (0.4, 0.5);
- the regime cases: mu < tan(theta), 0.5 spheres per d^2, 1-2 per d^2, mu > 2 tan(theta), a range of angles
  at mu = 0.4;
- the stiffness cases: K1 x 1, x 10, x 100 at a deep (20) and a shallow (2.5) depth.

Every claim of section 3 (:data:`CLAIMS`) is evaluated by code from the measured outputs (the summaries
and the time-averaged profiles, :func:`profile_metrics`), and ``report.md`` / ``report.html`` give each
claim, the measured outcome and whether it holds, with the figures.  ``--quick`` (:data:`QUICK`) is a
reduced study: a 5 d x 5 d cell, depths up to 10, fewer variations, K1 x 100 only at the shallow depth,
shorter runs and dt = t_c/25; it finishes in 5-10 minutes on 2 cores.
"""

from __future__ import annotations

import base64
import html
import math
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from rich.console import Console

from .. import __version__
from ..config import DEFAULT_K_LOAD, Config
from ..errors import ChuteflowError
from ..io.atomic import write_text
from ..measure.steady import interval_of_blocks
from ..sweep import (
    RATE_PER_CORE,
    Profile,
    SweepSpec,
    available_cores,
    estimate_seconds,
    gather,
    measured_rate,
    plot_depth_profiles,
    plot_regime_map,
    plot_velocity_vs_depth,
    read_profile,
    read_profile_blocks,
    run_sweep,
    save,
)
from .evidence import FAILS, HOLDS, INCONCLUSIVE, UNTESTED, order, place, robust, share, wilson

PAPER = ("O. R. Walton, Numerical simulation of inclined chute flows of monodisperse, inelastic, frictional "
         "spheres, Mech. Mater. 16 (1993) 239-247")


# ---- the study -------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Settings:
    """Size of the study: cell (diameters), cases, run lengths (s) and time step.

    ``duration`` is the longest run (s; runs end earlier once steady and averaged, accelerating or
    arrested); ``shallow_duration`` that of the beds of <= 2.5 spheres per d^2, whose mean velocity is
    noisier (fewer spheres) so that the equivalence test needs a longer window; ``stiff_duration`` that of
    the K1 x 10 and x 100 cases (3x and 10x the steps per second).  ``arrest_friction`` and
    ``arrest_seeds``: the flat-plane arrest cases (N/d^2 = ``regime_depth``, started at 1 m/s as the LAMMPS
    comparison), each run to ``arrest_duration`` or until arrested.  ``start_pair``: a depth also started at
    1 m/s (the others start above their expected speed, :func:`start_velocity`).  ``deep_cell``: the cell
    (diameters) of the beds of >= ``deep_from`` spheres per d^2 (Walton: "the calculational space is quite
    small, being only 5 or 10 particles across", and Figs. 1.5-1.6, the 20 and 40 per d^2 flows, show "the
    entire calculational cell").  ``skin``: the Verlet skin (diameters) of every case, None for the default.
    """

    name: str
    cell: float
    depths: tuple[float, ...]
    fig2_materials: tuple[tuple[float, float], ...]
    fig2_depths: tuple[float, ...]
    low_friction: tuple[float, ...]
    high_friction: tuple[float, ...]
    extra_depths: tuple[float, ...]
    regime_depth: float
    angles: tuple[float, ...]
    stiffness: dict[float, tuple[float, ...]]
    duration: float
    steady_window: float
    averaging: float
    timeseries_interval: float
    profile_interval: float
    dt_fraction: float | None
    order: bool
    shallow_duration: float | None = None
    stiff_duration: float | None = None
    arrest_friction: tuple[float, ...] = ()
    arrest_seeds: tuple[int, ...] = ()
    arrest_duration: float | None = None
    start_pair: tuple[float, ...] = ()
    deep_cell: float | None = None
    deep_from: float = 20.0
    skin: float | None = None
    notes: tuple[str, ...] = field(default=())


TAN17 = math.tan(math.radians(17.0))

FULL = Settings(
    name="full", cell=10.0, depths=(1.24, 2.5, 5.0, 10.0, 20.0, 40.0),
    fig2_materials=((0.75, 0.4), (0.95, 0.4), (0.75, 0.5), (0.85, 0.5), (0.95, 0.5)),
    fig2_depths=(2.5, 5.0), low_friction=(0.2, 0.3), high_friction=(),
    extra_depths=(0.5, 2.0), regime_depth=5.0, angles=(10.0, 12.5, 15.0, 20.0, 22.5, 25.0),
    stiffness={20.0: (10.0,), 2.5: (10.0,)}, duration=14.0, steady_window=0.5, averaging=2.0,
    timeseries_interval=0.01, profile_interval=0.02, dt_fraction=None, order=True,
    shallow_duration=18.0, stiff_duration=10.0, arrest_friction=(0.7, 1.0),
    arrest_seeds=(0, 1, 2, 3), arrest_duration=6.0, start_pair=(20.0,), deep_cell=5.0, skin=0.2,
    notes=("cell 10 d x 10 d up to 10 per d^2, 5 d x 5 d at 20 and 40 per d^2 (the paper's cells were 5 or 10 "
           "spheres across, and its Figs. 1.5-1.6 of the 20 and 40 per d^2 flows show the entire cell); "
           "dt = t_c/100 (the default); Verlet skin 0.2 d (speed only: the forces are those of the default "
           "0.1 d); runs of at most 14 s (18 s at <= 2.5 per d^2, 10 s for the stiffer spheres, 6 s for the "
           "arrest realisations), each ending once steady and averaged for 2 s, accelerating or arrested",
           "cut to fit this 2-core machine within one working session (8.8e10 particle-steps at most, against "
           "1.9e11 for every depth and material at 10 d; study cases run at 3-5e6 particle-steps/s per core): "
           "the Fig. 2 variations of e and mu at 2.5 and 5 per d^2 (not 1.24, 10 and 20); stiffness x 10 at 20 "
           "per d^2 (the paper's 'deeper than 10', in the 5 d cell) and at 2.5 per d^2; no x 100 (10x the steps "
           "of x 1: 2e10 particle-steps at 20 per d^2); arrest realisations: 4 seeds at mu = 0.7 and 1.0 "
           "(not 2 tan(theta)), 6 s each (the one arrest seen in 21 earlier runs came at 3.7 s)",))

QUICK = Settings(
    name="quick", cell=5.0, depths=(1.24, 2.5, 5.0, 10.0),
    fig2_materials=((0.75, 0.4), (0.95, 0.4), (0.85, 0.5)), fig2_depths=(1.24, 2.5, 5.0),
    low_friction=(0.2,), high_friction=(1.0,), extra_depths=(0.5,), regime_depth=2.5,
    angles=(12.0, 15.0, 20.0, 23.0), stiffness={10.0: (10.0,), 2.5: (10.0, 100.0)}, duration=1.2,
    steady_window=0.2, averaging=0.2, timeseries_interval=0.005, profile_interval=0.01, dt_fraction=1 / 25,
    order=False,
    notes=("quick: cell 5 d x 5 d, depths up to 10 per d^2 (no 20 and 40), Fig. 2 variations at 1.24-5 per d^2 "
           "only, stiffness x 10 at 10 per d^2 and x 10, x 100 at 2.5 per d^2, runs of at most 1.2 s with a "
           "0.2 s steady-state window and 0.2 s of averaging, dt = t_c/25 (the default is t_c/100); a smoke "
           "test: most runs end undecided, as 1.2 s holds too few correlation times for a verdict",))

#: the expected steady speed: a power law through the base case (5 per d^2: 0.81 m/s) and the 20 per d^2
#: bed (2.2-2.4 m/s from above and below), both measured with this code at 17 deg, e = 0.85, mu = 0.4
SPEED_MODEL = (0.81, 5.0, 0.75)  # U = 0.81 m/s (N / 5)^0.75
START_MARGIN = 1.25


def start_velocity(n: float) -> float:
    """Initial mean velocity (m/s) of a case with ``n`` spheres per d^2: Walton's section 1, "an initial mean
    group velocity down the incline (usually at a speed slightly faster than the expected steady-state
    speed)": 1.25 x the :data:`SPEED_MODEL` speed, and at least the paper's 1 m/s."""
    u0, n0, power = SPEED_MODEL
    return round(max(1.0, START_MARGIN * u0 * (n / n0) ** power), 3)


def _case(s: Settings, n: float, e: float = 0.85, mu: float = 0.4, angle: float = 17.0,
          k: float = 1.0, start: float | None = None, seed: int | None = None,
          duration: float | None = None) -> tuple[str, dict[str, Any]]:
    full = s.name == "full"
    v0 = (start_velocity(n) if full else 1.0) if start is None else start
    label = f"N={n:g} e={e:g} mu={mu:g} theta={angle:g} K1x{k:g}"
    if full and (start is not None or v0 != 1.0):
        label += f" v0={v0:g}"
    if seed is not None:
        label += f" seed={seed}"
    o: dict[str, Any] = {"particles.per_area": n, "contact.restitution": e, "contact.friction": mu,
                         "base.friction": mu, "chute.angle": angle, "contact.k_load": DEFAULT_K_LOAD * k,
                         "init.mean_velocity": v0}
    if seed is not None:
        o["init.seed"] = seed
    if duration is None:
        if k > 1.0 and s.stiff_duration is not None:
            duration = s.stiff_duration
        elif n <= 2.5 and s.shallow_duration is not None:
            duration = s.shallow_duration
    if duration is not None:
        o["run.duration"] = duration
    if full and s.deep_cell is not None and n >= s.deep_from - 1e-9:
        o["chute.length"] = o["chute.width"] = s.deep_cell * 1e-3
        label += f" cell={s.deep_cell:g}d"
    return label, o


def study_spec(s: Settings) -> SweepSpec:
    """The study as a sweep (one [[cases]] entry per case; shared cases appear once), most important first:
    the depth series, the start pair, the arrest realisations, then Fig. 2's materials and the rest."""
    d = 1e-3
    base = {
        "chute": {"length": s.cell * d, "width": s.cell * d},
        "run": {"duration": s.duration, "steady_window": s.steady_window, "averaging": s.averaging},
        "output": {"timeseries_interval": s.timeseries_interval, "profile_interval": s.profile_interval,
                   "snapshot_interval": None, "vtu": False, "plots": False, "order": s.order},
    }
    if s.skin is not None:
        base["neighbors"] = {"skin": s.skin * d}
    entries = [_case(s, n) for n in s.depths]
    entries += [_case(s, n, start=1.0) for n in s.start_pair]
    entries += [_case(s, s.regime_depth, mu=mu, start=1.0, seed=seed, duration=s.arrest_duration)
                for mu in s.arrest_friction for seed in s.arrest_seeds]
    entries += [_case(s, n, e, mu) for e, mu in s.fig2_materials for n in s.fig2_depths]
    entries += [_case(s, s.regime_depth, mu=mu) for mu in s.low_friction + s.high_friction]
    entries += [_case(s, n) for n in s.extra_depths]
    entries += [_case(s, s.regime_depth, angle=a) for a in s.angles]
    entries += [_case(s, n, k=k) for n, ks in s.stiffness.items() for k in ks]
    cases = []
    for label, o in entries:
        if s.dt_fraction is not None:
            data = {sec: dict(v) for sec, v in base.items()}
            for key, value in o.items():
                sec, name = key.split(".")
                data.setdefault(sec, {})[name] = value
            o = {**o, "run.dt": s.dt_fraction * Config.from_dict(data).resolved().contact_time}
        cases.append({"label": label, **o})
    return SweepSpec(base=base, cases=cases, name=f"walton1993-{s.name}")


def estimate(spec: SweepSpec, out: Path | None = None) -> tuple[int, float, float, str]:
    """(cases left to run, their run time on one core in s -- an upper bound: every case to its run.duration
    --, the particle-steps/s used, and where that rate comes from)."""
    rate = measured_rate(out) if out is not None and Path(out).is_dir() else None
    source = "measured by this study's finished cases" if rate else "measured on this machine (sweep.RATE_PER_CORE)"
    rate = rate or RATE_PER_CORE
    left, total = 0, 0.0
    for c in spec.expand():
        if not c.ok or (out is not None and (out / "cases" / c.key / "summary.json").is_file()):
            continue
        left += 1
        total += estimate_seconds(c.config, rate)
    return left, total, rate, source


# ---- profile measures --------------------------------------------------------------------------------------
def flow_top(z: np.ndarray, phi: np.ndarray, fraction: float = 0.99) -> float:
    """Height (m) below which ``fraction`` of the solids lie (bins of equal width)."""
    phi = np.nan_to_num(np.asarray(phi, dtype=float))
    c = np.cumsum(phi)
    if c[-1] <= 0:
        return float(z[-1])
    k = int(np.searchsorted(c, fraction * c[-1]))
    w = float(z[1] - z[0]) if len(z) > 1 else 0.0
    return float(z[min(k, len(z) - 1)] + 0.5 * w)


def slabs(z: np.ndarray, vx: np.ndarray, phi: np.ndarray, width: float, top: float):
    """Slabs [k w, (k+1) w) from the base up to ``top``: (lower edges, mean solids fraction, solids-weighted
    mean velocity)."""
    n = max(1, int(math.ceil(top / width - 1e-9)))
    lo = np.arange(n) * width
    ph, v = np.full(n, np.nan), np.full(n, np.nan)
    phi = np.nan_to_num(phi)
    for k in range(n):
        m = (z >= lo[k]) & (z < lo[k] + width)
        if m.any():
            ph[k] = float(np.mean(phi[m]))
            w = phi[m]
            good = np.isfinite(vx[m])
            if w[good].sum() > 0:
                v[k] = float(np.sum(w[good] * vx[m][good]) / w[good].sum())
    return lo, ph, v


def profile_metrics(p: Profile, *, tol_velocity: float = 0.05, tol_density: float = 0.02,
                    plug_level: float = 0.95, plug_spread: float = 0.1) -> dict[str, Any]:
    """Shape measures of a (time-averaged) profile, heights in diameters.

    - ``top_d``: height below which 99 % of the solids lie;
    - ``velocity_monotonic``: the solids-weighted v_x in slabs of d/2 (solids fraction > 0.02) never
      drops by more than ``tol_velocity`` x max v_x going up;
    - ``shear_thickness_d`` (delta): the lowest height where v_x reaches ``plug_level`` x v_top (v_top: the
      surface speed, solids-weighted v_x of the top 1 d of the bed), interpolated between slab centres
      (d/2 slabs); ``shear_fraction`` =
      delta / top; ``plug``: a non-shearing region over a thin shear layer, i.e. delta / top <= 0.5, at
      least 2 d above delta, and v_x varying by at most ``plug_spread`` x v_top above delta;
    - ``density_shape`` from the solids fraction in 1 d slabs from the base: "decreasing" (never rises by
      more than ``tol_density``, falls overall), "interior maximum" (largest in a slab neither the lowest
      nor the highest, by more than ``tol_density`` above the lowest), else "other";
    - ``plug_phi``, ``plug_phi_cv``: mean and coefficient of variation of the solids fraction of the whole
      1 d slabs between delta and top - d; ``shear_phi``: mean of the slabs below max(delta, d);
      ``crystalline_plug``: mean crystal-like fraction there (when recorded).
    """
    d = p.diameter
    z, vx, phi = p.z, p.vx, np.nan_to_num(p.phi)
    top = flow_top(z, phi)
    out: dict[str, Any] = {"top_d": top / d}
    # velocity shape
    lo, ph, v = slabs(z, vx, phi, 0.5 * d, top)
    ok = np.isfinite(v) & (ph > 0.02)
    vv, zc = v[ok], lo[ok] + 0.25 * d
    if len(vv) >= 2:
        out["velocity_monotonic"] = bool(np.all(np.diff(vv) >= -tol_velocity * np.max(np.abs(vv))))
    else:
        out["velocity_monotonic"] = None
    # shear layer
    sel = (z >= top - d) & (z <= top) & np.isfinite(vx) & (phi > 0)
    if len(vv) and sel.any():
        v_top = float(np.sum(phi[sel] * vx[sel]) / np.sum(phi[sel]))
        thr = plug_level * v_top
        above = np.nonzero(vv >= thr)[0]
        if not len(above):
            delta = top
        elif above[0] == 0:
            delta = 0.0
        else:
            k = above[0]
            z0, z1, v0, v1 = zc[k - 1], zc[k], vv[k - 1], vv[k]
            delta = float(z0 + (thr - v0) * (z1 - z0) / (v1 - v0)) if v1 != v0 else float(z1)
        upper = vv[zc >= delta]
        spread = float((upper.max() - upper.min()) / abs(v_top)) if len(upper) and v_top else math.nan
        mid = (z >= 0.5 * top - 0.25 * d) & (z <= 0.5 * top + 0.25 * d) & np.isfinite(vx) & (phi > 0)
        v_mid = float(np.sum(phi[mid] * vx[mid]) / np.sum(phi[mid])) if mid.any() else math.nan
        out.update(v_top=v_top, shear_thickness_d=delta / d, shear_fraction=delta / top if top > 0 else math.nan,
                   plug_spread=spread, upper_shear=(v_top - v_mid) / abs(v_top) if v_top else math.nan,
                   plug=bool(delta / top <= 0.5 and top - delta >= 2 * d and spread <= plug_spread))
    else:
        out.update(v_top=math.nan, shear_thickness_d=math.nan, shear_fraction=math.nan, plug_spread=math.nan,
                   upper_shear=math.nan, plug=None)
    # density shape
    lo1, ph1, _ = slabs(z, vx, phi, d, top)
    ph1 = ph1[np.isfinite(ph1)]
    if len(ph1) >= 2:
        k = int(np.argmax(ph1))
        if np.all(np.diff(ph1) <= tol_density) and ph1[0] - ph1[-1] > tol_density:
            shape = "decreasing"
        elif 0 < k < len(ph1) - 1 and ph1[k] - ph1[0] > tol_density:
            shape = "interior maximum"
        else:
            shape = "other"
    else:
        shape = "other"
    out["density_shape"] = shape
    delta = out["shear_thickness_d"] * d if math.isfinite(out["shear_thickness_d"]) else math.nan
    if math.isfinite(delta):
        lo1 = lo1[: len(ph1)]
        plug = ph1[(lo1 >= delta) & (lo1 + d <= top - d)]
        shear = ph1[lo1 < max(delta, d) - 1e-12]
        out["plug_phi"] = float(np.mean(plug)) if len(plug) else math.nan
        out["plug_phi_cv"] = float(np.std(plug) / np.mean(plug)) if len(plug) >= 2 and np.mean(plug) > 0 \
            else math.nan
        out["shear_phi"] = float(np.mean(shear)) if len(shear) else math.nan
        if p.crystalline is not None:
            m = (z >= delta) & (z <= top - d) & np.isfinite(p.crystalline)
            out["crystalline_plug"] = float(np.mean(p.crystalline[m])) if m.any() else math.nan
    return out


# ---- the study table -----------------------------------------------------------------------------------
COLUMNS = ("case", "dir", "label", "status", "regime", "error", "N", "e", "mu", "mu_base", "angle", "k_factor",
           "v0", "seed", "v", "v_lo", "v_hi", "v_final", "steady_from", "simulated_time", "wall_time", "particles",
           "overlap_d", "overlap_lo_d", "overlap_hi_d", "normal_fraction", "normal_fraction_lo",
           "normal_fraction_hi", "tangential_fraction", "tangential_fraction_lo", "tangential_fraction_hi",
           "traction_ratio", "traction_deviation", "steady_confirmed", "cell", "tau_v", "n_eff", "test_window")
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


def block_measures(blocks: Sequence[Profile]) -> dict[str, Any]:
    """Intervals of the profile measures and shares of the profile properties over the blocks."""
    out: dict[str, Any] = {"profile_blocks": len(blocks)}
    if not blocks:
        return out
    ms = [profile_metrics(b) for b in blocks]
    for name in BLOCK_NUMBERS:
        iv = interval_of_blocks([_num(m.get(name)) for m in ms])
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
                   mu_base=cfg.base.friction, angle=cfg.chute.angle, k_factor=res.pair.k_load / DEFAULT_K_LOAD,
                   v0=cfg.init.mean_velocity, seed=cfg.init.seed, cell=res.length / d,
                   designated=settings is None or settings.name != "full"
                   or abs(cfg.init.mean_velocity - start_velocity(cfg.particles.per_area)) < 1e-6,
                   v=g("intervals.mean_velocity.mean"), v_lo=g("intervals.mean_velocity.low"),
                   v_hi=g("intervals.mean_velocity.high"), v_final=g("final_mean_velocity"),
                   overlap_d=g("intervals.max_overlap.mean") / d, overlap_lo_d=g("intervals.max_overlap.low") / d,
                   overlap_hi_d=g("intervals.max_overlap.high") / d,
                   traction_ratio=g("base_traction.ratio"),
                   traction_deviation=g("base_traction.ratio") / tan - 1.0 if tan > 0 else math.nan)
        try:  # the steady test's own statistics: why a case is undecided
            ev = json.loads((out / r["dir"] / "summary.json").read_text())["evidence"]["steady"]
            row.update(tau_v=_num(ev.get("correlation_time")), n_eff=_num(ev.get("n_eff")),
                       test_window=_num(ev.get("window")))
        except (OSError, KeyError, ValueError, TypeError):
            pass
        for part in ("normal_fraction", "tangential_fraction"):
            row[part] = g(f"intervals.{part}.mean")
            row[f"{part}_lo"], row[f"{part}_hi"] = g(f"intervals.{part}.low"), g(f"intervals.{part}.high")
        if r["status"] == "done" and r.get("regime") == "steady":
            prof = read_profile(out / r["dir"])
            if prof is not None:
                row.update(profile_metrics(prof))
                row["uniform_plug"] = _uniform_plug(row)
                row["density_decreasing"] = row["density_shape"] == "decreasing"
                row["density_interior_maximum"] = row["density_shape"] == "interior maximum"
            row.update(block_measures(read_profile_blocks(out / r["dir"])))
        rows.append(row)
    t = pd.DataFrame(rows)
    for c in COLUMNS:
        if c not in t.columns:
            t[c] = np.nan
    return t


def _num(x: Any) -> float:
    try:
        return float(x) if x is not None else math.nan
    except (TypeError, ValueError):
        return math.nan


# ---- claims ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Outcome:
    verdict: str
    measured: str
    note: str = ""


@dataclass(frozen=True)
class Claim:
    """A statement of section 3, how it is tested, the test, and a possible reason when it fails."""

    id: str
    paper: str
    test: str
    evaluate: Callable[[pd.DataFrame], Outcome]
    if_fails: str = ""


def _close(a: pd.Series, b: float) -> pd.Series:
    return pd.Series(np.isclose(a.astype(float), b, rtol=1e-6, atol=1e-9), index=a.index)


def _designated(t: pd.DataFrame) -> pd.DataFrame:
    """Cases started at the study's designated speed (not the start-pair probes nor the arrest
    realisations, which start at 1 m/s), when the table says (column ``designated``)."""
    return t[t["designated"].fillna(True).astype(bool)] if "designated" in t.columns else t


def _std(t: pd.DataFrame) -> pd.DataFrame:
    """Cases at 17 deg with the default stiffness and friction above tan(theta), designated starts."""
    t = _designated(t)
    return t[_close(t["angle"], 17.0) & _close(t["k_factor"], 1.0) & (t["mu"] > math.tan(math.radians(17.0)))]


def _base(t: pd.DataFrame) -> pd.DataFrame:
    """The depth series: e = 0.85, mu = 0.4 (spheres and plane), 17 deg, default stiffness."""
    s = _std(t)
    return s[_close(s["e"], 0.85) & _close(s["mu"], 0.4) & _close(s["mu_base"], 0.4)]


def _steady(t: pd.DataFrame) -> pd.DataFrame:
    return t[t["regime"] == "steady"]


def _g(x: float) -> str:
    return f"{x:.3g}" if isinstance(x, float | int | np.floating) and math.isfinite(x) else "n/a"


def spearman(x: Sequence[float], y: Sequence[float]) -> float:
    """Spearman's rank correlation (nan with fewer than 3 points or a constant series)."""
    x, y = pd.Series(list(x), dtype=float), pd.Series(list(y), dtype=float)
    if len(x) < 3 or x.nunique() < 2 or y.nunique() < 2:
        return math.nan
    return float(np.corrcoef(x.rank(), y.rank())[0, 1])


def _interval(r, name: str) -> tuple[float, float]:
    """(low, high) of a table column with its ``_lo``/``_hi`` columns (velocity: v_lo, v_hi)."""
    if name == "v":
        return _num(getattr(r, "v_lo", math.nan)), _num(getattr(r, "v_hi", math.nan))
    return _num(getattr(r, f"{name}_lo", math.nan)), _num(getattr(r, f"{name}_hi", math.nan))


def _iv(r, name: str, scale: float = 1.0, unit: str = "") -> str:
    lo, hi = _interval(r, name)
    mid = _num(getattr(r, name, math.nan))
    if math.isfinite(lo) and math.isfinite(hi):
        return f"{_g(mid * scale)} [{_g(lo * scale)}, {_g(hi * scale)}]{unit}"
    return f"{_g(mid * scale)}{unit}"


def _undecided_note(rows: pd.DataFrame) -> str:
    n = int((rows["regime"] == "undecided").sum()) if len(rows) else 0
    failed = int((rows["status"] != "done").sum()) if len(rows) else 0
    parts = []
    if n:
        und = rows[rows["regime"] == "undecided"]
        tau = und["tau_v"].astype(float) if "tau_v" in und.columns else pd.Series(dtype=float)
        why = ""
        if tau.notna().any():
            why = (f"; their mean velocity's correlation time is {_g(float(tau.min()))}-{_g(float(tau.max()))} s, "
                   f"so their windows of {_g(float(und['test_window'].min()))}-"
                   f"{_g(float(und['test_window'].max()))} s hold {_g(float(und['n_eff'].min()))}-"
                   f"{_g(float(und['n_eff'].max()))} effective samples (the test needs 10)")
        parts.append(f"{n} of the {len(rows)} cases concerned reached no verdict within run.duration "
                     f"(undecided): longer runs would decide them{why}")
    if failed:
        parts.append(f"{failed} failed or did not finish")
    return "; ".join(parts)


#: verdicts of a case that say nothing yet about a claim (a longer run, or the finished study, decides)
OPEN = ("undecided", "pending", "failed", "interrupted")


def _unresolved(regime: str) -> str:
    """The claim's verdict when a case it needs steady is not: inconclusive if the case has no verdict yet,
    does not hold if it is accelerating or arrested."""
    return INCONCLUSIVE if regime in OPEN else FAILS


def _no_steady(t: pd.DataFrame, measured: str) -> Outcome:
    """No steady case to judge: inconclusive while the study has cases without a verdict (longer runs may
    give steady ones), not tested otherwise."""
    open_ = int(t["regime"].isin(OPEN).sum()) if "regime" in t.columns and len(t) else 0
    if open_:
        return Outcome(INCONCLUSIVE, measured, f"{open_} cases of the study have no verdict yet (undecided or "
                       "pending)")
    return Outcome(UNTESTED, measured)


def _all_regime(rows: pd.DataFrame, regime: str, what: str) -> Outcome:
    """Every case in ``rows`` has ``regime``: holds; one has another verdict: does not hold; some undecided
    (and none contradicting): inconclusive."""
    if not len(rows):
        return Outcome(UNTESTED, f"no {what} case in this study")
    got = ", ".join(f"N={r.N:g} mu={r.mu:g} theta={r.angle:g}: {r.regime}" for r in rows.itertuples())
    decided = rows[rows["regime"].isin(["steady", "accelerating", "arrested"])]
    if (decided["regime"] != regime).any():
        return Outcome(FAILS, got, _undecided_note(rows))
    if len(decided) < len(rows):
        return Outcome(INCONCLUSIVE, got, _undecided_note(rows))
    return Outcome(HOLDS, got)


def c_low_friction(t: pd.DataFrame) -> Outcome:
    tan = np.tan(np.radians(t["angle"].astype(float)))
    return _all_regime(t[(t["mu"] < tan) & (t["mu_base"] < tan)], "accelerating", "mu < tan(theta)")


def c_sparse(t: pd.DataFrame) -> Outcome:
    return _all_regime(t[(t["N"] <= 0.5 + 1e-9) & (t["mu"] > np.tan(np.radians(t["angle"].astype(float))))],
                       "accelerating", "N/d^2 <= 0.5")


def c_high_friction(t: pd.DataFrame) -> Outcome:
    """Arrest on the flat plane is a rare event: the fraction of realisations (mu > 2 tan theta, every seed)
    that arrest within their run, with Wilson's interval; holds when its lower bound exceeds 1/2 (most beds
    arrest), does not hold when its upper bound is below 1/2."""
    tan = np.tan(np.radians(t["angle"].astype(float)))
    every = t[(t["mu"] > 2 * tan - 1e-9) & (t["mu_base"] > 2 * tan - 1e-9)]
    rows = every[every["status"] == "done"]
    if not len(every):
        return Outcome(UNTESTED, "no case with mu >= 2 tan(theta) in this study")
    if not len(rows):
        return Outcome(INCONCLUSIVE, f"none of the {len(every)} realisations with mu >= 2 tan(theta) has finished",
                       _undecided_note(every))
    parts = []
    for mu, g in rows.groupby("mu"):
        k, n = int((g["regime"] == "arrested").sum()), len(g)
        p, lo, hi = wilson(k, n)
        when = g.loc[g["regime"] == "arrested", "simulated_time"]
        flowing = g.loc[g["regime"] != "arrested", "v_final"]
        parts.append(f"mu={mu:g} ({mu / math.tan(math.radians(float(g['angle'].iloc[0]))):.2f} tan theta): "
                     f"{k} of {n} arrested within {_g(float(g['simulated_time'].max()))} s, fraction {_g(p)} "
                     f"[{_g(lo)}, {_g(hi)}]" + (f", at {', '.join(f'{x:.2g}' for x in when)} s" if len(when) else "")
                     + (f"; the others end at {_g(float(flowing.min()))}-{_g(float(flowing.max()))} m/s"
                        if len(flowing) else ""))
    strict = rows[rows["mu"] > 2 * np.tan(np.radians(rows["angle"].astype(float))) + 1e-3]
    k, n = int((strict["regime"] == "arrested").sum()), len(strict)
    p, lo, hi = wilson(k, n)
    verdict = HOLDS if lo > 0.5 else FAILS if hi < 0.5 else INCONCLUSIVE
    return Outcome(verdict, "; ".join(parts) + f" -- pooled over mu > 2 tan theta: {k} of {n}, {_g(p)} "
                   f"[{_g(lo)}, {_g(hi)}]")


def c_one_two(t: pd.DataFrame) -> Outcome:
    s = _std(t)
    rows = s[(s["N"] >= 1.0) & (s["N"] <= 2.0)]
    if not len(rows):
        return Outcome(UNTESTED, "no case with 1-2 spheres per d^2")
    parts, votes = [], []
    for r in rows.itertuples():
        deeper = _steady(s[_close(s["e"], r.e) & _close(s["mu"], r.mu) & (s["N"] >= 2.5)])
        if r.regime != "steady":
            parts.append(f"N={r.N:g} e={r.e:g} mu={r.mu:g}: {r.regime}")
            votes.append(0 if r.regime in OPEN else -1)
            continue
        if not len(deeper):
            parts.append(f"N={r.N:g} e={r.e:g} mu={r.mu:g}: steady, v={_iv(r, 'v')} (no deeper steady case)")
            continue
        o = [order(r.v_lo, r.v_hi, d.v_lo, d.v_hi) for d in deeper.itertuples()]
        votes.append(1 if all(x == -1 for x in o) else -1 if any(x == 1 for x in o) else 0)
        parts.append(f"N={r.N:g} e={r.e:g} mu={r.mu:g}: v={_iv(r, 'v')} m/s vs deeper lowest "
                     f"{_iv(deeper.loc[deeper['v'].idxmin()], 'v')}")
    if not votes:
        return Outcome(UNTESTED, "; ".join(parts))
    verdict = HOLDS if all(v == 1 for v in votes) else FAILS if any(v == -1 for v in votes) else INCONCLUSIVE
    return Outcome(verdict, "; ".join(parts), _undecided_note(rows) if verdict != HOLDS else "")


def _monotone_pairs(g: pd.DataFrame, x: str, y: str, sign: int) -> tuple[int, int, int]:
    """Consecutive pairs (sorted by x) of y: resolved in the direction ``sign``, resolved against it,
    unresolved."""
    g = g.sort_values(x)
    good = bad = open_ = 0
    rows = list(g.itertuples())
    for a, b in zip(rows[:-1], rows[1:], strict=True):
        lo_a, hi_a = _interval(a, y)
        lo_b, hi_b = _interval(b, y)
        o = order(lo_b, hi_b, lo_a, hi_a)
        if o == sign:
            good += 1
        elif o == -sign:
            bad += 1
        else:
            open_ += 1
    return good, bad, open_


def _trend_verdict(good: int, bad: int, open_: int, need: float = 0.75) -> str:
    total = good + bad + open_
    if not total:
        return UNTESTED
    if bad == 0 and good / total >= need - 1e-12:
        return HOLDS
    if bad > good or (good + open_) / total < need - 1e-12:
        return FAILS
    return INCONCLUSIVE


def c_depth_speed(t: pd.DataFrame) -> Outcome:
    s = _steady(_std(t))
    s = s[s["N"] >= 1.0]
    parts, g_all, b_all, o_all = [], 0, 0, 0
    for (e, mu), g in s.groupby(["e", "mu"]):
        if g["N"].nunique() < 3:
            continue
        g = g.sort_values("N")
        good, bad, open_ = _monotone_pairs(g, "N", "v", +1)
        g_all, b_all, o_all = g_all + good, b_all + bad, o_all + open_
        parts.append(f"e={e:g} mu={mu:g}: rho={_g(spearman(g['N'], g['v']))}, faster/slower/unresolved "
                     f"{good}/{bad}/{open_} (v = " + ", ".join(_iv(r, "v") for r in g.itertuples()) +
                     f" m/s at N = {', '.join(f'{n:g}' for n in g['N'])})")
    if not parts:
        return _no_steady(t, "no series with 3 or more steady depths")
    return Outcome(_trend_verdict(g_all, b_all, o_all), "; ".join(parts))


def _robust_share(rows: pd.DataFrame, prop: str, need: float, what: str, t: pd.DataFrame) -> Outcome:
    if not len(rows):
        return _no_steady(t, f"no steady {what} case with a profile")
    res = [robust(getattr(r, prop, None), _num(getattr(r, f"{prop}_blocks", math.nan))) for r in rows.itertuples()]
    verdict, yes, no, unresolved = share(res, need)
    def one(r, x) -> str:
        frac = _num(getattr(r, f"{prop}_blocks", math.nan))
        return (f"N={r.N:g} e={r.e:g} mu={r.mu:g}: {'yes' if x else 'no' if x is False else 'unresolved'} "
                f"(average {'yes' if getattr(r, prop, None) else 'no'}, {_g(100 * frac)} % of blocks)")

    parts = [one(r, x) for r, x in zip(rows.itertuples(), res, strict=True)]
    return Outcome(verdict, f"{yes} of {len(rows)} robustly, {no} robustly not, {unresolved} unresolved "
                   f"(need {100 * need:g} %): " + "; ".join(parts))


def c_shallow_monotonic(t: pd.DataFrame) -> Outcome:
    s = _steady(_std(t))
    return _robust_share(s[s["N"] < 5], "velocity_monotonic", 0.75, "N < 5", t)


def c_deep_plug(t: pd.DataFrame) -> Outcome:
    s = _steady(_std(t))
    rows = s[s["N"] >= 10]
    out = _robust_share(rows, "plug", 0.5, "N >= 10", t)
    if len(rows) and "shear_thickness_d" in rows:
        detail = "; ".join(f"N={r.N:g} e={r.e:g}: delta={_iv(r, 'shear_thickness_d')} d of {_g(r.top_d)} d, "
                           f"spread above {_g(r.plug_spread)}" for r in rows.itertuples())
        out = Outcome(out.verdict, out.measured + " -- " + detail, out.note)
    return out


def c_shallow_density(t: pd.DataFrame) -> Outcome:
    s = _steady(_std(t))
    return _robust_share(s[s["N"] < 2.5], "density_decreasing", 0.75, "N < 2.5", t)


def c_intermediate_density(t: pd.DataFrame) -> Outcome:
    s = _steady(_std(t))
    return _robust_share(s[(s["N"] >= 2.5) & (s["N"] < 10)], "density_interior_maximum", 0.75, "2.5 <= N < 10",
                         t)


def c_deepest_density(t: pd.DataFrame) -> Outcome:
    b = _base(t)
    b = b[b["N"] >= 10]
    if not len(b):
        return Outcome(UNTESTED, "no case with N >= 10 in the depth series")
    r = b.loc[b["N"].idxmax()]
    if r["regime"] != "steady":
        return Outcome(_unresolved(r["regime"]), f"N={r['N']:g}: {r['regime']}", _undecided_note(b.loc[[r.name]]))
    x = robust(r.get("uniform_plug"), _num(r.get("uniform_plug_blocks")))
    verdict = HOLDS if x else FAILS if x is False else INCONCLUSIVE
    cr = r.get("crystalline_plug", math.nan)
    rr = next(b.loc[[r.name]].itertuples())
    return Outcome(verdict, f"N={r['N']:g}: plug {'yes' if r.get('plug') else 'no'}, solids fraction "
                   f"{_iv(rr, 'plug_phi')} (variation {_g(100 * _num(r.get('plug_phi_cv')))} %) above delta = "
                   f"{_iv(rr, 'shear_thickness_d')} d, {_iv(rr, 'shear_phi')} below; uniform plug in "
                   f"{_g(100 * _num(r.get('uniform_plug_blocks')))} % of blocks" +
                   (f"; crystal-like fraction in the plug {_g(cr)}" if isinstance(cr, float) and math.isfinite(cr)
                    else ""))


def _pairs(t: pd.DataFrame, column: str, sign: int) -> Outcome:
    """Neighbouring restitutions at the same (N, mu): the more elastic's ``column`` is larger (sign +1) or
    smaller (-1), resolved by the 95 % intervals."""
    s = _steady(_std(t))
    s = s[s["N"] >= 1.0]
    good = bad = open_ = 0
    parts = []
    for (n, mu), g in s.groupby(["N", "mu"]):
        if len(g) < 2 or column not in g:
            continue
        a, b, c = _monotone_pairs(g, "e", column, sign)
        good, bad, open_ = good + a, bad + b, open_ + c
        parts.append(f"N={n:g} mu={mu:g}: " + ", ".join(f"e={r.e:g}: {_iv(r, column)}"
                                                        for r in g.sort_values("e").itertuples()))
    if not good + bad + open_:
        return _no_steady(t, "no depth with steady cases of two or more restitutions")
    return Outcome(_trend_verdict(good, bad, open_),
                   f"as claimed/against/unresolved: {good}/{bad}/{open_} neighbouring pairs ({'; '.join(parts)})")


def c_elastic_slower(t: pd.DataFrame) -> Outcome:
    return _pairs(t, "v", -1)


def c_elastic_shear(t: pd.DataFrame) -> Outcome:
    return _pairs(t, "shear_thickness_d", +1)


def c_slowest_shear_throughout(t: pd.DataFrame) -> Outcome:
    s = _steady(_base(t))
    s = s[s["upper_shear"].notna()] if "upper_shear" in s else s.iloc[0:0]
    if not len(s):
        return _no_steady(t, "no steady case in the depth series")
    r = next(s.loc[[s["v"].idxmin()]].itertuples())
    verdict = {1: HOLDS, -1: FAILS, 0: INCONCLUSIVE}[place(*_interval(r, "upper_shear"), low=0.1)]
    base = _base(t)
    open_ = base[base["regime"].isin(OPEN) & (base["N"] >= 1.0)]
    note = ""
    if len(open_):  # an undecided or pending depth may be the slowest steady flow
        verdict = INCONCLUSIVE
        note = (f"the slowest flow is not known yet: {len(open_)} depth(s) of the series without a verdict "
                f"(N = {', '.join(f'{n:g}' for n in sorted(open_['N']))})")
    return Outcome(verdict, f"slowest steady: N={r.N:g}, v={_iv(r, 'v')} m/s; v_x grows by "
                   f"{_iv(r, 'upper_shear', 100, ' %')} of the surface speed across the upper half of its "
                   f"{_g(r.top_d)} d (shearing throughout: > 10 %)", note)


def c_shear_thinner(t: pd.DataFrame) -> Outcome:
    s = _steady(_base(t))
    s = s[(s["N"] >= 1.0) & s["shear_fraction"].notna()] if "shear_fraction" in s else s.iloc[0:0]
    if len(s) < 3:
        return _no_steady(t, f"{len(s)} steady depths in the depth series (need 3)")
    s = s.sort_values("N")
    good, bad, open_ = _monotone_pairs(s, "N", "shear_fraction", -1)
    return Outcome(_trend_verdict(good, bad, open_),
                   f"thinner/thicker/unresolved {good}/{bad}/{open_}; rho = {_g(spearman(s['N'], s['shear_fraction']))}"
                   "; delta/top = " + ", ".join(_iv(r, "shear_fraction") for r in s.itertuples()) + " at N = " +
                   ", ".join(f"{n:g}" for n in s["N"]))


def c_angle_range(t: pd.DataFrame) -> Outcome:
    b = t[_close(t["e"], 0.85) & _close(t["mu"], 0.4) & _close(t["mu_base"], 0.4) & _close(t["k_factor"], 1.0)]
    b = _designated(b)
    if not len(b):
        return Outcome(UNTESTED, "no mu = 0.4 case")
    counts = b.groupby("N")["angle"].nunique()
    n = counts.idxmax()
    rows = b[_close(b["N"], n)].sort_values("angle")
    if rows["angle"].nunique() < 2:
        return Outcome(UNTESTED, "no angle series")
    steady = rows[rows["regime"] == "steady"]["angle"]
    maybe = rows[rows["regime"].isin(["steady", *OPEN])]["angle"]
    got = ", ".join(f"{a:g} deg: {r}" for a, r in zip(rows["angle"], rows["regime"], strict=True))
    ok = steady.nunique() >= 2 and float(steady.max() - steady.min()) >= 3.0
    could = maybe.nunique() >= 2 and float(maybe.max() - maybe.min()) >= 3.0
    span = f"steady from {steady.min():g} to {steady.max():g} deg" if len(steady) else "no steady angle"
    verdict = HOLDS if ok else INCONCLUSIVE if could else FAILS
    return Outcome(verdict, f"N={n:g}: {got} ({span})", "" if ok else _undecided_note(rows))


def c_energy_split(t: pd.DataFrame) -> Outcome:
    s = _steady(_std(t))
    s = s[s["normal_fraction"].notna() & s["tangential_fraction"].notna()]
    if not len(s):
        return _no_steady(t, "no steady case with an energy balance")
    res = [min(place(*_interval(r, "normal_fraction"), low=0.1), place(*_interval(r, "tangential_fraction"), low=0.1))
           for r in s.itertuples()]
    verdict = HOLDS if all(x == 1 for x in res) else FAILS if any(x == -1 for x in res) else INCONCLUSIVE
    lo = s["normal_fraction_lo"].min()
    hi = s["normal_fraction_hi"].max()
    return Outcome(verdict, f"collisional (normal) share of the dissipation {_g(100 * s['normal_fraction'].min())}-"
                   f"{_g(100 * s['normal_fraction'].max())} % (95 % intervals within {_g(100 * lo)}-{_g(100 * hi)} %), "
                   f"frictional (tangential) the rest, over {len(s)} steady cases")


def _stiffness(t: pd.DataFrame, deep: bool) -> tuple[float | None, pd.DataFrame]:
    b = t[_close(t["e"], 0.85) & _close(t["mu"], 0.4) & _close(t["mu_base"], 0.4) & _close(t["angle"], 17.0)]
    b = _designated(b)
    depths = sorted(set(b.loc[b["k_factor"] > 1.0 + 1e-9, "N"]))
    depths = [n for n in depths if (n >= 10 if deep else n < 5)]
    if not depths:
        return None, b.iloc[0:0]
    n = depths[-1] if deep else depths[0]
    return n, b[_close(b["N"], n)].sort_values("k_factor")


def _stiff_compare(t: pd.DataFrame, deep: bool, column: str, test: Callable[[Any, Any], int],
                   unit: str) -> Outcome:
    n, rows = _stiffness(t, deep)
    if n is None:
        return Outcome(UNTESTED, f"no stiffness series at a {'deep (>= 10)' if deep else 'shallow (< 5)'} depth")
    ref = rows[_close(rows["k_factor"], 1.0)]
    got = ", ".join(f"K1x{r.k_factor:g}: {r.regime}, {_iv(r, column)}{unit}" for r in rows.itertuples())
    if not len(ref):
        return Outcome(UNTESTED, f"N={n:g}: {got}, no K1 x 1 case")
    if not (rows["regime"] == "steady").all():
        verdict = INCONCLUSIVE if rows["regime"].isin(["steady", *OPEN]).all() else FAILS
        return Outcome(verdict, f"N={n:g}: {got}", "needs every case of the series steady: " +
                       (_undecided_note(rows) or "they are not"))
    a = next(ref.itertuples())
    res = [test(a, b) for b in rows[rows["k_factor"] > 1.0 + 1e-9].itertuples()]
    verdict = HOLDS if res and all(x == 1 for x in res) else FAILS if any(x == -1 for x in res) else INCONCLUSIVE
    return Outcome(verdict, f"N={n:g}: {got}")


def c_stiff_deep_slower(t: pd.DataFrame) -> Outcome:
    # slower by >= 5 %: the stiffer's interval below 0.95 x K1 x 1's
    return _stiff_compare(t, True, "v", lambda a, b: order(b.v_lo, b.v_hi, 0.95 * a.v_lo, 0.95 * a.v_hi) * -1,
                          " m/s")


def c_stiff_deep_shear(t: pd.DataFrame) -> Outcome:
    return _stiff_compare(t, True, "shear_thickness_d",
                          lambda a, b: order(*_interval(b, "shear_thickness_d"), *_interval(a, "shear_thickness_d")),
                          " d")


def c_stiff_shallow(t: pd.DataFrame) -> Outcome:
    # within 10 %: the stiffer's interval inside [0.9, 1.1] x the K1 x 1 mean (whose own interval widens it)
    def test(a, b) -> int:
        lo = 0.9 * a.v_hi
        hi = 1.1 * a.v_lo
        return place(b.v_lo, b.v_hi, lo, hi)

    return _stiff_compare(t, False, "v", test, " m/s")


def c_overlap_deep(t: pd.DataFrame) -> Outcome:
    b = _base(t)
    rows = b[b["N"] >= 40]
    if not len(rows):
        return Outcome(UNTESTED, "no case with 40 spheres per d^2 in this study")
    r = next(rows.itertuples())
    if r.regime != "steady":
        return Outcome(_unresolved(r.regime), f"N={r.N:g} ({r.regime})")
    verdict = {1: HOLDS, -1: FAILS, 0: INCONCLUSIVE}[place(r.overlap_lo_d, r.overlap_hi_d, 0.02, 0.1)]
    return Outcome(verdict, f"N={r.N:g} ({r.regime}): {_iv(r, 'overlap', 100, ' % of d')} "
                   f"(mean over the averaging window of the largest overlap)".replace("overlap'", "overlap"))


def c_overlap_shallow(t: pd.DataFrame) -> Outcome:
    s = _steady(_std(t))
    s = s[(s["N"] < 5) & s["overlap_d"].notna()]
    if not len(s):
        return _no_steady(t, "no steady case with N < 5")
    res = [place(r.overlap_lo_d, r.overlap_hi_d, high=0.01) for r in s.itertuples()]
    verdict = HOLDS if all(x == 1 for x in res) else FAILS if any(x == -1 for x in res) else INCONCLUSIVE
    return Outcome(verdict, f"largest overlap {_g(100 * s['overlap_d'].min())}-{_g(100 * s['overlap_d'].max())} % "
                   f"of d (95 % upper bounds up to {_g(100 * s['overlap_hi_d'].max())} %) over {len(s)} steady "
                   "cases with N < 5")


CLAIMS: tuple[Claim, ...] = (
    Claim("low-friction", "when mu is less than the tangent of the angle of inclination, the entire assembly "
          "simply accelerates unboundedly", "every case with mu (spheres and plane) < tan(theta) is "
          "'accelerating' (a steady verdict: does not hold; undecided: inconclusive)", c_low_friction),
    Claim("sparse", "very sparse flows (0.5 particles per d^2) also accelerated unboundedly",
          "every case with N/d^2 <= 0.5 (mu > tan theta) is 'accelerating'", c_sparse,
          "spheres rolling on a flat frictional plane lose energy only in occasional collisions, so a sparse "
          "layer accelerates slowly; a short run may end before the detector sees a persistent growth"),
    Claim("one-two", "flows with between one and two particles per unit area arrive at steady-state "
          "velocities that are slower than other flow depths", "each case with 1 <= N/d^2 <= 2 (17 deg, "
          "default K1) is steady and its 95 % interval of mean velocity lies below that of every steady deeper "
          "case (N/d^2 >= 2.5) of its (e, mu)",
          c_one_two),
    Claim("depth-speed", "the mean velocities of the simulated flows tended to increase as the number of "
          "particles per unit area increases (deep assemblies flow faster than shallow ones)",
          "consecutive depths of each (e, mu) series of >= 3 steady depths: "
          ">= 75 % of the pairs faster with disjoint 95 % intervals and none slower", c_depth_speed),
    Claim("shallow-velocity", "shallow flows (fewer than 5 particles per d^2) usually exhibit monotonically "
          "increasing velocity profiles", "in >= 75 % of the steady cases with N/d^2 < 5, robustly (the "
          "average and >= 75 % of the blocks), the v_x of d/2 slabs never drops by more than 5 % of its maximum "
          "going up", c_shallow_monotonic),
    Claim("deep-plug", "deeper flows often exhibit a non-shearing region riding over the top of a relatively "
          "thin shearing layer", "in >= 50 % of the steady cases with N/d^2 >= 10: shear layer delta (height "
          "where v_x reaches 95 % of the surface speed, that of the top 1 d of the bed) <= half the flow height "
          "(99 % of the solids below it), >= 2 d of bed above it, v_x above it within 10 %", c_deep_plug,
          "a thicker shear layer than Walton's would follow from stiffer effective contacts or a shorter "
          "averaging time"),
    Claim("shallow-density", "the shallowest flows (fewer than 2.5 per d^2) exhibit monotonically decreasing "
          "density profiles with height above the incline", "in >= 75 % of the steady cases with N/d^2 < 2.5, "
          "robustly, the solids fraction in 1 d slabs from the plane never rises by more than 0.02 going up",
          c_shallow_density),
    Claim("intermediate-density", "intermediate depth flows exhibit a maximum solids fraction somewhere "
          "inside the flow region", "in >= 75 % of the steady cases with 2.5 <= N/d^2 < 10, robustly, "
          "the largest solids fraction of the 1 d slabs is in neither the lowest nor the highest slab",
          c_intermediate_density),
    Claim("deepest-density", "the deepest flows exhibit an essentially uniform (random close packed or "
          "crystal) non-shearing region above a lower density shearing region", "deepest case of the depth "
          "series: a plug (as above) whose 1 d slabs vary by <= 10 % in solids fraction and are denser than "
          "the slabs of the shear layer", c_deepest_density),
    Claim("elastic-slower", "more elastic particles flow slower", "for neighbouring restitutions at the same "
          "(N/d^2, mu), steady cases: the more elastic slower (disjoint 95 % intervals) in >= 75 % of the pairs, "
          "faster in none", c_elastic_slower),
    Claim("elastic-shear", "more elastic particles have a deeper shearing layer at the bottom",
          "same pairs: the more elastic has the thicker shear layer delta (block intervals) in >= 75 % of them, "
          "the thinner in none", c_elastic_shear),
    Claim("slowest-shear", "the slowest flows exhibit shearing throughout their height", "slowest steady case "
          "of the depth series: still shearing in its upper half, v_x growing there by > 10 % of the surface "
          "speed (no non-shearing region)", c_slowest_shear_throughout),
    Claim("shear-thinner", "as the flows get deeper, the thickness of the shearing layer tends to decrease "
          "(a smaller fraction of the bed is shearing)", "consecutive steady depths of the depth series: "
          "delta / flow height smaller (disjoint block intervals) in >= 75 % of the pairs, larger in none",
          c_shear_thinner),
    Claim("high-friction", "arrested flow for coefficients of friction greatly exceeding the inclination angle "
          "tangent (e.g., by more than a factor of 2)", "arrest is a rare event on a flat plane: the fraction "
          "of realisations (seeds) with mu (spheres and plane) > 2 tan(theta) that arrest within their run, with "
          "Wilson's 95 % interval, exceeds 1/2 (holds) or stays below it (does not hold); mu = 2 tan(theta) "
          "reported beside", c_high_friction,
          "on a flat frictional plane a bed stops only when the spheres touching the plane jam into a dense "
          "monolayer (a rare event: 1 of 21 realisations within ~4 s, and none of 3 in LAMMPS, at mu = 1, 5 per "
          "d^2); until then its bottom layer rolls, which the plane's friction does not resist, and the bed "
          "flows slowly (0.10-0.13 m/s); on a rough base of frozen spheres the same bed stops within 0.4 s "
          "(README, 'What we found'; tests/test_runner.py)"),
    Claim("angle-range", "a significant range of inclination angles that will result in steady flows for a "
          "given set of assembly properties is expected to exist (mu = 0.4)", "mu = 0.4 angle series: steady "
          "at >= 2 angles spanning >= 3 deg", c_angle_range),
    Claim("energy-split", "the total energy loss is a result of a combination of both frictional sliding and "
          "collisional losses", "every steady case (17 deg, default K1): the 95 % intervals of the normal "
          "(collisional) and tangential (frictional) shares of the dissipation each above 10 %", c_energy_split),
    Claim("stiff-deep-slower", "increasing the stiffness by 1 or 2 orders of magnitude produced lower mean flow "
          "velocities for the flows deeper than 10 per unit area", "deep stiffness series: every steady "
          "K1 x 10 / x 100 case's velocity interval below 0.95 x that of K1 x 1", c_stiff_deep_slower),
    Claim("stiff-deep-shear", "increasing the stiffness significantly increased the depth of the shearing "
          "layer (deep flows)", "deep stiffness series: the delta interval of every stiffer case above that of K1 x 1",
          c_stiff_deep_shear),
    Claim("stiff-shallow", "the shallow flows (less than 5 per d^2) were relatively insensitive to the stiffness",
          "shallow stiffness series: the velocity interval of every stiffer case inside 0.9-1.1 x K1 x 1's",
          c_stiff_shallow),
    Claim("overlap-deep", "relatively soft particles produce dynamic loads in the rapid shearing lower layer "
          "with up to 5 % of a diameter overlap (40 per d^2)", "N/d^2 = 40, K1 x 1: the 95 % interval of the mean "
          "over the averaging window of the largest overlap inside 2-10 % of d", c_overlap_deep),
    Claim("overlap-shallow", "even the softest particles (shallow flows, < 5 per d^2) only experienced dynamic "
          "overlaps of one half of one percent of a particle diameter", "steady cases with N/d^2 < 5 at K1 x 1: "
          "the 95 % interval of the largest overlap (mean over the averaging window) below 1 % of d",
          c_overlap_shallow),
)


def evaluate_claims(table: pd.DataFrame, claims: Sequence[Claim] = CLAIMS) -> list[tuple[Claim, Outcome]]:
    """Each claim with its outcome on the study table (a claim whose test raises is reported, not fatal)."""
    out = []
    for c in claims:
        try:
            o = c.evaluate(table)
        except Exception as exc:  # a broken test must not hide the others
            o = Outcome(UNTESTED, f"the test failed: {type(exc).__name__}: {exc}")
        if o.verdict == FAILS and c.if_fails:
            o = Outcome(o.verdict, o.measured, "; ".join(x for x in (o.note, "possible reason: " + c.if_fails) if x))
        out.append((c, o))
    return out


# ---- figures -----------------------------------------------------------------------------------------------
def plot_stiffness(t: pd.DataFrame) -> Figure:
    """Mean velocity (relative to K1 x 1) and shear-layer thickness against the stiffness factor."""
    import matplotlib

    from ..sweep import STYLE

    with matplotlib.rc_context(STYLE):
        fig = Figure(figsize=(7.0, 3.0), layout="constrained")
        ax_v, ax_d = fig.subplots(1, 2)
        for i, deep in enumerate((True, False)):
            n, rows = _stiffness(t, deep)
            if n is None:
                continue
            ref = rows[_close(rows["k_factor"], 1.0)]
            v0 = float(ref.iloc[0]["v"]) if len(ref) else math.nan
            st = rows["regime"] == "steady"
            for ax, y in ((ax_v, rows["v"] / v0), (ax_d, rows.get("shear_thickness_d", rows["v"] * np.nan))):
                ax.plot(rows["k_factor"], y, "-", color=f"C{i}", lw=1.0)
                ax.plot(rows["k_factor"][st], y[st], "o", color=f"C{i}", label=f"$N/d^2$ = {n:g}")
                ax.plot(rows["k_factor"][~st], y[~st], "o", mfc="none", color=f"C{i}")
        for ax in (ax_v, ax_d):
            ax.set_xscale("log")
            ax.set_xlabel(r"stiffness $K_1$ / 100 N m$^{-1}$")
        ax_v.set_ylabel(r"mean velocity / value at $K_1 \times 1$")
        ax_d.set_ylabel(r"shear layer thickness $\delta/d$")
        ax_v.legend(loc="best")
        ax_v.set_title("open symbols: not steady", fontsize=8)
    return fig


def plot_shear_layer(t: pd.DataFrame) -> Figure:
    """Shear-layer thickness (d) and its fraction of the flow height against N/d^2, one line per (e, mu)."""
    import matplotlib

    from ..sweep import STYLE

    s = _steady(_std(t))
    with matplotlib.rc_context(STYLE):
        fig = Figure(figsize=(7.0, 3.0), layout="constrained")
        ax_a, ax_b = fig.subplots(1, 2)
        if "shear_thickness_d" in s:
            for i, ((e, mu), g) in enumerate(s.groupby(["e", "mu"])):
                g = g.sort_values("N")
                ax_a.plot(g["N"], g["shear_thickness_d"], "o-", color=f"C{i}", ms=4,
                          label=f"e = {e:g}, $\\mu$ = {mu:g}")
                ax_b.plot(g["N"], g["shear_fraction"], "o-", color=f"C{i}", ms=4)
        for ax in (ax_a, ax_b):
            ax.set_xscale("log")
            ax.set_xlabel(r"spheres per unit area $N/d^2$")
        ax_a.set_ylabel(r"shear layer thickness $\delta/d$")
        ax_b.set_ylabel(r"$\delta$ / flow height")
        ax_b.set_ylim(0, 1.05)
        ax_a.legend(loc="best")
    return fig


def figures(t: pd.DataFrame, out: Path) -> list[tuple[str, Path]]:
    """Write the report's figures to OUT/figures; returns (caption, path) pairs."""
    from ..plots import plot_run

    figdir = out / "figures"
    figs: list[tuple[str, Path]] = []
    done = t[t["status"] == "done"]
    b = _base(done).sort_values("N")
    b = b[b["N"] >= 1.0]
    if len(b):
        f = plot_depth_profiles([out / d for d in b["dir"]], [f"$N/d^2$ = {n:g}\n({r})" for n, r in
                                                              zip(b["N"], b["regime"], strict=True)],
                                title="e = 0.85, $\\mu$ = 0.4, 17°: velocity and solids fraction")
        figs.append(("Fig. 1.1-1.6 (a, b): time-averaged velocity and solids-fraction profiles of the depth series "
                     "(dashed: final instant of a run that never became steady)",
                     save(f, figdir / "fig1_profiles.png")))
        for r in b.itertuples():
            try:
                written = plot_run(out / r.dir, dpi=110)
            except Exception:
                continue
            src = next((p for p in written if p.name == "fig1.png"), None)
            if src is not None:
                dst = figdir / f"fig1_N{r.N:g}.png"
                shutil.copyfile(src, dst)
                figs.append((f"Fig. 1 row for N/d^2 = {r.N:g} ({r.regime}): (a) velocity, (b) solids fraction, "
                             "(c) final snapshot, spheres coloured by down-slope speed", dst))
    s = _std(done)
    s = s[(s["N"] >= 0.5) & (s["mu"] <= 2 * math.tan(math.radians(17.0)))]
    if len(s):
        f = plot_velocity_vs_depth(s, ("e", "mu"), depth="N", velocity="v", final="v_final", low="v_lo",
                                   high="v_hi", title="mean velocity vs depth, 17°")
        figs.append(("Fig. 2: mean velocity against spheres per unit area, one series per (e, mu), with 95 % "
                     "intervals; triangles: accelerating (speed when stopped) or arrested; open circles: "
                     "undecided (final speed)", save(f, figdir / "fig2_velocity.png")))
        figs.append(("Shear-layer thickness delta (height where v_x reaches 95 % of the surface speed) of the "
                     "steady cases", save(plot_shear_layer(done), figdir / "shear_layer.png")))
    reg = done[_close(done["e"], 0.85) & _close(done["k_factor"], 1.0)]
    if reg["angle"].nunique() > 1 or reg["mu"].nunique() > 1:
        counts = reg.groupby("N")["angle"].nunique()
        n = counts.idxmax()
        m = reg[_close(reg["N"], n)]
        f = plot_regime_map(m, "angle", "mu", title=f"regimes at $N/d^2$ = {n:g}", tan_lines=True)
        figs.append((f"Regime map at N/d^2 = {n:g}: friction against inclination",
                     save(f, figdir / "regime_angle.png")))
        m = reg[_close(reg["angle"], 17.0)]
        f = plot_regime_map(m, "N", "mu", title="regimes at 17°", tan_angle=17.0, logx=True)
        figs.append(("Regime map at 17 deg: friction against spheres per unit area",
                     save(f, figdir / "regime_depth.png")))
    n, rows = _stiffness(done, True)
    if n is not None or _stiffness(done, False)[0] is not None:
        figs.append(("Stiffness sensitivity: mean velocity relative to K1 x 1, and shear-layer thickness",
                     save(plot_stiffness(done), figdir / "stiffness.png")))
    if n is not None and len(rows):
        f = plot_depth_profiles([out / d for d in rows["dir"]], [f"$K_1 \\times$ {k:g}" for k in rows["k_factor"]],
                                title=f"$N/d^2$ = {n:g}: profiles against stiffness")
        figs.append((f"Profiles at N/d^2 = {n:g} for K1 x 1, 10, 100", save(f, figdir / "stiffness_profiles.png")))
    return figs


# ---- the report ----------------------------------------------------------------------------------------------
def _md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    def cell(x: str) -> str:
        return str(x).replace("|", "\\|").replace("\n", " ")

    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(cell(x) for x in r) + " |" for r in rows]
    return "\n".join(lines)


def _html_table(header: Sequence[str], rows: Sequence[Sequence[str]], verdict_col: int | None = None) -> str:
    h = "<tr>" + "".join(f"<th>{html.escape(x)}</th>" for x in header) + "</tr>"
    body = []
    for r in rows:
        cells = []
        for i, x in enumerate(r):
            cls = ""
            if i == verdict_col:
                cls = {HOLDS: "holds", FAILS: "fails", INCONCLUSIVE: "inconclusive"}.get(x, "untested")
            cells.append(f'<td class="{cls}">{html.escape(str(x))}</td>' if cls else f"<td>{html.escape(str(x))}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return "<table>" + h + "".join(body) + "</table>"


def claims_rows(results: Sequence[tuple[Claim, Outcome]]) -> list[list[str]]:
    return [[str(i + 1), c.paper, c.test, o.measured, o.verdict, o.note] for i, (c, o) in enumerate(results)]


CLAIM_HEADER = ("#", "claim (Walton 1993, section 3)", "test", "measured", "verdict", "note")
CASE_HEADER = ("case", "N/d^2", "e", "mu", "theta", "K1 x", "cell (d)", "v0 (m/s)", "seed", "regime",
               "v (m/s) [95 %]", "final v (m/s)", "base traction / tan(theta) - 1", "steady from (s)", "t end (s)",
               "tau_v (s)", "n_eff", "delta (d) [95 %]", "delta/top", "v profile", "density", "wall (s)")


def case_rows(t: pd.DataFrame) -> list[list[str]]:
    rows = []
    for r in t.sort_values(["angle", "k_factor", "mu", "e", "N"]).itertuples():
        mono = getattr(r, "velocity_monotonic", None)
        rows.append([r.case, _g(r.N), _g(r.e), _g(r.mu), _g(r.angle), _g(r.k_factor),
                     _g(getattr(r, "cell", math.nan)), _g(getattr(r, "v0", math.nan)),
                     _g(getattr(r, "seed", math.nan)),
                     r.regime if r.status == "done" else f"{r.status}: {r.error}", _iv(r, "v"), _g(r.v_final),
                     _g(getattr(r, "traction_deviation", math.nan)), _g(r.steady_from),
                     _g(r.simulated_time), _g(getattr(r, "tau_v", math.nan)), _g(getattr(r, "n_eff", math.nan)),
                     _iv(r, "shear_thickness_d") if hasattr(r, "shear_thickness_d") else "n/a",
                     _g(getattr(r, "shear_fraction", math.nan)),
                     "" if mono is None or (isinstance(mono, float) and math.isnan(mono)) else
                     ("monotonic" if mono else "not monotonic"),
                     str(getattr(r, "density_shape", "") or "") if isinstance(getattr(r, "density_shape", ""), str)
                     else "", _g(r.wall_time)])
    return rows


def write_report(out: Path, settings: Settings, t: pd.DataFrame, results: Sequence[tuple[Claim, Outcome]],
                 figs: Sequence[tuple[str, Path]], wall: float | None = None) -> tuple[Path, Path]:
    """``report.md`` and ``report.html`` (figures embedded) in ``out``."""
    counts = {v: sum(o.verdict == v for _, o in results) for v in (HOLDS, FAILS, INCONCLUSIVE, UNTESTED)}
    done = t[t["status"] == "done"]
    intro = [
        f"Reproduction of {PAPER}, section 3, with chuteflow {__version__} "
        f"({time.strftime('%Y-%m-%d %H:%M')}), study '{settings.name}'.",
        f"{len(t)} cases ({len(done)} finished; regimes: " +
        ", ".join(f"{k} {v}" for k, v in done["regime"].value_counts().items()) + "); "
        f"case run time {_g(float(np.nansum(done['wall_time'])))} s in total" +
        (f", this invocation {wall:.0f} s wall" if wall is not None else "") + ".",
        f"Claims: {counts[HOLDS]} hold, {counts[FAILS]} do not hold, {counts[INCONCLUSIVE]} inconclusive, "
        f"{counts[UNTESTED]} not tested.",
        "A verdict rests on 95 % intervals (block means over each case's averaging window; Wilson's interval "
        "for fractions of realisations): a comparison holds or fails only when the intervals are disjoint, "
        "else it is inconclusive, as it could flip between two realisations (chuteflow.reproduce.evidence).",
        "Spheres of d = 1 mm, m = 1.492e-6 kg, Walton-Braun normal force, Walton's tangential force, "
        "a flat frictional plane with the spheres' friction, g = 9.8 m/s^2; " + (
            "each case starts at 1.25 x its expected speed (a power law through the measured 5 and 20 per d^2 "
            "speeds), at least 1 m/s, as Walton's section 1 does; the start-pair and arrest cases at 1 m/s. "
            if settings.name == "full" else "initial mean velocity 1 m/s. ") +
        "Every verdict below is computed from the measured summaries and time-averaged profiles "
        "(chuteflow.reproduce.walton1993); thresholds are given with each test.",
        *settings.notes,
    ]
    claims = claims_rows(results)
    cases = case_rows(t)
    md = ["# Walton (1993), section 3, reproduced", "", *[p + "\n" for p in intro], "## Claims", "",
          _md_table(CLAIM_HEADER, claims), "", "## Figures", ""]
    for cap, p in figs:
        md += [f"![{cap}]({p.relative_to(out).as_posix()})", "", f"*{cap}*", ""]
    md += ["## Cases", "", _md_table(CASE_HEADER, cases), "",
           "Per-case data: `cases/<case>/` (summary.json, profiles.nc, timeseries.nc); all cases: sweep.csv, "
           "sweep.nc.", ""]
    md_path = out / "report.md"
    write_text(md_path, "\n".join(md))
    style = ("body{font-family:sans-serif;max-width:1200px;margin:2em auto;font-size:14px}"
             "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 6px;"
             "vertical-align:top}th{background:#eee}td.holds{background:#d4f4d4}td.fails{background:#f8d0d0}"
             "td.inconclusive{background:#fbeec8}td.untested{background:#eee}img{max-width:100%}figure{margin:1.5em 0}")
    body = ["<h1>Walton (1993), section 3, reproduced</h1>", *[f"<p>{html.escape(p)}</p>" for p in intro],
            "<h2>Claims</h2>", _html_table(CLAIM_HEADER, claims, verdict_col=4), "<h2>Figures</h2>"]
    for cap, p in figs:
        data = base64.b64encode(p.read_bytes()).decode()
        body.append(f'<figure><img src="data:image/png;base64,{data}" alt="{html.escape(cap)}">'
                    f"<figcaption>{html.escape(cap)}</figcaption></figure>")
    body += ["<h2>Cases</h2>", _html_table(CASE_HEADER, cases)]
    html_path = out / "report.html"
    html_path.write_text(f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>Walton 1993 reproduced"
                         f"</title><style>{style}</style></head><body>{''.join(body)}</body></html>")
    return md_path, html_path


def report(out: Path, settings: Settings, sweep_table: pd.DataFrame, wall: float | None = None,
           console: Console | None = None) -> Path:
    """Evaluate the claims on a finished sweep in ``out`` and write the report (``report.md``, ``report.html``,
    ``figures/``, and the case table ``cases.csv``: one row per case, every measure with its interval);
    returns report.md."""
    t = study_table(sweep_table, out, settings)
    results = evaluate_claims(t)
    if settings.name != "full":
        results = [(c, o if o.verdict != FAILS else Outcome(o.verdict, o.measured, "; ".join(
            x for x in (o.note, f"{settings.name} study: small cell and short runs, see above") if x)))
            for c, o in results]
    figs = figures(t, out)
    md, _ = write_report(out, settings, t, results, figs, wall)
    write_text(out / "cases.csv", t.drop(columns=[c for c in ("dir",) if c in t.columns]).to_csv(index=False))
    if console is not None:
        from rich.table import Table

        table = Table(title="Walton (1993) section 3: claims", show_lines=True)
        for col, kw in (("#", {}), ("claim", {"max_width": 50}), ("measured", {"max_width": 60}), ("verdict", {})):
            table.add_column(col, overflow="fold", **kw)
        for i, (c, o) in enumerate(results):
            color = {HOLDS: "green", FAILS: "red", INCONCLUSIVE: "yellow"}.get(o.verdict, "white")
            table.add_row(str(i + 1), c.paper, o.measured, f"[{color}]{o.verdict}[/]")
        console.print(table)
        console.print(f"report: {md} and {md.with_suffix('.html')}", highlight=False)
    return md


def reproduce(out: str | Path, *, quick: bool = False, scheduler: str | None = None, workers: int | None = None,
              console: Console | None = None, quiet: bool = False, report_only: bool = False) -> Path:
    """Run the study (resuming what is there) into ``out``, then write report.md and report.html.

    ``report_only``: run nothing; report on the cases finished so far (the others are listed as pending and
    their claims are inconclusive or not tested), e.g. while the study runs elsewhere."""
    console = console or Console(stderr=True, quiet=quiet)
    settings = QUICK if quick else FULL
    out = Path(out)
    spec = study_spec(settings)
    if report_only:
        if not (out / "cases").is_dir():
            raise ChuteflowError(f"--report-only: {str(out)!r} holds no study (no cases/ directory)")
        cases = spec.expand()
        table = gather(cases, out, spec.parameters)
        done = int((table["status"] == "done").sum())
        console.print(f"Walton (1993) {settings.name} study in {out}: reporting on {done} of {len(cases)} cases "
                      "finished", highlight=False)
        return report(out, settings, table, None, console)
    left, seconds, rate, source = estimate(spec, out)
    cores = available_cores()
    where = f"; about {_hours(seconds / cores)} on this machine's {cores} cores" if scheduler is None else ""
    console.print(f"Walton (1993) {settings.name} study: {len(spec.expand())} cases, {left} to run, expected at most "
                  f"{_hours(seconds)} of one core{where} (upper bound: every case to run.duration at "
                  f"{rate:.2g} particle-steps/s per core, {source}; steady, accelerating and arrested cases "
                  "stop earlier)", highlight=False)
    t0 = time.time()
    result = run_sweep(spec, out, scheduler=scheduler, workers=workers, console=console, quiet=quiet,
                       figures=False, show_table=False)
    return report(out, settings, result.table, time.time() - t0, console)


def _hours(s: float) -> str:
    return f"{s / 3600:.1f} h" if s >= 3600 else f"{s / 60:.0f} min"
