"""Silbert et al. (2001, 2003) and Pouliquen (1999) as code: each claim, its test, the published value beside
the measured one, and the verdict (holds / does not hold / inconclusive / not tested, from 95 % intervals:
:mod:`chuteflow.reproduce.evidence`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy import stats

from ...errors import ChuteflowError
from ...measure.rheology import Fit, fit_curve
from ..evidence import FAILS, HOLDS, INCONCLUSIVE, UNTESTED, order, place, robust, share
from ..walton1993.claims import Outcome, _g, _iv, spearman
from ..walton1993.table import _num
from .hstop import bracket, fit_flow_rule, fit_hstop, fit_hstop_fixed, h_stop

#: the exponent of Bagnold's profile and velocity scaling, and the tolerance a measured one must lie within
BAGNOLD, EXPONENT_TOL = 1.5, 0.25
#: the largest change of the solids fraction across the bulk that counts as "independent of depth"
PHI_DRIFT_TOL = 0.02
#: Pouliquen's (1999) flow-rule constant for glass beads (experiment), and Jop et al.'s (2006) mu(I)
POULIQUEN_BETA = 0.136
JOP = {"mu_s": math.tan(math.radians(20.9)), "mu_2": math.tan(math.radians(32.76)), "I_0": 0.279}


@dataclass(frozen=True)
class Claim:
    """A published statement, its source, how it is tested here, the test, and the published value."""

    id: str
    paper: str
    source: str
    test: str
    evaluate: Callable[[pd.DataFrame], Outcome]
    published: str


def _flows(t: pd.DataFrame) -> pd.DataFrame:
    return t[t["kind"] == "flow"] if "kind" in t.columns else t.iloc[0:0]


def _steady(t: pd.DataFrame) -> pd.DataFrame:
    f = _flows(t)
    return f[f["regime"] == "steady"]


def _label(r) -> str:
    return f"N={_g(r.N)} {_g(r.angle)} deg"


def _pending(t: pd.DataFrame, what: str) -> Outcome:
    f = _flows(t)
    n = len(f)
    if not n:
        return Outcome(UNTESTED, "no case")
    regimes = ", ".join(f"{k} {v}" for k, v in f["regime"].value_counts().items())
    return Outcome(INCONCLUSIVE, f"no steady flow to measure {what} ({regimes})")


def c_steady_range(t: pd.DataFrame) -> Outcome:
    f = _flows(t)
    f = f[(f["angle"] > 19.5) & (f["angle"] < 26.0)]
    if not len(f):
        return Outcome(UNTESTED, "no flow between 19.5 and 26 deg")
    res = [True if r == "steady" else False if r in ("accelerating", "arrested") else None for r in f["regime"]]
    verdict, *_ = share(res, 1.0)
    return Outcome(verdict, "; ".join(f"{_label(r)}: {r.regime}" for r in f.itertuples()))


def c_bagnold_profile(t: pd.DataFrame) -> Outcome:
    s = _steady(t)
    if not len(s):
        return _pending(t, "a profile")
    res = [robust(bool(r.chi2_bagnold < r.chi2_linear), r.bagnold_blocks)
           if math.isfinite(_num(getattr(r, "chi2_linear", math.nan))) else None for r in s.itertuples()]
    verdict, *_ = share(res, 0.75)
    return Outcome(verdict, "; ".join(
        f"{_label(r)}: chi2 Bagnold/linear {_g(_num(getattr(r, 'chi2_ratio', math.nan)))}, Bagnold better in "
        f"{_g(100 * _num(getattr(r, 'bagnold_blocks', math.nan)))} % of blocks" for r in s.itertuples()))


def _inside(s: pd.DataFrame, name: str, low: float, high: float) -> str:
    """Verdict on ">= 75 % of the steady flows have the 95 % block interval of ``name`` inside [low, high]"
    (a case whose interval lies wholly outside counts against, one that straddles a bound is unresolved)."""
    res = []
    for r in s.itertuples():
        p = place(_num(getattr(r, f"{name}_lo", math.nan)), _num(getattr(r, f"{name}_hi", math.nan)), low, high)
        res.append(True if p > 0 else False if p < 0 else None)
    return share(res, 0.75)[0]


def c_exponent(t: pd.DataFrame) -> Outcome:
    s = _steady(t)
    if not len(s):
        return _pending(t, "a profile")
    return Outcome(_inside(s, "alpha", BAGNOLD - EXPONENT_TOL, BAGNOLD + EXPONENT_TOL),
                   "; ".join(f"{_label(r)}: alpha = {_iv(r, 'alpha')}" for r in s.itertuples()))


def c_phi_depth(t: pd.DataFrame) -> Outcome:
    s = _steady(t)
    if not len(s):
        return _pending(t, "a profile")
    return Outcome(_inside(s, "phi_drift", -PHI_DRIFT_TOL, PHI_DRIFT_TOL),
                   "; ".join(f"{_label(r)}: change across the bulk {_iv(r, 'phi_drift')} (phi = "
                             f"{_iv(r, 'phi_bulk')})" for r in s.itertuples()))


def _series(t: pd.DataFrame, fixed: str, varied: str, by: str) -> pd.DataFrame:
    """The steady flows at the value of ``fixed`` with the most distinct values of ``varied`` (more than
    one), sorted by ``by``."""
    s = _steady(t)
    counts = s.groupby(fixed)[varied].nunique()
    counts = counts[counts > 1]
    if not len(counts):
        return s.iloc[0:0]
    return s[s[fixed] == counts.idxmax()].sort_values(by)


def angle_series(t: pd.DataFrame) -> pd.DataFrame:
    """The steady flows of the height with the most angles (more than one), by angle."""
    return _series(t, "N", "angle", "angle")


def height_series(t: pd.DataFrame) -> pd.DataFrame:
    """The steady flows of the angle with the most heights (more than one), by height."""
    return _series(t, "angle", "N", "h")


def c_phi_angle(t: pd.DataFrame) -> Outcome:
    a = angle_series(t)
    a = a[np.isfinite(a["phi_bulk"].astype(float))] if "phi_bulk" in a.columns else a.iloc[0:0]
    if len(a) < 2:
        return _pending(t, "phi against the angle") if not len(_steady(t)) else \
            Outcome(INCONCLUSIVE, f"{len(a)} steady flow(s) of one height with a bulk: need 2 angles")
    lo, hi = a.iloc[0], a.iloc[-1]
    o = order(lo.phi_bulk_lo, lo.phi_bulk_hi, hi.phi_bulk_lo, hi.phi_bulk_hi)
    rho = spearman(a["angle"], a["phi_bulk"])
    verdict = HOLDS if o > 0 and (len(a) < 3 or rho <= -0.8) else FAILS if o < 0 else INCONCLUSIVE
    return Outcome(verdict, f"N={_g(lo.N)}: " + "; ".join(f"{_g(r.angle)} deg: {_iv(r, 'phi_bulk')}"
                                                          for r in a.itertuples()) + f"; Spearman {_g(rho)}")


def theta_r_bagnold(t: pd.DataFrame) -> Fit:
    """The angle of repose where the Bagnold coefficient vanishes (Silbert et al. 2001, sec. III and Fig. 18:
    A_Bag falls continuously to 0 at theta_r [secondary]): the line A(theta) = slope (theta - theta_r) (deg,
    A in sqrt(g d) / d^(3/2)) through every steady flow's bulk A (Bagnold's form fitted to its profile; at
    one angle A does not depend on the height), weighted by its 95 % block interval; bootstrap intervals
    (``fit_curve``).  Raises ChuteflowError with fewer than three flows or two angles."""
    s = _steady(t)
    if "A" in s.columns:
        ok = np.isfinite(s["A"].astype(float)) & np.isfinite(s["A_lo"].astype(float)) & \
            np.isfinite(s["A_hi"].astype(float))
        s = s[ok]
    else:
        s = s.iloc[0:0]
    if s["angle"].nunique() < 2:
        raise ChuteflowError(f"theta_r from the Bagnold coefficient: steady flows at {s['angle'].nunique()} "
                             "angle(s); need 2 or more")
    x, y = s["angle"].to_numpy(float), s["A"].to_numpy(float)
    se = (s["A_hi"].to_numpy(float) - s["A_lo"].to_numpy(float)) / (2 * 1.96)
    slope0 = max(float(np.polyfit(x, y, 1)[0]), 1e-6)
    p0 = (float(np.clip(x.min() - y[np.argmin(x)] / slope0, 1.0, 89.0)), slope0)
    return fit_curve(lambda th, tr, b: b * (th - tr), x, y, se, p0, ("theta_r", "slope"), ([0.0, 0.0],
                                                                                          [90.0, np.inf]),
                     what="theta_r from the Bagnold coefficient: {n} steady flows for {p} parameters")


def power_fit(x, y, y_lo, y_hi) -> Fit:
    """Weighted fit of y = c x^p (weights from the 95 % intervals of y)."""
    x, y, lo, hi = (np.asarray(v, dtype=float) for v in (x, y, y_lo, y_hi))
    se = (hi - lo) / (2 * 1.96)
    p0 = (float(y[0] / x[0] ** 1.5), 1.5)
    return fit_curve(lambda xx, c, p: c * xx**p, x, y, se, p0, ("c", "p"), ([0.0, -10.0], [np.inf, 10.0]),
                     what="power-law fit: {n} flows for {p} parameters")


def c_velocity_height(t: pd.DataFrame) -> Outcome:
    s = height_series(t)
    s = s[np.isfinite(s["u_lo"].astype(float)) & np.isfinite(s["h"].astype(float))]
    if len(s) < 3:
        return _pending(t, "u(h)") if not len(_steady(t)) else \
            Outcome(INCONCLUSIVE, f"{len(s)} steady flow(s) at one angle: need 3 heights for an exponent")
    fit = power_fit(s["h"], s["u"], s["u_lo"], s["u_hi"])
    p, lo, hi = fit.values[1], fit.low[1], fit.high[1]
    pl = place(lo, hi, BAGNOLD - EXPONENT_TOL, BAGNOLD + EXPONENT_TOL)
    verdict = HOLDS if pl > 0 else FAILS if pl < 0 else INCONCLUSIVE
    return Outcome(verdict, f"{_g(s.iloc[0].angle)} deg, h = " + ", ".join(_g(h) for h in s["h"]) +
                   f" d: u ~ h^p, p = {_g(p)} [{_g(lo)}, {_g(hi)}] (reduced chi2 {_g(fit.chi2_reduced)})")


def replicate_scatter(s: pd.DataFrame) -> tuple[float, int]:
    """The pooled standard deviation (deg) of the stop angles of repeated tilt runs of one N (different
    seeds), and its degrees of freedom (0, with nan, when no N was repeated)."""
    ss, dof = 0.0, 0
    for _, g in s.groupby("N"):
        if len(g) >= 2:
            x = g["theta_stop"].astype(float).to_numpy()
            ss += float(((x - x.mean()) ** 2).sum())
            dof += len(x) - 1
    return (math.sqrt(ss / dof) if dof else math.nan), dof


def stops(t: pd.DataFrame) -> pd.DataFrame:
    """The tilt runs that stopped, with a deposit height; ``theta_stop_se`` is each run's resolution, raised to
    the replicates' pooled scatter (:func:`replicate_scatter`) where the study repeated heights."""
    if "kind" not in t.columns:
        return t.iloc[0:0]
    s = t[(t["kind"] == "stop")]
    s = s[np.isfinite(s["theta_stop"].astype(float)) & np.isfinite(s["h_stop"].astype(float))].copy()
    sd, dof = replicate_scatter(s)
    if dof:
        s["theta_stop_se"] = np.maximum(s["theta_stop_se"].astype(float), sd)
    return s


