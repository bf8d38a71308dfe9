"""chuteflow.reproduce.evidence: verdicts from intervals."""

import math

import pytest

from chuteflow.reproduce import evidence as ev


def test_order_needs_disjoint_intervals():
    assert ev.order(2.0, 3.0, 0.0, 1.0) == 1
    assert ev.order(0.0, 1.0, 2.0, 3.0) == -1
    assert ev.order(0.0, 2.0, 1.0, 3.0) == 0
    assert ev.order(math.nan, 1.0, 0.0, 0.5) == 0


def test_place_inside_outside_or_straddling():
    assert ev.place(0.03, 0.05, 0.02, 0.1) == 1
    assert ev.place(0.001, 0.005, 0.02, 0.1) == -1
    assert ev.place(0.01, 0.03, 0.02, 0.1) == 0
    assert ev.place(0.2, 0.3, low=0.1) == 1


def test_wilson_interval_closed_forms():
    """Wilson's score interval: 0 of n has upper bound z^2 / (n + z^2); k = n/2 is symmetric about 1/2."""
    z = 1.959964
    p, lo, hi = ev.wilson(0, 10)
    assert p == 0 and lo == 0 and hi == pytest.approx(z * z / (10 + z * z))
    p, lo, hi = ev.wilson(5, 10)
    assert p == 0.5 and lo + hi == pytest.approx(1.0)
    assert ev.wilson(1, 21)[1] < 1 / 21 < ev.wilson(1, 21)[2]


def test_robust_and_share():
    assert ev.robust(True, 0.875) is True and ev.robust(False, 0.125) is False
    assert ev.robust(True, 0.5) is None and ev.robust(None, 1.0) is None
    assert ev.share([True, True, True, False], 0.75)[0] == ev.HOLDS
    assert ev.share([True, None, False, False], 0.75)[0] == ev.FAILS
    assert ev.share([True, True, None, False], 0.75)[0] == ev.INCONCLUSIVE
    assert ev.share([], 0.5)[0] == ev.UNTESTED
