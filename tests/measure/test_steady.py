"""Steady-state detection and regime verdicts on synthetic series."""

import json
import math

import numpy as np
import pytest

from chuteflow.measure import RegimeDetector, trend
from chuteflow.measure.steady import t_sf

D, M, G = 1e-3, 1.492e-6, 9.8
N = 200
DT = 0.02  # s between samples
WINDOW = 2.0  # s (about 200 t*)


def _detector(**kw):
    return RegimeDetector(WINDOW, diameter=D, mass=M, gravity=G, angle=17.0, **kw)


def _ar1(rng, n, phi, sigma):
    e = np.zeros(n)
    w = rng.normal(0, sigma, n)
    for i in range(1, n):
        e[i] = phi * e[i - 1] + w[i]
    return e


def _kinetic(u, spread=0.2):
    return 0.5 * N * M * u * u * (1 + spread)


def _first(det, t, u, k):
    """First sample at which compute() gives a verdict other than undecided, as (time, detector)."""
    for end in range(2, t.size + 1):
        det.compute(t[:end], u[:end], k[:end], N)
        if det.regime != "undecided":
            return t[end - 1], det
    return None, det


def test_student_t_tail_closed_forms():
    assert t_sf(0.0, 7.3) == pytest.approx(0.5)
    assert t_sf(1.0, 1.0) == pytest.approx(0.25, abs=1e-13)  # Cauchy
    for t in (0.3, 1.7, 4.0, -2.2):
        assert t_sf(t, 2.0) == pytest.approx(0.5 - t / (2 * math.sqrt(t * t + 2)), abs=1e-13)


def test_trend_false_positive_rate_under_correlated_noise():
    """AR(1) noise, phi = 0.6, no trend: the corrected test rejects at about alpha (< 2.5 alpha)."""
    rng = np.random.default_rng(7)
    t = np.arange(150.0)
    rejected = 0
    for _ in range(300):
        tr = trend(t, _ar1(rng, t.size, 0.6, 1.0))
        rejected += tr["p_two"] < 0.05
        assert tr["n_eff"] < t.size
    assert rejected / 300 < 0.125
    tr = trend(t, 3.0 + 0.01 * t + rng.normal(0, 0.05, t.size))
    assert tr["slope"] == pytest.approx(0.01, rel=0.05) and tr["p_pos"] < 1e-10


def test_noisy_constant_after_a_transient_is_steady_at_the_right_time():
    """U = 0.5 + 0.3 exp(-t / 0.5 s) + AR(1) noise: steady once the transient is below the noise."""
    rng = np.random.default_rng(3)
    t = np.arange(0, 12, DT)
    u = 0.5 + 0.3 * np.exp(-t / 0.5) + _ar1(rng, t.size, 0.5, 0.004)
    k = _kinetic(u) * (1 + _ar1(rng, t.size, 0.5, 0.01))
    when, det = _first(_detector(friction=0.4), t, u, k)
    assert det.regime == "steady" and not det.stop
    assert det.detected_at == pytest.approx(det.steady_from + WINDOW, abs=DT)
    # the transient has decayed to 0.3 e^-2 = 4% of U at 1 s; no verdict is possible before a full window
    assert 1.0 <= det.steady_from <= 3.0 and when >= WINDOW
    json.dumps(det.evidence, allow_nan=False)


def test_steady_needs_a_full_window():
    rng = np.random.default_rng(4)
    t = np.arange(0, 0.8 * WINDOW, DT)
    u = 0.5 + rng.normal(0, 0.003, t.size)
    det = _detector().compute(t, u, _kinetic(u), N)
    assert det.regime == "undecided" and det.evidence["steady"]["covered"] is False
    assert _detector().compute(t[:5], u[:5], _kinetic(u[:5]), N).evidence["reason"]


def test_constant_acceleration_is_accelerating_early():
    """mu = 0.2 < tan 17 deg: U grows at the sliding-bed rate g (sin - mu cos); verdict < a window."""
    rng = np.random.default_rng(5)
    det = _detector(friction=0.2)
    a = det.expected_acceleration()
    assert a == pytest.approx(G * (math.sin(math.radians(17)) - 0.2 * math.cos(math.radians(17))))
    t = np.arange(0, 6, DT)
    u = 0.5 + a * t + rng.normal(0, 0.01, t.size)
    when, det = _first(det, t, u, _kinetic(u))
    assert det.regime == "accelerating" and det.stop
    assert when == pytest.approx(2 * det.early_window, abs=2 * DT)  # two early windows: no steady possible
    assert det.evidence["accelerating"]["acceleration_ratio"] == pytest.approx(1.0, rel=0.1)
    assert _detector(friction=0.4).expected_acceleration() is None
    # base friction not given: the speed must also have doubled, U > 2 U_0 = 4 m/s near t = 2 s
    u = 2.0 + a * t + rng.normal(0, 0.01, t.size)
    when, det = _first(_detector(), t, u, _kinetic(u))
    assert det.regime == "accelerating" and 2.0 - 2 * DT < when < 2.0 + 4 * DT


def test_no_steady_state_on_a_flat_base_with_friction_below_tan_theta():
    """The same plateau is steady with base friction 0.4 and refused with 0.2 < tan 17 deg."""
    rng = np.random.default_rng(9)
    t = np.arange(0, 5, DT)
    u = 0.8 + rng.normal(0, 0.003, t.size)
    assert _detector(friction=0.4).compute(t, u, _kinetic(u), N).regime == "steady"
    det = _detector(friction=0.2).compute(t, u, _kinetic(u), N)
    assert det.regime == "undecided" and det.evidence["steady"]["possible"] is False
    assert _detector(friction=None).compute(t, u, _kinetic(u), N).regime == "steady"


def test_relaxation_from_below_is_not_accelerating():
    """U rising to a plateau, 0.2 + 0.3 (1 - exp(-t / 0.4 s)): growth dies away: steady."""
    rng = np.random.default_rng(6)
    t = np.arange(0, 8, DT)
    u = 0.2 + 0.3 * (1 - np.exp(-t / 0.4)) + rng.normal(0, 0.003, t.size)
    when, det = _first(_detector(), t, u, _kinetic(u))
    assert det.regime == "steady"


def test_exponential_decay_is_arrested_early():
    """K = 5 m g d N exp(-t / 0.3 s): < 1e-3 m g d per sphere after 2.6 s; arrested an early window later."""
    rng = np.random.default_rng(8)
    t = np.arange(0, 8, DT)
    k = 5.0 * N * M * G * D * np.exp(-t / 0.3) * (1 + 0.05 * rng.normal(size=t.size))
    u = np.sqrt(k / (0.5 * N * M))
    when, det = _first(_detector(), t, u, k)
    t_below = 0.3 * math.log(5.0 / 1e-3)
    assert det.regime == "arrested" and det.stop
    assert t_below < when < t_below + det.early_window + 2 * DT
    # at rest (K = 0 exactly) is arrested too
    det = _detector().compute(t, np.zeros(t.size), np.zeros(t.size), N)
    assert det.regime == "arrested"
