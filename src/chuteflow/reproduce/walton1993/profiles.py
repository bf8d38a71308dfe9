"""What a time-averaged profile says: flow top, shear layer, plug, densities (Walton's Fig. 1 words)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...measure.profiles import flow_top
from ...sweep import Profile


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


def density_margins(phi_slabs: np.ndarray) -> tuple[float, float, float]:
    """(rise, fall, excess) of the solids fractions of 1 d slabs from the base up: the largest rise from one
    slab to the next, the fall from the lowest slab to the highest, and by how much the largest lies above the
    lowest where it is in neither the lowest nor the highest slab (-inf where it is, or with < 2 slabs): the
    numbers the density shapes' tolerance is compared with (:func:`density_shape`)."""
    ph = np.asarray(phi_slabs, dtype=float)
    if len(ph) < 2:
        return math.inf, -math.inf, -math.inf
    k = int(np.argmax(ph))
    excess = float(ph[k] - ph[0]) if 0 < k < len(ph) - 1 else -math.inf
    return float(np.max(np.diff(ph))), float(ph[0] - ph[-1]), excess


def density_decreasing(margins, tol: float) -> bool:
    """Walton's shallowest density profile at tolerance ``tol``: never rises by more than ``tol`` going up,
    falls overall by more than ``tol``."""
    rise, fall, _ = margins
    return bool(rise <= tol and fall > tol)


def density_interior_maximum(margins, tol: float) -> bool:
    """An interior maximum at tolerance ``tol``: the largest slab neither the lowest nor the highest, more
    than ``tol`` above the lowest."""
    return bool(margins[2] > tol)


def density_shape(margins, tol: float = 0.02) -> str:
    """"decreasing", "interior maximum" or "other" (in that order) from :func:`density_margins`."""
    if density_decreasing(margins, tol):
        return "decreasing"
    if density_interior_maximum(margins, tol):
        return "interior maximum"
    return "other"


def plug_at(margins, fraction: float = 0.5, above_d: float = 2.0, spread: float = 0.1) -> bool:
    """Walton's "non-shearing region riding over the top of a relatively thin shearing layer" from a profile's
    ``plug_margins`` (delta / top, (top - delta) / d, the spread of v_x above delta over the surface speed):
    the shear layer at most ``fraction`` of the flow height, at least ``above_d`` diameters of bed above it,
    v_x varying there by at most ``spread`` of the surface speed."""
    f, above, sp = margins
    return bool(f <= fraction and above >= above_d and sp <= spread)


def profile_metrics(p: Profile, *, tol_velocity: float = 0.05, tol_density: float = 0.02,
                    plug_level: float = 0.95, plug_spread: float = 0.1, plug_fraction: float = 0.5) -> dict[str, Any]:
    """Shape measures of a (time-averaged) profile, heights in diameters.

    - ``top_d``: height below which 99 % of the solids lie;
    - ``velocity_monotonic``: the solids-weighted v_x in slabs of d/2 (solids fraction > 0.02) never
      drops by more than ``tol_velocity`` x max v_x going up;
    - ``shear_thickness_d`` (delta): the lowest height where v_x reaches ``plug_level`` x v_top (v_top: the
      surface speed, solids-weighted v_x of the top 1 d of the bed), interpolated between slab centres
      (d/2 slabs); ``shear_fraction`` =
      delta / top; ``plug``: a non-shearing region over a thin shear layer, i.e. delta / top <=
      ``plug_fraction``, at least 2 d above delta, and v_x varying by at most ``plug_spread`` x v_top above
      delta (:func:`plug_at` of ``plug_margins``, so that a claim can re-decide it at another fraction);
    - ``density_shape`` from the solids fraction in 1 d slabs from the base: "decreasing" (never rises by
      more than ``tol_density``, falls overall by more), "interior maximum" (largest in a slab neither the
      lowest nor the highest, by more than ``tol_density`` above the lowest), else "other";
      ``density_margins``: the (rise, fall, excess) it compares with ``tol_density`` (:func:`density_margins`);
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
                   plug_spread=spread, upper_shear=(v_top - v_mid) / abs(v_top) if v_top else math.nan)
        out["plug_margins"] = margins = (delta / top if top > 0 else math.nan, (top - delta) / d, spread)
        out["plug"] = plug_at(margins, plug_fraction, spread=plug_spread)
    else:
        out.update(v_top=math.nan, shear_thickness_d=math.nan, shear_fraction=math.nan, plug_spread=math.nan,
                   upper_shear=math.nan, plug=None, plug_margins=None)
    # density shape
    lo1, ph1, _ = slabs(z, vx, phi, d, top)
    ph1 = ph1[np.isfinite(ph1)]
    out["density_margins"] = margins = density_margins(ph1)
    out["density_shape"] = density_shape(margins, tol_density)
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
