"""Figures of a run: the row of Walton (1993) Fig. 1 and the time series, as PNG files.

Inputs are xarray Datasets (SI units), as ``chuteflow.measure`` writes them.  Every variable is optional:
a missing one leaves its curve out, and an empty panel says "not recorded".

``profiles`` (``profiles.nc``), dimension ``z`` (coordinate ``z``: slab centre height above the base, m):

- ``velocity`` (m/s) with dimension ``axis`` = x, y, z, and ``solids_fraction`` (1), each with a
  dimension ``kind`` = ``instantaneous`` (solid line) / ``cumulative`` (time average, dotted line) —
  the ``chuteflow.measure.profiles`` layout;
- or flat: ``velocity_x``, ``velocity_x_mean``, ``solids_fraction``, ``solids_fraction_mean``;
- a variable that also has a ``time`` dimension is drawn at its last time;
- attributes: ``t_end_s`` or ``time`` (s, the instantaneous profile), ``t_start_s`` or ``steady_from``
  (s, start of the average), ``diameter`` (m; heights are drawn in diameters).

``timeseries`` (``timeseries.nc``), dimension ``time`` (coordinate ``time``, s):

- ``mean_velocity`` (m/s);
- ``kinetic_translational``, ``kinetic_rotational`` (J; or ``kinetic_energy``,
  ``kinetic_energy_rotational``);
- ``interval_gravity_work``, ``interval_dissipation_normal``, ``interval_dissipation_tangential``,
  ``interval_residual`` (J over the interval that ends at each record); without the ``interval_*`` ones
  the cumulative ``gravity_work``, ``dissipation_normal``, ``dissipation_tangential`` are differenced;
- attribute ``steady_from`` (s; or the ``steady_from`` argument, or summary.json's), marked on each panel.

:func:`plot_run` redraws ``fig1.png`` and ``timeseries.png`` in a run directory from ``profiles.nc``,
``timeseries.nc`` and the latest snapshot dump (``chuteflow plot DIR``).

Figures are ``matplotlib.figure.Figure`` objects saved through the Agg canvas: no pyplot, no global
backend switch, no figure left open.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from pathlib import Path

import matplotlib
import numpy as np
import xarray as xr
from matplotlib import colors as mcolors
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.figure import Figure

from .errors import ChuteflowError
from .io.atomic import write_figure
from .io.dump import ParticleState, latest_dump, read_dump_frame
from .io.netcdf import read_dataset
from .measure.profiles import flow_top

FIG1 = "fig1.png"
TIMESERIES = "timeseries.png"
CMAP = "viridis"
FROZEN_RGB = (0.72, 0.72, 0.74)
STYLE = {
    "font.size": 9, "axes.labelsize": 9, "axes.titlesize": 9, "legend.fontsize": 8,
    "xtick.labelsize": 8, "ytick.labelsize": 8, "axes.linewidth": 0.8,
    "xtick.direction": "in", "ytick.direction": "in", "xtick.top": True, "ytick.right": True,
    "xtick.minor.visible": True, "ytick.minor.visible": True, "legend.frameon": False,
    "figure.dpi": 100, "mathtext.fontset": "dejavuserif", "axes.formatter.limits": (-3, 4),
    "axes.formatter.use_mathtext": True,
}
_LIGHT = np.array([-0.45, 0.55, 0.70]) / np.linalg.norm([-0.45, 0.55, 0.70])
_HALF = (_LIGHT + np.array([0.0, 0.0, 1.0])) / np.linalg.norm(_LIGHT + np.array([0.0, 0.0, 1.0]))


# ---- sphere rendering ------------------------------------------------------------------------------
def render_spheres(cx: np.ndarray, cy: np.ndarray, radius: np.ndarray, rgb: np.ndarray,
                   extent: tuple[float, float, float, float], scale: float,
                   background: Sequence[float] = (1.0, 1.0, 1.0)) -> np.ndarray:
    """Raster of shaded spheres drawn in the given order (painter's algorithm: pass far ones first).

    ``cx, cy, radius`` in the units of ``extent = (x0, x1, y0, y1)``, ``scale`` pixels per unit, ``rgb``
    (N, 3) base colours.  Lambert plus Blinn-Phong shading from the upper left, anti-aliased rims.
    Returns an (H, W, 3) float image with row 0 at y0 (``imshow(..., origin="lower")``).
    """
    x0, x1, y0, y1 = extent
    nw = max(1, int(math.ceil((x1 - x0) * scale)))
    nh = max(1, int(math.ceil((y1 - y0) * scale)))
    img = np.empty((nh, nw, 3))
    img[:] = np.asarray(background, dtype=float)
    for k in range(len(cx)):
        r = float(radius[k])
        i0 = max(0, int((cx[k] - r - x0) * scale))
        i1 = min(nw, int(math.ceil((cx[k] + r - x0) * scale)) + 1)
        j0 = max(0, int((cy[k] - r - y0) * scale))
        j1 = min(nh, int(math.ceil((cy[k] + r - y0) * scale)) + 1)
        if i0 >= i1 or j0 >= j1:
            continue
        dx = ((np.arange(i0, i1) + 0.5) / scale + x0 - cx[k]) / r
        dy = ((np.arange(j0, j1) + 0.5) / scale + y0 - cy[k]) / r
        rho2 = dy[:, None] ** 2 + dx[None, :] ** 2
        alpha = np.clip((1.0 - np.sqrt(rho2)) * r * scale + 0.5, 0.0, 1.0)[..., None]
        nz = np.sqrt(np.clip(1.0 - rho2, 0.0, 1.0))
        nx = np.broadcast_to(dx[None, :], rho2.shape)
        ny = np.broadcast_to(dy[:, None], rho2.shape)
        diffuse = np.clip(nx * _LIGHT[0] + ny * _LIGHT[1] + nz * _LIGHT[2], 0.0, 1.0)
        spec = np.clip(nx * _HALF[0] + ny * _HALF[1] + nz * _HALF[2], 0.0, 1.0) ** 40
        col = np.asarray(rgb[k])[None, None, :] * (0.22 + 0.78 * diffuse)[..., None] + 0.45 * spec[..., None]
        patch = img[j0:j1, i0:i1]
        patch *= 1.0 - alpha
        patch += alpha * np.clip(col, 0.0, 1.0)
    return img


def _periodic_copies(pos: np.ndarray, r: np.ndarray, axes: Sequence[int], periods: Sequence[float]):
    """Indices and shifted positions of the spheres and their images that reach into the cell."""
    idx = np.arange(len(pos))
    p = pos.copy()
    for ax, period in zip(axes, periods, strict=True):
        lo = np.nonzero(p[:, ax] - r[idx] < 0.0)[0]
        hi = np.nonzero(p[:, ax] + r[idx] > period)[0]
        plo, phi = p[lo].copy(), p[hi].copy()
        plo[:, ax] += period
        phi[:, ax] -= period
        p = np.concatenate([p, plo, phi])
        idx = np.concatenate([idx, idx[lo], idx[hi]])
    return idx, p


def plot_snapshot(ax_side: Axes | None, ax_top: Axes | None, state: ParticleState, length: float,
                  width: float, *, diameter: float | None = None, norm: mcolors.Normalize | None = None,
                  cmap: str = CMAP, z_range: tuple[float, float] | None = None, x_max: float | None = None,
                  y_max: float | None = None, dpi: float = 200.0) -> ScalarMappable:
    """Draw the cell as shaded spheres coloured by down-slope speed: side view (x-z) and top view (x-y).

    Lengths are drawn in diameters when ``diameter`` (m) is given, else in mm.  ``z_range`` (m) is the
    side view's height range; ``x_max``/``y_max`` (m) crop the views to a portion of the cell.  Frozen
    spheres are grey; spheres outside the side view (fallen below the base, flung high) are counted in a
    note.  Images are rendered at about one pixel per output dot at ``dpi``.  Returns the colour mapping.
    """
    unit, label = (diameter, "d") if diameter else (1e-3, "mm")
    pos = np.asarray(state.positions, dtype=float) / unit
    rad = np.asarray(state.radii, dtype=float) / unit
    frozen = np.asarray(state.frozen, dtype=bool)
    vx = np.asarray(state.velocities, dtype=float)[:, 0]
    L, W = length / unit, width / unit
    pos[:, 0] %= L
    pos[:, 1] %= W
    if z_range is None:
        z_range = _z_range(state, None, unit)
    zlo, ztop = z_range[0] / unit, z_range[1] / unit
    xv = min(L, x_max / unit) if x_max else L
    yv = min(W, y_max / unit) if y_max else W
    outside = (pos[:, 2] + rad < zlo) | (pos[:, 2] - rad > ztop)
    if norm is None:
        shown = ~frozen & ~outside
        free_vx = vx[shown] if shown.any() else np.zeros(1)
        lo, hi = float(np.min(free_vx)), float(np.max(free_vx))
        norm = mcolors.Normalize(lo, hi if hi > lo else lo + 1.0)
    mapping = ScalarMappable(norm=norm, cmap=cmap)
    rgb = mapping.to_rgba(vx)[:, :3]
    rgb[frozen] = FROZEN_RGB
    pos, rad, rgb = pos[~outside], rad[~outside], rgb[~outside]
    for ax, plane, depth_axis, sign, periods, ext in (
            (ax_side, (0, 2), 1, -1.0, ((0,), (L,)), (0.0, xv, zlo, ztop)),
            (ax_top, (0, 1), 2, 1.0, ((0, 1), (L, W)), (0.0, xv, 0.0, yv))):
        if ax is None:
            continue
        idx, p = _periodic_copies(pos, rad, *periods)
        # painter's algorithm: far spheres first (side view looks along +y, top view along -z)
        depth = sign * p[:, depth_axis]
        order = np.argsort(depth, kind="stable")
        idx, p, d = idx[order], p[order], depth[order]
        fog = 1.0 - 0.3 * (d.max() - d) / max(float(np.ptp(d)), 1e-12) if len(d) else d
        fig = ax.get_figure()
        inches = min(ax.get_position().width * fig.get_figwidth() / (ext[1] - ext[0]),
                     ax.get_position().height * fig.get_figheight() / (ext[3] - ext[2]))
        px = float(np.clip(1.2 * dpi * inches, 4.0, 80.0))
        img = render_spheres(p[:, plane[0]], p[:, plane[1]], rad[idx], rgb[idx] * fog[:, None], ext, px)
        ax.imshow(img, origin="lower", extent=ext, interpolation="antialiased", aspect="equal")
        ax.set_xlim(ext[0], ext[1])
        ax.set_ylim(ext[2], ext[3])
        ax.set_xlabel(f"$x$ ({label})")
        ax.set_ylabel(f"$z$ ({label})" if depth_axis == 1 else f"$y$ ({label})")
        ax.minorticks_off()
    if ax_side is not None and outside.any():
        n = int(outside.sum())
        ax_side.text(0.98, 0.98, f"{n} sphere{'s' if n > 1 else ''} outside the view", fontsize=7,
                     color="0.3", transform=ax_side.transAxes, ha="right", va="top")
    return mapping


def _z_range(state: ParticleState | None, profiles: xr.Dataset | None, d: float) -> tuple[float, float]:
    """Height range (m) to draw: from the base (at most ``d/2`` below z = 0) to the top of the bed.

    The top holds the filled bins of ``profiles`` and the spheres of ``state``, except lone spheres far
    above the bed (more than ``4 d`` above the 98th percentile of the sphere tops).
    """
    lo, tops = 0.0, []
    top = _profile_top(profiles)
    if top is not None:
        tops.append(top)
    if state is not None and len(state.radii):
        z = np.asarray(state.positions, dtype=float)[:, 2]
        r = np.asarray(state.radii, dtype=float)
        lo = max(min(lo, float(np.min(z - r))), -0.5 * d)
        up = z + r
        bed = float(np.percentile(up, 98))
        tops.append(float(np.max(up[up <= bed + 4.0 * d])))
    return lo, (max(tops) if tops else 10.0 * d) + 0.4 * d


# ---- profiles ---------------------------------------------------------------------------------------
def _profile_pair(ds: xr.Dataset | None, name: str) -> tuple[np.ndarray | None, np.ndarray | None]:
    """(instantaneous, cumulative) values of profile ``name`` in either layout (see the module docstring)."""
    if ds is None:
        return None, None
    base, comp = name, None
    if name not in ds and name.rsplit("_", 1)[-1] in ("x", "y", "z"):
        base, comp = name.rsplit("_", 1)  # velocity_x -> velocity[..., axis="x"]

    def get(var: str, kind: str | None) -> np.ndarray | None:
        if var not in ds:
            return None
        da = ds[var]
        if comp is not None:
            if "axis" not in da.dims:
                return None
            da = da.sel(axis=comp) if "axis" in da.coords else da.isel(axis="xyz".index(comp))
        if "kind" in da.dims:
            if kind is None or "kind" not in da.coords or kind not in da["kind"].values:
                return None
            da = da.sel(kind=kind)
        elif kind == "cumulative":
            return None
        if "time" in da.dims:
            da = da.isel(time=-1)
        return np.asarray(da.values, dtype=float).ravel()

    inst = get(base, "instantaneous")
    mean = get(base, "cumulative")
    if mean is None:
        mean = get(name + "_mean", None)
    return inst, mean


def _attr(ds: xr.Dataset | None, *names: str) -> float | None:
    """The first finite attribute among ``names`` as a float, else None."""
    for n in names:
        if ds is not None and n in ds.attrs:
            try:
                v = float(ds.attrs[n])
            except (TypeError, ValueError):
                continue
            if math.isfinite(v):
                return v
    return None


def _profile_top(ds: xr.Dataset | None) -> float | None:
    """Top (m) of a profile dataset's solids: :func:`chuteflow.measure.profiles.flow_top` at 99.9 % of the
    higher of its instantaneous and cumulative profiles."""
    if ds is None or "z" not in ds.coords:
        return None
    z = np.asarray(ds["z"].values, dtype=float)
    tops = [flow_top(z, phi, 0.999) for phi in _profile_pair(ds, "solids_fraction")
            if phi is not None and phi.size == z.size and np.any(phi > 0)]
    return max(tops) if tops else (float(z.max()) if z.size else None)


def _draw_profile(ax: Axes, ds: xr.Dataset | None, name: str, unit: float, xlabel: str, ylabel: str,
                  z_max: float = math.inf) -> bool:
    inst = mean = None
    if ds is not None and "z" in ds.coords:
        z = np.asarray(ds["z"].values, dtype=float) / unit
        inst, mean = (np.where(z <= z_max / unit, v, np.nan) if v is not None and v.size == z.size else None
                      for v in _profile_pair(ds, name))
        if inst is not None:
            ax.plot(inst, z, "-", color="k", lw=1.0, label="instantaneous")
        if mean is not None:
            ax.plot(mean, z, ":", color="k", lw=1.6, label="cumulative average")
    if inst is None and mean is None:
        _not_recorded(ax)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    return inst is not None or mean is not None


def _not_recorded(ax: Axes) -> None:
    ax.text(0.5, 0.5, "not recorded", transform=ax.transAxes, ha="center", va="center", color="0.5")


def _panel_label(ax: Axes, text: str) -> None:
    ax.text(-0.02, 1.015, text, transform=ax.transAxes, ha="right", va="bottom", fontweight="bold")


def plot_figure1(profiles: xr.Dataset | None, snapshot: ParticleState | None, path: str | os.PathLike, *,
                 length: float | None = None, width: float | None = None, diameter: float | None = None,
                 title: str | None = None, dpi: int = 200) -> Path:
    """The Fig. 1 row of Walton (1993) for one run, saved as a PNG at ``path``.

    (a) velocity profile v_x(z), (b) solids-fraction profile phi(z), each instantaneous (solid) and
    cumulative average (dotted); (c) the snapshot, side view (x-z) and top view (x-y), spheres coloured by
    down-slope speed; a long cell is shown in part (at most twice the flow height, like the paper).
    ``length``/``width`` (m) of the cell default to the snapshot's box (a
    :class:`chuteflow.io.dump.DumpFrame`).  Heights are in diameters (``diameter`` m, else the profiles'
    ``diameter`` attribute, else the median free sphere size of the snapshot), else in mm.  ``title``
    defaults to the profiles' time and start of averaging (attributes ``time``/``t_end_s``,
    ``steady_from``/``t_start_s``), else the snapshot's time.
    """
    path = Path(path)
    if diameter is None:
        diameter = _attr(profiles, "diameter", "diameter_m")
    if diameter is None and snapshot is not None and len(snapshot.radii):
        free = ~np.asarray(snapshot.frozen, dtype=bool)
        diameter = 2.0 * float(np.median(np.asarray(snapshot.radii)[free if free.any() else slice(None)]))
    unit, ulabel = (diameter, "d") if diameter else (1e-3, "mm")
    if snapshot is not None:
        pos = np.asarray(snapshot.positions, dtype=float)
        reach = pos.max(axis=0) + float(np.max(snapshot.radii)) if len(pos) else np.full(3, unit)
        if length is None:
            length = getattr(snapshot, "length", None) or float(reach[0])
        if width is None:
            width = getattr(snapshot, "width", None) or float(reach[1])
    z_range = _z_range(snapshot, profiles, unit)
    zspan = z_range[1] - z_range[0]
    zlabel = f"$z$ ({ulabel})"
    if title is None:
        t, t0 = _attr(profiles, "time", "t_end_s"), _attr(profiles, "steady_from", "t_start_s")
        parts = ([f"$t$ = {t:.3g} s"] if t is not None else []) + \
                ([f"averaged from {t0:.3g} s"] if t0 is not None else [])
        title = ", ".join(parts) or None
    if title is None and snapshot is not None and getattr(snapshot, "time", None) is not None:
        title = f"$t$ = {float(snapshot.time):.3g} s"

    with matplotlib.rc_context(STYLE):
        h = 3.0
        ratios = [2.1, 2.1]
        if snapshot is not None:
            x_view = min(length, max(2.0 * zspan, 8.0 * unit))
            y_view = min(width, 1.5 * x_view)
            side_w = float(np.clip(h * x_view / zspan, 0.9, 6.5))
            top_w = float(np.clip(h * x_view / y_view, 0.9, max(side_w, 2.1)))
            ratios += [side_w, top_w, 0.11]
        fig = Figure(figsize=(sum(ratios) + 0.5 * len(ratios) + 0.4, h + 0.95), layout="constrained")
        gs = fig.add_gridspec(1, len(ratios), width_ratios=ratios)
        ax_v = fig.add_subplot(gs[0])
        ax_p = fig.add_subplot(gs[1], sharey=ax_v)
        if _draw_profile(ax_v, profiles, "velocity_x", unit, r"$v_x$ (m s$^{-1}$)", zlabel, z_range[1]):
            ax_v.legend(loc="best", handlelength=2.2)
        _draw_profile(ax_p, profiles, "solids_fraction", unit, r"solids fraction $\phi$", "", z_range[1])
        ax_p.set_xlim(0.0, max(0.7, ax_p.get_xlim()[1]))
        ax_p.tick_params(labelleft=False)
        ax_v.set_ylim(z_range[0] / unit, z_range[1] / unit)
        _panel_label(ax_v, "(a)")
        _panel_label(ax_p, "(b)")
        if snapshot is not None:
            ax_s, ax_t, cax = (fig.add_subplot(gs[k]) for k in (2, 3, 4))
            mapping = plot_snapshot(ax_s, ax_t, snapshot, length, width, diameter=diameter, z_range=z_range,
                                    x_max=x_view, y_max=y_view, dpi=dpi)
            part = " (part)" if x_view < length or y_view < width else ""
            ax_s.set_title("side view" + part, pad=3)
            ax_t.set_title("top view" + part, pad=3)
            _panel_label(ax_s, "(c)")
            cb = fig.colorbar(mapping, cax=cax)
            cb.set_label(r"down-slope speed $v_x$ (m s$^{-1}$)")
            cb.ax.minorticks_off()
        if title:
            fig.suptitle(title, fontsize=9)
        write_figure(fig, path, dpi=dpi)  # in memory, then atomically: a full disk is one clear error
    return path


# ---- time series ------------------------------------------------------------------------------------
_KINETIC = ((("kinetic_translational", "kinetic_energy"), "translational", "C0"),
            (("kinetic_rotational", "kinetic_energy_rotational"), "rotational", "C1"))
# per-interval energy terms: (interval name, cumulative name it can be differenced from), label, style
_ENERGY = ((("interval_gravity_work", "gravity_work"), "work by gravity", "C0", "-"),
           (("interval_dissipation_normal", "dissipation_normal"), "normal dissipation", "C3", "-"),
           (("interval_dissipation_tangential", "dissipation_tangential"),
            "tangential (friction) dissipation", "C2", "-"),
           (("interval_residual", None), "balance residual", "0.35", "--"))


def _series(ts: xr.Dataset, n: int, *names: str | None) -> np.ndarray | None:
    for name in names:
        if name is not None and name in ts and ts[name].size == n:
            return np.asarray(ts[name].values, dtype=float).ravel()
    return None


def _interval(ts: xr.Dataset, n: int, interval: str, cumulative: str | None) -> np.ndarray | None:
    y = _series(ts, n, interval)
    if y is None and cumulative is not None:
        c = _series(ts, n, cumulative)
        y = np.diff(c, prepend=0.0) if c is not None else None
    return y


def plot_timeseries(timeseries: xr.Dataset, path: str | os.PathLike, *, steady_from: float | None = None,
                    title: str | None = None, dpi: int = 200, averaged_from: float | None = None) -> Path:
    """Time series of a run as a PNG at ``path``: (a) mean down-slope velocity, (b) kinetic energy
    (translational, rotational), (c) energy balance per interval (work by gravity, normal and tangential
    dissipation, residual).  ``steady_from`` (s; default: the ``steady_from`` attribute), the start of the
    window the steady test passed on, is marked; ``averaged_from`` (s, the verdict's time), when given,
    starts the darker averaging window."""
    path = Path(path)
    ts = timeseries
    t = np.asarray(ts["time"].values, dtype=float).ravel() if "time" in ts.variables else np.zeros(0)
    n = t.size
    steady = steady_from if steady_from is not None else _attr(ts, "steady_from", "steady_from_s")

    with matplotlib.rc_context(STYLE):
        fig = Figure(figsize=(6.4, 6.2), layout="constrained")
        axes = fig.subplots(3, 1, sharex=True)
        ax_v, ax_k, ax_e = axes
        v = _series(ts, n, "mean_velocity")
        if v is not None:
            ax_v.plot(t, v, color="k", lw=1.1)
        else:
            _not_recorded(ax_v)
        ax_v.set_ylabel(r"mean $v_x$ (m s$^{-1}$)")
        drawn = False
        for names, label, color in _KINETIC:
            y = _series(ts, n, *names)
            if y is not None:
                ax_k.plot(t, y, color=color, lw=1.1, label=label)
                drawn = True
        if drawn:
            ax_k.legend(loc="best")
        else:
            _not_recorded(ax_k)
        ax_k.set_ylabel("kinetic energy (J)")
        terms = [_interval(ts, n, *names) for names, *_ in _ENERGY]
        for y, (_, label, color, ls) in zip(terms, _ENERGY, strict=True):
            if y is not None:
                ax_e.plot(t, y, color=color, ls=ls, lw=1.1, label=label)
        if any(y is not None for y in terms):
            ax_e.axhline(0.0, color="0.6", lw=0.6, zorder=0)
            lo, hi = ax_e.get_ylim()
            ax_e.set_ylim(lo, hi + 0.3 * (hi - lo))  # headroom for the legend
            ax_e.legend(loc="upper left", ncol=2)
            start = averaged_from if averaged_from is not None else steady
            split = _energy_split(t, terms[0], terms[1], terms[2], start)
            if split:
                ax_e.set_title(split, loc="right", fontsize=8, pad=3)
        else:
            _not_recorded(ax_e)
        ax_e.set_ylabel("energy per interval (J)")
        ax_e.set_xlabel("time $t$ (s)")
        for ax, lab in zip(axes, ("(a)", "(b)", "(c)"), strict=True):
            _panel_label(ax, lab)
            if steady is not None and n:
                ax.axvspan(steady, max(steady, float(t.max())), color="0.95", zorder=-1, lw=0)
                ax.axvline(steady, color="0.5", lw=0.8, ls="--", zorder=0)
                if averaged_from is not None:
                    ax.axvspan(averaged_from, max(averaged_from, float(t.max())), color="0.86", zorder=-1, lw=0)
        if steady is not None and n:
            ax_v.text(steady, 1.01, " steady (tested window)" if averaged_from is not None else " steady state",
                      transform=ax_v.get_xaxis_transform(), fontsize=8, color="0.35", va="bottom")
            if averaged_from is not None:
                ax_v.text(averaged_from, 1.01, " averaged", transform=ax_v.get_xaxis_transform(), fontsize=8,
                          color="0.35", va="bottom")
        if n:
            ax_e.set_xlim(min(0.0, float(t.min())), float(t.max()) if t.max() > min(0.0, t.min()) else 1.0)
        if title:
            fig.suptitle(title, fontsize=9)
        write_figure(fig, path, dpi=dpi)  # in memory, then atomically: a full disk is one clear error
    return path


def _energy_split(t: np.ndarray, work, normal, tangential, steady: float | None) -> str | None:
    """'normal x %, tangential y % of the work by gravity' over the steady window (or the whole run)."""
    if work is None or normal is None or tangential is None or not t.size:
        return None
    sel = t > steady if steady is not None else np.ones(t.size, dtype=bool)
    w, dn, dt = (float(np.nansum(y[sel])) for y in (work, normal, tangential))
    if not w > 0:
        return None
    where = "steady state" if steady is not None else "whole run"
    return f"{where}: normal {100 * dn / w:.1f} %, tangential {100 * dt / w:.1f} % of the work by gravity"


# ---- a run directory --------------------------------------------------------------------------------
def plot_run(run_dir: str | os.PathLike, *, dpi: int = 200) -> list[Path]:
    """Redraw ``fig1.png`` and ``timeseries.png`` in ``run_dir`` from ``profiles.nc``, ``timeseries.nc``
    and the latest snapshot dump (each optional); ``summary.json``, if there, gives ``steady_from`` and the
    sphere diameter (``config.particles.diameter``).  Returns the PNGs written."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise ChuteflowError(f"{str(run_dir)!r}: no such run directory")
    profiles = read_dataset(run_dir / "profiles.nc") if (run_dir / "profiles.nc").is_file() else None
    timeseries = read_dataset(run_dir / "timeseries.nc") if (run_dir / "timeseries.nc").is_file() else None
    dump = latest_dump(run_dir)
    snapshot = read_dump_frame(dump) if dump is not None else None
    if profiles is None and timeseries is None and snapshot is None:
        raise ChuteflowError(f"{str(run_dir)!r}: no profiles.nc, timeseries.nc or snapshot dump to plot")
    steady, diameter = _from_summary(run_dir / "summary.json")
    averaged = _detected_at(run_dir / "summary.json")
    written = []
    if profiles is not None or snapshot is not None:
        written.append(plot_figure1(profiles, snapshot, run_dir / FIG1, diameter=diameter, dpi=dpi))
    if timeseries is not None:
        written.append(plot_timeseries(timeseries, run_dir / TIMESERIES, steady_from=steady, dpi=dpi,
                                       averaged_from=averaged if steady is not None else None))
    return written


def _detected_at(path: Path) -> float | None:
    """The steady verdict's time (s, the start of the averaging window) from a run's summary.json."""
    try:
        v = json.loads(path.read_text()).get("steady_detected_at")
    except (OSError, ValueError, AttributeError):
        return None
    return float(v) if isinstance(v, int | float) and math.isfinite(v) else None


def _from_summary(path: Path) -> tuple[float | None, float | None]:
    """(steady_from in s, sphere diameter in m) from a run's summary.json; None where absent."""
    try:
        summary = json.loads(path.read_text())
    except (OSError, ValueError):
        return None, None

    def num(v) -> float | None:
        return float(v) if isinstance(v, int | float) and math.isfinite(v) else None

    cfg = summary.get("config") if isinstance(summary.get("config"), dict) else {}
    particles = cfg.get("particles") if isinstance(cfg.get("particles"), dict) else {}
    return num(summary.get("steady_from")), num(particles.get("diameter"))


def plot_rheology(ds: xr.Dataset) -> Figure:
    """mu against I (log scale) and phi against I from a :func:`chuteflow.measure.rheology.gather` dataset,
    each run's bulk points with their 95 % block intervals, and the fits of its attributes."""
    from .measure.rheology import mu_of_i, phi_of_i

    fig = Figure(figsize=(7.5, 3.2), layout="constrained")
    ax_mu, ax_phi = fig.subplots(1, 2)
    runs = list(dict.fromkeys(ds["run"].values.tolist()))
    i_all = ds["inertial_number"].values
    for k, run in enumerate(runs):
        sel = ds["run"].values == run
        i = ds["inertial_number"].values[sel]
        xerr = [i - ds["inertial_number_low"].values[sel], ds["inertial_number_high"].values[sel] - i]
        label = Path(run).name if len(runs) <= 10 else None
        for ax, y in ((ax_mu, "mu"), (ax_phi, "solids_fraction")):
            v = ds[y].values[sel]
            ax.errorbar(i, v, xerr=np.clip(xerr, 0, None),
                        yerr=np.clip([v - ds[y + "_low"].values[sel], ds[y + "_high"].values[sel] - v], 0, None),
                        fmt="o", ms=3, lw=0.8, color=f"C{k % 10}", label=label)
    grid = np.geomspace(max(i_all.min() * 0.5, 1e-6), i_all.max() * 2.0, 200)
    a = ds.attrs
    if "mu_fit_mu_s" in a:
        ax_mu.plot(grid, mu_of_i(grid, a["mu_fit_mu_s"], a["mu_fit_mu_2"], a["mu_fit_I_0"]), "k-", lw=1,
                   label=(f"mu_s = {a['mu_fit_mu_s']:.3f}, mu_2 = {a['mu_fit_mu_2']:.3f}, "
                          f"I_0 = {a['mu_fit_I_0']:.3g}"))
    if "phi_fit_phi_max" in a:
        ax_phi.plot(grid, phi_of_i(grid, a["phi_fit_phi_max"], a["phi_fit_b"]), "k-", lw=1,
                    label=f"phi_max = {a['phi_fit_phi_max']:.3f}, b = {a['phi_fit_b']:.3g}")
    for ax, ylabel in ((ax_mu, r"$\mu = -\sigma_{xz}/\sigma_{zz}$"), (ax_phi, r"solids fraction $\phi$")):
        ax.set_xscale("log")
        ax.set_xlabel(r"inertial number $I = \dot\gamma d / \sqrt{P/\rho_p}$")
        ax.set_ylabel(ylabel)
        ax.legend(fontsize=6, frameon=False)
    return fig
