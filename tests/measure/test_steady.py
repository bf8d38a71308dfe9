"""Steady-state detection and regime verdicts on synthetic series with known answers."""

import json
import math

import numpy as np
import pytest

from chuteflow.measure import RegimeDetector, trend
from chuteflow.measure.correlation import integrated_time
from chuteflow.measure.steady import (
    block_interval,
    equivalence,
    stationary_start,
    t_quantile,
    t_sf,
    widened_interval_of_blocks,
)

D, M, G = 1e-3, 1.492e-6, 9.8
N = 500
DT = 0.01  # s between samples, as a run's default output.timeseries_interval
WINDOW = 0.5  # s, the default run.steady_window (the shortest steady window)
G_SIN = G * math.sin(math.radians(17.0))


def _detector(**kw):
    kw.setdefault("angle", 17.0)
    return RegimeDetector(WINDOW, diameter=D, mass=M, gravity=G, **kw)


def _ar1(rng, n, phi, sigma):
    """AR(1) noise with innovation sd sigma: correlation time -DT / ln(phi)."""
    e = np.zeros(n)
    w = rng.normal(0, sigma, n)
    for i in range(1, n):
        e[i] = phi * e[i - 1] + w[i]
    return e


def _kinetic(u, spread=0.2):
    return 0.5 * N * M * u * u * (1 + spread)


def _verdicts(det, t, u, every=5):
    """(time, regime, steady_from) at every ``every``-th sample, as a run would see them."""
    out = []
    k = _kinetic(u)
    for end in range(10, t.size + 1, every):
        det.compute(t[:end], u[:end], k[:end], N)
        out.append((float(t[end - 1]), det.regime, det.steady_from))
    return out


# ---- the statistics ------------------------------------------------------------------------------------
def test_student_t_closed_forms():
    assert t_sf(0.0, 7.3) == pytest.approx(0.5)
    assert t_sf(1.0, 1.0) == pytest.approx(0.25, abs=1e-13)  # Cauchy
    for t in (0.3, 1.7, 4.0, -2.2):
        assert t_sf(t, 2.0) == pytest.approx(0.5 - t / (2 * math.sqrt(t * t + 2)), abs=1e-13)
    assert t_quantile(0.975, 1e9) == pytest.approx(1.959964, abs=1e-5)


def test_inefficiency_of_ar1_noise_is_its_closed_form():
    """AR(1) with coefficient phi: g = (1 + phi) / (1 - phi) (within 15 % on 20,000 samples)."""
    rng = np.random.default_rng(1)
    for phi in (0.0, 0.5, 0.9):
        ct = integrated_time(_ar1(rng, 20000, phi, 1.0))
        assert ct.measured and ct.g == pytest.approx((1 + phi) / (1 - phi), rel=0.15)


def test_trend_false_positive_rate_under_correlated_noise():
    """AR(1) noise, phi = 0.9, no trend: the corrected test rejects at about alpha (< 2 alpha)."""
    rng = np.random.default_rng(7)
    t = np.arange(400.0) * DT
    rejected = 0
    for _ in range(300):
        tr = trend(t, _ar1(rng, t.size, 0.9, 1.0))
        rejected += tr["p_two"] < 0.05
        assert tr["n_eff"] < t.size / 5
    assert rejected / 300 < 0.10
    tr = trend(t, 3.0 + 0.01 * t + rng.normal(0, 0.0005, t.size))
    assert tr["slope"] == pytest.approx(0.01, rel=0.05) and tr["p_pos"] < 1e-10


def test_equivalence_needs_the_interval_inside_the_tolerance():
    """TOST: a drift of 0.8 tol is equivalent when the interval is narrow, not when noise widens it past
    the tolerance; a drift beyond the tolerance never is."""
    rng = np.random.default_rng(2)
    t = np.arange(300) * DT
    assert equivalence(t, 1.0 + rng.normal(0, 0.001, t.size), 0.05)["equivalent"]
    e = equivalence(t, 1.0 + 0.04 * t / t[-1] + rng.normal(0, 0.001, t.size), 0.05)
    assert e["equivalent"] and e["drift"] == pytest.approx(0.04, abs=0.002) and e["bound"] < 0.05
    e = equivalence(t, 1.0 + 0.04 * t / t[-1] + rng.normal(0, 0.05, t.size), 0.05)
    assert not e["equivalent"] and e["bound"] > 0.05
    assert not equivalence(t, 1.0 + 0.06 * t / t[-1] + rng.normal(0, 0.001, t.size), 0.05)["equivalent"]


