"""Averages over a steady window: their 95 % intervals cover the mean of correlated noise."""

import math

import numpy as np
import pytest
from scipy.signal import lfilter

from chuteflow.measure.averages import AVERAGED, steady_averages

PHI, DT = 0.95, 0.01
#: the integrated correlation time of AR(1) noise x_k = phi x_{k-1} + e_k: g = (1 + phi) / (1 - phi),
#: tau_int = g dt / 2 (s)
TAU = 0.5 * (1 + PHI) / (1 - PHI) * DT


def _ar1(rng, n: int) -> np.ndarray:
    e = rng.standard_normal(n) * math.sqrt(1 - PHI ** 2)
    x0 = rng.standard_normal()
    return lfilter([1.0], [1.0, -PHI], e, zi=[PHI * x0])[0]


def _series(u: np.ndarray) -> dict:
    n = u.size
    return {**{name: u for name in AVERAGED}, "dissipation_normal": np.arange(n, dtype=float),
            "dissipation_tangential": 3.0 * np.arange(n, dtype=float), "base_force_x": -0.3 + 0.0 * u,
            "base_force_z": 1.0 + 0.0 * u}


@pytest.mark.parametrize("n_eff", [10, 30])
def test_intervals_cover_the_mean_of_ar1_noise_at_the_nominal_rate(n_eff):
    """With tau_int known (as the runner knows it from the whole steady span), the window holds
    n_eff = T / (2 tau_int) effective samples and the mean's interval covers the true mean (0) in 95 % of
    realisations: within [0.925, 0.975] over 800 (binomial sd 0.008).  The reported interval adds the bound
    on a relaxation still to come (none here), so it covers at least as often."""
    rng = np.random.default_rng(7)
    n = int(round(n_eff * 2 * TAU / DT)) + 1
    t = np.arange(n) * DT
    hits, hits_total, shares = 0, 0, 0
    for _ in range(800):
        a = steady_averages(t, _series(_ar1(rng, n)), 0.0, angle=17.0, gravity=9.8, correlation_time=TAU)
        iv = a["intervals"]["mean_velocity"]
        hw = iv["statistical_half_width"]
        hits += iv["mean"] - hw <= 0.0 <= iv["mean"] + hw
        hits_total += iv["low"] <= 0.0 <= iv["high"]
        rb = iv["relaxation_bound"]
        assert iv["half_width"] == pytest.approx(hw + (rb if math.isfinite(rb) else 0.0), rel=1e-12)
        shares += a["intervals"]["normal_fraction"]["mean"] == pytest.approx(0.25, rel=1e-3)
    assert a["n_eff_velocity"] == pytest.approx(n_eff, rel=0.01) and a["resolved"] and a["widening"] == 1.0
    assert a["correlation_from"] == "steady span" and a["blocks"] == n_eff // 2
    assert 0.925 <= hits / 800 <= 0.975
    assert hits_total >= hits
    assert shares == 800  # the share over the whole window, its interval about it


def test_a_window_too_short_for_its_correlation_is_not_resolved_and_wider():
    """Two effective samples: the window is flagged, and its interval (Student's t at one degree of freedom)
    still covers the mean at least at the nominal rate, where four blocks of half an effective sample each
    would cover it in ~80 %."""
    rng = np.random.default_rng(8)
    n = int(round(2 * 2 * TAU / DT)) + 1
    t = np.arange(n) * DT
    hits = 0
    for _ in range(400):
        a = steady_averages(t, _series(_ar1(rng, n)), 0.0, angle=17.0, gravity=9.8, correlation_time=TAU)
        iv = a["intervals"]["mean_velocity"]
        hits += abs(iv["mean"]) <= iv["statistical_half_width"]
    assert not a["resolved"] and a["blocks"] == 4 and a["widening"] > 1.0
    assert hits / 400 >= 0.95
    # without tau from a longer span, the window measures its own: too short to, so no value, not resolved
    b = steady_averages(t, _series(_ar1(rng, n)), 0.0, angle=17.0, gravity=9.8)
    assert b["correlation_from"] == "window, not measured" and b["correlation_time"] is None
    assert not b["resolved"]


def test_the_largest_overlap_over_each_block_and_over_the_window():
    """max_overlap_window: each block's largest max_overlap (a spike placed in each block: its height), their
    mean with Student's interval over the blocks, and the window's largest."""
    n_eff = 12
    n = int(round(n_eff * 2 * TAU / DT)) + 1
    t = np.arange(n) * DT
    s = _series(np.zeros(n))
    a = steady_averages(t, s, 0.0, angle=17.0, gravity=9.8, correlation_time=TAU)
    blocks = a["blocks"]
    edges = np.array_split(np.arange(n), blocks)
    spikes = np.linspace(1.0, 2.0, blocks) * 1e-5
    mo = np.full(n, 1e-6)
    for e, h in zip(edges, spikes, strict=True):
        mo[e[len(e) // 2]] = h
    s["max_overlap"] = mo
    iv = steady_averages(t, s, 0.0, angle=17.0, gravity=9.8, correlation_time=TAU)["intervals"]
    w = iv["max_overlap_window"]
    assert w["mean"] == pytest.approx(spikes.mean(), rel=1e-12) and w["blocks"] == blocks
    from scipy.stats import t as student

    hw = student.ppf(0.975, blocks - 1) * spikes.std(ddof=1) / math.sqrt(blocks)
    assert w["half_width"] == pytest.approx(hw, rel=1e-9)
    assert w["window_max"] == pytest.approx(2e-5) and w["n_eff"] == pytest.approx(n_eff, rel=0.01)
    assert "overlap_p99" in iv


@pytest.mark.parametrize("n_eff", [3, 5])
def test_a_window_that_cannot_measure_its_correlation_still_covers_the_mean(n_eff):
    """Without tau_int from a longer span (an undecided record's later half, ``deep._late``), a window of 600
    samples of AR(1) noise holding 3 or 5 effective samples estimates its own correlation, biased low (the
    statistical half-width alone covers the mean in ~88 % of such windows), and the reported interval, which
    adds the bound on a relaxation still to come, covers it in >= 95 % of 300 (measured: 99-100 %)."""
    rng = np.random.default_rng(11 + n_eff)
    n = 600
    g = n / n_eff
    phi = (g - 1) / (g + 1)
    t = np.arange(n) * DT
    hits = 0
    for _ in range(300):
        e = rng.standard_normal(n) * math.sqrt(1 - phi ** 2)
        x = lfilter([1.0], [1.0, -phi], e, zi=[phi * rng.standard_normal()])[0]
        a = steady_averages(t, _series(x), 0.0, angle=17.0, gravity=9.8)
        iv = a["intervals"]["mean_velocity"]
        hits += iv["low"] <= 0.0 <= iv["high"]
    assert a["correlation_from"] == "window, not measured"
    assert hits / 300 >= 0.95, hits
