"""Steady-state detection and the regime verdict of a chute run, from its time series.

Statistics (all on samples y_k at times t_k, equally spaced by Delta):

- **Statistical inefficiency** (``correlation.integrated_time``): g = 1 + 2 sum_k rho_k of the residuals by
  Geyer's initial monotone sequence (ArviZ's ``ess``), corrected for the fitted parameters, and *measured*
  only where the series spans >= 30 inefficiencies; n_eff = n / g, tau_int = g Delta / 2 (s).  A test that
  needs a measured correlation (the steady one) does not pass on an unmeasured one, whose tau_int is
  reported as a bound (``correlation_time_bound``), never as a value.
- **Polynomial fits** (``fit``): ordinary least squares y = sum_j c_j (t - t_mean)^j, with the
  covariance s^2 (X^T X)^-1 and s^2 = SSR / (n_eff - p) (residual variance on the effective count), and
  Student's t with n_eff - p degrees of freedom (Santer et al., J. Geophys. Res. 105, 7337 (2000),
  eqs. 3-6, with n_eff from the inefficiency).  ``trend`` is the degree-1 case.
- **Equivalence** (``equivalence``): two one-sided tests (TOST; Schuirmann, J. Pharmacokin. Biopharm.
  15, 657 (1987)) that the drift b W of y across a window of length W lies inside +-tol: both
  H0: b W <= -tol and H0: b W >= +tol are rejected at level alpha, i.e. |b W| + t_{1-alpha} se(b) W
  <= tol.  "No significant trend" is not evidence of steadiness; this is.
- **Start of the stationary part** (``stationary_start``): the truncation point that minimises the
  marginal standard error of batch means of 5 samples, MSER-5 (White, Simulation 69, 323 (1997)),
  searched over the first half of the series, so the tested window is at least half the run.
- **Block intervals** (``block_interval``): the mean over B contiguous blocks and its 95 % interval
  mean +- t_{0.975, B-1} sd(block means) / sqrt(B) (batch means; Flyvbjerg & Petersen, J. Chem. Phys.
  91, 461 (1989)).

Verdicts (``RegimeDetector``), checked in this order at the latest sample t_end:

- ``arrested``: over the trailing early window every sample has kinetic energy per sphere
  k* = K / (N m g d) < ``arrest_energy`` and it keeps decreasing: ln K has a significantly negative
  slope (one-sided p < alpha) or k* has fallen below arrest_energy * 1e-3 (at rest).
- ``accelerating``: over the trailing span S (the later half of the series, at least two early windows;
  n_eff >= min_eff / 2, as the test's t quantiles carry the rest) the mean velocity U grows: the lower
  95 % bound of its mean acceleration exceeds the steady tolerance
  ``acceleration_tol`` g sin(theta); the growth is shown not to be a relaxation towards a steady state:
  a quadratic fit gives, with 95 % confidence, an acceleration at the end of S of at least
  ``persistence`` (0.7) times that at its start (a relaxation U_inf - A exp(-t/tau) has the ratio
  exp(-S/tau), below 0.7 once S > 0.36 tau: a relaxation is not called accelerating once the run,
  2 S, is longer than 0.7 of its relaxation time); U_end > ``speed_factor`` max(|U_0|, sqrt(g d)); and S
  at least ``accelerating_span`` (default 4 windows, 2 s: a bed started below its steady speed accelerates
  at a nearly constant rate before its relaxation shows).
  On a flat base with friction mu < tan(theta) no steady state exists
  (``timeseries.sliding_acceleration``), so the significant growth over the span suffices, and the
  evidence gives the ratio of the acceleration to g (sin - mu cos).
- ``steady``: the window is [t_0, t_end] with t_0 from MSER-5 on U (at least ``window`` long, and so at
  least half the series); with 95 % confidence (TOST, alpha = 0.05)
  (a) the mean acceleration is inside +- ``acceleration_tol`` g sin(theta) (1.5 %: the base traction
      ratio -sigma_xz/sigma_zz = tan(theta) (1 - a / (g sin theta)) is within 1.5 % of tan(theta));
  (b) the drift of U across the window is inside +- ``rel_tol`` of U (and of ``rel_tol_energy`` of K);
  (c) the drifts of the coarse velocity and solids-fraction profiles (``layers``: v_x and phi in four
      layers of the flow height) are inside +- ``rel_tol`` of U and +- ``phi_tol``;
  every tested series measures its correlation (``correlation``: >= 30 effective samples, so >= ``min_eff``);
  (d) the relaxation still to come at t_0, bounded at 95 % from a fit of U_inf + A exp(-t / tau) over the
      whole run (``relaxation_bound``), is inside +- ``rel_tol`` of U and not slower than the run (where it is
      not at MSER's t_0, the window starts at the first sample where it is, if that leaves half the run);
  K is above the arrest level; a flat base with mu < tan(theta) refuses steady.  The tests are evaluated in
  that order and a look stops at the first that fails (``not_tested`` lists the rest).  ``steady_from`` is
  t_0, ``detected_at`` t_end; a run averages over [detected_at, end] (``runner``), after the verdict, and
  confirms the test over [t_0, end] before it ends (``runner.look``).  The looks' error rates on synthetic
  relaxations of 0.1-10 s are ``benchmarks/steady_power.py``'s.
- otherwise ``undecided``.

The tests are an intersection-union test (every component must pass at alpha), valid without a
multiplicity correction (Berger, Technometrics 24, 295 (1982)).
"""