def hstop_fit(t: pd.DataFrame) -> Fit:
    s = stops(t)
    return fit_hstop(s["h_stop"], s["theta_stop"], s["theta_stop_se"])


def c_hstop(t: pd.DataFrame) -> Outcome:
    s = stops(t)
    runs = t[t["kind"] == "stop"] if "kind" in t.columns else t.iloc[0:0]
    if not len(runs):
        return Outcome(UNTESTED, "no tilt run")
    pts = "; ".join(f"h = {_g(r.h_stop)} d stopped at {_g(r.theta_stop)} +- {_g(r.theta_stop_se)} deg"
                    for r in s.sort_values("h_stop").itertuples())
    try:
        fit = hstop_fit(t)
    except (ChuteflowError, RuntimeError, ValueError) as exc:
        return Outcome(INCONCLUSIVE, f"{pts}; no fit: {exc}")
    dof = fit.points - 3
    p = float(stats.chi2.sf(fit.chi2_reduced * dof, dof))
    sd, rep = replicate_scatter(s)
    # the test's weights are only as good as the stop angles' uncertainty: without repeated heights that is
    # the ramp's resolution alone, which says nothing of how two realisations differ, so no verdict
    verdict = INCONCLUSIVE if fit.at_bound or not rep else HOLDS if p >= 0.05 else FAILS
    scatter = f"; replicates' scatter {_g(sd)} deg ({rep} dof)" if rep else \
        "; no height repeated with another seed: the stop angles' scatter is unmeasured, so no verdict"
    return Outcome(verdict, f"{pts}{scatter}; fit: " + ", ".join(
        f"{n} = {_g(v)} [{_g(lo)}, {_g(hi)}]" for n, v, lo, hi in zip(fit.names, fit.values, fit.low, fit.high,
                                                                      strict=True))
        + f"; reduced chi2 {_g(fit.chi2_reduced)} ({dof} dof, p = {_g(p)})"
        + (f"; at a bound: {', '.join(fit.at_bound)}" if fit.at_bound else ""))


