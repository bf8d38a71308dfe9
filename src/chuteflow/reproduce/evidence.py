"""Verdicts from 95 % intervals: what a claim of a paper can be said to do, given measured uncertainties.

Three answers, never a fourth: ``holds``, ``does not hold``, ``inconclusive`` (and ``not tested`` when the
study has no case for the claim).  A comparison of two measured quantities a and b with 95 % intervals
[a_lo, a_hi] and [b_lo, b_hi] is resolved only when the intervals are disjoint (``order``); a measured
quantity is inside (outside) a range when its whole interval is (``place``).  A verdict whose intervals
overlap would flip between two realisations that differ in round-off, so it is inconclusive.  Fractions
of realisations (e.g. beds that arrest within a time) carry Wilson's score interval (Wilson, J. Am. Stat.
Assoc. 22, 209 (1927)).  A profile property (a shape: monotonic, a plug, a density maximum) is *robust*
in a case when it holds in the time-averaged profile and in at least 75 % of the averaging window's
consecutive blocks, *robustly absent* when it fails in the average and holds in at most 25 % of them.

A claim that makes several comparisons holds only when every one of them resolves its way (an intersection-
union test: no correction needed; Berger, Technometrics 24, 295 (1982)); it does not hold only when a
comparison that resolves against it survives Holm's step-down correction over all the claim's comparisons
(S. Holm, Scand. J. Stat. 6, 65 (1979)), each with the one-sided p value of the evidence against the claim
from the two intervals read as normal ones (``p_order``, ``p_place``); otherwise it is inconclusive
(``verdict``).
"""

from __future__ import annotations

import math

HOLDS, FAILS, INCONCLUSIVE, UNTESTED = "holds", "does not hold", "inconclusive", "not tested"


def _finite(*xs) -> bool:
    return all(x is not None and isinstance(x, int | float) and math.isfinite(float(x)) for x in xs)


def order(a_lo: float, a_hi: float, b_lo: float, b_hi: float) -> int:
    """+1 when a > b with 95 % confidence (a_lo > b_hi), -1 when a < b (a_hi < b_lo), 0 when unresolved
    (overlapping or missing intervals)."""
    if not _finite(a_lo, a_hi, b_lo, b_hi):
        return 0
    if a_lo > b_hi:
        return 1
    if a_hi < b_lo:
        return -1
    return 0


def place(lo: float, hi: float, low: float = -math.inf, high: float = math.inf) -> int:
    """+1 when [lo, hi] lies inside [low, high], -1 when it lies wholly outside, 0 otherwise."""
    if not _finite(lo, hi):
        return 0
    if lo >= low and hi <= high:
        return 1
    if hi < low or lo > high:
        return -1
    return 0


def wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float, float]:
    """(k / n, lower, upper): Wilson's 95 % score interval of a binomial fraction."""
    if n <= 0:
        return math.nan, 0.0, 1.0
    p = k / n
    den = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return p, max(0.0, centre - half), min(1.0, centre + half)


def robust(full, block_fraction) -> bool | None:
    """True when a property holds in the average (``full``) and in >= 75 % of the blocks, False when it fails
    in the average and holds in <= 25 % of them, None otherwise (or when unknown)."""
    if full is None or (isinstance(full, float) and math.isnan(full)):
        return None
    if block_fraction is None or not _finite(block_fraction):
        return None
    if bool(full) and block_fraction >= 0.75 - 1e-12:
        return True
    if not bool(full) and block_fraction <= 0.25 + 1e-12:
        return False
    return None


def share(results: list[bool | None], need: float) -> tuple[str, int, int, int]:
    """Verdict on "a fraction >= need of the cases has the property" from per-case robust answers
    (True / False / None): holds when the robust True cases alone reach ``need``, does not hold when even
    counting every unresolved case as True falls short; (verdict, true, false, unresolved)."""
    t = sum(r is True for r in results)
    f = sum(r is False for r in results)
    u = sum(r is None for r in results)
    n = len(results)
    if not n:
        return UNTESTED, 0, 0, 0
    if t / n >= need - 1e-12:
        return HOLDS, t, f, u
    if (t + u) / n < need - 1e-12:
        return FAILS, t, f, u
    return INCONCLUSIVE, t, f, u


def _se(lo: float, hi: float, z: float = 1.959964) -> float:
    return (hi - lo) / (2.0 * z)


def _phi(x: float) -> float:
    return 0.5 * math.erfc(-x / math.sqrt(2.0))


def p_order(a_lo: float, a_hi: float, b_lo: float, b_hi: float, sign: int) -> float:
    """One-sided p value of the evidence against sign (a - b) > 0 from the two 95 % intervals (normal, their
    centres and half-widths / 1.96): Phi(sign (a - b) / sqrt(se_a^2 + se_b^2)); 1 where an interval is
    missing."""
    if not _finite(a_lo, a_hi, b_lo, b_hi):
        return 1.0
    se = math.hypot(_se(a_lo, a_hi), _se(b_lo, b_hi))
    diff = sign * (0.5 * (a_lo + a_hi) - 0.5 * (b_lo + b_hi))
    if se <= 0:
        return 0.0 if diff < 0 else 1.0
    return _phi(diff / se)