from __future__ import annotations

import math

import numpy as np
from scipy import special

from ..jsonable import strict
from .correlation import integrated_time
from .timeseries import sliding_acceleration

REGIMES = ("steady", "accelerating", "arrested", "undecided")
#: kinetic energy per sphere (in m g d) below which a bed counts as at rest (the detector's default, the tilt
#: protocol's threshold)
ARREST_ENERGY = 1e-3
LAYERS = 4  # the coarse profiles of the steady test: v_x and phi in four layers of the flow height


# ---- statistics ----------------------------------------------------------------------------------------
def t_sf(t: float, dof: float) -> float:
    """P(T > t) for Student's t with ``dof`` (> 0, real) degrees of freedom (``scipy.special.stdtr``: the
    function ``scipy.stats.t.sf`` calls, without its per-call overhead, which dominated a run's looks)."""
    return float(special.stdtr(dof, -t))


def t_quantile(q: float, dof: float) -> float:
    """The q quantile of Student's t with ``dof`` (> 0, real) degrees of freedom (``scipy.special.stdtrit``)."""
    return float(special.stdtrit(dof, q))


def fit(t, y, degree: int = 1, g: float | None = None, fitted: int | None = None) -> dict:
    """OLS polynomial fit in (t - t_mean) with the correlation-corrected covariance (module docstring).

    Returns coef (c_0..c_degree), cov, t_mean, n, n_eff (n / g), g (inefficiency), measured (the residuals
    measure their correlation, or ``g`` was given), correlation_time (tau_int, s; None where not measured),
    correlation_time_bound (tau_int >= this, s, where not measured), dof (n_eff - p, <= 0 when undefined),
    residual sd.  ``g``: the inefficiency to use (default: that of the residuals, corrected for ``fitted``
    parameters, default p; an unmeasured one is used as estimated, biased low: see ``measured``).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    n, p = t.size, degree + 1
    out = dict(n=int(n), t_mean=float(t.mean()) if n else math.nan, coef=np.full(p, np.nan),
               cov=np.full((p, p), np.nan), n_eff=0.0, g=math.nan, measured=False, correlation_time=None,
               correlation_time_bound=None, dof=0.0, sd=math.nan)
    if n < p + 2 or not np.all(np.isfinite(y)):
        return out
    tm = float(t.mean())
    x = np.vander(t - tm, p, increasing=True)
    coef, *_ = np.linalg.lstsq(x, y, rcond=None)
    e = y - x @ coef
    spacing = float(t[-1] - t[0]) / (n - 1)
    if g is None:
        ct = integrated_time(e, spacing, fitted=p if fitted is None else fitted)
        g, measured, tau, bound = ct.g, ct.measured, ct.tau_int, ct.bound
    else:
        measured, tau, bound = True, 0.5 * g * spacing, None
    n_eff = n / g
    dof = n_eff - p
    out.update(coef=coef, n_eff=float(n_eff), g=float(g), measured=bool(measured), correlation_time=tau,
               correlation_time_bound=bound, dof=float(dof), sd=float(np.std(e)))
    if dof > 0:
        s2 = float(e @ e) / dof
        out["cov"] = s2 * np.linalg.inv(x.T @ x)
    return out


def trend(t, y, fitted: int = 2) -> dict:
    """Linear trend of y(t): slope, intercept, mean, se (of the slope), n, n_eff, measured,
    correlation_time (s, None where not measured), correlation_time_bound, t_stat, p_two, p_pos (one-sided,
    slope > 0), p_neg; p values are 1 (no evidence) when n_eff <= 2.  ``fitted``: parameters the
    inefficiency is corrected for (2; 1 for the large-effect verdicts)."""
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    f = fit(t, y, 1, fitted=fitted)
    b = float(f["coef"][1])
    out = dict(n=f["n"], slope=b, intercept=float(f["coef"][0] - b * f["t_mean"]),
               mean=float(np.mean(y)) if y.size else math.nan, se=math.nan, n_eff=f["n_eff"],
               measured=f["measured"], correlation_time=f["correlation_time"],
               correlation_time_bound=f["correlation_time_bound"], t_stat=math.nan, p_two=1.0, p_pos=1.0,
               p_neg=1.0)
    if f["dof"] <= 0 or not np.isfinite(f["cov"][1, 1]):
        return out
    se = math.sqrt(max(float(f["cov"][1, 1]), 0.0))
    ts = b / se if se > 0 else (math.inf if b > 0 else -math.inf if b < 0 else 0.0)
    p_pos = t_sf(ts, f["dof"]) if ts != 0.0 else 0.5
    out.update(se=se, t_stat=ts, p_pos=p_pos, p_neg=1.0 - p_pos, p_two=min(1.0, 2.0 * min(p_pos, 1.0 - p_pos)))
    return out


def equivalence(t, y, tolerance: float, alpha: float = 0.05, fitted_trend: dict | None = None) -> dict:
    """TOST that the drift (slope x window length) of y(t) lies inside +-``tolerance`` (units of y).

    Returns drift, se (of the drift), bound (|drift| + t_{1-alpha} se: the drift is inside +-bound with
    confidence 1 - alpha on each side), tolerance, p (the larger one-sided p value), n_eff, measured,
    correlation_time (None where not measured), correlation_time_bound, mean, ``equivalent`` (p < alpha) and
    ``trend`` (the fit, which ``fitted_trend`` takes back for another tolerance on the same series).
    """
    t = np.asarray(t, dtype=float)
    tr = trend(t, y) if fitted_trend is None else fitted_trend
    w = float(t[-1] - t[0]) if t.size else 0.0
    out = dict(drift=tr["slope"] * w, se=math.nan, bound=math.inf, tolerance=float(tolerance), p=1.0,
               n_eff=tr["n_eff"], measured=tr["measured"], correlation_time=tr["correlation_time"],
               correlation_time_bound=tr["correlation_time_bound"], mean=tr["mean"], equivalent=False, trend=tr)
    if not math.isfinite(tr["se"]):
        return out
    dof = tr["n_eff"] - 2.0
    se = tr["se"] * w
    d = out["drift"]
    if se > 0:
        p = max(t_sf((d + tolerance) / se, dof), t_sf((tolerance - d) / se, dof))
    else:
        p = 0.0 if abs(d) < tolerance else 1.0
    out.update(se=se, bound=abs(d) + t_quantile(1.0 - alpha, dof) * se, p=float(p), equivalent=bool(p < alpha))
    return out


def relaxation_bound(t, y, at: float, alpha: float = 0.05, taus: int = 40) -> dict:
    """The relaxation y(t) still has to make at time ``at`` (or times: then also ``bounds``, one each),
    bounded with confidence 1 - alpha.

    Fits y = c + A exp(-(t - t_1) / tau) over the whole series (t_1 its first sample: a run relaxes from its
    start) by least squares for tau on a log grid from 2 Delta to the series' length T; the remaining
    relaxation is R(at) = A exp(-(at - t_1) / tau).  The taus the data do not reject are those whose residual
    sum of squares is within chi^2_1(1 - alpha) s^2 g of the best (a profile-likelihood region, s^2 g the
    residual variance times the residuals' inefficiency); over them the bound is the largest |R| +
    t_{1-alpha} se(R) (se from var(A) = s^2 g / sum (f - f_mean)^2).  A relaxation slower than the series
    itself (the region reaches tau = T with A nonzero at 95 %) is ``slower_than_run``: not bounded by it.
    Returns bound (units of y, at the first of ``at``; inf where undefined), at, tau (the best), tau_low,
    tau_high (the region), slower_than_run, n_eff (of the residuals), measured (their correlation).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    out = dict(bound=math.inf, at=float(np.atleast_1d(at)[0]), tau=None, tau_low=None, tau_high=None,
               slower_than_run=True, n_eff=None, measured=False)
    if np.ndim(at):
        out["bounds"] = np.full(np.size(at), math.inf)
    ok = np.isfinite(y)
    t, y = t[ok], y[ok]
    n = t.size
    if n < 10 or not t[-1] > t[0]:
        return out
    length = float(t[-1] - t[0])
    spacing = length / (n - 1)
    grid = np.geomspace(2.0 * spacing, length, taus)
    f = np.exp(-(t[None, :] - t[0]) / grid[:, None])
    fc = f - f.mean(axis=1, keepdims=True)
    yc = y - y.mean()
    sff = np.einsum("ij,ij->i", fc, fc)
    sfy = fc @ yc
    amp = sfy / sff
    ssr = float(yc @ yc) - sfy * amp
    best = int(np.argmin(ssr))
    resid = yc - amp[best] * fc[best]
    ct = integrated_time(resid, spacing, fitted=3)
    g = ct.g_bound
    dof = n / g - 3.0
    if dof <= 0:
        return out
    s2 = max(float(ssr[best]), 0.0) / (n - 3)
    region = ssr - ssr[best] <= special.chdtri(1, alpha) * s2 * g
    se_amp = np.sqrt(s2 * g / sff)
    # a time before the first finite sample (a series that starts later than the run) is bounded as at it
    times = np.maximum(np.atleast_1d(np.asarray(at, dtype=float)), t[0])
    decay = np.exp(-(times[:, None] - t[0]) / grid[None, :])
    upper = ((np.abs(amp) + t_quantile(1.0 - alpha, dof) * se_amp) * decay)[:, region].max(axis=1)
    slow = bool(region[-1] and abs(amp[-1]) > t_quantile(1.0 - alpha / 2, dof) * se_amp[-1])
    if np.ndim(at):
        out["bounds"] = upper
    out.update(bound=float(upper[0]), tau=float(grid[best]), tau_low=float(grid[region].min()),
               tau_high=float(grid[region].max()), slower_than_run=slow, n_eff=float(n / g),
               measured=bool(ct.measured))
    return out


def stationary_start(y, batch: int = 5, max_fraction: float = 0.5) -> int:
    """Index of the first sample of the stationary part of y by MSER-``batch`` (module docstring)."""
    y = np.asarray(y, dtype=float)
    nb = y.size // batch
    if nb < 4:
        return 0
    # batches aligned with the end of the series (its latest samples are all used)
    first = y.size - nb * batch
    z = y[first:].reshape(nb, batch).mean(axis=1)
    best, best_d = math.inf, 0
    csum, csq = np.cumsum(z[::-1])[::-1], np.cumsum((z * z)[::-1])[::-1]
    for d in range(int(max_fraction * nb) + 1):
        m = nb - d
        mean = csum[d] / m
        mser = (csq[d] - m * mean * mean) / (m * m)
        if mser < best:
            best, best_d = mser, d
    return first + best_d * batch


def block_interval(y, blocks: int, level: float = 0.95) -> dict:
    """Mean of y and its ``level`` interval from ``blocks`` contiguous block means (batch means)."""
    y = np.asarray(y, dtype=float)
    y = y[np.isfinite(y)]
    b = int(min(blocks, y.size))
    if b < 2:
        return dict(mean=float(np.mean(y)) if y.size else math.nan, half_width=math.nan, low=math.nan,
                    high=math.nan, blocks=0)
    return interval_of_blocks([float(part.mean()) for part in np.array_split(y, b)], level)


def interval_of_blocks(values, level: float = 0.95) -> dict:
    """Mean and ``level`` interval of independent block values (e.g. a profile measure per block)."""
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    out = dict(mean=float(v.mean()) if v.size else math.nan, half_width=math.nan, low=math.nan, high=math.nan,
               blocks=int(v.size))
    if v.size >= 2:
        hw = t_quantile(0.5 + 0.5 * level, v.size - 1) * float(np.std(v, ddof=1)) / math.sqrt(v.size)
        out.update(half_width=hw, low=out["mean"] - hw, high=out["mean"] + hw)
    return out


def with_half_width(iv: dict, hw: float, mean: float | None = None) -> dict:
    """The interval ``iv`` with half-width ``hw``, about ``mean`` (default its own)."""
    m = iv["mean"] if mean is None else float(mean)
    return {**iv, "mean": m, "half_width": hw, "low": m - hw, "high": m + hw}


def widen(iv: dict, factor: float, mean: float | None = None) -> dict:
    """The interval ``iv`` with its half-width times ``factor``, about ``mean`` (default its own)."""
    return with_half_width(iv, iv["half_width"] * factor, mean)


def widening_factor(widening) -> float:
    """An averaging window's ``widening`` (``averages.steady_averages``) as a factor >= 1 (1 where unknown)."""
    try:
        f = float(widening)
    except (TypeError, ValueError):
        return 1.0
    return max(f, 1.0) if math.isfinite(f) else 1.0


def widened_interval_of_blocks(values, widening: float = 1.0, n_eff: float | None = None,
                               level: float = 0.95, centre: float | None = None) -> dict:
    """``interval_of_blocks`` of a measure taken on each block of an averaging window, widened by the
    window's ``widening`` (``averages.steady_averages``: >= 1 where the window held too few effective samples
    for its blocks to be independent, as its scalars are) and carrying the ``n_eff`` the window rests on.

    ``centre``: the measure of the whole window's average (e.g. the shear layer of the averaged profile), the
    estimate the interval is reported with.  The blocks' spread then gives its standard error (batch means,
    H. Flyvbjerg & H. G. Petersen, J. Chem. Phys. 91, 461 (1989)) and the interval is centred on it: a
    nonlinear measure of a block's noisier profile is biased, so the blocks' mean is not the estimate, and
    an interval about it could miss the value printed beside it.  Without ``centre`` (or a non-finite one),
    about the blocks' mean."""
    f = widening_factor(widening)
    iv = interval_of_blocks(values, level)
    c = centre if centre is not None and math.isfinite(float(centre)) else None
    return {**widen(iv, f, c), "widening": f, "n_eff": n_eff}


def blocks_for(n_eff: float, lo: int = 4, hi: int = 20) -> int:
    """Number of blocks for intervals: about two statistical inefficiencies per block, within [lo, hi]."""
    return int(min(max(int(n_eff // 2), lo), hi))


# ---- the verdict ---------------------------------------------------------------------------------------
class RegimeDetector:
    """Regime verdict of a run from its series (freud-style: settings, ``compute(...)``, results).

    Parameters
    ----------
    window : shortest steady window (s); the tested window is [t_0, t_end] (module docstring).
    diameter (m), mass (kg per sphere), gravity (|g|, m/s^2): scales sqrt(g d) and m g d.
    angle (degrees): the chute's inclination (sets the acceleration tolerance, acceleration_tol g sin theta;
        None: no acceleration test); friction: that of a flat base plane (``base.friction``; None for a base
        of frozen spheres, where the bound does not hold): with friction < tan(angle) steady is refused.
    early_window : trailing window (s) of the arrested test, and half the shortest accelerating span;
        default window / 4.
    alpha : level of every one-sided test (0.05: 95 % confidence).
    acceleration_tol : largest mean acceleration across a steady window, as a fraction of g sin(theta).
    rel_tol, rel_tol_energy : largest drift across the window of U (and of the layer velocities), as a
        fraction of U, and of K (default 2 rel_tol, as K ~ U^2).
    phi_tol : largest drift of a layer's solids fraction across the window (absolute).
    arrest_energy : kinetic energy per sphere, in units of m g d, below which motion counts as dying out.
    speed_factor, persistence : accelerating criteria (module docstring).
    accelerating_span : shortest span (s; default 4 window) over which growth must persist to be called
        accelerating (without the flat-base proof).
    min_samples, min_eff : fewest samples, and effective samples, a window needs for any verdict.

    Results after ``compute``: ``regime`` (one of ``REGIMES``), ``steady_from`` and ``detected_at`` (s,
    steady only, else None), ``stop`` (True when accelerating or arrested: the run may end), ``evidence``
    (nested dict of plain floats/bools, None where a number is undefined: strict JSON).
    """

    def __init__(self, window: float, *, diameter: float, mass: float, gravity: float,
                 angle: float | None = None, friction: float | None = None,
                 early_window: float | None = None, alpha: float = 0.05, acceleration_tol: float = 0.015,
                 rel_tol: float = 0.1, rel_tol_energy: float | None = None, phi_tol: float = 0.03,
                 arrest_energy: float = ARREST_ENERGY, speed_factor: float = 2.0, persistence: float = 0.7,
                 min_samples: int = 10, min_eff: float = 10.0, accelerating_span: float | None = None):
        if not (window > 0 and math.isfinite(window)):
            raise ValueError(f"window = {window!r}: must be a finite time > 0 (s)")
        self.window = float(window)
        self.early_window = float(early_window) if early_window is not None else 0.25 * self.window
        self.diameter, self.mass, self.gravity = float(diameter), float(mass), float(gravity)
        self.angle, self.friction = angle, friction
        self.alpha, self.rel_tol = float(alpha), float(rel_tol)
        self.acceleration_tol = float(acceleration_tol)
        self.rel_tol_energy = 2.0 * self.rel_tol if rel_tol_energy is None else float(rel_tol_energy)
        self.phi_tol = float(phi_tol)
        self.arrest_energy = float(arrest_energy)
        self.speed_factor, self.persistence = float(speed_factor), float(persistence)
        self.min_samples, self.min_eff = int(min_samples), float(min_eff)
        self.accelerating_span = 4.0 * self.window if accelerating_span is None else float(accelerating_span)
        self.regime = "undecided"
        self.steady_from = None
        self.detected_at = None
        self.evidence: dict = {}

    @property
    def stop(self) -> bool:
        return self.regime in ("accelerating", "arrested")

    @property
    def velocity_scale(self) -> float:
        return math.sqrt(self.gravity * self.diameter)

    @property
    def energy_scale(self) -> float:
        return self.mass * self.gravity * self.diameter

    @property
    def driving_acceleration(self) -> float | None:
        """g sin(theta) (m/s^2), None without an angle or on a level bed."""
        if self.angle is None:
            return None
        a = self.gravity * math.sin(math.radians(self.angle))
        return a if a > 0 else None

    def expected_acceleration(self) -> float | None:
        """g (sin theta - mu cos theta) (m/s^2) when angle and friction are known and mu < tan theta."""
        if self.angle is None or self.friction is None:
            return None
        a = sliding_acceleration(self.angle, self.friction, self.gravity)
        return a if a > 0 else None

    def _tail(self, t, span):
        return t >= t[-1] - span * (1.0 + 1e-12)

    def compute(self, times, mean_velocity, kinetic_energy, n_particles: int,
                layers: dict[str, np.ndarray] | None = None) -> RegimeDetector:
        """Verdict on the series so far: times (s), mean down-slope velocity (m/s), total kinetic energy
        (translational + rotational, J) of the ``n_particles`` mobile spheres; ``layers`` (optional):
        ``{"velocity": (n, L) m/s, "solids_fraction": (n, L)}``, the coarse profiles of each sample."""
        t = np.asarray(times, dtype=float)
        u = np.asarray(mean_velocity, dtype=float)
        k = np.asarray(kinetic_energy, dtype=float)
        self.regime, self.steady_from, self.detected_at = "undecided", None, None
        ev: dict = {"t_end": float(t[-1]) if t.size else math.nan, "samples": int(t.size)}
        self.evidence = ev
        if t.size < self.min_samples:
            ev["reason"] = f"fewer than {self.min_samples} samples"
            return self
        kstar = k / (max(int(n_particles), 1) * self.energy_scale)
        span = float(t[-1] - t[0])
        arr = self._arrested(t, k, kstar, span)
        ev["arrested"] = arr
        acc = self._accelerating(t, u, span)
        ev["accelerating"] = acc
        st = self._steady(t, u, k, kstar, n_particles, span, layers)
        ev["steady"] = st
        if arr["verdict"]:
            self.regime = "arrested"
        elif acc["verdict"]:
            self.regime = "accelerating"
        elif st["verdict"]:
            self.regime = "steady"
            self.detected_at = float(t[-1])
            self.steady_from = st["from"]
        ev["regime"] = self.regime
        self.evidence = strict(self.evidence)
        return self

    # ---- the three tests ------------------------------------------------------------------------------
    def _arrested(self, t, k, kstar, span) -> dict:
        early = self._tail(t, self.early_window)
        kmax, kend = float(kstar[early].max()), float(kstar[-1])
        arr = {"window": self.early_window, "covered": span >= self.early_window * (1 - 1e-12),
               "n": int(early.sum()), "kstar_max": kmax, "kstar_end": kend, "threshold": self.arrest_energy}
        lt = trend(t[early], np.log(np.maximum(k[early], 1e-300)), fitted=1)
        arr.update(log_slope=lt["slope"], p_neg=lt["p_neg"], n_eff=lt["n_eff"])
        arr["verdict"] = bool(arr["covered"] and arr["n"] >= self.min_samples and kmax < self.arrest_energy
                              and (lt["p_neg"] < self.alpha or kend < 1e-3 * self.arrest_energy))
        return arr

    def _accelerating(self, t, u, span) -> dict:
        s_len = max(0.5 * span, 2.0 * self.early_window)
        sel = self._tail(t, s_len)
        ts, us = t[sel], u[sel]
        a_exp = self.expected_acceleration()
        g_sin = self.driving_acceleration
        tol = self.acceleration_tol * g_sin if g_sin is not None else 0.0
        need = self.speed_factor * max(abs(float(u[0])), self.velocity_scale)
        acc = {"span": s_len, "covered": span >= 2.0 * self.early_window * (1 - 1e-12), "n": int(sel.sum()),
               "u_start": float(u[0]), "u_end": float(u[-1]), "speed_needed": need,
               "acceleration_tolerance": tol}
        # one inefficiency for both fits, from the line's residuals corrected for their mean only: the
        # verdict needs a large effect (a lower bound above the tolerance, a persisting growth); where the
        # residuals do not measure their correlation, its lower bound (at most TRUST effective samples)
        lin0 = fit(ts, us, 1, g=1.0)
        if lin0["dof"] > 0:
            g_res = integrated_time(us - np.vander(ts - lin0["t_mean"], 2, increasing=True) @ lin0["coef"],
                                    fitted=1).g_bound
        else:
            g_res = float(max(ts.size, 1))
        lin = fit(ts, us, 1, g=g_res)
        ok = (acc["covered"] and acc["n"] >= self.min_samples and lin["dof"] > 0
              and lin["n_eff"] >= 0.5 * self.min_eff)
        if lin["dof"] > 0:
            b, se = float(lin["coef"][1]), math.sqrt(max(float(lin["cov"][1, 1]), 0.0))
            low = b - t_quantile(1.0 - self.alpha, lin["dof"]) * se
        else:
            b = se = low = math.nan
        acc.update(acceleration=b, acceleration_low=low, n_eff=lin["n_eff"])
        grows = bool(ok and low > tol)
        acc["grows"] = grows
        if a_exp is not None:
            acc["expected_sliding_acceleration"] = a_exp
            acc["acceleration_ratio"] = b / a_exp if math.isfinite(b) else None
            acc["persists"] = None
            acc["fast_enough"] = None
            acc["verdict"] = grows  # no steady state exists: growth is not a relaxation
            return acc
        quad = fit(ts, us, 2, g=g_res)
        persists = False
        ratio_low = math.nan
        if grows and quad["dof"] > 0:
            # a(t) = c1 + 2 c2 (t - t_mean); L beta = a(t_e) - p a(t_s) > 0 with 95 % confidence
            te, tb = float(ts[-1] - quad["t_mean"]), float(ts[0] - quad["t_mean"])
            p = self.persistence
            lvec = np.array([0.0, 1.0 - p, 2.0 * (te - p * tb)])
            est = float(lvec @ quad["coef"])
            se_l = math.sqrt(max(float(lvec @ quad["cov"] @ lvec), 0.0))
            persists = bool(est - t_quantile(1.0 - self.alpha, quad["dof"]) * se_l > 0.0)
            a_s = float(quad["coef"][1] + 2 * quad["coef"][2] * tb)
            a_e = float(quad["coef"][1] + 2 * quad["coef"][2] * te)
            ratio_low = a_e / a_s if a_s > 0 else math.nan
            acc.update(acceleration_start=a_s, acceleration_end=a_e)
        acc["acceleration_ratio_end_start"] = ratio_low
        acc["persists"] = persists
        fast = bool(float(u[-1]) > need)
        acc["fast_enough"] = fast
        # a bed started below its steady speed first accelerates at a nearly constant rate (its relaxation
        # has not begun: the 20 per d^2 bed from 1 m/s, at 1.4 m/s^2 over 0.7-1.4 s, overshoots its steady
        # speed): the persisting growth counts only over a span of at least ``accelerating_span``
        long_enough = bool(float(ts[-1] - ts[0]) >= self.accelerating_span * (1 - 1e-9))
        acc["long_enough"] = long_enough
        acc["verdict"] = bool(grows and persists and fast and long_enough)
        return acc

    def confirm(self, times, mean_velocity, kinetic_energy, n_particles: int, start: float,
                layers: dict[str, np.ndarray] | None = None) -> dict:
        """The steady test on the fixed window [start, end] (e.g. a run's whole steady span, once averaged):
        the evidence dict of the steady test, whose ``verdict`` says whether it is confirmed."""
        t = np.asarray(times, dtype=float)
        u = np.asarray(mean_velocity, dtype=float)
        k = np.asarray(kinetic_energy, dtype=float)
        kstar = k / (max(int(n_particles), 1) * self.energy_scale)
        i0 = int(np.searchsorted(t, start - 1e-12))
        st = self._steady(t, u, k, kstar, n_particles, float(t[-1] - t[i0]), layers, start=i0)
        return strict(st)

    def _steady(self, t, u, k, kstar, n_particles, span, layers, start: int | None = None) -> dict:
        st: dict = {"window_min": self.window, "covered": span >= self.window * (1 - 1e-12)}
        i0 = stationary_start(u) if start is None else start
        t0 = float(t[i0])
        if start is None and float(t[-1]) - t0 < self.window * (1 - 1e-12):
            i0 = int(np.searchsorted(t, t[-1] - self.window * (1 + 1e-12)))
            i0 = max(i0, 0)
            t0 = float(t[i0])
        w = slice(i0, None)
        tw = t[w]
        st.update({"from": t0, "window": float(t[-1] - t0), "n": int(tw.size)})
        ok = bool(st["covered"] and tw.size >= self.min_samples)
        u_scale = max(abs(float(np.mean(u[w]))), 1e-2 * self.velocity_scale)
        k_scale = max(float(np.mean(k[w])), self.arrest_energy * max(int(n_particles), 1) * self.energy_scale)
        tests: dict = {}
        g_sin = self.driving_acceleration
        # the tests in order, each (name, series, tolerance); the first that fails ends the look (its verdict
        # cannot be steady), the others are listed as not tested; the acceleration and the velocity drift share
        # U's fit
        jobs: list[tuple[str, np.ndarray, float]] = []
        if ok:
            width = float(tw[-1] - tw[0])
            uw = u[w]
            if g_sin is not None:
                jobs.append(("acceleration", uw, self.acceleration_tol * g_sin * width))
            jobs.append(("velocity", uw, self.rel_tol * u_scale))
            jobs.append(("kinetic_energy", k[w], self.rel_tol_energy * k_scale))
            if layers is not None:
                for name, tol in (("velocity", self.rel_tol * u_scale), ("solids_fraction", self.phi_tol)):
                    arr = layers.get(name)
                    if arr is None:
                        continue
                    arr = np.asarray(arr, dtype=float)[w]
                    jobs.extend((f"layer_{name}_{j + 1}", arr[:, j], tol) for j in range(arr.shape[1]))
        u_trend = None  # U's fit, shared by the acceleration and the velocity drift
        skipped: list[str] = []
        failed = False
        for name, series, tol in jobs:
            if failed:
                skipped.append(name)
                continue
            shares_u = name in ("acceleration", "velocity")
            e = equivalence(tw, series, tol, self.alpha, fitted_trend=u_trend if shares_u else None)
            if shares_u:
                u_trend = e["trend"]
            if name == "acceleration":
                e.update(acceleration=e["drift"] / width if width > 0 else math.nan,
                         acceleration_bound=e["bound"] / width if width > 0 else math.nan,
                         acceleration_tolerance=self.acceleration_tol * g_sin)
            e["relative_bound"] = e["bound"] / e["tolerance"] if e["tolerance"] > 0 else math.inf
            e["enough_samples"] = bool(e["measured"] and e["n_eff"] >= self.min_eff)
            tests[name] = e
            failed = not (e["equivalent"] and e["enough_samples"])
        for e in tests.values():
            e.pop("trend", None)
        st["not_tested"] = skipped
        st["tests"] = tests
        passed = bool(ok and tests and all(e["equivalent"] and e["enough_samples"] for e in tests.values()))
        # the relaxation still to come at the window's start, from a fit over the whole run, within the
        # drift tolerance at its upper bound (the window's drift alone misses a relaxation slower than it)
        if passed:
            # one fit for the bound at t_0 and at every later sample (the window's next possible starts)
            rel = relaxation_bound(t, u, t[i0:], self.alpha)
            later = rel.pop("bounds")
            rel.update(tolerance=self.rel_tol * u_scale,
                       passed=bool(rel["bound"] <= self.rel_tol * u_scale and not rel["slower_than_run"]))
            st["relaxation"] = rel
            passed = rel["passed"]
            if not passed and start is None and not rel["slower_than_run"]:
                # the window starts where the relaxation still to come is within the tolerance, if that
                # leaves it at least half the run and run.steady_window long: tested again from there
                ok_at = np.nonzero(later <= self.rel_tol * u_scale)[0]
                i1 = i0 + int(ok_at[0]) if ok_at.size else t.size
                if i1 < t.size and t[i1] <= 0.5 * (t[0] + t[-1]) and t[-1] - t[i1] >= self.window * (1 - 1e-12):
                    return self._steady(t, u, k, kstar, n_particles, float(t[-1] - t[i1]), layers, start=i1)
        if tests:
            worst = max(tests, key=lambda name: tests[name]["relative_bound"]
                        if math.isfinite(tests[name]["relative_bound"]) else math.inf)
            st["limiting"] = worst
            st["n_eff"] = min(e["n_eff"] for e in tests.values())
            # a correlation time appears as a value only where measured, else as its bound
            u_test = tests.get("velocity", tests.get("acceleration", next(iter(tests.values()))))
            st["correlation_time"] = u_test["correlation_time"]
            st["correlation_time_bound"] = u_test["correlation_time_bound"]
            # the slowest tested series sets how long an average over the steady state must run (runner);
            # None while any tested series has not measured its correlation
            slow = {name: e["correlation_time"] for name, e in tests.items()}
            st["slowest"] = max(tests, key=lambda name: slow[name] if slow[name] is not None else math.inf)
            st["slowest_correlation_time"] = slow[st["slowest"]]
        moving = bool(kstar[w].min() >= self.arrest_energy) if tw.size else False
        possible = self.expected_acceleration() is None
        st.update(moving=moving, possible=possible, verdict=bool(passed and moving and possible))
        return st