#: a deposit's height per sphere per d^2 (d) where no held layer has stopped yet: pi / 6 / phi at phi = 0.6
HEIGHT_PER_N = math.pi / 6 / 0.6
#: realisations (seeds) each height of a fixed-angle series needs for its bracket to count
HOLD_SEEDS = 2
#: angles with a closed bracket the fixed-angle fit needs for a verdict
HOLD_ANGLES = 5


def holds(t: pd.DataFrame) -> pd.DataFrame:
    """The fixed-angle h_stop runs (kind "hold")."""
    return t[t["kind"] == "hold"] if "kind" in t.columns else t.iloc[0:0]


def _hold_word(outcome, why) -> str:
    if not isinstance(outcome, str):
        return "undecided"
    return "moving at t_max" if why == "moving at t_max" else outcome


def brackets(t: pd.DataFrame) -> pd.DataFrame:
    """Per angle of the fixed-angle runs: h_stop's bracket (``hstop.bracket``) in d, the layers' heights
    being N times the deposits' measured height per sphere per d^2 (the median over the stopped layers;
    :data:`HEIGHT_PER_N` before any stopped), with the runs stopped, flowed and undecided, and the fewest
    seeds of a height; ``moving``: the layers that flowed by running to t_max unarrested (``table.hold_outcome``)."""
    hd = holds(t)
    if not len(hd):
        return pd.DataFrame(columns=["angle", "h_low", "h_high", "stopped", "flowed", "moving", "undecided", "seeds"])
    done = hd[hd["outcome"] == "stopped"]
    ratio = (done["h_final"].astype(float) / done["N"].astype(float))
    ratio = ratio[np.isfinite(ratio) & (ratio > 0)]
    per_n = float(ratio.median()) if len(ratio) else HEIGHT_PER_N
    rows = []
    for angle, g in hd.groupby("angle"):
        outcome = [o if isinstance(o, str) else None for o in g["outcome"]]
        lo, hi = bracket(g["N"].astype(float) * per_n, outcome)
        why = g["hold_verdict"] if "hold_verdict" in g.columns else g["outcome"]
        rows.append({"angle": float(angle), "h_low": lo, "h_high": hi, "height_per_n": per_n,
                     "stopped": sum(o == "stopped" for o in outcome), "flowed": sum(o == "flowed" for o in outcome),
                     "moving": int((why == "moving at t_max").sum()),
                     "undecided": sum(o is None for o in outcome), "seeds": int(g.groupby("N").size().min()),
                     "heights": ", ".join(f"{n:g}: " + "/".join(_hold_word(o, w) for o, w in
                                                                zip(gg["outcome"], why.loc[gg.index], strict=True))
                                          for n, gg in g.sort_values("N").groupby("N"))})
    return pd.DataFrame(rows).sort_values("angle")


