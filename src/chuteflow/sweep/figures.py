"""A sweep's figures: mean velocity against depth, regime maps, time-averaged depth profiles."""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ..io.atomic import write_figure
from ..measure.profiles import flow_top
from .table import _fmt

#: regimes and their colours in the figures
REGIME_COLORS = {"steady": "tab:green", "accelerating": "tab:red", "arrested": "tab:blue",
                 "undecided": "tab:orange", "failed": "0.5", "pending": "0.8"}


STYLE = {"font.size": 9, "axes.labelsize": 9, "legend.fontsize": 7.5, "xtick.direction": "in",
         "ytick.direction": "in", "legend.frameon": False, "figure.dpi": 100}


def plot_velocity_vs_depth(table: pd.DataFrame, series: Sequence[str] = ("contact.restitution", "contact.friction"),
                           *, depth: str = "particles.per_area", velocity: str = "mean_velocity",
                           title: str | None = None, final: str | None = None, low: str | None = None,
                           high: str | None = None) -> Figure:
    """Mean velocity against N/d^2, one line per value of ``series`` (Walton 1993 Fig. 2).

    Rows need ``depth``, ``velocity``, ``regime`` and the ``series`` columns present in the table.
    Steady cases are filled circles joined by lines, with error bars: the 95 % interval of each case
    (columns ``low`` and ``high``) or, for replicas, the spread of their means; accelerating cases are
    up-triangles at their final speed (column ``final``, default ``velocity``), arrested ones down-triangles,
    undecided ones open circles.
    """
    import matplotlib
    from matplotlib.lines import Line2D

    series = [s for s in series if s in table.columns]
    final = final if final is not None and final in table.columns else velocity
    t = table[table[velocity].notna() | table[final].notna()] if velocity in table.columns else table.iloc[0:0]
    with matplotlib.rc_context(STYLE):
        fig = Figure(figsize=(5.2, 3.8), layout="constrained")
        ax = fig.add_subplot()
        groups = t.groupby(series, sort=True) if series else [((), t)]
        for i, (key, g) in enumerate(groups):
            key = key if isinstance(key, tuple) else (key,)
            color = f"C{i % 10}"
            label = ", ".join(f"{_short(s)} = {_fmt(v)}" for s, v in zip(series, key, strict=True)) or "cases"
            st = g[g["regime"] == "steady"]
            steady = st.groupby(depth)[velocity].agg(["mean", "std", "count"])
            if len(steady):
                if low in st.columns and high in st.columns:
                    lo = st.groupby(depth)[low].min()
                    hi = st.groupby(depth)[high].max()
                    yerr = [np.maximum(steady["mean"] - lo, 0.0).fillna(0.0).values,
                            np.maximum(hi - steady["mean"], 0.0).fillna(0.0).values]
                else:
                    yerr = steady["std"].fillna(0.0)
                ax.errorbar(steady.index, steady["mean"], yerr=yerr, fmt="o-", color=color,
                            ms=4, lw=1.2, capsize=2, label=label)
            else:
                ax.plot([], [], "o-", color=color, label=label)
            for regime, marker, fill in (("accelerating", "^", color), ("arrested", "v", color),
                                         ("undecided", "o", "none")):
                r = g[g["regime"] == regime]
                if len(r):
                    ax.plot(r[depth], r[final], marker, ls="none", color=color, mfc=fill, ms=5)
        handles = [Line2D([], [], marker=m, color="0.3", mfc=f, ls="none")
                   for m, f in (("^", "0.3"), ("v", "0.3"), ("o", "none"))]
        leg = ax.legend(loc="best")
        ax.add_artist(leg)
        ax.legend(handles, ["accelerating (final speed)", "arrested", "undecided (final speed)"],
                  loc="lower right")
        ax.set_xlabel(r"spheres per unit area $N/d^2$")
        ax.set_ylabel(r"mean velocity (m s$^{-1}$)")
        ax.set_xscale("log")
        ax.set_xticks(sorted(t[depth].unique()) if len(t) else [])
        ax.set_xticklabels([_fmt(v) for v in (sorted(t[depth].unique()) if len(t) else [])])
        ax.minorticks_off()
        if title:
            ax.set_title(title)
    return fig


def _short(key: str) -> str:
    return {"contact.restitution": "e", "contact.friction": r"$\mu$", "chute.angle": r"$\theta$",
            "particles.per_area": r"$N/d^2$", "contact.k_load": "$K_1$", "init.seed": "seed", "mu": r"$\mu$",
            "angle": r"$\theta$", "N": r"$N/d^2$"}.get(key, key)