def test_block_interval_covers_the_mean_of_correlated_noise():
    """95 % intervals of AR(1) noise (phi = 0.9) from 10 blocks cover the true mean 0 in 90-99 % of 400."""
    rng = np.random.default_rng(11)
    hits = 0
    for _ in range(400):
        b = block_interval(_ar1(rng, 1000, 0.9, 1.0), 10)
        hits += b["low"] <= 0.0 <= b["high"]
    assert 0.90 <= hits / 400 <= 0.99


def test_block_interval_of_a_measure_is_centred_on_the_whole_windows_value():
    """Half-width t_{n-1, 0.975} s / sqrt(n) times the widening, about ``centre`` where given (else the blocks'
    mean); a ratio of means a / b (a ~ 2, b ~ 1, sd 0.3 per block, 10 blocks: a block's ratio biased by ~9 %)
    centred on the whole window's ratio covers the truth 2 in 94-98.5 % of 2000, and the value printed with
    the interval always lies in it."""
    v = [1.0, 2.0, 4.0, 5.0]
    hw = t_quantile(0.975, 3) * float(np.std(v, ddof=1)) / 2.0
    iv = widened_interval_of_blocks(v, 2.0, 7.5, centre=2.5)
    assert iv["mean"] == 2.5 and iv["half_width"] == pytest.approx(2.0 * hw) and iv["n_eff"] == 7.5
    assert iv["low"] == pytest.approx(2.5 - 2.0 * hw) and iv["widening"] == 2.0
    assert widened_interval_of_blocks(v)["mean"] == 3.0
    assert widened_interval_of_blocks(v, centre=math.nan)["mean"] == 3.0
    rng = np.random.default_rng(5)
    hits = 0
    for _ in range(2000):
        a, b = 2.0 + 0.3 * rng.standard_normal(10), 1.0 + 0.3 * rng.standard_normal(10)
        whole = a.mean() / b.mean()
        iv = widened_interval_of_blocks(a / b, centre=whole)
        assert iv["low"] <= whole <= iv["high"]
        hits += iv["low"] <= 2.0 <= iv["high"]
    assert 0.94 <= hits / 2000 <= 0.985


def test_stationary_start_is_after_the_transient():
    """U = 0.8 + 0.3 exp(-t / 0.3 s) + noise: MSER-5 truncates where the transient is below the noise."""
    rng = np.random.default_rng(3)
    t = np.arange(0, 6, DT)
    u = 0.8 + 0.3 * np.exp(-t / 0.3) + rng.normal(0, 0.005, t.size)
    t0 = t[stationary_start(u)]
    assert 0.9 <= t0 <= 2.0  # 0.3 exp(-t0/0.3) is 0.015 (3 noise sd) at 0.9 s


# ---- the verdicts --------------------------------------------------------------------------------------
@pytest.mark.parametrize("u_inf,amplitude,tau", [(0.8, 0.3, 0.5), (0.8, 0.3, 2.0), (2.3, -1.3, 1.0),
                                                 (2.3, 0.7, 1.0)])
def test_exponential_relaxation_is_steady_only_once_settled_and_never_accelerating(u_inf, amplitude, tau):
    """U = U_inf + A exp(-t / tau), from above (A > 0) and from below (A < 0, the 20 per d^2 bed started at
    1 m/s): never accelerating; steady only once settled; and steady in the end."""
    rng = np.random.default_rng(4)
    t = np.arange(0, 14 * tau + 2, DT)
    u = u_inf + amplitude * np.exp(-t / tau) + _ar1(rng, t.size, 0.9, 0.002)
    det = _detector(friction=0.4)
    seen = _verdicts(det, t, u)
    assert all(r != "accelerating" for _, r, _ in seen)
    steady = [(when, t0) for when, r, t0 in seen if r == "steady"]
    assert steady, "a settled relaxation must end steady"
    when, t0 = steady[0]
    # settled when declared: the remaining deviation and the acceleration are inside the tolerances, and
    # the window's start within twice them (a run averages after the verdict)
    assert abs(amplitude) * math.exp(-when / tau) < det.rel_tol * u_inf
    assert abs(amplitude) / tau * math.exp(-when / tau) < det.acceleration_tol * G_SIN
    assert abs(amplitude) * math.exp(-t0 / tau) < 2 * det.rel_tol * u_inf
    assert abs(amplitude) / tau * math.exp(-t0 / tau) < 2 * det.acceleration_tol * G_SIN
    json.dumps(det.evidence, allow_nan=False)