def hstop_fixed_fit(t: pd.DataFrame) -> Fit:
    b = brackets(t)
    return fit_hstop_fixed(b["angle"], b["h_low"], b["h_high"])


def c_hstop_fixed(t: pd.DataFrame) -> Outcome:
    """Pouliquen's form through the fixed-angle brackets, and the tilt protocol's fit beside."""
    b = brackets(t)
    if not len(b):
        return Outcome(UNTESTED, "no fixed-angle run")
    closed = b[(b["h_low"] > 0) & np.isfinite(b["h_high"].astype(float))]
    pts = "; ".join(f"{_g(r.angle)} deg: h_stop in ({_g(r.h_low)}, {_g(r.h_high)}] d ({r.heights})"
                    for r in b.itertuples())
    try:
        fit = fit_hstop_fixed(closed["angle"], closed["h_low"], closed["h_high"])
    except (ChuteflowError, RuntimeError, ValueError) as exc:
        return Outcome(INCONCLUSIVE, f"{pts}; no fit: {exc}")
    dof = fit.points - 3
    p = float(stats.chi2.sf(fit.chi2_reduced * dof, dof))
    enough = len(closed) >= HOLD_ANGLES and int(closed["seeds"].min()) >= HOLD_SEEDS and not (
        closed["undecided"] > 0).any()
    verdict = INCONCLUSIVE if fit.at_bound or not enough else HOLDS if p >= 0.05 else FAILS
    text = f"{pts}; fit: " + ", ".join(f"{n} = {_g(v)} [{_g(lo)}, {_g(hi)}]" for n, v, lo, hi in
                                       zip(fit.names, fit.values, fit.low, fit.high, strict=True)) + \
        f"; reduced chi2 {_g(fit.chi2_reduced)} ({dof} dof, p = {_g(p)})"
    try:
        tilt = hstop_fit(t)
        text += "; the tilt ramp's fit: " + ", ".join(
            f"{n} = {_g(v)} [{_g(lo)}, {_g(hi)}]" for n, v, lo, hi in zip(tilt.names, tilt.values, tilt.low,
                                                                         tilt.high, strict=True)) + \
            " (h_stop at each angle from it: " + ", ".join(
                f"{_g(a)} deg {_g(float(h_stop(a, *tilt.values)))} d" for a in b["angle"]) + ")"
    except (ChuteflowError, RuntimeError, ValueError, KeyError):
        pass  # no tilt runs, or too few stopped
    note = "" if enough else (f"needs >= {HOLD_ANGLES} angles bracketed on both sides, each height with >= "
                              f"{HOLD_SEEDS} seeds, none undecided")
    return Outcome(verdict, text, note)