def plot_regime_map(table: pd.DataFrame, x: str, y: str, *, title: str | None = None,
                    tan_lines: bool | None = None, tan_angle: float | None = None, logx: bool | None = None) -> Figure:
    """Each case at (x, y) coloured by its regime (several cases at one point: side by side).

    ``tan_lines`` (default: when x is chute.angle and y a friction) draws mu = tan(theta) and 2 tan(theta)
    against x in degrees; ``tan_angle`` (deg; default: the single chute.angle of the table when y is a
    friction) draws the horizontal lines tan and 2 tan of that angle.  ``logx`` defaults to x = N/d^2.
    """
    import matplotlib

    t = table[table[x].notna() & table[y].notna()]
    with matplotlib.rc_context(STYLE):
        fig = Figure(figsize=(4.8, 3.6), layout="constrained")
        ax = fig.add_subplot()
        xs = np.sort(t[x].unique()) if len(t) else np.zeros(0)
        dx = 0.12 * (np.min(np.diff(xs)) if len(xs) > 1 else 1.0)
        for (_, _), g in t.groupby([x, y]):
            n = len(g)
            for k, (_, r) in enumerate(g.iterrows()):
                reg = r["regime"] if r["regime"] in REGIME_COLORS else "undecided"
                ax.scatter(r[x] + (k - (n - 1) / 2) * dx, r[y], color=REGIME_COLORS[reg], s=46,
                           edgecolor="k", linewidth=0.4, zorder=3)
        for reg, c in REGIME_COLORS.items():
            if len(t) and (t["regime"] == reg).any():
                ax.scatter([], [], color=c, edgecolor="k", linewidth=0.4, label=reg)
        if tan_lines is None:
            tan_lines = x == "chute.angle" and "friction" in y
        if tan_angle is None and "friction" in y and "chute.angle" in t.columns and t["chute.angle"].nunique() == 1:
            tan_angle = float(t["chute.angle"].iloc[0])
        if tan_lines and len(xs):
            th = np.linspace(xs.min() - 1, xs.max() + 1, 100)
            ax.plot(th, np.tan(np.radians(th)), "k--", lw=0.8, label=r"$\mu = \tan\theta$")
            ax.plot(th, 2 * np.tan(np.radians(th)), "k:", lw=0.8, label=r"$\mu = 2\tan\theta$")
        elif tan_angle is not None:
            tan = math.tan(math.radians(tan_angle))
            ax.axhline(tan, color="k", ls="--", lw=0.8, label=rf"$\tan {tan_angle:g}°$")
            ax.axhline(2 * tan, color="k", ls=":", lw=0.8, label=rf"$2\tan {tan_angle:g}°$")
        ax.set_xlabel(_label(x))
        ax.set_ylabel(_label(y))
        if logx if logx is not None else x == "particles.per_area":
            ax.set_xscale("log")
        # outside the axes, to their right: a legend marker inside them reads as one more case (the
        # constrained layout makes room for it, the saved figure included)
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
        if title:
            ax.set_title(title)
    return fig


def _label(key: str) -> str:
    names = {"chute.angle": r"inclination $\theta$ (deg)", "contact.friction": r"friction coefficient $\mu$",
             "particles.per_area": r"spheres per unit area $N/d^2$", "contact.restitution": "restitution $e$",
             "contact.k_load": r"$K_1$ (N m$^{-1}$)"}
    short = {"angle": "chute.angle", "mu": "contact.friction", "N": "particles.per_area", "e": "contact.restitution"}
    return names.get(short.get(key, key), key)


@dataclass(frozen=True)
class Profile:
    """A run's profile: heights (m), down-slope velocity (m/s) and solids fraction; averaged or final."""

    z: np.ndarray
    vx: np.ndarray
    phi: np.ndarray
    diameter: float
    averaged: bool
    crystalline: np.ndarray | None = None


def read_profile(case_dir: str | os.PathLike) -> Profile | None:
    """The cumulative (steady-state average; the final instant if the run never became steady) profile
    from a case's ``profiles.nc``; None when absent."""
    from ..io.netcdf import read_dataset

    path = Path(case_dir) / "profiles.nc"
    if not path.is_file():
        return None
    ds = read_dataset(path)
    if "velocity" not in ds or "solids_fraction" not in ds:
        return None
    kind = "cumulative" if "kind" in ds.dims and "cumulative" in ds["kind"].values else None

    def pick(da):
        if kind is not None and "kind" in da.dims:
            da = da.sel(kind=kind)
        if "time" in da.dims:
            da = da.isel(time=-1)
        return np.asarray(da.values, dtype=float)

    vx = pick(ds["velocity"].sel(axis="x") if "axis" in ds["velocity"].dims else ds["velocity"])
    cryst = pick(ds["crystalline_fraction"]) if "crystalline_fraction" in ds else None
    steady = ds.attrs.get("steady_from")
    averaged = steady is not None and np.isfinite(float(steady))
    d = float(ds.attrs.get("diameter", 1e-3))
    return Profile(np.asarray(ds["z"].values, dtype=float), vx, pick(ds["solids_fraction"]), d, averaged, cryst)