def p_place(lo: float, hi: float, low: float = -math.inf, high: float = math.inf) -> float:
    """One-sided p value of the evidence that the quantity with 95 % interval [lo, hi] lies outside
    [low, high] (against the claim that it lies inside): the smaller of the two sides' p values."""
    if not _finite(lo, hi):
        return 1.0
    m, se = 0.5 * (lo + hi), _se(lo, hi)
    ps = []
    for edge, side in ((low, 1.0), (high, -1.0)):
        if math.isfinite(edge):
            d = side * (m - edge)
            ps.append(_phi(d / se) if se > 0 else (0.0 if d < 0 else 1.0))
    return min(ps) if ps else 1.0


def ordered(a_lo: float, a_hi: float, b_lo: float, b_hi: float, sign: int) -> tuple[int, float]:
    """A comparison for a claim that sign (a - b) > 0: its vote (+1 resolved its way, -1 against, 0
    unresolved: ``order`` times sign) and its p value against the claim (``p_order``)."""
    return sign * order(a_lo, a_hi, b_lo, b_hi), p_order(a_lo, a_hi, b_lo, b_hi, sign)


def placed(lo: float, hi: float, low: float = -math.inf, high: float = math.inf) -> tuple[int, float]:
    """A comparison for a claim that a quantity lies in [low, high]: ``place``'s vote and ``p_place``."""
    return place(lo, hi, low, high), p_place(lo, hi, low, high)


def holm(pvalues: list[float], alpha: float = 0.05) -> list[bool]:
    """Holm's step-down rejections at family-wise level alpha: the k-th smallest p is rejected while every
    p before it is and p_(k) <= alpha / (m - k + 1)."""
    m = len(pvalues)
    out = [False] * m
    for k, i in enumerate(sorted(range(m), key=lambda j: pvalues[j])):
        if pvalues[i] <= alpha / (m - k):
            out[i] = True
        else:
            break
    return out


def verdict(votes: list[int], p_against: list[float], alpha: float = 0.05) -> tuple[str, int]:
    """A claim's verdict from its comparisons: ``votes`` (+1 resolved its way, -1 against, 0 unresolved)
    and each one's p value against it: holds when every vote is +1; does not hold when a vote of -1 survives
    Holm's correction over all of them; else inconclusive.  Returns (verdict, failing comparisons kept)."""
    if votes and all(v == 1 for v in votes):
        return HOLDS, 0
    rejected = holm(p_against, alpha)
    kept = sum(1 for v, r in zip(votes, rejected, strict=True) if v == -1 and r)
    return (FAILS, kept) if kept else (INCONCLUSIVE, 0)


def realisation_mean(means, half_widths, level: float = 0.95) -> dict:
    """The mean of a quantity over m independent realisations (seeds), each measured as ``means[i]`` with a
    95 % half-width ``half_widths[i]``, with an interval that includes their spread: the random-effects mean
    with the Hartung-Knapp-Sidik-Jonkman interval, never narrower than the DerSimonian-Laird one (D. Jackson,
    M. Law, G. Ruecker & G. Schwarzer, Stat. Med. 36, 3923 (2017); IntHout, Ioannidis & Borm, BMC Med. Res.
    Methodol. 14, 25 (2014)).

    With s_i = h_i / 1.96, tau^2 the DerSimonian-Laird between-realisation variance
    (max(0, (Q - (m - 1)) / (W - sum w^2 / W)), w_i = 1 / s_i^2, W = sum w_i, Q Cochran's statistic),
    w*_i = 1 / (s_i^2 + tau^2): mean = sum w*_i x_i / sum w*_i and half-width
    max(t_{m-1} sqrt(q / sum w*_i), 1.96 sqrt(1 / sum w*_i)), q = sum w*_i (x_i - mean)^2 / (m - 1): Student's
    interval on the realisations' spread (which holds each one's own noise), or, where the seeds agree better
    than their own noise says (q < 1, by chance with few seeds), the interval of their pooled own errors
    widened by the between-seed variance.  Also: ``spread`` (the realisations' standard deviation), ``tau`` and
    ``homogeneity_p`` (Cochran's Q against chi^2_{m-1}: small where realisations differ beyond their own
    noise, e.g. settle in different states), ``m``.  One realisation: its own interval.  Non-finite
    inputs give NaN."""
    from scipy.special import chdtrc, ndtri, stdtrit

    x = [float(v) for v in means]
    h = [float(v) for v in half_widths]
    m = len(x)
    nan = {"mean": math.nan, "low": math.nan, "high": math.nan, "half_width": math.nan, "spread": math.nan,
           "tau": math.nan, "homogeneity_p": math.nan, "m": m}
    if m == 0 or not all(math.isfinite(v) for v in x + h):
        return nan
    if m == 1:
        return {**nan, "mean": x[0], "low": x[0] - h[0], "high": x[0] + h[0], "half_width": h[0], "spread": 0.0,
                "tau": 0.0}
    z = 1.959964
    s2 = [max((hi / z) ** 2, 1e-300) for hi in h]
    w = [1.0 / v for v in s2]
    sw = sum(w)
    mw = sum(wi * xi for wi, xi in zip(w, x, strict=True)) / sw
    q_stat = sum(wi * (xi - mw) ** 2 for wi, xi in zip(w, x, strict=True))
    tau2 = max(0.0, (q_stat - (m - 1)) / (sw - sum(wi * wi for wi in w) / sw))
    ws = [1.0 / (v + tau2) for v in s2]
    sws = sum(ws)
    mean = sum(wi * xi for wi, xi in zip(ws, x, strict=True)) / sws
    q = sum(wi * (xi - mean) ** 2 for wi, xi in zip(ws, x, strict=True)) / (m - 1)
    hw = max(float(stdtrit(m - 1, 0.5 + 0.5 * level)) * math.sqrt(q / sws),
             float(ndtri(0.5 + 0.5 * level)) * math.sqrt(1.0 / sws))
    spread = math.sqrt(sum((xi - sum(x) / m) ** 2 for xi in x) / (m - 1))
    return {"mean": mean, "low": mean - hw, "high": mean + hw, "half_width": hw, "spread": spread,
            "tau": math.sqrt(tau2), "homogeneity_p": float(chdtrc(m - 1, q_stat)), "m": m}