#: the measures the cell check compares between the two cells
CELL_MEASURES = (("phi_bulk", "bulk phi"), ("alpha", "profile exponent alpha"), ("u_h32", "u / h^(3/2)"))


def c_cell_size(t: pd.DataFrame) -> Outcome:
    """The flows run in both cells (kind "check" beside "flow" at the same N and angle): bulk phi, the free
    profile exponent and u / h^(3/2) (95 % intervals; the last from u's interval at the measured h) agree,
    no pair resolved apart (holds); one resolved apart: does not hold (Holm over the comparisons is not
    needed: a single resolved difference at 95 % names the cell a dependence)."""
    if "kind" not in t.columns or not (t["kind"] == "check").any():
        return Outcome(UNTESTED, "no flow run in a second cell")
    s = t[t["regime"] == "steady"].copy()
    h = s["h"].astype(float)
    for suffix in ("", "_lo", "_hi"):
        s[f"u_h32{suffix}"] = s[f"u{suffix}"].astype(float) / h ** 1.5
    checks = s[s["kind"] == "check"]
    parts, votes = [], []
    for r in t[t["kind"] == "check"].itertuples():
        mate = s[(s["kind"] == "flow") & np.isclose(s["N"].astype(float), r.N) & np.isclose(s["angle"].astype(float),
                                                                                            r.angle)]
        mine = checks[checks["case"] == r.case]
        if not len(mate) or not len(mine):
            parts.append(f"{_label(r)}: {r.regime} in {r.cell} d, " + (f"{mate.iloc[0].regime} in the study's cell"
                                                                      if len(mate) else "no steady twin"))
            votes.append(0)
            continue
        a, b = next(mine.itertuples()), next(mate.itertuples())
        one = []
        for name, what in CELL_MEASURES:
            o = order(*(float(getattr(a, f"{name}{x}", math.nan)) for x in ("_lo", "_hi")),
                      *(float(getattr(b, f"{name}{x}", math.nan)) for x in ("_lo", "_hi")))
            lo_a, hi_a = _num(getattr(a, f"{name}_lo", math.nan)), _num(getattr(a, f"{name}_hi", math.nan))
            known = math.isfinite(lo_a) and math.isfinite(hi_a)
            votes.append(-1 if o != 0 else 1 if known else 0)
            one.append(f"{what} {_iv(a, name)} vs {_iv(b, name)}")
        parts.append(f"{_label(r)}: {a.cell} d against {b.cell} d: " + ", ".join(one))
    verdict = FAILS if any(v == -1 for v in votes) else HOLDS if votes and all(v == 1 for v in votes) \
        else INCONCLUSIVE
    return Outcome(verdict, "; ".join(parts))


