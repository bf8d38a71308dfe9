"""The integrated correlation time of a series, and whether the series is long enough to measure it.

For samples y_k equally spaced by Delta (s), the statistical inefficiency is g = 1 + 2 sum_{k>=1} rho_k
(rho_k the autocorrelation at lag k), the effective sample count n_eff = n / g and the integrated
correlation time tau_int = g Delta / 2 (s): the variance of the series' mean is sigma^2 g / n.

- **rho_k**: the FFT autocovariance of the mean-subtracted series over n, as one chain of ArviZ's ``ess``
  (``rho_k = 1 - (s^2 - c_k) / c_0`` with the unbiased variance s^2 = c_0 n / (n - 1)).
- **The sum**: Geyer's initial monotone sequence (C. J. Geyer, Stat. Sci. 7, 473 (1992), sec. 3.3): the
  pair sums Gamma_m = rho_2m + rho_2m+1 are summed while positive and made non-increasing; g_raw =
  -1 + 2 sum_m Gamma_m, exactly as ArviZ's ``ess(method="mean")`` for one chain (``geyer`` returns n / that
  ESS, the test checks it to round-off).  It needs no tuning constant, unlike Sokal's window (c = 5 in emcee),
  and on AR(1) noise it is far less often fooled by a short series than the window (below).
- **The fitted parameters**: residuals of ``fitted`` fitted parameters (1: the mean; 2: a line) have
  autocorrelations biased low by about ``fitted`` g / n at every lag, so summed over the M lags used the raw
  sum is short by 2 M fitted g / n: g = g_raw / (1 - 2 M fitted / n) (the bias of
  the sample autocovariance about a fitted mean: Sokal 1996, sec. 3; Chodera 2016).  Where 2 M fitted / n >
  3/4 nothing is measured.
- **Measured or not**: a series that spans fewer than ``TRUST`` = 30 of its inefficiencies (n < 30 g,
  i.e. fewer than 30 effective samples) does not measure its correlation: its estimate is biased low (the
  subtracted mean absorbs the slow part of a short series) and is given only as a lower bound, tau_int >=
  max(g, n / 30) Delta / 2, never as a value.  The criterion is emcee's ``integrated_time(tol=50)``
  (D. Foreman-Mackey et al., PASP 125, 306 (2013); emcee's tau is this g), at the 30 calibrated below.

Calibration (``tests/measure/test_correlation.py``, 600 samples, AR(1) and a sum of two AR(1) processes of
known tau_int): the median of tau_int's relative error is within 10 % at true n_eff >= 20, and a series of
true n_eff <= 5 is reported as measured with n_eff >= 10 in <= 5 % of series (the Sokal window with c = 3,
this module's predecessor: 13-25 % at true n_eff 3-5).  One series of n_eff 20 fixes its tau_int only to
about +-25 % (the estimator's own scatter); at true n_eff 50, 90 % of series are measured.

Where the calibration is tight (2000 series of 600 samples each, medians of the relative error of the
estimate, measured or not): AR(1) -0.06 at n_eff 20, -0.01 at 50; the tests' mixture (80 % of the
variance in the slow part, 10 times slower) -0.10 at 20, -0.05 at 50, 0.00 at 100, so the test at n_eff 20
sits at its line.  The bias is the tail that Geyer's sequence cuts where noise first makes a pair sum
negative, and it grows as the slow part carries less of the variance, since the series then holds fewer
effective samples of it: half the variance in a part 10 times slower gives -0.23, -0.10, -0.04 at n_eff 20,
50, 100, and 6 % of its series of true n_eff 5 are measured at n_eff >= 10; a fifth of it gives -0.40,
-0.27, -0.17, -0.05 at 20, 50, 100, 200.  Such a series' n_eff is overstated, so an interval resting on it
alone is short: ``averages`` widens it with block means and the relaxation bound (on these mixtures its
reported interval covers the mean in >= 99 % of windows that estimate their own correlation).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

#: a series measures its correlation only if it spans at least TRUST inefficiencies (emcee's ``tol``)
TRUST = 30.0


@dataclasses.dataclass(frozen=True)
class CorrelationTime:
    """The correlation of one series (module docstring): read-only results.

    ``g`` the estimated inefficiency (>= 1; biased low when not ``measured``), ``n`` samples, ``spacing``
    Delta (s), ``lag`` the last lag summed, ``measured`` (n >= TRUST g).
    """

    g: float
    n: int
    spacing: float
    lag: int
    measured: bool

    @property
    def tau_int(self) -> float | None:
        """The integrated correlation time (s), None where the series does not measure it."""
        return 0.5 * self.g * self.spacing if self.measured else None

    @property
    def tau_int_estimate(self) -> float:
        """The estimate (s) whether measured or not (a lower bound in spirit when not: see ``bound``)."""
        return 0.5 * self.g * self.spacing

    @property
    def g_bound(self) -> float:
        """g where measured; else the lower bound on it, max(g, n / TRUST) (at most TRUST effective samples):
        the inefficiency a test may use when it must go on without a measured one."""
        return self.g if self.measured else max(self.g, self.n / TRUST)

    @property
    def bound(self) -> float | None:
        """Where not measured: tau_int >= this (s), ``g_bound`` Delta / 2; None where measured."""
        return None if self.measured else 0.5 * self.g_bound * self.spacing

    @property
    def n_eff(self) -> float | None:
        """n / g where measured, else None (the series holds fewer than n / ``g_bound``)."""
        return self.n / self.g if self.measured else None


def autocorrelation(x) -> np.ndarray:
    """rho_k, k = 0..n-1, of the series x as ArviZ computes it for one chain (module docstring)."""
    x = np.asarray(x, dtype=float)
    n = x.size
    y = x - x.mean()
    m = 1 << int(2 * n - 1).bit_length()
    f = np.fft.rfft(y, n=m)
    c = np.fft.irfft(f * np.conj(f), n=m)[:n] / n
    if not c[0] > 0.0:
        return np.zeros(n)
    rho = 1.0 - (c[0] * n / (n - 1.0) - c) / c[0]
    rho[0] = 1.0
    return rho


def geyer(rho, n: int) -> tuple[float, int]:
    """(g_raw, last lag summed) from the autocorrelation ``rho`` of n samples by Geyer's initial monotone
    sequence, step for step as ArviZ's one-chain ``ess`` (g_raw = n / ess): pairs m = 1, 2, ... (lags 2m,
    2m + 1) are looked at while the previous pair's sum is positive and 2 m - 1 < n - 3; the pairs before
    the last one looked at, K, are summed as a non-increasing sequence, and rho_2K is added (where the
    pair K ended the sequence, only if positive)."""
    rho = np.asarray(rho, dtype=float)
    m_max = (n - 3) // 2
    if n < 5 or m_max < 1 or not 1.0 + rho[1] > 0.0:
        return max(0.0, 1.0 / math.log10(max(n, 2))), 0
    m = np.arange(1, m_max + 1)
    sums = rho[2 * m] + rho[2 * m + 1]
    ends = np.nonzero(sums <= 0.0)[0]
    if ends.size:  # pair K ends it: not kept, and rho_2K counts only if positive
        k = int(ends[0]) + 1
        extra = rho[2 * k] if (rho[2 * k] > 0.0 or sums[k - 1] == 0.0) else 0.0
    else:  # the last pair looked at is K = m_max: its rho_2K counts as it is
        k = m_max
        extra = rho[2 * k]
    pairs = np.concatenate([[1.0 + rho[1]], sums[:k - 1]])  # pairs 0..K-1
    g = -1.0 + 2.0 * float(np.minimum.accumulate(pairs).sum()) + float(extra)
    return max(g, 1.0 / math.log10(n)), 2 * k


def integrated_time(x, spacing: float = 1.0, fitted: int = 1) -> CorrelationTime:
    """The correlation of the series x (residuals of ``fitted`` fitted parameters), samples ``spacing``
    (s) apart: the inefficiency corrected for the fit and whether the series measures it (docstring)."""
    x = np.asarray(x, dtype=float)
    n = int(x.size)
    if n < 4 or not np.all(np.isfinite(x)):
        return CorrelationTime(float(max(n, 1)), n, float(spacing), 0, False)
    if float(np.ptp(x)) <= np.finfo(float).resolution * max(1.0, float(np.max(np.abs(x)))):
        return CorrelationTime(1.0, n, float(spacing), 0, n >= TRUST)  # a constant: no correlation
    g_raw, lag = geyer(autocorrelation(x), n)
    frac = 2.0 * (lag + 1) * fitted / n
    if frac >= 0.75:
        return CorrelationTime(float(n), n, float(spacing), lag, False)
    g = max(g_raw / (1.0 - frac), 1.0)
    return CorrelationTime(float(g), n, float(spacing), lag, bool(n >= TRUST * g))
