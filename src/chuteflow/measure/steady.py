"""Steady-state detection and the regime verdict of a chute run, from its time series.

Trend test (``trend``): ordinary least squares y = a + b t over a window, with the standard error of b
corrected for the serial correlation of the residuals by the effective sample size of an AR(1) process,

    n_eff = n (1 - rho_1) / (1 + rho_1),   s_e^2 = sum e^2 / (n_eff - 2),
    se(b) = s_e / sqrt(sum (t - t_mean)^2),

and t = b / se(b) against Student's t with n_eff - 2 degrees of freedom (Santer et al., J. Geophys. Res.
105, 7337 (2000), eqs. 3-6; Bretherton et al., J. Climate 12, 1990 (1999)); rho_1 is the lag-1
autocorrelation of the residuals (taken as 0 when negative).

Verdicts (``RegimeDetector``), checked in this order on the latest samples:

- ``arrested``: over the trailing early window every sample has kinetic energy per sphere
  k* = K / (N m g d) < ``arrest_energy`` and it keeps decreasing: ln K has a significantly negative
  slope (one-sided p < alpha) or k* has fallen below arrest_energy * 1e-3 (at rest).
- ``accelerating``: over each of the last two consecutive early windows the mean velocity U has a
  significantly positive slope (one-sided p < alpha), the later slope is at least ``persistence`` times
  the earlier one (the growth does not die away: a relaxation U_inf - A exp(-t/tau) gives the ratio
  exp(-early_window/tau), a constant acceleration 1), and U > ``speed_factor`` * max(|U_0|, sqrt(g d))
  (far above the initial speed; waived on a flat base with friction mu < tan(theta), where no steady
  state exists).  With a flat base of friction mu < tan(theta) the evidence includes
  g (sin theta - mu cos theta), the acceleration of a sliding bed and a lower bound of the time-averaged
  acceleration of any bed on that base (``timeseries.sliding_acceleration``), and the measured ratio
  to it (>= 1 on average).
- ``steady``: over the trailing full ``window`` (the series must span it), neither U nor the kinetic
  energy K has a significant slope (two-sided p >= alpha), and both the fitted change across the window
  and the largest deviation of the means of its ``blocks`` (4) equal parts from the window mean (this
  catches a dip or a bump, to which a straight-line fit is blind) are below ``rel_tol`` of the window
  mean for U and below ``rel_tol_energy`` (default 2 rel_tol, as K ~ U^2) for K; each needs at least
  ``min_eff`` effective samples (so the window should span several correlation times, reported in the
  evidence); K must be above the arrest level; and with a flat base of friction mu < tan(theta) (when
  given) steady is refused, as no steady state exists there.  ``steady_from`` is the window's start,
  ``detected_at`` its end.
- otherwise ``undecided``.

Arrested needs one early window (default window / 4), accelerating two, so a run can stop early; steady
needs a full window.
"""

from __future__ import annotations

import math

import numpy as np

from .timeseries import sliding_acceleration

REGIMES = ("steady", "accelerating", "arrested", "undecided")


# ---- Student's t without scipy ------------------------------------------------------------------------
def _betacf(a: float, b: float, x: float) -> float:
    """Continued fraction of the incomplete beta function (Numerical Recipes, 3rd ed., 6.4)."""
    tiny = 1e-300
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 - qab * x / qap
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 300):
        m2 = 2 * m
        aa = m * (b - m) * x / ((qam + m2) * (a + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c
        c = c if abs(c) > tiny else tiny
        h *= d * c
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))
        d = 1.0 + aa * d
        d = 1.0 / (d if abs(d) > tiny else tiny)
        c = 1.0 + aa / c
        c = c if abs(c) > tiny else tiny
        de = d * c
        h *= de
        if abs(de - 1.0) < 1e-15:
            break
    return h


