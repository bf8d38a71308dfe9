"""The vectorisable cube root of Walton's Eq. (1) against the C library's, and the branch-free stiffness
against ``walton.stiffness``."""

import ctypes
import ctypes.util
import platform

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numba import njit

from chuteflow.contact import walton
from chuteflow.contact.cube_root import cube_root

GLIBC = platform.libc_ver()[0] == "glibc"
#: the C library's own cbrt, called from a kernel through ctypes: numpy's np.cbrt is not a reference, as it
#: takes its own SIMD path on CPUs with AVX-512 (it differed from libm on 27,850 of 50,000 values on one)
_LIBM = ctypes.CDLL(ctypes.util.find_library("m")) if GLIBC else None
if _LIBM is not None:
    _libm_cbrt = _LIBM.cbrt
    _libm_cbrt.argtypes, _libm_cbrt.restype = [ctypes.c_double], ctypes.c_double


    @njit
    def _libm_roots(x, out):
        for i in range(x.shape[0]):
            out[i] = _libm_cbrt(x[i])


@njit(fastmath={"contract"}, error_model="numpy")
def _roots(x, out):
    """cube_root in a loop as the Walton chunk calls it (a caller that allows fused multiply-adds)."""
    for i in range(x.shape[0]):
        out[i] = cube_root(x[i])


def _samples(n):
    rng = np.random.default_rng(11)
    x = np.concatenate([rng.uniform(0.0, 1.0, n),  # Eq. (1)'s base lies in (0, 1)
                        10.0 ** rng.uniform(-16.0, 0.0, n),  # down to 1 - (1 - 2^-53)
                        1.0 - rng.uniform(0.0, 1e-6, n // 4),
                        10.0 ** rng.uniform(-300.0, 300.0, n // 4),  # every exponent class mod 3
                        np.ldexp(1.0, np.arange(-1020, 1020))])  # powers of two: each branch of e mod 3
    return x[x > 0.0]


@pytest.mark.skipif(not GLIBC, reason="cube_root runs GNU libc's arithmetic; another libm may round otherwise")
def test_cube_root_is_libm_cbrt_bit_for_bit():
    x = _samples(3_000_000)
    out = np.empty_like(x)
    _roots(x, out)
    ref = np.empty_like(x)
    _libm_roots(x, ref)
    assert ref[:3].tolist() == [_libm_cbrt(v) for v in x[:3].tolist()]  # the kernel calls libm's cbrt
    assert np.array_equal(out, ref)


@pytest.mark.skipif(np.finfo(np.longdouble).eps >= np.finfo(float).eps, reason="needs an extended long double")
def test_cube_root_is_as_accurate_as_glibc_states():
    """On any platform: within 4 ulp of x^(1/3) in extended precision for every class of exponent (glibc's
    double cbrt: up to 3.33 ulp measured here, on 2.5 million values; the error libm-test-ulps allows it)."""
    x = _samples(200_000)
    out = np.empty_like(x)
    _roots(x, out)
    exact = np.cbrt(x.astype(np.longdouble))
    assert np.all(np.abs(out - exact) <= 4 * np.spacing(exact.astype(float)))
    assert cube_root(1.0) == 1.0 and cube_root(8.0) == 2.0 and cube_root(64.0) == 4.0
    assert cube_root(27.0) == 3.0000000000000004  # glibc's cbrt(27), one ulp above 3


finite = st.floats(-2.0, 2.0, allow_nan=False, allow_infinity=False)


@njit(error_model="numpy")
def _branch_free(k0, t, t_star, limit, increasing):
    """The chunk's call (``error_model="numpy"``: a zero room to the limit divides by zero, then is not
    selected)."""
    return walton.stiffness_one_third(k0, t, t_star, limit, increasing)


@settings(max_examples=400, deadline=None)
@given(t=st.floats(0.0, 2.0), t_star=finite, limit=st.floats(0.0, 2.0), increasing=st.booleans())
def test_branch_free_stiffness_is_eq_1_value_for_value(t, t_star, limit, increasing):
    """``stiffness_one_third`` (the chunk's) gives ``stiffness(gamma = 1/3)``'s value in every case: either
    direction, no room to the limit (den <= 0), a base at or beyond 0 and 1."""
    k0 = 28.57
    a = _branch_free(k0, t, t_star, limit, increasing)
    b = walton.stiffness(k0, walton.ONE_THIRD, t, t_star, limit, increasing)
    if GLIBC:
        assert a == b
    else:
        assert a == pytest.approx(b, rel=2.3e-16, abs=0.0)