def c_flow_rule(t: pd.DataFrame) -> Outcome:
    s = _steady(t)
    if not len(s):
        return _pending(t, "the flow rule")
    fixed = True
    try:  # h_stop from the fixed-angle brackets where they give a fit, else from the tilt ramp
        fit = hstop_fixed_fit(t)
    except (ChuteflowError, RuntimeError, ValueError):
        fixed = False
        try:
            fit = hstop_fit(t)
        except (ChuteflowError, RuntimeError, ValueError) as exc:
            return Outcome(INCONCLUSIVE, f"no h_stop fit: {exc}")
    try:
        res = fit_flow_rule(s["h"], s["u"], s["u_lo"], s["u_hi"], s["angle"], fit)
    except ChuteflowError as exc:
        return Outcome(INCONCLUSIVE, str(exc))
    b, blo, bhi = res["beta"], res["beta_low"], res["beta_high"]
    per = []
    for r in s.itertuples():
        hs = float(h_stop(r.angle, *fit.values))
        if not math.isfinite(hs):
            continue
        one = fit_flow_rule([r.h], [r.u], [r.u_lo], [r.u_hi], [r.angle], fit, min_points=1)
        per.append((r, one))
    apart = [order(o["beta_low"], o["beta_high"], blo, bhi) != 0 for _, o in per]
    tight = math.isfinite(blo) and (bhi - blo) <= 0.5 * abs(b)
    if len(per) >= 3 and not any(apart) and tight:
        verdict = HOLDS
    elif per and sum(apart) >= 0.25 * len(per):
        verdict = FAILS
    else:
        verdict = INCONCLUSIVE
    return Outcome(verdict, f"beta = {_g(b)} [{_g(blo)}, {_g(bhi)}] over {res['points']} flows (h_stop from "
                   f"the {'fixed-angle runs' if fixed else 'tilt ramp'}); per flow: " +
                   "; ".join(f"{_label(r)}: h/h_stop = {_g(r.h / float(h_stop(r.angle, *fit.values)))}, "
                             f"beta {_g(o['beta'])} [{_g(o['beta_low'])}, {_g(o['beta_high'])}]"
                             for r, o in per))


