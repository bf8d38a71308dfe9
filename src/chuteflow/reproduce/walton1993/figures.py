"""The study's figures: Fig. 1 rows, Fig. 2 with error bars, regime maps, stiffness, shear layer."""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from ...sweep import (
    plot_depth_profiles,
    plot_regime_map,
    plot_velocity_vs_depth,
    save,
)
from .claims import _base, _close, _std, _steady, _stiffness


def plot_stiffness(t: pd.DataFrame) -> Figure:
    """Mean velocity (relative to K1 x 1) and shear-layer thickness against the stiffness factor."""
    import matplotlib

    from ...sweep import STYLE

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

    from ...sweep import STYLE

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


def _start(r) -> str:
    """", 1 m/s start" for a deep run's start (its ``state``), "" for a case of the study itself."""
    from .deep import STATE_LABELS

    state = getattr(r, "state", None)
    return f", {STATE_LABELS[state]}" if isinstance(state, str) and state in STATE_LABELS else ""


def figures(t: pd.DataFrame, out: Path) -> list[tuple[str, Path]]:
    """Write the report's figures to OUT/figures; returns (caption, path) pairs."""
    from ...io.dump import latest_dump
    from ...plots import plot_run

    figdir = out / "figures"
    figs: list[tuple[str, Path]] = []
    done = t[t["status"] == "done"]
    b = _base(done).sort_values("N")
    b = b[b["N"] >= 1.0]
    if len(b):
        f = plot_depth_profiles([out / d for d in b["dir"]], [f"$N/d^2$ = {r.N:g}{_start(r)}\n({r.regime})"
                                                              for r in b.itertuples()],
                                title="e = 0.85, $\\mu$ = 0.4, 17°: velocity and solids fraction")
        figs.append(("Fig. 1.1-1.6 (a, b): time-averaged velocity and solids-fraction profiles of the depth series "
                     "(dashed: a run that never became steady, at its final instant, or a deep run over the later "
                     "half of its record)",
                     save(f, figdir / "fig1_profiles.png")))
        for r in b.itertuples():
            try:
                written = plot_run(out / r.dir, dpi=110)
            except Exception:
                continue
            src = next((p for p in written if p.name == "fig1.png"), None)
            if src is not None:
                state = getattr(r, "state", None)
                dst = figdir / (f"fig1_N{r.N:g}" + (f"_{state}" if isinstance(state, str) else "") + ".png")
                shutil.copyfile(src, dst)
                snap = ", (c) final snapshot, spheres coloured by down-slope speed" \
                    if latest_dump(out / r.dir) is not None else " (over the averaging window)"
                figs.append((f"Fig. 1 row for N/d^2 = {r.N:g}{_start(r)} ({r.regime}): (a) velocity, (b) solids "
                             f"fraction{snap}", dst))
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