def test_constant_acceleration_is_accelerating():
    """U = 0.5 + 1.0 t (m/s) with noise and no steady state: accelerating once the later half of the run
    spans accelerating_span (2 s), the growth persisting over it."""
    rng = np.random.default_rng(5)
    t = np.arange(0, 6, DT)
    u = 0.5 + 1.0 * t + _ar1(rng, t.size, 0.9, 0.003)
    seen = _verdicts(_detector(friction=0.4), t, u)
    first = next((when, r) for when, r, _ in seen if r != "undecided")
    assert first[1] == "accelerating"
    assert 4.0 - 2 * DT <= first[0] <= 4.5  # the later half must span accelerating_span = 2 s
    later = [r for when, r, _ in seen if when >= first[0]]
    assert later.count("accelerating") >= 0.75 * len(later) and "steady" not in later


def test_constant_initial_acceleration_of_a_bed_below_its_steady_speed_is_not_accelerating():
    """The 20 per d^2 bed from 1 m/s: U rises at ~1.4 m/s^2 to 2.7 m/s by 1.4 s, overshooting its steady
    speed, and only then relaxes; the persisting early growth is not an accelerating verdict."""
    rng = np.random.default_rng(13)
    t = np.arange(0, 1.6, DT)
    u = 1.0 + 1.2 * t + _ar1(rng, t.size, 0.9, 0.002)
    assert all(r != "accelerating" for _, r, _ in _verdicts(_detector(friction=0.4), t, u))


def test_sliding_bed_below_tan_theta_is_accelerating_and_never_steady():
    """mu = 0.2 < tan 17 deg: no steady state exists; U grows at g (sin - mu cos)."""
    rng = np.random.default_rng(6)
    det = _detector(friction=0.2)
    a = det.expected_acceleration()
    assert a == pytest.approx(G * (math.sin(math.radians(17)) - 0.2 * math.cos(math.radians(17))))
    t = np.arange(0, 2, DT)
    u = 1.0 + a * t + rng.normal(0, 0.01, t.size)
    seen = _verdicts(det, t, u)
    assert seen[-1][1] == "accelerating"
    assert det.evidence["accelerating"]["acceleration_ratio"] == pytest.approx(1.0, rel=0.1)
    plateau = 0.8 + rng.normal(0, 0.003, 500)
    tt = np.arange(500) * DT
    assert _detector(friction=0.2).compute(tt, plateau, _kinetic(plateau), N).evidence["steady"]["possible"] is False
    assert _detector(friction=0.4).compute(tt, plateau, _kinetic(plateau), N).regime == "steady"


def test_long_correlation_time_needs_a_longer_window():
    """The same noise amplitude (5 % of U) with a 5x longer correlation time: steady is declared later
    (median over 6 realisations; never within 20 s counts as 20 s), and always on >= min_eff samples."""
    t = np.arange(0, 20, DT)
    first = {0.9: [], 0.98: []}  # tau = 0.095 s and 0.5 s
    for seed in range(6):
        rng = np.random.default_rng(100 + seed)
        for phi in first:
            e = _ar1(rng, t.size, phi, 1.0)
            u = 0.8 + 0.04 * e / e.std()
            det = _detector(friction=0.4)
            seen = _verdicts(det, t, u, every=10)
            when = next((w for w, r, _ in seen if r == "steady"), None)
            first[phi].append(20.0 if when is None else when)
            if when is not None:
                end = int(round(when / DT)) + 1
                det.compute(t[:end], u[:end], _kinetic(u[:end]), N)
                assert det.regime == "steady" and det.evidence["steady"]["n_eff"] >= det.min_eff
    assert np.median(first[0.98]) > 1.5 * np.median(first[0.9])


def test_small_real_drift_in_a_short_window_is_not_steady():
    """A drift of 0.1 m/s^2 (the default run's decay, 0.87 -> 0.79 m/s in 0.8 s) in a quiet series is not
    steady however little noise there is: it is 2.3x the acceleration tolerance."""
    t = np.arange(0, 1.5, DT)
    u = 0.87 - 0.1 * t + 1e-4 * np.sin(40 * t)
    det = _detector(friction=0.4).compute(t, u, _kinetic(u), N)
    assert det.regime != "steady"
    acc = det.evidence["steady"]["tests"]["acceleration"]
    assert not acc["equivalent"] and acc["acceleration"] == pytest.approx(-0.1, rel=0.05)