def read_profile_blocks(case_dir: str | os.PathLike) -> list[Profile]:
    """The profiles of the consecutive blocks of a case's averaging window (``profile_blocks.nc``; empty
    when absent)."""
    from ..io.netcdf import read_dataset

    path = Path(case_dir) / "profile_blocks.nc"
    if not path.is_file():
        return []
    ds = read_dataset(path)
    if "velocity" not in ds or "solids_fraction" not in ds or "block" not in ds.dims:
        return []
    d = float(ds.attrs.get("diameter", 1e-3))
    z = np.asarray(ds["z"].values, dtype=float)
    vel = ds["velocity"].sel(axis="x") if "axis" in ds["velocity"].dims else ds["velocity"]
    out = []
    for b in range(ds.sizes["block"]):
        cryst = np.asarray(ds["crystalline_fraction"].isel(block=b).values, dtype=float) \
            if "crystalline_fraction" in ds else None
        out.append(Profile(z, np.asarray(vel.isel(block=b).values, dtype=float),
                           np.asarray(ds["solids_fraction"].isel(block=b).values, dtype=float), d, True, cryst))
    return out


def plot_depth_profiles(case_dirs: Sequence[str | os.PathLike], labels: Sequence[str] | None = None,
                        *, title: str | None = None) -> Figure:
    """Velocity and solids-fraction profiles of a depth series, one row per case (Walton 1993 Fig. 1.1-1.6,
    views a and b); heights in diameters.  Dashed: the final instant of a run that never became steady."""
    import matplotlib

    n = max(1, len(case_dirs))
    labels = list(labels) if labels is not None else [Path(p).name for p in case_dirs]
    with matplotlib.rc_context(STYLE):
        fig = Figure(figsize=(5.0, 1.9 * n + 0.4), layout="constrained")
        axes = fig.subplots(n, 2, squeeze=False)
        for i, d in enumerate(case_dirs):
            ax_v, ax_p = axes[i]
            prof = read_profile(d)
            if prof is None:
                for ax in (ax_v, ax_p):
                    ax.text(0.5, 0.5, "no profile", transform=ax.transAxes, ha="center", color="0.5")
            else:
                top = flow_top(prof.z, prof.phi, 0.995)
                sel = prof.z <= top + prof.diameter
                z = prof.z[sel] / prof.diameter
                ls = "-" if prof.averaged else "--"
                ax_v.plot(prof.vx[sel], z, ls, color="k", lw=1.1)
                ax_p.plot(prof.phi[sel], z, ls, color="k", lw=1.1)
                ax_p.set_xlim(0.0, 0.75)
                for ax in (ax_v, ax_p):
                    ax.set_ylim(0.0, max(z.max(), 1.0))
            ax_v.set_ylabel(f"{labels[i]}\n$z/d$")
            if i == n - 1:
                ax_v.set_xlabel(r"$v_x$ (m s$^{-1}$)")
                ax_p.set_xlabel(r"solids fraction $\phi$")
        axes[0][0].set_title("(a) velocity")
        axes[0][1].set_title("(b) solids fraction")
        if title:
            fig.suptitle(title)
    return fig


def save(fig: Figure, path: str | os.PathLike, dpi: int = 150) -> Path:
    """Save a figure through the Agg canvas (no pyplot): rendered in memory, then written atomically, so a full
    disk is one clear error with the previous figure intact."""
    return write_figure(fig, path, dpi=dpi)


def write_figures(table: pd.DataFrame, out: str | os.PathLike, parameters: Sequence[str]) -> list[Path]:
    """The sweep's figures, where its parameters allow: velocity vs depth (per e, mu), a regime map, the
    profiles of a depth series.  Written to ``OUT/figures/``."""
    out = Path(out)
    figdir = out / "figures"
    params = [p for p in parameters if p in table.columns and table[p].nunique() > 1]
    done = table[table["status"] == "done"]
    written: list[Path] = []
    if not len(done) or not params:
        return written
    depth = "particles.per_area"
    others = [p for p in params if p not in (depth, "init.seed")]
    if depth in params:
        written.append(save(plot_velocity_vs_depth(done, others), figdir / "velocity_vs_depth.png"))
        # profiles: the first series with the most depths (first seed)
        t = done
        if "init.seed" in params:
            t = t[t["init.seed"] == t["init.seed"].min()]
        groups = list(t.groupby(others, sort=False)) if others else [((), t)]
        _, g = max(groups, key=lambda kg: kg[1][depth].nunique())
        g = g.sort_values(depth).drop_duplicates(depth)
        written.append(save(plot_depth_profiles([out / d for d in g["dir"]],
                                                [f"$N/d^2$ = {v:g}" for v in g[depth]]),
                            figdir / "depth_profiles.png"))
    prefer_y = [p for p in ("contact.friction", "contact.restitution") if p in params] + params
    y = prefer_y[0]
    rest = [p for p in ("chute.angle", depth) if p in params and p != y] + [p for p in params if p != y]
    x = rest[0] if rest else None
    if x is not None:
        written.append(save(plot_regime_map(done, x, y), figdir / "regime_map.png"))
    return written