def kaplan_meier(times, events, at: float, z: float = 1.959964) -> dict:
    """The Kaplan-Meier estimate of the probability of the event by time ``at`` (1 - S(at)), from realisations
    that had it at ``times[i]`` (``events[i]`` true) or were still without it when they ended there (censored),
    with the 95 % interval of S(at) on the log(-log) scale from Greenwood's variance (E. L. Kaplan & P. Meier,
    J. Am. Stat. Assoc. 53, 457 (1958); Kalbfleisch & Prentice 2002, sec. 1.4); where Greenwood's variance
    vanishes (no event by ``at``, or no one left without it) the exact binomial bound instead.  Returns
    probability, low, high, at_risk (at ``at``), events (by ``at``), median (the time S falls to 1/2, None if
    it does not), and the event times."""
    tt = [float(x) for x in times]
    ev = [bool(e) for e in events]
    order_ = sorted(range(len(tt)), key=lambda i: (tt[i], not ev[i]))  # events before censorings at a tie
    s, var_sum, at_risk, median, seen = 1.0, 0.0, len(tt), None, 0
    frozen = None  # (S, Greenwood sum, at risk, events) at ``at``
    for i in order_:
        if tt[i] > at and frozen is None:
            frozen = (s, var_sum, at_risk, seen)
        if ev[i]:
            if at_risk > 0:
                s *= 1.0 - 1.0 / at_risk
                var_sum = var_sum + 1.0 / (at_risk * (at_risk - 1)) if at_risk > 1 else math.inf
            seen += 1
            if median is None and s <= 0.5:
                median = tt[i]
        at_risk -= 1
    if frozen is None:
        frozen = (s, var_sum, at_risk, seen)
    s, var_sum, at_risk, seen = frozen
    tail = 0.5 * math.erfc(z / math.sqrt(2.0))  # one tail of the interval: 0.025 at z = 1.96
    if s <= 0.0:
        # every one followed had the event: Greenwood's variance vanishes; the exact (Clopper-Pearson)
        # bound of a binomial with as many trials as events, conservative where some were censored before
        lo_s, hi_s = 0.0, 1.0 - tail ** (1.0 / seen)
    elif s >= 1.0 or var_sum == 0.0:
        # no event yet: S = 1, its exact (Clopper-Pearson) lower bound for the realisations followed past
        # ``at`` (C. J. Clopper & E. S. Pearson, Biometrika 26, 404 (1934)); those censored before weigh nothing
        followed = sum(1 for x in tt if x >= at - 1e-9 * max(1.0, abs(at)))  # a run ending at ``at`` included
        lo_s, hi_s = (tail ** (1.0 / followed) if followed else 0.0), 1.0
    else:
        se = math.sqrt(var_sum) / abs(math.log(s)) if math.isfinite(var_sum) else math.inf
        c = math.log(-math.log(s))
        lo_s, hi_s = (math.exp(-math.exp(c + z * se)), math.exp(-math.exp(c - z * se))) if math.isfinite(se) \
            else (0.0, 1.0)
    return {"probability": 1.0 - s, "low": 1.0 - hi_s, "high": 1.0 - lo_s, "at": float(at),
            "at_risk": at_risk, "events": seen, "median": median,
            "event_times": sorted(tt[i] for i in range(len(tt)) if ev[i] and tt[i] <= at)}