CLAIMS: tuple[Claim, ...] = (
    Claim("steady_range", "Steady flows exist between the angle of repose and a maximum angle",
          "Silbert et al. 2001, sec. III; 2003, phase diagram",
          "every flow case between 19.5 and 26 deg reaches a confirmed steady state (the regime detector's "
          "TOST equivalence tests); one that accelerates or arrests refutes it", c_steady_range,
          "steady for 19.5 deg < theta < 26 deg (h = 40 d)"),
    Claim("bagnold_profile", "The bulk velocity profile is Bagnold's, v ~ h^(3/2) - (h - z)^(3/2), not linear",
          "Silbert et al. 2001, eq. 9 and Fig. 4",
          "the two-parameter Bagnold form fits the bulk v_x (0.5 d slabs, 2 d from the base and the surface) with "
          "a smaller weighted residual than a straight line, in the average and in >= 75 % of the blocks, in "
          ">= 75 % of the steady flows", c_bagnold_profile, "Bagnold (3/2 power) in the bulk"),
    Claim("exponent", "A free power-law fit of the bulk profile gives the exponent 3/2",
          "Silbert et al. 2001, sec. III.B",
          f"alpha of v_b + A (h^alpha - (h - z)^alpha), 95 % block interval inside 3/2 +- {EXPONENT_TOL:g}, "
          "in >= 75 % of the steady flows", c_exponent, "alpha = 3/2"),
    Claim("phi_depth", "The solids fraction is independent of depth in the bulk",
          "Silbert et al. 2001, sec. III.A and Fig. 3",
          f"the change of phi across the bulk (a line through the 1 d slabs), 95 % block interval inside "
          f"+-{PHI_DRIFT_TOL:g}, in >= 75 % of the steady flows", c_phi_depth, "constant phi in the bulk"),
    Claim("phi_angle", "The bulk solids fraction decreases as the angle increases",
          "Silbert et al. 2001, sec. III.A",
          "bulk phi at the lowest angle of the angle series exceeds that at the highest (disjoint 95 % "
          "intervals), Spearman's rank correlation over the series <= -0.8", c_phi_angle,
          "phi decreasing with theta"),
    Claim("velocity_height", "At a fixed angle the flow velocity scales as h^(3/2) (Bagnold scaling)",
          "Silbert et al. 2001, eq. 10; 2003, regime (i)",
          f"weighted fit u = c h^p of the mean velocities of the height series (their 95 % intervals as "
          f"weights): the 95 % interval of p inside 3/2 +- {EXPONENT_TOL:g}", c_velocity_height, "p = 3/2"),
    Claim("hstop", "h_stop(theta) follows Pouliquen's form tan theta = tan theta_1 + (tan theta_2 - tan theta_1) "
          "/ (1 + h_stop / (A d))", "Silbert et al. 2003, sec. III; Pouliquen 1999, eq. 2",
          "weighted fit to the tilt runs' (deposit height, stop angle); holds when its chi-square (the stop "
          "angles' uncertainty: half the ramp over the confirming hold) has p >= 0.05 and no parameter sits "
          "on a bound, fails when p < 0.05", c_hstop,
          "the form fits Silbert et al.'s h_stop; theta_1 ~ 20 deg there"),
    Claim("hstop_fixed", "h_stop(theta) measured at fixed angles follows Pouliquen's form h_stop = A d "
          "(tan theta_2 - tan theta) / (tan theta - tan theta_1)", "Silbert et al. 2003, sec. III; Pouliquen "
          "1999, eq. 2; MercuryDPM's SilbertHstop driver (the protocol)",
          f"layers of several heights held at >= {HOLD_ANGLES} angles, each started flowing and run until "
          "steady (flowed) or arrested (stopped), at most t_max = 500 sqrt(d/g); a layer still moving at t_max "
          "flowed (MercuryDPM's SilbertHstop convention: it did not subside within t_max; counted and named "
          "'moving at t_max'); h_stop bracketed at each angle between the highest layer that "
          f"stopped and the lowest from which all flowed ({HOLD_SEEDS} seeds per height); the fit through the "
          "brackets' midpoints (uncertainty: a uniform distribution over the bracket) holds when its chi-square "
          "has p >= 0.05 and no parameter sits on a bound, fails when p < 0.05", c_hstop_fixed,
          "the form fits Silbert et al.'s h_stop; theta_1 ~ 20 deg there"),
    Claim("cell_size", "The results do not depend on the periodic cell's size (ours 10 d x 10 d, the paper's "
          "20 d x 10 d)", "Silbert et al. 2001, sec. II (the cell) [secondary]",
          "the flows of the cell check, steady in both cells: bulk phi, the free profile exponent alpha and u / "
          "h^(3/2), none with disjoint 95 % intervals between the cells (holds); one disjoint: does not hold",
          c_cell_size, "20 d x 10 d cell"),
    Claim("flow_rule", "Steady flows follow Pouliquen's flow rule u / sqrt(g h) = beta h / h_stop(theta)",
          "Silbert et al. 2003, sec. IV; Pouliquen 1999, eq. 3",
          "beta through the origin over the steady flows (95 % interval from the velocities' intervals and the "
          "h_stop fit's bootstrap refits; h_stop from the fixed-angle brackets where they give a fit, else from "
          "the tilt ramp); holds when >= 3 flows' own beta intervals all overlap the common one and "
          "it is within +-25 % of beta; fails when >= 25 % of the flows are apart from it", c_flow_rule,
          f"beta = {POULIQUEN_BETA:g} (glass beads, Pouliquen 1999)"),
)


#: the kinds of case a claim rests on (the others: the flows)
RESTS_ON = {"hstop": ("stop",), "hstop_fixed": ("hold", "stop"), "flow_rule": ("flow", "stop", "hold"),
            "cell_size": ("flow", "check")}


def evaluate_claims(t: pd.DataFrame) -> list[tuple[Claim, Outcome]]:
    """Every claim's outcome on the study table ``t``.  While cases a claim rests on are still to run (a
    partial report, ``--report-only``), a verdict of holds or does not hold on the finished ones is
    inconclusive: the rest could change it ("a fraction of the flows" counts the flows not yet run too)."""
    out = []
    for c in CLAIMS:
        o = c.evaluate(t)
        if o.verdict in (HOLDS, FAILS) and {"kind", "status"} <= set(t.columns):
            waiting = int((t["kind"].isin(RESTS_ON.get(c.id, ("flow",))) & (t["status"] == "pending")).sum())
            if waiting:
                o = Outcome(INCONCLUSIVE, f"{o.measured}; {waiting} of its cases still to run ({o.verdict} on "
                                          "those finished)", o.note)
        out.append((c, o))
    return out
