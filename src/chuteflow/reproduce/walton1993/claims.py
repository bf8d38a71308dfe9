"""Walton (1993) section 3 as code: each claim, the test that decides it, and its verdict."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

from ..evidence import (
    FAILS,
    HOLDS,
    INCONCLUSIVE,
    UNTESTED,
    kaplan_meier,
    order,
    ordered,
    p_order,
    place,
    placed,
    robust,
    share,
)
from ..evidence import verdict as holm_verdict
from .profiles import density_decreasing, density_interior_maximum, plug_at
from .table import _num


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
    evaluate: Callable[..., Outcome]
    if_fails: str = ""
    #: the test's threshold (``evaluate(t, threshold=x)``), None where it has none; its verdict stands only
    #: where it is the same for every threshold within PLAUSIBLE times it (``threshold_range``)
    threshold: float | None = None
    #: the factors of ``threshold`` over which its verdict must stay to stand, where this claim's test defends
    #: another range than PLAUSIBLE (said in its ``test``)
    plausible: tuple[float, float] | None = None
    #: evaluated on the runs, one row per realisation (the arrest hazard), not on the cases
    per_run: bool = False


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
        sampled = und["limiting_sampled"].fillna(False).astype(bool) if "limiting_sampled" in und.columns \
            else pd.Series(False, index=und.index)
        drifted, short = und[sampled], und[~sampled]
        whys = []
        tau = short["tau_v"].astype(float) if "tau_v" in short.columns else pd.Series(dtype=float)
        if tau.notna().any():
            whys.append(f"{len(short)} with a mean velocity correlation time of {_g(float(tau.min()))}-"
                        f"{_g(float(tau.max()))} s, so that their windows of {_g(float(short['test_window'].min()))}-"
                        f"{_g(float(short['test_window'].max()))} s hold {_g(float(short['n_eff'].min()))}-"
                        f"{_g(float(short['n_eff'].max()))} effective samples (the test needs 10)")
        for r in drifted.itertuples():
            whys.append(f"N={r.N:g} with its samples ({_g(r.n_eff)} effective over {_g(r.test_window)} s) but a "
                        f"drift of its {r.limiting} whose 95 % bound, {_g(r.limiting_drift_bound)}, exceeds the "
                        f"tolerance, {_g(r.limiting_tolerance)}")
        parts.append(f"{n} of the {len(rows)} cases concerned reached no verdict within run.duration "
                     f"(undecided): longer runs may decide them" + (": " + "; ".join(whys) if whys else ""))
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


#: claim 14 as an arrest hazard: realisations run to ARREST_BY (s) or to their arrest
ARREST_BY = 30.0
#: seeds each friction needs for the claim to be decided
ARREST_SEEDS = 8


def c_high_friction(t: pd.DataFrame) -> Outcome:
    """Arrest on the flat plane as a hazard: per set of realisations of one friction mu (spheres and plane)
    > 2 tan theta at one angle, their arrest times (censored where a run ended flowing) give the Kaplan-Meier
    probability of arrest by ARREST_BY = 30 s with its 95 % interval.  The hazard is decided on the sets the
    study designed for it, of >= ARREST_SEEDS realisations each run to 30 s or to arrest: holds when the lower
    bound exceeds 1/2 in every such set, does not hold when the upper bound is below 1/2 in one, inconclusive
    otherwise, or while a realisation of such a set is unfinished or ended flowing before 30 s.  Smaller sets
    (a case of another series that happens to have mu > 2 tan theta) and mu = 2 tan theta are reported beside.
    Each set says why 30 s is long enough, from its distribution (``_horizon``): when its last arrest came, and
    whether each realisation flowing at 30 s is steady (settled) or, undecided, too far from rest to stop
    within another 30 s at the fastest slowing its drift allows; where 30 s is not shown long enough, a
    probability below 1/2 by then does not make the claim fail (inconclusive: the flows left may yet stop).
    """
    tan = np.tan(np.radians(t["angle"].astype(float)))
    every = t[(t["mu"] > 2 * tan - 1e-9) & (t["mu_base"] > 2 * tan - 1e-9)]
    if not len(every):
        return Outcome(UNTESTED, "no case with mu >= 2 tan(theta) in this study")
    if not (every["status"] == "done").any():
        return Outcome(INCONCLUSIVE, f"none of the {len(every)} realisations with mu >= 2 tan(theta) has finished",
                       _undecided_note(every))
    parts, votes, enough, sets, short = [], [], True, 0, False
    for (mu, angle), design in every.groupby(["mu", "angle"]):
        g = design[design["status"] == "done"]
        ratio = mu / math.tan(math.radians(float(angle)))
        voting = ratio > 2.0 + 1e-3 and len(design) >= ARREST_SEEDS
        sets += voting
        head = f"mu={mu:g} at {float(angle):g} deg ({ratio:.2f} tan theta)"
        beside = "" if voting else " (reported beside: mu = 2 tan theta)" if ratio <= 2.0 + 1e-3 else \
            f" (reported beside: {len(design)} realisations, not a set of the hazard)"
        if not len(g):
            parts.append(f"{head}: none of {len(design)} finished{beside}")
            enough &= not voting
            continue
        km = kaplan_meier(g["simulated_time"].astype(float), g["regime"] == "arrested", ARREST_BY)
        flowing = g.loc[g["regime"] != "arrested", "v_final"]
        longest = float(g["simulated_time"].max())
        when = ", ".join(f"{x:.2g}" for x in km["event_times"]) or "-"
        parts.append(f"{head}: {km['events']} of {len(g)} arrested by {_g(min(longest, ARREST_BY))} s (at {when} s); "
                     f"P(arrest by {ARREST_BY:g} s) = {_g(km['probability'])} [{_g(km['low'])}, {_g(km['high'])}]"
                     + (f", median arrest {_g(km['median'])} s" if km["median"] is not None else "")
                     + (f"; the others end at {_g(float(flowing.min()))}-{_g(float(flowing.max()))} m/s"
                        if len(flowing) else "")
                     + beside)
        if not voting:
            continue
        said, spans = _horizon(km, g)
        parts[-1] += said
        short |= not spans
        done = (g["regime"] == "arrested") | _ran_to_horizon(g)
        enough &= len(g) == len(design) and bool(done.all())
        votes.append(1 if km["low"] > 0.5 else -1 if km["high"] < 0.5 else 0)
    if not votes:
        return Outcome(INCONCLUSIVE, "; ".join(parts),
                       f"none of the {sets} sets of >= {ARREST_SEEDS} realisations has a finished one yet" if sets else
                       f"no set of >= {ARREST_SEEDS} realisations of one friction above 2 tan(theta)")
    v = HOLDS if all(x == 1 for x in votes) else FAILS if any(x == -1 for x in votes) else INCONCLUSIVE
    note = ""
    if v == FAILS and short:  # a low probability by 30 s says little if the flows left may yet stop
        v, note = INCONCLUSIVE, (f"'{FAILS}' by {ARREST_BY:g} s, but {ARREST_BY:g} s is not shown to span the "
                                 "arrests: a flowing realisation neither steady nor far from rest may yet arrest")
    if not enough and v != INCONCLUSIVE:
        note = (f"needs >= {ARREST_SEEDS} realisations of each mu, every one run to {ARREST_BY:g} s or to arrest: "
                f"'{v}' on fewer")
        v = INCONCLUSIVE
    return Outcome(v, "; ".join(parts), note)


def _ran_to_horizon(g: pd.DataFrame) -> pd.Series:
    """The realisations of ``g`` that ran to ARREST_BY (s), whatever their regime."""
    return g["simulated_time"].astype(float) >= ARREST_BY - 1e-6


def _horizon(km: dict, g: pd.DataFrame) -> tuple[str, bool]:
    """Why ARREST_BY is long enough for a set of arrest realisations, from the distribution: when the arrests
    came (the time without one after the last), and the realisations flowing at the horizon: steady (a
    settled flow, no longer slowing towards rest), or undecided but slowing, at the fastest their velocity
    test's drift allows at 95 % (``table``'s ``slowing_bound``, m/s^2), too slowly to stop within another
    ARREST_BY (their speed over that rate exceeds it: an arrest after the horizon is then a sudden jam, not
    the end of a slowing), or not shown so (then they may yet arrest, and the probability is that by the
    horizon only).  Returns the text and whether the horizon spans the set's arrests (every flowing
    realisation steady or far from rest)."""
    flowing = g[(g["regime"] != "arrested") & _ran_to_horizon(g)]
    settled = flowing["regime"] == "steady"
    rate = flowing["slowing_bound"].astype(float) if "slowing_bound" in flowing else pd.Series(np.nan, flowing.index)
    to_rest = flowing["v_final"].astype(float) / rate.where(rate > 0, np.nan)
    far = (~settled) & ((rate == 0) | (to_rest > ARREST_BY))
    bits = []
    if km["events"]:
        last = max(km["event_times"])
        bits.append(f"the last arrest at {_g(last)} s, none in the {_g(ARREST_BY - last)} s after it")
    if len(flowing):
        txt = f"of the {len(flowing)} flowing at {ARREST_BY:g} s, {int(settled.sum())} steady"
        if far.any():
            soonest = float(to_rest[far].min()) if to_rest[far].notna().any() else math.inf
            txt += f", {int(far.sum())} of the {int((~settled).sum())} undecided " + (
                f"slowing at most {_g(float(rate[far].max()))} m/s^2 at 95 %, at least {_g(soonest)} s from rest"
                if math.isfinite(soonest) else "not slowing at 95 %")
        elif (~settled).any():
            txt += f", {int((~settled).sum())} undecided"
        bits.append(txt)
    enough = bool((settled | far).all())
    return (f" ({'; '.join(bits)}: {ARREST_BY:g} s " +
            ("spans the arrests the set makes, a later one being a sudden jam, not the end of a slowing"
             if enough else "may be short: a flowing bed not shown to be settled or far from rest may yet arrest")
            + ")") if bits else "", enough


def c_one_two(t: pd.DataFrame) -> Outcome:
    s = _std(t)
    rows = s[(s["N"] >= 1.0) & (s["N"] <= 2.0)]
    if not len(rows):
        return Outcome(UNTESTED, "no case with 1-2 spheres per d^2")
    parts, votes, ps = [], [], []
    for r in rows.itertuples():
        deeper = _steady(s[_close(s["e"], r.e) & _close(s["mu"], r.mu) & (s["N"] >= 2.5)])
        if r.regime != "steady":
            parts.append(f"N={r.N:g} e={r.e:g} mu={r.mu:g}: {r.regime}")
            votes.append(0 if r.regime in OPEN else -1)
            ps.append(1.0 if r.regime in OPEN else 0.0)
            continue
        if not len(deeper):
            parts.append(f"N={r.N:g} e={r.e:g} mu={r.mu:g}: steady, v={_iv(r, 'v')} (no deeper steady case)")
            continue
        o = [order(r.v_lo, r.v_hi, d.v_lo, d.v_hi) for d in deeper.itertuples()]
        votes.append(1 if all(x == -1 for x in o) else -1 if any(x == 1 for x in o) else 0)
        # against "slower than every deeper one": faster than some (Bonferroni over the deeper cases)
        ps.append(min(1.0, len(o) * min(p_order(r.v_lo, r.v_hi, d.v_lo, d.v_hi, -1) for d in deeper.itertuples())))
        parts.append(f"N={r.N:g} e={r.e:g} mu={r.mu:g}: v={_iv(r, 'v')} m/s vs deeper lowest "
                     f"{_iv(deeper.loc[deeper['v'].idxmin()], 'v')}")
    if not votes:
        return Outcome(UNTESTED, "; ".join(parts))
    v, kept = holm_verdict(votes, ps)
    return Outcome(v, "; ".join(parts) + _holm_note(votes, kept), _undecided_note(rows) if v != HOLDS else "")


def _holm_note(votes: list[int], kept: int) -> str:
    against = sum(x == -1 for x in votes)
    if not against:
        return ""
    return (f" -- {against} of {len(votes)} comparisons against the claim, {kept} surviving Holm's correction over "
            f"the {len(votes)}")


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


#: claim 4's scope: from 2 per d^2 on (claim 3 makes 1-2 per d^2 the slowest flows, so the pair 1.24 -> 2 per d^2
#: is claim 3's, not a trend with depth)
DEPTH_SPEED_FROM = 2.0
#: claim 13's scope: from 5 per d^2 on, where a shear layer can be thinner than the bed (below it the whole bed
#: shears: claim 12)
SHEAR_THINNER_FROM = 5.0


def c_depth_speed(t: pd.DataFrame) -> Outcome:
    s = _steady(_std(t))
    s = s[s["N"] >= DEPTH_SPEED_FROM - 1e-9]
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


def c_deep_plug(t: pd.DataFrame, threshold: float = 0.5) -> Outcome:
    """Walton's plug over a thin shear layer in >= half the steady cases of >= 10 per d^2, each case's plug
    decided with the shear layer at most ``threshold`` of the flow height (``profiles.plug_at``)."""
    s = _steady(_std(t))
    rows = _at_tolerance(s[s["N"] >= 10], "plug", lambda m, x: plug_at(m, x), threshold, each="plug_each",
                         blocks="plug_margin_blocks")
    out = _robust_share(rows, "plug", 0.5, "N >= 10", t)
    if len(rows) and "shear_thickness_d" in rows:
        detail = "; ".join(f"N={r.N:g} e={r.e:g}: delta={_iv(r, 'shear_thickness_d')} d of {_g(r.top_d)} d, "
                           f"spread above {_g(r.plug_spread)}" for r in rows.itertuples())
        out = Outcome(out.verdict, out.measured + " -- " + detail, out.note)
    return out


def _at_tolerance(rows: pd.DataFrame, prop: str, test: Callable[[Any, float], bool], tol: float,
                  each: str = "density_each", blocks: str = "density_blocks") -> pd.DataFrame:
    """``rows`` with ``prop`` and ``prop_blocks`` re-decided at tolerance ``tol`` from each case's margins
    (``each``: its realisations' averages, ``blocks``: their blocks; the density margins by default), where
    recorded."""
    rows = rows.copy()
    rows[prop] = rows[prop].astype(object) if prop in rows else None
    each_col, blocks_col = each, blocks
    for i, r in rows.iterrows():
        each, blocks = r.get(each_col), r.get(blocks_col)
        if not isinstance(each, list | tuple) or not each:
            continue
        got = [test(m, tol) for m in each]
        rows.at[i, prop] = True if all(got) else False if not any(got) else None
        if isinstance(blocks, list | tuple) and blocks:
            rows.at[i, f"{prop}_blocks"] = float(np.mean([test(m, tol) for m in blocks]))
    return rows


def c_shallow_density(t: pd.DataFrame, threshold: float = 0.02) -> Outcome:
    s = _steady(_std(t))
    rows = _at_tolerance(s[s["N"] < 2.5], "density_decreasing", density_decreasing, threshold)
    return _robust_share(rows, "density_decreasing", 0.75, "N < 2.5", t)


def c_intermediate_density(t: pd.DataFrame, threshold: float = 0.02) -> Outcome:
    s = _steady(_std(t))
    rows = _at_tolerance(s[(s["N"] >= 2.5) & (s["N"] < 10)], "density_interior_maximum", density_interior_maximum,
                         threshold)
    return _robust_share(rows, "density_interior_maximum", 0.75, "2.5 <= N < 10", t)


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


def c_slowest_shear_throughout(t: pd.DataFrame, threshold: float = 0.1) -> Outcome:
    s = _steady(_base(t))
    s = s[s["upper_shear"].notna()] if "upper_shear" in s else s.iloc[0:0]
    if not len(s):
        return _no_steady(t, "no steady case in the depth series")
    r = next(s.loc[[s["v"].idxmin()]].itertuples())
    verdict = {1: HOLDS, -1: FAILS, 0: INCONCLUSIVE}[place(*_interval(r, "upper_shear"), low=threshold)]
    base = _base(t)
    open_ = base[base["regime"].isin(OPEN) & (base["N"] >= 1.0)]
    # an undecided depth whose later half ran faster than the slowest steady flow (disjoint intervals) is not
    # the slowest
    faster = open_[open_["v_late_lo"].astype(float) > _num(r.v_hi)] if "v_late_lo" in open_ else open_.iloc[0:0]
    open_ = open_.drop(index=faster.index)
    note = "; ".join(f"N={x.N:g} ({x.regime}) is not the slowest: over the later half of its record "
                     f"v = {_iv(x, 'v_late')} m/s" for x in faster.itertuples())
    if len(open_):  # an undecided or pending depth may be the slowest steady flow
        verdict = INCONCLUSIVE
        note = "; ".join(x for x in (note, f"the slowest flow is not known yet: {len(open_)} depth(s) of the series "
                                     f"without a verdict (N = {', '.join(f'{n:g}' for n in sorted(open_['N']))})")
                         if x)
    return Outcome(verdict, f"slowest steady: N={r.N:g}, v={_iv(r, 'v')} m/s; v_x grows by "
                   f"{_iv(r, 'upper_shear', 100, ' %')} of the surface speed across the upper half of its "
                   f"{_g(r.top_d)} d (shearing throughout: > {_g(100 * threshold)} %)", note)


def c_shear_thinner(t: pd.DataFrame) -> Outcome:
    s = _steady(_base(t))
    s = s[(s["N"] >= SHEAR_THINNER_FROM - 1e-9) & s["shear_fraction"].notna()] if "shear_fraction" in s \
        else s.iloc[0:0]
    if len(s) < 3:
        return _no_steady(t, f"{len(s)} steady depths of 5 per d^2 or more in the depth series (need 3)")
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


def c_energy_split(t: pd.DataFrame, threshold: float = 0.1) -> Outcome:
    s = _steady(_std(t))
    s = s[s["normal_fraction"].notna() & s["tangential_fraction"].notna()]
    if not len(s):
        return _no_steady(t, "no steady case with an energy balance")
    res, ps = [], []
    for r in s.itertuples():  # both shares above the line: the worse vote, Bonferroni over the two p values
        (vn, pn), (vt, pt) = (placed(*_interval(r, part), low=threshold)
                              for part in ("normal_fraction", "tangential_fraction"))
        res.append(min(vn, vt))
        ps.append(min(1.0, 2.0 * min(pn, pt)))
    v, kept = holm_verdict(res, ps)
    lo = s["normal_fraction_lo"].min()
    hi = s["normal_fraction_hi"].max()
    return Outcome(v, f"collisional (normal) share of the dissipation {_g(100 * s['normal_fraction'].min())}-"
                   f"{_g(100 * s['normal_fraction'].max())} % (95 % intervals within {_g(100 * lo)}-{_g(100 * hi)} %), "
                   f"frictional (tangential) the rest, over {len(s)} steady cases{_holm_note(res, kept)}")


def _stiffness(t: pd.DataFrame, deep: bool) -> tuple[float | None, pd.DataFrame]:
    b = t[_close(t["e"], 0.85) & _close(t["mu"], 0.4) & _close(t["mu_base"], 0.4) & _close(t["angle"], 17.0)]
    b = _designated(b)
    depths = sorted(set(b.loc[b["k_factor"] > 1.0 + 1e-9, "N"]))
    depths = [n for n in depths if (n >= 10 if deep else n < 5)]
    if not depths:
        return None, b.iloc[0:0]
    n = depths[-1] if deep else depths[0]
    return n, b[_close(b["N"], n)].sort_values("k_factor")


def _stiff_compare(t: pd.DataFrame, deep: bool, column: str, test: Callable[[Any, Any], tuple[int, float]],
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
    if not res:
        return Outcome(INCONCLUSIVE, f"N={n:g}: {got}")
    votes, ps = [x[0] for x in res], [x[1] for x in res]
    v, kept = holm_verdict(votes, ps)
    return Outcome(v, f"N={n:g}: {got}{_holm_note(votes, kept)}")


def c_stiff_deep_slower(t: pd.DataFrame, threshold: float = 0.05) -> Outcome:
    # slower by >= 5 %: the stiffer's interval below 0.95 x K1 x 1's
    f = 1.0 - threshold
    return _stiff_compare(t, True, "v", lambda a, b: ordered(b.v_lo, b.v_hi, f * a.v_lo, f * a.v_hi, -1), " m/s")


def c_stiff_deep_shear(t: pd.DataFrame) -> Outcome:
    return _stiff_compare(t, True, "shear_thickness_d",
                          lambda a, b: ordered(*_interval(b, "shear_thickness_d"), *_interval(a, "shear_thickness_d"),
                                               1),
                          " d")


def c_stiff_shallow(t: pd.DataFrame, threshold: float = 0.1) -> Outcome:
    # within 10 %: the stiffer's interval inside [0.9, 1.1] x the K1 x 1 mean (whose own interval widens it)
    def test(a, b) -> tuple[int, float]:
        lo = (1.0 - threshold) * a.v_hi
        hi = (1.0 + threshold) * a.v_lo
        return placed(b.v_lo, b.v_hi, lo, hi)

    return _stiff_compare(t, False, "v", test, " m/s")


def c_overlap_deep(t: pd.DataFrame, threshold: float = 0.05) -> Outcome:
    """"Up to 5 % of a diameter": the largest overlap over each averaging block (mean of the blocks' maxima,
    its 95 % interval over the blocks) between 0.4 and 2 times the threshold (holds), wholly outside (does not
    hold); the 99th percentile of the contact overlaps beside."""
    b = _base(t)
    rows = b[b["N"] >= 40]
    if not len(rows):
        return Outcome(UNTESTED, "no case with 40 spheres per d^2 in this study")
    r = next(rows.itertuples())
    if r.regime != "steady":
        return Outcome(_unresolved(r.regime), f"N={r.N:g} ({r.regime})")
    lo, hi = _interval(r, "overlapmax_d")
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return Outcome(INCONCLUSIVE, f"N={r.N:g}: no block maxima of the overlap recorded (mean largest overlap "
                       f"{_iv(r, 'overlap_d', 100, ' % of d')})")
    verdict = {1: HOLDS, -1: FAILS, 0: INCONCLUSIVE}[place(lo, hi, 0.4 * threshold, 2.0 * threshold)]
    return Outcome(verdict, f"N={r.N:g} ({r.regime}): largest overlap over each averaging block "
                   f"{_iv(r, 'overlapmax_d', 100, ' % of d')} (over the whole window "
                   f"{_g(100 * _num(getattr(r, 'overlapmax_window_d', math.nan)))} %); 99th percentile of the "
                   f"contact overlaps {_iv(r, 'overlap99_d', 100, ' % of d')}")


def c_overlap_shallow(t: pd.DataFrame, threshold: float = 0.01) -> Outcome:
    """"Only ... one half of one percent": in every steady case with N < 5, the 99th percentile of the contact
    overlaps (time mean over the averaging window) and the largest overlap over each averaging block, both
    with their 95 % intervals, below the threshold (holds); the percentile's interval above it in one case
    (does not hold); the percentile below but the blocks' maxima not: inconclusive (the bulk of the overlaps
    as claimed, their extremes not)."""
    s = _steady(_std(t))
    s = s[s["N"] < 5]
    if not len(s):
        return _no_steady(t, "no steady case with N < 5")
    s = s[s["overlap99_d"].notna()] if "overlap99_d" in s else s.iloc[0:0]
    if not len(s):
        return Outcome(INCONCLUSIVE, "no steady case with N < 5 recorded the distribution of its contact overlaps")
    res, extremes = [], []
    for r in s.itertuples():
        res.append(place(*_interval(r, "overlap99_d"), high=threshold))
        extremes.append(place(*_interval(r, "overlapmax_d"), high=threshold))
    if any(x == -1 for x in res):
        verdict = FAILS
    elif all(x == 1 for x in res) and all(x == 1 for x in extremes):
        verdict = HOLDS
    else:
        verdict = INCONCLUSIVE
    note = ""
    if all(x == 1 for x in res) and verdict == INCONCLUSIVE:
        note = "the 99th percentiles are below the line, but not every block's largest overlap"
    return Outcome(verdict, f"99th percentile of the contact overlaps {_g(100 * s['overlap99_d'].min())}-"
                   f"{_g(100 * s['overlap99_d'].max())} % of d (95 % upper bounds up to "
                   f"{_g(100 * s['overlap99_d_hi'].max())} %); largest overlap over each averaging block "
                   f"{_g(100 * s['overlapmax_d'].min())}-{_g(100 * s['overlapmax_d'].max())} % (upper bounds up to "
                   f"{_g(100 * s['overlapmax_d_hi'].max())} %), over {len(s)} steady cases with N < 5", note)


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
          "consecutive depths (>= 2 per d^2) of each (e, mu) series of >= 3 steady depths: "
          ">= 75 % of the pairs faster with disjoint 95 % intervals and none slower", c_depth_speed),
    Claim("shallow-velocity", "shallow flows (fewer than 5 particles per d^2) usually exhibit monotonically "
          "increasing velocity profiles", "in >= 75 % of the steady cases with N/d^2 < 5, robustly (the "
          "average and >= 75 % of the blocks), the v_x of d/2 slabs never drops by more than 5 % of its maximum "
          "going up", c_shallow_monotonic),
    Claim("deep-plug", "deeper flows often exhibit a non-shearing region riding over the top of a relatively "
          "thin shearing layer", "in >= 50 % of the steady cases with N/d^2 >= 10: shear layer delta (height "
          "where v_x reaches 95 % of the surface speed, that of the top 1 d of the bed) <= half the flow height "
          "(99 % of the solids below it), >= 2 d of bed above it, v_x above it within 10 %; the verdict must stay "
          "for shear layers of 1/3-2/3 of the flow height (thinner than a third is thin on any reading, thicker "
          "than two thirds is not; 'relatively thin' is a choice only between)", c_deep_plug,
          "a thicker shear layer than Walton's would follow from stiffer effective contacts or a shorter "
          "averaging time", threshold=0.5, plausible=(2 / 3, 4 / 3)),
    Claim("shallow-density", "the shallowest flows (fewer than 2.5 per d^2) exhibit monotonically decreasing "
          "density profiles with height above the incline", "in >= 75 % of the steady cases with N/d^2 < 2.5, "
          "robustly, the solids fraction in 1 d slabs from the plane never rises by more than 0.02 going up "
          "and falls by more than 0.02 overall", c_shallow_density, threshold=0.02),
    Claim("intermediate-density", "intermediate depth flows exhibit a maximum solids fraction somewhere "
          "inside the flow region", "in >= 75 % of the steady cases with 2.5 <= N/d^2 < 10, robustly, "
          "the largest solids fraction of the 1 d slabs is in neither the lowest nor the highest slab, and more "
          "than 0.02 above the lowest", c_intermediate_density, threshold=0.02),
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
          "speed (no non-shearing region)", c_slowest_shear_throughout, threshold=0.1),
    Claim("shear-thinner", "as the flows get deeper, the thickness of the shearing layer tends to decrease "
          "(a smaller fraction of the bed is shearing)",
          "consecutive steady depths (>= 5 per d^2) of the depth series: "
          "delta / flow height smaller (disjoint block intervals) in >= 75 % of the pairs, larger in none",
          c_shear_thinner),
    Claim("high-friction", "arrested flow for coefficients of friction greatly exceeding the inclination angle "
          "tangent (e.g., by more than a factor of 2)", "arrest as a hazard on a flat plane: for each set of >= 8 "
          "realisations (seeds) of one mu (spheres and plane) > 2 tan(theta), run to 30 s or to arrest, the "
          "Kaplan-Meier probability of arrest by 30 s, with its 95 % interval, above 1/2 in every set (holds) or "
          "below it in one (does not hold); smaller sets and mu = 2 tan(theta) reported beside", c_high_friction,
          "on a flat frictional plane a bed stops only when the spheres touching the plane jam into a dense "
          "monolayer (a rare event: 1 of 21 realisations within ~4 s, and none of 3 in LAMMPS, at mu = 1, 5 per "
          "d^2); until then its bottom layer rolls, which the plane's friction does not resist, and the bed "
          "flows slowly (0.10-0.13 m/s); on a rough base of frozen spheres the same bed stops within 0.4 s "
          "(README, 'What we found'; tests/test_runner.py)", per_run=True),
    Claim("angle-range", "a significant range of inclination angles that will result in steady flows for a "
          "given set of assembly properties is expected to exist (mu = 0.4)", "mu = 0.4 angle series: steady "
          "at >= 2 angles spanning >= 3 deg", c_angle_range),
    Claim("energy-split", "the total energy loss is a result of a combination of both frictional sliding and "
          "collisional losses", "every steady case (17 deg, default K1): the 95 % intervals of the normal "
          "(collisional) and tangential (frictional) shares of the dissipation each above 10 %", c_energy_split,
          threshold=0.1),
    Claim("stiff-deep-slower", "increasing the stiffness by 1 or 2 orders of magnitude produced lower mean flow "
          "velocities for the flows deeper than 10 per unit area", "deep stiffness series: every steady "
          "K1 x 10 / x 100 case's velocity interval below 0.95 x that of K1 x 1", c_stiff_deep_slower,
          threshold=0.05),
    Claim("stiff-deep-shear", "increasing the stiffness significantly increased the depth of the shearing "
          "layer (deep flows)", "deep stiffness series: the delta interval of every stiffer case above that of K1 x 1",
          c_stiff_deep_shear),
    Claim("stiff-shallow", "the shallow flows (less than 5 per d^2) were relatively insensitive to the stiffness",
          "shallow stiffness series: the velocity interval of every stiffer case inside 0.9-1.1 x K1 x 1's",
          c_stiff_shallow, threshold=0.1),
    Claim("overlap-deep", "relatively soft particles produce dynamic loads in the rapid shearing lower layer "
          "with up to 5 % of a diameter overlap (40 per d^2)", "N/d^2 = 40, K1 x 1: the 95 % interval of the largest "
          "overlap over each averaging block (the blocks' mean) inside 2-10 % of d", c_overlap_deep,
          threshold=0.05),
    Claim("overlap-shallow", "even the softest particles (shallow flows, < 5 per d^2) only experienced dynamic "
          "overlaps of one half of one percent of a particle diameter", "steady cases with N/d^2 < 5 at K1 x 1: "
          "the 95 % intervals of the 99th percentile of the contact overlaps (time mean) and of the largest "
          "overlap over each averaging block below 1 % of d (the percentile's above it: does not hold)",
          c_overlap_shallow, threshold=0.01),
)


#: the range of a threshold, as factors of the one chosen, over which a verdict must stay the same to stand:
#: +-50 % (a threshold of the test, not of the paper, is a choice; half to one and a half of it is the range a
#: referee could as well have chosen)
PLAUSIBLE = (0.5, 1.5)


def threshold_range(claim: Claim, table: pd.DataFrame, steps: int = 41) -> tuple[str, float, float]:
    """(verdict at the threshold, lowest, highest threshold of the contiguous range about it over which the
    verdict is the same), scanned over 0.25-2 times the threshold (the ends of its plausible range on the
    grid)."""
    x0 = float(claim.threshold)
    grid = np.unique(np.concatenate([np.linspace(0.25, 2.0, steps), [1.0], claim.plausible or PLAUSIBLE])) * x0
    verdicts = [claim.evaluate(table, threshold=float(x)).verdict for x in grid]
    i0 = int(np.argmin(np.abs(grid - x0)))
    lo = hi = i0
    while lo > 0 and verdicts[lo - 1] == verdicts[i0]:
        lo -= 1
    while hi < grid.size - 1 and verdicts[hi + 1] == verdicts[i0]:
        hi += 1
    return verdicts[i0], float(grid[lo]), float(grid[hi])


def evaluate_claims(table: pd.DataFrame, claims: Sequence[Claim] = CLAIMS,
                    runs: pd.DataFrame | None = None) -> list[tuple[Claim, Outcome]]:
    """Each claim with its outcome on the study table of cases, one row per case with the mean over its
    realisations (``realisations.by_case``); the claims marked ``per_run`` on ``runs``, one row per
    realisation (default: ``table``).  A claim whose test raises is reported, not fatal.  A claim with a
    threshold keeps its verdict only where that verdict holds over the PLAUSIBLE range of the threshold; else
    it is inconclusive (threshold), and the range over which it held is given."""
    out = []
    cases = table
    for c in claims:
        table = runs if c.per_run and runs is not None else cases
        try:
            o = c.evaluate(table)
            if c.threshold is not None and o.verdict in (HOLDS, FAILS):
                v, lo, hi = threshold_range(c, table)
                span = f"{_g(lo)}-{_g(hi)}"
                f0, f1 = c.plausible or PLAUSIBLE
                want = (f0 * c.threshold, f1 * c.threshold)
                what = "+-50 %" if c.plausible is None else "the range its test defends"
                if lo <= want[0] * (1 + 1e-9) and hi >= want[1] * (1 - 1e-9):
                    o = Outcome(o.verdict, o.measured + f" -- the same verdict for thresholds {span} (the test's "
                                f"{_g(c.threshold)}; {what}: {_g(want[0])}-{_g(want[1])})", o.note)
                else:
                    o = Outcome(INCONCLUSIVE, o.measured, "; ".join(x for x in (
                        o.note, f"inconclusive (threshold): '{o.verdict}' only for thresholds {span}, not over "
                        f"{what} of the test's {_g(c.threshold)} ({_g(want[0])}-{_g(want[1])})") if x))
        except Exception as exc:  # a broken test must not hide the others
            o = Outcome(UNTESTED, f"the test failed: {type(exc).__name__}: {exc}")
        if o.verdict == FAILS and c.if_fails:
            o = Outcome(o.verdict, o.measured, "; ".join(x for x in (o.note, "possible reason: " + c.if_fails) if x))
        out.append((c, o))
    return out


#: a claim's verdict where the deep beds' two starts settle in states that decide it differently (each start
#: decided, one way in one and the other way in the other)
DEPENDS = "depends on the state"


def evaluate_by_state(table: pd.DataFrame, claims: Sequence[Claim] = CLAIMS,
                      runs: pd.DataFrame | None = None) -> list[tuple[Claim, Outcome]]:
    """:func:`evaluate_claims` once per start of the deep beds (column ``state``, set on the deep study's
    cases: ``deep.STATES``; the other start's cases left out), and the outcomes joined: a claim whose
    outcome is the same for each start keeps it; else its measured text gives each start's with its verdict,
    and its verdict is inconclusive where a start's is (or not tested), else ``DEPENDS`` (each start decided,
    not the same way).  A table without two starts is evaluated once."""
    from .deep import STATES

    if "state" not in table.columns or table["state"].dropna().nunique() < 2:
        return evaluate_claims(table, claims, runs)
    states = [s for s in STATES if (table["state"] == s).any()]

    def only(t: pd.DataFrame | None, s: str) -> pd.DataFrame | None:
        if t is None or "state" not in t.columns:
            return t
        return t[t["state"].isna() | (t["state"] == s)]

    per = {s: evaluate_claims(only(table, s), claims, only(runs, s)) for s in states}
    out = []
    for i, c in enumerate(claims):
        got = [per[s][i][1] for s in states]
        if all(o.verdict == got[0].verdict and o.measured == got[0].measured for o in got):
            notes = list(dict.fromkeys(o.note for o in got if o.note))
            out.append((c, Outcome(got[0].verdict, got[0].measured, " | ".join(notes))))
            continue
        verdicts = {o.verdict for o in got}
        v = got[0].verdict if len(verdicts) == 1 else \
            INCONCLUSIVE if verdicts & {INCONCLUSIVE, UNTESTED} else DEPENDS
        measured = " | ".join(f"deep beds {STATES[s]}: {o.measured} ({o.verdict})" for s, o in zip(states, got,
                                                                                                  strict=True))
        note = " | ".join(f"{STATES[s]}: {o.note}" for s, o in zip(states, got, strict=True) if o.note)
        out.append((c, Outcome(v, measured, note)))
    return out

