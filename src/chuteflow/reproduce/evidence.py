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
