"""The local rheology of steady runs: friction coefficient, inertial number and solids fraction in the bulk.

From the time-averaged profiles of a steady run (``profiles.nc``, its averaging window cut into blocks in
``profile_blocks.nc``), in slabs of width ``slab`` (default 1 d) away from the base and the free surface:

    mu  = -sigma_xz / sigma_zz                  (1; sigma_xz = stress[x, z], negative down a chute)
    I   = gamma_dot d / sqrt(P / rho_p)          (1; gamma_dot = du_x/dz in 1/s, P = sigma_zz in Pa,
                                                   rho_p the spheres' material density in kg/m^3)
    phi = solids fraction

(GDR MiDi, Eur. Phys. J. E 14, 341 (2004); da Cruz et al., Phys. Rev. E 72, 021309 (2005)).  Slabs:
the profile bins are merged into slabs of width ``slab`` (stress and solids fraction averaged, velocity
weighted by density); gamma_dot at a slab is the central difference of u_x between its neighbours.  The
bulk: slabs whose centre lies at least ``base_margin`` above the base and ``top_margin`` below the flow top
(:func:`flow_top`, 99 % of the solids), with P > 0.  Each quantity carries a 95 % interval from its
blocks (Student t over the block values, ``n_blocks - 1`` degrees of freedom).

Fits (:func:`fit_mu_of_i`, :func:`fit_phi_of_i`), weighted by the block standard errors, with 95 %
intervals from a parametric bootstrap of ``BOOTSTRAP`` (500) refits (:func:`fit_curve`; scipy ``curve_fit``):

    mu(I)  = mu_s + (mu_2 - mu_s) / (I_0 / I + 1)    (Jop, Forterre & Pouliquen, Nature 441, 727 (2006))
    phi(I) = phi_max - b I                           (da Cruz et al. 2005; GDR MiDi 2004)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr
from scipy import optimize, stats

from ..errors import ChuteflowError
from .profiles import flow_top

#: what each point of a rheology dataset holds
POINT_FIELDS = ("z", "mu", "inertial_number", "solids_fraction", "pressure", "shear_rate")


@dataclass(frozen=True)
class Fit:
    """A weighted least-squares fit: parameter names, values, 95 % intervals, reduced chi-square."""

    names: tuple[str, ...]
    values: tuple[float, ...]
    low: tuple[float, ...]
    high: tuple[float, ...]
    chi2_reduced: float
    points: int
    #: parameters that ended on a bound of the fit (their intervals are not meaningful there)
    at_bound: tuple[str, ...] = ()
    #: the parameters' covariance (scaled up by the reduced chi-square when it exceeds 1)
    covariance: tuple[tuple[float, ...], ...] = ()
    #: the parameters of each bootstrap refit that converged (``fit_curve``), and how many were tried
    replicates: tuple[tuple[float, ...], ...] = ()
    tried: int = 0

    def as_dict(self) -> dict[str, float | str]:
        out: dict[str, float | str] = {"points": float(self.points), "chi2_reduced": self.chi2_reduced,
                                       "at_bound": " ".join(self.at_bound)}
        for n, v, lo, hi in zip(self.names, self.values, self.low, self.high, strict=True):
            out[n], out[n + "_low"], out[n + "_high"] = v, lo, hi
        return out


def mu_of_i(i, mu_s, mu_2, i_0):
    """Jop et al. (2006): mu_s + (mu_2 - mu_s) / (I_0 / I + 1)."""
    return mu_s + (mu_2 - mu_s) / (i_0 / np.asarray(i, dtype=float) + 1.0)


def phi_of_i(i, phi_max, b):
    """da Cruz et al. (2005): phi_max - b I."""
    return phi_max - b * np.asarray(i, dtype=float)


def _slabs(ds: xr.Dataset, slab: float) -> dict[str, np.ndarray]:
    """Merge the bins of one profile (dims z, ...) into slabs of width ``slab`` (m)."""
    z = np.asarray(ds["z"].values, dtype=float)
    dz = float(z[1] - z[0]) if z.size > 1 else slab
    per = max(1, int(round(slab / dz)))
    n = z.size // per
    if n < 3:
        raise ChuteflowError(f"rheology: the profile has {z.size} bins of {dz:.3g} m: fewer than 3 slabs of "
                             f"{slab:.3g} m")
    cut = n * per

    def merged(a: np.ndarray) -> np.ndarray:
        return a[:cut].reshape(n, per, *a.shape[1:])

    phi = np.nan_to_num(np.asarray(ds["solids_fraction"].values, dtype=float))
    rho = np.nan_to_num(np.asarray(ds["density"].values, dtype=float))
    ux = np.nan_to_num(np.asarray(ds["velocity"].sel(axis="x").values, dtype=float))
    stress = np.asarray(ds["stress"].values, dtype=float)
    m = merged(rho)
    w = m.sum(axis=1)
    return {
        "z": merged(z).mean(axis=1),
        "solids_fraction": merged(phi).mean(axis=1),
        "ux": np.where(w > 0, (merged(ux) * m).sum(axis=1) / np.where(w > 0, w, 1.0), np.nan),
        "sxz": merged(stress[:, 0, 2]).mean(axis=1),
        "szz": merged(stress[:, 2, 2]).mean(axis=1),
    }


def _local(s: dict[str, np.ndarray], diameter: float, rho_p: float) -> dict[str, np.ndarray]:
    """mu, I, phi, P, gamma_dot at the inner slabs (central differences need both neighbours)."""
    z, ux, p = s["z"], s["ux"], s["szz"]
    gd = np.full(z.size, np.nan)
    gd[1:-1] = (ux[2:] - ux[:-2]) / (z[2:] - z[:-2])
    with np.errstate(divide="ignore", invalid="ignore"):
        mu = np.where(p > 0, -s["sxz"] / p, np.nan)
        inertial = np.where(p > 0, gd * diameter / np.sqrt(p / rho_p), np.nan)
    return {"z": z, "mu": mu, "inertial_number": inertial, "solids_fraction": s["solids_fraction"],
            "pressure": p, "shear_rate": gd}


class Rheology:
    """The local rheology of one steady run (freud style: settings here, :meth:`compute`, read-only results).

    ``slab`` (m; default the diameter), ``base_margin`` and ``top_margin`` (in diameters; defaults 2 and 2):
    see the module docstring.  ``min_shear``: a slab enters the bulk only if its shear rate's 95 % interval
    excludes zero (a plug's I is not measured).
    """

    def __init__(self, slab: float | None = None, base_margin: float = 2.0, top_margin: float = 2.0,
                 min_shear: bool = True):
        if base_margin < 0 or top_margin < 0:
            raise ChuteflowError(f"rheology: margins must be >= 0 diameters (got {base_margin}, {top_margin})")
        self.slab = slab
        self.base_margin = float(base_margin)
        self.top_margin = float(top_margin)
        self.min_shear = min_shear
        self._points: dict[str, np.ndarray] | None = None

    def compute(self, profiles: xr.Dataset, blocks: xr.Dataset, diameter: float, particle_density: float
                ) -> Rheology:
        """``profiles``: the run's cumulative profile (dims z, ...); ``blocks``: its averaging window in blocks
        (dim block); ``diameter`` (m); ``particle_density`` rho_p (kg/m^3)."""
        slab = self.slab or diameter
        if "block" not in blocks.dims or blocks.sizes["block"] < 3:
            raise ChuteflowError("rheology: need the averaging window in >= 3 blocks (profile_blocks.nc)")
        per_block = [_local(_slabs(blocks.isel(block=b), slab), diameter, particle_density)
                     for b in range(blocks.sizes["block"])]
        nb = len(per_block)
        t = float(stats.t.ppf(0.975, nb - 1))
        top = flow_top(profiles["z"].values, profiles["solids_fraction"].values)
        z = per_block[0]["z"]  # the slab centres (every block has the run's bins)
        out: dict[str, np.ndarray] = {}
        for name in POINT_FIELDS[1:]:
            vals = np.stack([b[name] for b in per_block])
            m = vals.mean(axis=0)
            se = vals.std(axis=0, ddof=1) / math.sqrt(nb)
            out[name] = m
            out[name + "_se"] = se
            out[name + "_low"], out[name + "_high"] = m - t * se, m + t * se
        keep = (z >= self.base_margin * diameter) & (z <= top - self.top_margin * diameter)
        keep &= np.isfinite(out["mu"]) & np.isfinite(out["inertial_number"]) & (out["pressure"] > 0)
        keep &= out["inertial_number"] > 0
        if self.min_shear:
            keep &= out["shear_rate_low"] > 0
        self.flow_top = top
        self._points = {"z": z[keep], **{k: v[keep] for k, v in out.items()}}
        return self

    @property
    def points(self) -> dict[str, np.ndarray]:
        """Per bulk slab: z (m) and each field with ``_se``, ``_low``, ``_high`` (read-only arrays)."""
        if self._points is None:
            raise ChuteflowError("Rheology: call compute() first")
        out = {}
        for k, v in self._points.items():
            a = v.copy()
            a.flags.writeable = False
            out[k] = a
        return out


#: refits of the parametric bootstrap behind every fit's intervals
BOOTSTRAP = 500


def fit_curve(f, x, y, se, p0, names, bounds, what: str = "rheology: {n} bulk points for a fit of {p} "
              "parameters; need more (more runs, deeper flows, or smaller margins)", boot: int = BOOTSTRAP,
              seed: int = 0) -> Fit:
    """Weighted least squares of y = f(x, *p) (weights 1/se^2, scipy ``curve_fit`` with ``absolute_sigma``)
    with 95 % intervals from a parametric bootstrap: ``boot`` synthetic data sets y* = f(x, p_hat) + s se z
    (z standard normal, s^2 the reduced chi-square where it exceeds 1, seeded: the same intervals every time)
    are refitted, and each parameter's interval is the 2.5 and 97.5 percentiles of its refits (B. Efron &
    R. Tibshirani, *An Introduction to the Bootstrap*, 1993, ch. 6 and 13).  Unlike draws from the
    covariance, the refits follow the model's own nonlinearity and the correlation of its parameters, and stay
    inside the bounds.  ``what``: the error when there are no more points than parameters (``{n}``, ``{p}``
    filled in).  The covariance (scaled by the reduced chi-square) is kept beside."""
    n = len(x)
    if n <= len(p0):
        raise ChuteflowError(what.format(n=n, p=len(p0)))
    sigma = np.where(se > 0, se, np.nanmax(se[se > 0]) if np.any(se > 0) else 1.0)
    popt, pcov = optimize.curve_fit(f, x, y, p0=p0, sigma=sigma, absolute_sigma=True, bounds=bounds,
                                    maxfev=20000)
    dof = n - len(p0)
    chi2 = float(np.sum(((y - f(x, *popt)) / sigma) ** 2) / dof)
    pcov = pcov * max(1.0, chi2)
    lo_b, hi_b = (np.asarray(b, dtype=float) for b in bounds)
    span = hi_b - lo_b
    at = tuple(nm for nm, v, lo, hi, w in zip(names, popt, lo_b, hi_b, span, strict=True)
               if v - lo < 1e-6 * w or hi - v < 1e-6 * w)
    rng = np.random.default_rng(seed)
    model = f(x, *popt)
    scale = math.sqrt(max(1.0, chi2))
    inside = np.clip(popt, lo_b + 1e-9 * np.where(np.isfinite(span), span, 1.0),
                     hi_b - 1e-9 * np.where(np.isfinite(span), span, 1.0))
    reps = []
    for _ in range(int(boot)):
        ys = model + scale * sigma * rng.standard_normal(n)
        try:
            p_b, _ = optimize.curve_fit(f, x, ys, p0=inside, sigma=sigma, absolute_sigma=True, bounds=bounds,
                                        maxfev=20000)
        except (RuntimeError, ValueError, optimize.OptimizeWarning):
            continue
        if np.all(np.isfinite(p_b)):
            reps.append(tuple(map(float, p_b)))
    if len(reps) >= max(0.9 * boot, 2):
        arr = np.asarray(reps)
        low, high = np.percentile(arr, 2.5, axis=0), np.percentile(arr, 97.5, axis=0)
    else:  # too few refits converged: the covariance's Student-t interval, and no replicates
        err = np.sqrt(np.diag(pcov))
        t = float(stats.t.ppf(0.975, dof))
        low, high = popt - t * err, popt + t * err
    return Fit(tuple(names), tuple(map(float, popt)), tuple(map(float, low)), tuple(map(float, high)), chi2, n,
               at, tuple(tuple(map(float, r)) for r in pcov), tuple(reps), int(boot))


def fit_mu_of_i(i, mu, mu_se) -> Fit:
    """Weighted fit of mu(I) = mu_s + (mu_2 - mu_s) / (I_0 / I + 1); 0 <= mu_s <= mu_2, I_0 > 0."""
    i, mu, se = (np.asarray(a, dtype=float) for a in (i, mu, mu_se))
    p0 = (float(np.min(mu)), float(np.max(mu)) + 0.05, float(np.median(i)))
    return fit_curve(mu_of_i, i, mu, se, p0, ("mu_s", "mu_2", "I_0"), ([0.0, 0.0, 1e-9], [5.0, 10.0, 100.0]))


def fit_phi_of_i(i, phi, phi_se) -> Fit:
    """Weighted fit of phi(I) = phi_max - b I."""
    i, phi, se = (np.asarray(a, dtype=float) for a in (i, phi, phi_se))
    return fit_curve(phi_of_i, i, phi, se, (float(np.max(phi)), 0.1), ("phi_max", "b"), ([0.0, -10.0], [1.0, 10.0]))


def run_rheology(run_dir: str | Path, **settings) -> Rheology:
    """:class:`Rheology` of a run directory: refused unless the run is steady with its blocks on disk."""
    import json

    from ..config import Config
    from ..io.netcdf import read_dataset

    d = Path(run_dir)
    try:
        summary = json.loads((d / "summary.json").read_text())
    except (OSError, ValueError) as exc:
        raise ChuteflowError(f"{d}: no readable summary.json ({exc}); is it a finished run?") from None
    if summary.get("regime") != "steady":
        raise ChuteflowError(f"{d}: regime {summary.get('regime')!r}; the rheology needs a steady run "
                             "(its averaging window)")
    for name in ("profiles.nc", "profile_blocks.nc", "config.toml"):
        if not (d / name).is_file():
            raise ChuteflowError(f"{d}: {name} is missing")
    cfg = Config.from_toml(d / "config.toml")
    p = cfg.particles
    rho_p = p.mass / (math.pi / 6.0 * p.diameter**3)
    prof = read_dataset(d / "profiles.nc")
    if "kind" in prof.dims:
        prof = prof.sel(kind="cumulative")
    return Rheology(**settings).compute(prof, read_dataset(d / "profile_blocks.nc"), p.diameter, rho_p)


def gather(run_dirs, **settings) -> tuple[xr.Dataset, list[str]]:
    """The bulk points of many runs in one dataset (dim ``point``; coordinate ``run``), with the fits of
    mu(I) and phi(I) over all of them as attributes (``mu_s``, ``mu_s_low``, ..., NaN where too few points).
    Returns the dataset and one line per run that was left out, saying why."""
    Rheology(**settings)  # bad settings: one error, before any run is read
    rows: dict[str, list] = {}
    skipped: list[str] = []
    for d in run_dirs:
        try:
            pts = run_rheology(d, **settings).points
        except ChuteflowError as exc:
            skipped.append(str(exc))
            continue
        if not len(pts["z"]):
            skipped.append(f"{d}: no bulk slab is sheared (a plug, or too shallow for the margins)")
            continue
        rows.setdefault("run", []).extend([str(d)] * len(pts["z"]))
        for k, v in pts.items():
            rows.setdefault(k, []).extend(v.tolist())
    if not rows:
        raise ChuteflowError("rheology: no run gave bulk points:\n  " + "\n  ".join(skipped))
    units = {"z": "m", "mu": "1", "inertial_number": "1", "solids_fraction": "1", "pressure": "Pa",
             "shear_rate": "1/s"}
    data = {}
    for k, v in rows.items():
        if k == "run":
            continue
        base = next(u for u in units if k == u or k.startswith(u + "_"))
        data[k] = ("point", np.asarray(v, dtype=float), {"units": units[base]})
    ds = xr.Dataset(data, coords={"run": ("point", np.asarray(rows["run"], dtype=str))})
    ds.attrs["description"] = ("local rheology in the bulk of steady runs: mu = -sigma_xz/sigma_zz, "
                               "I = gamma_dot d / sqrt(P/rho_p), P = sigma_zz; *_low/*_high 95 % block intervals")
    for prefix, fitter, y in (("mu_fit_", fit_mu_of_i, "mu"), ("phi_fit_", fit_phi_of_i, "solids_fraction")):
        try:
            fit = fitter(ds["inertial_number"].values, ds[y].values, ds[y + "_se"].values)
        except (ChuteflowError, RuntimeError, ValueError) as exc:
            ds.attrs[prefix + "error"] = str(exc)
            continue
        for k, v in fit.as_dict().items():
            ds.attrs[prefix + k] = v
    return ds, skipped
