"""What a steady rough-base profile says (Silbert et al. 2001, sec. III): the flow height, the bulk, the
Bagnold fit against a linear one, the free exponent, the solids fraction, and the surface speed.

Heights are measured from the base's top z_b (the frozen spheres' top, ``summary["base"]["basal_slab"][0]``):
zeta = z - z_b.  The flow height h is that of the bed packed at its bulk solids fraction
(:func:`flow_height`).  The *bulk* is the slabs whose centres lie at least ``BASE_MARGIN`` d above z_b and
``TOP_MARGIN`` d below h (the base layer and the dilute surface are not the Bagnold flow).  Profiles: the
solids-weighted down-slope velocity and the mean solids fraction of slabs of ``VELOCITY_SLAB`` (velocity) and
``DENSITY_SLAB`` (solids fraction) d.

Fits to the bulk velocity (weights: each slab's standard error over the averaging window's blocks):

    Bagnold   v(zeta) = v_b + A (h^(3/2) - (h - zeta)^(3/2))      (Silbert et al. 2001, eq. 9; v_b the slip)
    linear    v(zeta) = a + b zeta
    free      v(zeta) = v_b + A (h^alpha - (h - zeta)^alpha)       (alpha = 3/2 is Bagnold's)

The Bagnold and linear forms have two parameters each, so their weighted residual sums compare directly.
Every measure is computed on the average profile and on each block; its 95 % interval comes from the block
values (Student t, :func:`chuteflow.measure.steady.interval_of_blocks`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy import optimize

from ...measure.profiles import flow_top
from ...measure.steady import widened_interval_of_blocks, widening_factor
from ...sweep import Profile
from ..walton1993.profiles import slabs

BASE_MARGIN = 2.0
TOP_MARGIN = 2.0
VELOCITY_SLAB = 0.5
DENSITY_SLAB = 1.0
#: the exponent of the free fit is searched in this range
ALPHA_RANGE = (0.3, 6.0)


def bagnold(zeta, h: float, v_b: float, a: float, alpha: float = 1.5):
    """v_b + a (h^alpha - (h - zeta)^alpha) (sqrt(g d); zeta, h in d)."""
    zeta = np.asarray(zeta, dtype=float)
    return v_b + a * (h**alpha - np.clip(h - zeta, 0.0, None) ** alpha)


def _wls(x: np.ndarray, y: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, float]:
    """Weighted least squares of y = X c (weights w = 1/se^2): (c, weighted residual sum)."""
    sw = np.sqrt(w)
    c, *_ = np.linalg.lstsq(x * sw[:, None], y * sw, rcond=None)
    r = (y - x @ c) * sw
    return c, float(r @ r)


def flow_height(p: Profile, base_top: float, top: float | None = None) -> float:
    """The flow height h (d): the solids above the base's top per unit area over the bulk solids fraction,
    h = int_{z_b} phi dz / phi_bulk (the height of the bed packed at its bulk density: h = H for a uniform
    layer of height H, and the middle of a diffuse free surface), phi_bulk the mean solids fraction between
    ``BASE_MARGIN`` d above the base's top and ``TOP_MARGIN`` d below the 99 % top ``top`` (m)."""
    d = p.diameter
    phi = np.nan_to_num(p.phi)
    z_top = flow_top(p.z, phi) if top is None else top
    dz = float(p.z[1] - p.z[0]) if p.z.size > 1 else d
    zeta = (p.z - base_top) / d
    mid = (zeta >= BASE_MARGIN) & (zeta <= (z_top - base_top) / d - TOP_MARGIN)
    if not mid.any() or phi[mid].mean() <= 0:
        return (z_top - base_top) / d
    return float(phi[zeta >= 0].sum() * dz / d / phi[mid].mean())


def bulk(p: Profile, base_top: float, width: float, top: float | None = None, h: float | None = None):
    """(zeta centres, v, phi) of the bulk slabs of ``width`` (m) of profile ``p`` (heights in d, velocities
    in the profile's units; NaN where a slab holds no solids) and the flow height h (d).  ``top``: the 99 % top
    (m) to use (default: the profile's own); ``h``: the flow height to use (default :func:`flow_height`), so
    that the blocks of a run are cut into the slabs of its average."""
    d = p.diameter
    phi = np.nan_to_num(p.phi)
    z_top = flow_top(p.z, phi) if top is None else top
    if h is None:
        h = flow_height(p, base_top, z_top)
    lo, ph, v = slabs(p.z - base_top, p.vx, phi, width, max(z_top - base_top, width))
    zc = (lo + 0.5 * width) / d
    keep = (zc >= BASE_MARGIN) & (zc <= h - TOP_MARGIN)
    return zc[keep], v[keep], ph[keep], h


def fit_forms(zeta: np.ndarray, v: np.ndarray, se: np.ndarray, h: float) -> dict[str, float]:
    """The Bagnold and linear fits of one bulk velocity profile (weights 1/se^2): their parameters and
    weighted residual sums ``chi2_bagnold``, ``chi2_linear`` (both two-parameter forms)."""
    w = 1.0 / np.maximum(se, 1e-12 * max(1.0, float(np.nanmax(np.abs(v))))) ** 2
    one = np.ones_like(zeta)
    cb, chi_b = _wls(np.column_stack([one, h**1.5 - np.clip(h - zeta, 0, None) ** 1.5]), v, w)
    cl, chi_l = _wls(np.column_stack([one, zeta]), v, w)
    return {"v_b": float(cb[0]), "A": float(cb[1]), "chi2_bagnold": chi_b, "lin_a": float(cl[0]),
            "lin_b": float(cl[1]), "chi2_linear": chi_l}