def test_too_few_samples_and_a_short_series_are_undecided():
    rng = np.random.default_rng(9)
    t = np.arange(0, 0.8 * WINDOW, DT)
    u = 0.5 + rng.normal(0, 0.003, t.size)
    det = _detector().compute(t, u, _kinetic(u), N)
    assert det.regime == "undecided" and det.evidence["steady"]["covered"] is False
    assert _detector().compute(t[:5], u[:5], _kinetic(u[:5]), N).evidence["reason"]


def test_layer_profiles_that_drift_refuse_steady():
    """A constant U with a bottom-layer solids fraction falling by 0.05: not steady (phi_tol 0.02)."""
    rng = np.random.default_rng(10)
    t = np.arange(0, 4, DT)
    u = 0.8 + rng.normal(0, 0.002, t.size)
    vel = np.column_stack([u * f for f in (0.5, 0.9, 1.1, 1.3)])
    phi = np.column_stack([np.full(t.size, p) for p in (0.55, 0.5, 0.45, 0.3)]) + rng.normal(0, 0.002, (t.size, 4))
    ok = _detector(friction=0.4).compute(t, u, _kinetic(u), N, {"velocity": vel, "solids_fraction": phi})
    assert ok.regime == "steady"
    phi[:, 0] -= 0.05 * t / t[-1]
    bad = _detector(friction=0.4).compute(t, u, _kinetic(u), N, {"velocity": vel, "solids_fraction": phi})
    assert bad.regime != "steady" and not bad.evidence["steady"]["tests"]["layer_solids_fraction_1"]["equivalent"]


def test_exponential_decay_is_arrested_early():
    """K = 5 m g d N exp(-t / 0.3 s): < 1e-3 m g d per sphere after 2.6 s; arrested an early window later."""
    rng = np.random.default_rng(12)
    t = np.arange(0, 5, DT)
    k = 5.0 * N * M * G * D * np.exp(-t / 0.3) * (1 + 0.05 * rng.normal(size=t.size))
    u = np.sqrt(k / (0.5 * N * M))
    det = _detector()
    when = None
    for end in range(10, t.size + 1):
        det.compute(t[:end], u[:end], k[:end], N)
        if det.regime != "undecided":
            when = t[end - 1]
            break
    t_below = 0.3 * math.log(5.0 / 1e-3)
    assert det.regime == "arrested" and det.stop
    assert t_below < when < t_below + det.early_window + 2 * DT
    assert _detector().compute(t, np.zeros(t.size), np.zeros(t.size), N).regime == "arrested"


@pytest.mark.parametrize("tau_r", [0.3, 2.0])
def test_relaxation_bound_covers_the_relaxation_still_to_come(tau_r):
    """U = 0.8 + 0.24 exp(-t / tau_r) + AR(1) noise (sd 0.024, tau_int 0.15 s) over 4 tau_r + 10 s: the 95 %
    bound on what is left at t = 2 tau_r is at least the truth (an unbounded one, inf, counts) in >= 90 % of
    100 series (binomial: 95 % gives >= 90 with probability 0.98), and it shrinks as the relaxation dies
    out."""
    from chuteflow.measure.steady import relaxation_bound

    rng = np.random.default_rng(int(10 * tau_r))
    t = np.arange(1, int((4 * tau_r + 10.0) / DT) + 1) * DT
    at = 2.0 * tau_r
    truth = 0.24 * math.exp(-at / tau_r)
    g = 2 * 0.15 / DT
    phi = (g - 1) / (g + 1)
    hits, later = 0, []
    for _ in range(100):
        noise = _ar1(rng, t.size, phi, 0.024 * math.sqrt(1 - phi * phi))
        u = 0.8 + 0.24 * np.exp(-t / tau_r) + noise
        rb = relaxation_bound(t, u, [at, t[-1]])
        hits += rb["bound"] >= truth
        later.append(rb["bounds"][1])
    assert hits >= 90, hits
    assert np.median(later) < truth


def test_relaxation_bound_before_the_first_finite_sample():
    """A series that starts later than the run (its first samples NaN, as a quantity the code began to record
    in a resumed run): a time before its first finite sample is bounded as at that sample, a finite bound
    with no overflow, and no smaller than the bound there."""
    import warnings

    from chuteflow.measure.steady import relaxation_bound

    rng = np.random.default_rng(5)
    t = np.arange(1, 2001) * DT
    u = 0.8 + 0.24 * np.exp(-t / 2.0) + 0.01 * rng.standard_normal(t.size)
    u[:500] = np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        rb = relaxation_bound(t, u, [t[0], t[500], t[-1]])
    assert np.isfinite(rb["bounds"]).all()
    assert rb["bounds"][0] == rb["bounds"][1] > rb["bounds"][2]
