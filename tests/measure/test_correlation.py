"""The correlation-time estimator against series of known tau_int, and against its reference (ArviZ)."""

import math

import numpy as np
import pytest
from scipy.signal import lfilter

from chuteflow.measure.correlation import TRUST, autocorrelation, geyer, integrated_time

N = 600  # samples per series: a steady window of 6 s at the runner's 0.01 s
SERIES = 400  # per level


def ar1(rng, phi: float, shape) -> np.ndarray:
    """Unit-variance AR(1) series (rows), started in their stationary law."""
    e = rng.standard_normal(shape) * math.sqrt(1.0 - phi * phi)
    e[..., 0] = rng.standard_normal(shape[:-1])
    return lfilter([1.0], [1.0, -phi], e, axis=-1)


def phi_of(g: float) -> float:
    """The AR(1) coefficient of inefficiency g = (1 + phi) / (1 - phi)."""
    return (g - 1.0) / (g + 1.0)


def ar1_series(rng, n_eff: float) -> np.ndarray:
    return ar1(rng, phi_of(N / n_eff), (SERIES, N))


def two_ar1_series(rng, n_eff: float, slow: float = 0.8, ratio: float = 10.0) -> np.ndarray:
    """A slow AR(1) of variance ``slow`` plus a fast one ``ratio`` times quicker (g - 1 in proportion):
    g = slow g_s + (1 - slow) g_f, a wandering mean under fast noise, as a chute's mean velocity."""
    g = N / n_eff
    g_s = (g - (1.0 - slow) * (1.0 - 1.0 / ratio)) / (slow + (1.0 - slow) / ratio)
    g_f = (g_s - 1.0) / ratio + 1.0
    return (math.sqrt(slow) * ar1(rng, phi_of(g_s), (SERIES, N))
            + math.sqrt(1.0 - slow) * ar1(rng, phi_of(g_f), (SERIES, N)))


def detrend(x: np.ndarray) -> np.ndarray:
    t = np.arange(x.shape[-1], dtype=float)
    a = np.vander(t - t.mean(), 2)
    coef, *_ = np.linalg.lstsq(a, x.T, rcond=None)
    return x - (a @ coef).T


MAKERS = {"ar1": ar1_series, "two_ar1": two_ar1_series}


@pytest.mark.parametrize("fitted", [1, 2])
@pytest.mark.parametrize("kind", sorted(MAKERS))
def test_median_relative_error_of_tau_int_within_10_percent_from_20_effective_samples(kind, fitted):
    rng = np.random.default_rng(11 + fitted)
    for n_eff in (20, 50, 100):
        x = MAKERS[kind](rng, n_eff)
        if fitted == 2:
            x = detrend(x)
        est = [integrated_time(row, 0.01, fitted=fitted) for row in x]
        tau = 0.5 * (N / n_eff) * 0.01
        rel = np.array([c.tau_int_estimate / tau - 1.0 for c in est])
        assert abs(float(np.median(rel))) <= 0.10, (kind, fitted, n_eff, float(np.median(rel)))


@pytest.mark.parametrize("fitted", [1, 2])
@pytest.mark.parametrize("kind", sorted(MAKERS))
def test_a_series_of_at_most_5_effective_samples_is_rarely_measured_at_10_or_more(kind, fitted):
    rng = np.random.default_rng(23 + fitted)
    for n_eff in (2, 3, 4, 5):
        x = MAKERS[kind](rng, n_eff)
        if fitted == 2:
            x = detrend(x)
        est = [integrated_time(row, 0.01, fitted=fitted) for row in x]
        wrong = np.mean([c.n_eff is not None and c.n_eff >= 10 for c in est])
        assert wrong <= 0.05, (kind, fitted, n_eff, wrong)
        # where not measured, the estimate is a bound, never a value
        for c in est:
            if not c.measured:
                assert c.tau_int is None and c.n_eff is None
                assert c.bound >= 0.5 * (N / TRUST) * 0.01 - 1e-15


def test_series_of_many_effective_samples_are_measured():
    rng = np.random.default_rng(5)
    x = ar1_series(rng, 100)
    assert np.mean([integrated_time(row).measured for row in x]) >= 0.97


def test_geyer_equals_arviz_ess_of_one_chain():
    diag = pytest.importorskip("arviz.stats.diagnostics")
    rng = np.random.default_rng(0)
    for trial in range(300):
        n = int(rng.integers(5, 800))
        x = ar1(rng, float(rng.uniform(-0.9, 0.999)), (n,)) if trial % 5 else rng.standard_normal(n)
        g, _ = geyer(autocorrelation(x), n)
        # the private _ess: the public ess(method="mean") first splits the chain in two
        assert g == pytest.approx(n / diag._ess(x[None, :]), rel=1e-12, abs=0)


def test_white_noise_and_a_constant():
    rng = np.random.default_rng(1)
    c = integrated_time(rng.standard_normal(5000))
    assert c.measured and c.g == pytest.approx(1.0, abs=0.1)
    k = integrated_time(np.full(100, 3.0))
    assert k.g == 1.0 and k.measured
    short = integrated_time(np.arange(3.0))
    assert not short.measured and short.tau_int is None