def fit_exponent(zeta: np.ndarray, v: np.ndarray, se: np.ndarray, h: float) -> float:
    """The exponent alpha of the free fit v_b + A (h^alpha - (h - zeta)^alpha) (nan when it fails)."""
    if len(zeta) < 4:
        return math.nan
    sig = np.maximum(se, 1e-12 * max(1.0, float(np.nanmax(np.abs(v)))))
    lin = fit_forms(zeta, v, sig, h)

    def f(z, v_b, a, alpha):
        return bagnold(z, h, v_b, a, alpha)

    try:
        c, _ = optimize.curve_fit(f, zeta, v, p0=(lin["v_b"], lin["A"], 1.5), sigma=sig,
                                  bounds=([-np.inf, -np.inf, ALPHA_RANGE[0]], [np.inf, np.inf, ALPHA_RANGE[1]]),
                                  maxfev=20000)
    except (RuntimeError, ValueError):
        return math.nan
    return float(c[2])


def surface_velocity(p: Profile, top: float) -> float:
    """Solids-weighted v_x of the 1 d slab below the flow top ``top`` (m)."""
    sel = (p.z >= top - p.diameter) & (p.z <= top) & np.isfinite(p.vx) & (np.nan_to_num(p.phi) > 0)
    w = np.nan_to_num(p.phi)[sel]
    return float(np.sum(w * p.vx[sel]) / np.sum(w)) if sel.any() and w.sum() > 0 else math.nan


def _one(p: Profile, base_top: float, se: np.ndarray | None, top: float, h: float) -> dict[str, float]:
    """The measures of one profile (the average or one block) on the average's bulk slabs (``top``, ``h``);
    ``se`` the slabs' standard errors (None: equal weights)."""
    d = p.diameter
    zv, v, _, _ = bulk(p, base_top, VELOCITY_SLAB * d, top, h)
    zp, _, ph, _ = bulk(p, base_top, DENSITY_SLAB * d, top, h)
    s = np.ones_like(v) if se is None else se
    ok = np.isfinite(v) & np.isfinite(s)
    zv, v, s = zv[ok], v[ok], s[ok]
    fine = np.isfinite(ph)
    zp, ph = zp[fine], ph[fine]
    out: dict[str, float] = {"h": h, "v_surface": surface_velocity(p, top), "bulk_slabs": len(zv)}
    if len(zv) >= 3:
        out.update(fit_forms(zv, v, s, h))
        out["bagnold_better"] = float(out["chi2_bagnold"] < out["chi2_linear"])
        out["chi2_ratio"] = out["chi2_bagnold"] / out["chi2_linear"] if out["chi2_linear"] > 0 else math.nan
        out["alpha"] = fit_exponent(zv, v, s, h)
    if len(zp) >= 2:
        slope = np.polyfit(zp, ph, 1)[0]
        out["phi_bulk"] = float(np.mean(ph))
        out["phi_drift"] = float(slope * (zp[-1] - zp[0]))  # the change of phi across the bulk
    return out


def profile_measures(p: Profile, blocks: list[Profile], base_top: float, widening: float = 1.0,
                     n_eff: float = math.nan) -> dict[str, Any]:
    """The measures of a steady case: those of the average profile ``p`` (weights: the slab standard errors
    over ``blocks``), each with a 95 % interval from the same measure on every block (``<name>_lo``,
    ``<name>_hi``; widened as the averaging window's scalars are, ``widening``, and resting on its ``n_eff``,
    both given as ``profile_widening``, ``profile_n_eff``), the share of the blocks in which the Bagnold form
    fits better (``bagnold_blocks``), and ``bulk_slabs``, the number of bulk velocity slabs.  Every block is
    cut into the average's bulk slabs (its flow top and height), so a slab is the same heights in all of them."""
    d = p.diameter
    top = flow_top(p.z, np.nan_to_num(p.phi))
    h = flow_height(p, base_top, top)
    se = None
    if len(blocks) >= 2:
        vs = np.stack([bulk(b, base_top, VELOCITY_SLAB * d, top, h)[1] for b in blocks])
        n = np.isfinite(vs).sum(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            se = np.where(n >= 2, np.nanstd(np.where(n >= 2, vs, 0.0), axis=0, ddof=1) / np.sqrt(n), np.nan)
    out: dict[str, Any] = _one(p, base_top, se, top, h)
    out["blocks"] = len(blocks)
    per = [_one(b, base_top, se, top, h) for b in blocks]
    out["profile_widening"] = widening_factor(widening)
    out["profile_n_eff"] = n_eff
    for name in ("v_surface", "alpha", "phi_bulk", "phi_drift", "chi2_ratio", "A"):
        iv = widened_interval_of_blocks([float(m.get(name, math.nan)) for m in per], widening, n_eff,
                                        centre=float(out.get(name, math.nan)))
        out[f"{name}_lo"], out[f"{name}_hi"] = iv["low"], iv["high"]
    good = [m["bagnold_better"] for m in per if "bagnold_better" in m]
    out["bagnold_blocks"] = float(np.mean(good)) if good else math.nan
    return out