def _betai(a: float, b: float, x: float) -> float:
    """Regularised incomplete beta I_x(a, b)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    lbt = math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) + b * math.log1p(-x)
    if x < (a + 1.0) / (a + b + 2.0):
        return math.exp(lbt) * _betacf(a, b, x) / a
    return 1.0 - math.exp(lbt) * _betacf(b, a, 1.0 - x) / b


def t_sf(t: float, dof: float) -> float:
    """P(T > t) for Student's t with ``dof`` (> 0, real) degrees of freedom."""
    if not math.isfinite(t):
        return 0.0 if t > 0 else 1.0
    tail = 0.5 * _betai(0.5 * dof, 0.5, dof / (dof + t * t))
    return tail if t > 0 else 1.0 - tail


def trend(t, y) -> dict:
    """OLS slope of y(t) with its autocorrelation-corrected significance (see module docstring).

    Returns slope, intercept, mean, se, n, rho1, n_eff, correlation_time (-dt / ln rho1 for the mean
    sample spacing dt, the AR(1) e-folding time), t_stat, p_two (two-sided), p_pos (one-sided, slope > 0),
    p_neg (one-sided, slope < 0); p values are 1 (no evidence) when n_eff <= 2.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    n = t.size
    out = dict(n=int(n), slope=math.nan, intercept=math.nan, mean=float(np.mean(y)) if n else math.nan,
               se=math.nan, rho1=math.nan, n_eff=0.0, correlation_time=math.nan, t_stat=math.nan, p_two=1.0,
               p_pos=1.0, p_neg=1.0)
    if n < 3:
        return out
    tm = t.mean()
    sxx = float(np.sum((t - tm) ** 2))
    if sxx <= 0:
        return out
    b = float(np.sum((t - tm) * (y - y.mean())) / sxx)
    a = float(y.mean() - b * tm)
    e = y - (a + b * t)
    e0 = e - e.mean()
    den = float(np.sum(e0 * e0))
    rho1 = float(np.sum(e0[1:] * e0[:-1]) / den) if den > 0 else 0.0
    rho1 = min(max(rho1, 0.0), 0.999999)
    n_eff = n * (1.0 - rho1) / (1.0 + rho1)
    spacing = float(t[-1] - t[0]) / (n - 1)
    tau = -spacing / math.log(rho1) if rho1 > 0 else 0.0
    out.update(slope=b, intercept=a, rho1=rho1, n_eff=float(n_eff), correlation_time=tau)
    if n_eff <= 2.0:
        return out
    dof = n_eff - 2.0
    se = math.sqrt(float(np.sum(e * e)) / dof / sxx)
    if se == 0.0:
        ts = math.inf if b > 0 else -math.inf if b < 0 else 0.0
    else:
        ts = b / se
    p_pos = t_sf(ts, dof) if ts != 0.0 else 0.5
    p_neg = 1.0 - p_pos
    out.update(se=se, t_stat=ts, p_pos=p_pos, p_neg=p_neg, p_two=min(1.0, 2.0 * min(p_pos, p_neg)))
    return out


# ---- the verdict ---------------------------------------------------------------------------------------
class RegimeDetector:
    """Regime verdict of a run from its series (freud-style: settings, ``compute(...)``, results).

    Parameters
    ----------
    window : trailing window (s) over which steady state is tested (e.g. 100-300 t*, t* = sqrt(d/g)).
    diameter (m), mass (kg per sphere), gravity (|g|, m/s^2): scales sqrt(g d) and m g d.
    angle (degrees), friction : the chute's inclination and the friction of a flat base plane
        (``base.friction``; leave None for a base of frozen spheres, where the bound does not hold): with
        friction < tan(angle) steady is refused and the sliding-bed bound is reported (optional).
    early_window : trailing window (s) for the accelerating/arrested tests; default window / 4.
    alpha : significance level of the trend tests.
    rel_tol, rel_tol_energy : largest fitted relative change of U, and of K (default 2 rel_tol), across
        the window that still counts as steady.
    arrest_energy : kinetic energy per sphere, in units of m g d, below which motion counts as dying out.
    blocks : number of equal parts of the window whose means are compared (steady criterion).
    speed_factor, persistence : accelerating criteria (module docstring).
    min_samples, min_eff : fewest samples, and effective samples, a window needs for any verdict.

    Results after ``compute``: ``regime`` (one of ``REGIMES``), ``steady_from`` and ``detected_at`` (s,
    steady only, else None), ``stop`` (True when accelerating or arrested: the run may end), ``evidence``
    (nested dict of plain floats/bools, None where a number is undefined: strict JSON).
    """

    def __init__(self, window: float, *, diameter: float, mass: float, gravity: float,
                 angle: float | None = None, friction: float | None = None,
                 early_window: float | None = None, alpha: float = 0.01, rel_tol: float = 0.05,
                 rel_tol_energy: float | None = None, blocks: int = 4,
                 arrest_energy: float = 1e-3, speed_factor: float = 2.0, persistence: float = 0.5,
                 min_samples: int = 10, min_eff: float = 4.0):
        if not (window > 0 and math.isfinite(window)):
            raise ValueError(f"window = {window!r}: must be a finite time > 0 (s)")
        self.window = float(window)
        self.early_window = float(early_window) if early_window is not None else 0.25 * self.window
        self.diameter, self.mass, self.gravity = float(diameter), float(mass), float(gravity)
        self.angle, self.friction = angle, friction
        self.alpha, self.rel_tol = float(alpha), float(rel_tol)
        self.rel_tol_energy = 2.0 * self.rel_tol if rel_tol_energy is None else float(rel_tol_energy)
        self.arrest_energy = float(arrest_energy)
        self.speed_factor, self.persistence = float(speed_factor), float(persistence)
        self.min_samples, self.min_eff = int(min_samples), float(min_eff)
        self.blocks = int(blocks)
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

    def expected_acceleration(self) -> float | None:
        """g (sin theta - mu cos theta) (m/s^2) when angle and friction are known and mu < tan theta."""
        if self.angle is None or self.friction is None:
            return None
        a = sliding_acceleration(self.angle, self.friction, self.gravity)
        return a if a > 0 else None

    def _tail(self, t, span):
        return t >= t[-1] - span * (1.0 + 1e-12)

    def compute(self, times, mean_velocity, kinetic_energy, n_particles: int) -> RegimeDetector:
        """Verdict on the series so far: times (s), mean down-slope velocity (m/s), total kinetic energy
        (translational + rotational, J) of the ``n_particles`` mobile spheres."""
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

        # arrested
        early = self._tail(t, self.early_window)
        kmax, kend = float(kstar[early].max()), float(kstar[-1])
        arr = {"window": self.early_window, "covered": span >= self.early_window * (1 - 1e-12),
               "n": int(early.sum()), "kstar_max": _f(kmax), "kstar_end": _f(kend),
               "threshold": self.arrest_energy}
        lt = trend(t[early], np.log(np.maximum(k[early], 1e-300)))
        arr.update(log_slope=_f(lt["slope"]), p_neg=_f(lt["p_neg"]), n_eff=_f(lt["n_eff"]))
        arr["verdict"] = bool(arr["covered"] and arr["n"] >= self.min_samples
                              and kmax < self.arrest_energy
                              and (lt["p_neg"] < self.alpha or kend < 1e-3 * self.arrest_energy))
        ev["arrested"] = arr

        # accelerating: two consecutive early windows, A then B (the latest)
        we = self.early_window
        in_b = early
        in_a = (t >= t[-1] - 2 * we * (1.0 + 1e-12)) & ~in_b
        tb = trend(t[in_b], u[in_b])
        ta = trend(t[in_a], u[in_a])
        need = self.speed_factor * max(abs(float(u[0])), self.velocity_scale)
        acc = {"window": we, "covered": span >= 2 * we * (1 - 1e-12), "n": int(in_b.sum()),
               "slope": _f(tb["slope"]), "p_pos": _f(tb["p_pos"]), "n_eff": _f(tb["n_eff"]),
               "slope_before": _f(ta["slope"]), "p_pos_before": _f(ta["p_pos"]),
               "n_eff_before": _f(ta["n_eff"]), "u_start": _f(u[0]), "u_end": _f(u[-1]),
               "speed_needed": need}
        a_exp = self.expected_acceleration()
        if a_exp is not None:
            acc["expected_sliding_acceleration"] = a_exp
            acc["acceleration_ratio"] = _f(tb["slope"] / a_exp) if np.isfinite(tb["slope"]) else None
        persists = bool(np.isfinite(ta["slope"]) and np.isfinite(tb["slope"]) and ta["slope"] > 0
                        and tb["slope"] >= self.persistence * ta["slope"])
        acc["persists"] = persists
        fast = bool(float(u[-1]) > need or a_exp is not None)
        acc["fast_enough"] = fast
        acc["verdict"] = bool(acc["covered"] and min(in_a.sum(), in_b.sum()) >= self.min_samples
                              and min(ta["n_eff"], tb["n_eff"]) >= self.min_eff
                              and max(ta["p_pos"], tb["p_pos"]) < self.alpha and persists and fast)
        ev["accelerating"] = acc

        # steady
        full = self._tail(t, self.window)
        st = {"window": self.window, "covered": span >= self.window * (1 - 1e-12), "n": int(full.sum())}
        ok = st["covered"] and st["n"] >= self.min_samples
        floors = {"velocity": 1e-2 * self.velocity_scale,
                  "kinetic_energy": self.arrest_energy * max(int(n_particles), 1) * self.energy_scale}
        tols = {"velocity": self.rel_tol, "kinetic_energy": self.rel_tol_energy}
        for name, y in (("velocity", u), ("kinetic_energy", k)):
            tr = trend(t[full], y[full])
            mean = abs(tr["mean"])
            scale = max(mean, floors[name])
            rel = abs(tr["slope"]) * self.window / scale if np.isfinite(tr["slope"]) else math.inf
            tw, yw = t[full], y[full]
            part = np.minimum(((tw - tw[0]) / max(tw[-1] - tw[0], 1e-300) * self.blocks).astype(int),
                              self.blocks - 1)
            means = [yw[part == b].mean() for b in range(self.blocks) if np.any(part == b)]
            dev = max(abs(m - tr["mean"]) for m in means) / scale if len(means) == self.blocks else math.inf
            st[name] = {"slope": _f(tr["slope"]), "p_two": _f(tr["p_two"]), "n_eff": _f(tr["n_eff"]),
                        "mean": _f(tr["mean"]), "relative_change": _f(rel), "block_deviation": _f(dev),
                        "tolerance": tols[name],
                        "correlation_time": _f(tr["correlation_time"])}
            ok = (ok and tr["n_eff"] >= self.min_eff and tr["p_two"] >= self.alpha and rel <= tols[name]
                  and dev <= tols[name])
        moving = bool(kstar[full].min() >= self.arrest_energy) if st["n"] else False
        st["moving"] = moving
        possible = self.expected_acceleration() is None
        st["possible"] = possible
        st["verdict"] = bool(ok and moving and possible)
        ev["steady"] = st

        if arr["verdict"]:
            self.regime = "arrested"
        elif acc["verdict"]:
            self.regime = "accelerating"
        elif st["verdict"]:
            self.regime = "steady"
            self.detected_at = float(t[-1])
            self.steady_from = float(t[full][0])
        ev["regime"] = self.regime
        return self

    def first_steady(self, times, mean_velocity, kinetic_energy,
                     n_particles: int) -> tuple[float, float] | None:
        """(steady_from, detected_at) of the first sample at which the series would be judged steady
        (post-processing of a whole series; a run calls ``compute`` as samples arrive), or None."""
        t = np.asarray(times, dtype=float)
        for end in range(self.min_samples, t.size + 1):
            if t[end - 1] - t[0] < self.window * (1 - 1e-12):
                continue
            self.compute(t[:end], mean_velocity[:end], kinetic_energy[:end], n_particles)
            if self.regime == "steady":
                return self.steady_from, self.detected_at
        return None


def _f(x) -> float | None:
    """A plain float for the evidence, None where not finite (so it stays strict JSON)."""
    x = float(x)
    return x if math.isfinite(x) else None
