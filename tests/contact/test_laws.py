"""The contact laws as pure functions, against their closed forms (force tables; SI units).

Each law is called directly (the compiled numba function), with the history passed in and returned, so
every row checks one equation of Walton (1993) section 2 or of LAMMPS's gran/hooke/history.
"""

import math

import numpy as np
import pytest

from chuteflow.contact import dispatch, hertz, linear, walton, walton_braun

K1, K2 = 100.0, 100.0 / 0.81  # N/m, e = sqrt(K1/K2) = 0.9
A0 = 2e-5 * (1 - K1 / K2)  # alpha_0 (m) after loading to alpha_max = 2e-5 m


# --- Walton-Braun (section 2.1) ---------------------------------------------------------------------
@pytest.mark.parametrize(
    "overlap, alpha_max, force, new_max",
    [
        (1e-5, 0.0, K1 * 1e-5, 1e-5),  # virgin loading: K1 alpha
        (2e-5, 1e-5, K1 * 2e-5, 2e-5),  # loading past alpha_max
        (1.5e-5, 2e-5, K2 * (1.5e-5 - A0), 2e-5),  # unloading: K2 (alpha - alpha_0)
        (A0, 2e-5, 0.0, 2e-5),  # fully unloaded at alpha_0
        (0.5 * A0, 2e-5, 0.0, 2e-5),  # never attractive
    ],
)
def test_walton_braun_force_table(overlap, alpha_max, force, new_max):
    fn, _, a_max = walton_braun.force(K1, K2, 1.0 - K1 / K2, overlap, alpha_max)
    assert fn == pytest.approx(force, rel=1e-12, abs=1e-18)
    assert a_max == new_max


def test_walton_braun_loop_dissipates_its_area():
    """Loading to alpha_max and unloading loses (1/2) K1 (1 - K1/K2) alpha_max^2 = (1 - e^2) of the work."""
    a_max, lost = 0.0, 0.0
    for a in np.linspace(0, 2e-5, 201)[1:]:
        _, d, a_max = walton_braun.force(K1, K2, 1.0 - K1 / K2, a, a_max)
        lost += d
    expected = 0.5 * K1 * (1 - K1 / K2) * 2e-5**2
    assert lost == pytest.approx(expected, rel=1e-12)
    assert lost / (0.5 * K1 * 2e-5**2) == pytest.approx(1 - 0.9**2, rel=1e-12)
    # the energy it would return on unloading is the rest: (1/2) K2 (alpha_max - alpha_0)^2
    assert walton_braun.energy(K1, K2, 2e-5, a_max) == pytest.approx(0.5 * K1 * 2e-5**2 - expected, rel=1e-12)


# --- linear spring-dashpot (LAMMPS gran/hooke/history) ------------------------------------------------
@pytest.mark.parametrize("overlap, speed", [(1e-4, 0.0), (1e-4, 0.3), (2e-4, -0.2)])
def test_linear_normal_force_table(overlap, speed):
    kn, gn, m, dt = 2e5, 50.0, 0.5, 1e-4
    fn, diss = linear.normal_force(kn, gn, overlap, speed, dt, m)
    assert fn == pytest.approx(kn * overlap + m * gn * speed, rel=1e-14)
    assert diss == pytest.approx(m * gn * speed**2 * dt, rel=1e-14, abs=0.0)
    assert linear.normal_energy(kn, overlap) == pytest.approx(0.5 * kn * overlap**2, rel=1e-14)


def test_linear_tangential_elastic_projected_and_damped():
    kt, mu, gt, m = 1e4, 0.5, 25.0, 0.5
    k = np.array([0.0, 0.0, 1.0])
    s_old = np.array([1e-6, 2e-6, 3e-7])  # has a normal part: projected out
    ds = np.array([1e-7, 0.0, 0.0])
    vt = ds / 1e-4
    tx, ty, tz, diss, sx, sy, sz = linear.tangential_force(kt, mu, gt, gt / kt, *k, *ds, *vt, 10.0, m, *s_old)
    s = s_old + ds
    s[2] = 0.0
    np.testing.assert_allclose([sx, sy, sz], s, rtol=1e-14, atol=0)
    np.testing.assert_allclose([tx, ty, tz], kt * s + m * gt * vt, rtol=1e-14, atol=0)
    # below the cap: the dashpot, and the spring energy the projection took, (1/2) kt (s_old . k)^2
    assert diss == pytest.approx(m * gt * vt @ ds + 0.5 * kt * s_old[2] ** 2, rel=1e-14)
    assert linear.tangential_energy(kt, sx, sy, sz) == pytest.approx(0.5 * kt * s @ s, rel=1e-14)


def test_linear_tangential_cap_rescales_the_spring_as_lammps():
    """|T| > mu F_N: T is scaled onto the cone and s reset so that kt s + m* gt v_t is that T."""
    kt, mu, gt, m, fn = 1e4, 0.5, 25.0, 0.5, 1e-3
    ds = np.array([2e-6, -1e-6, 0.0])
    vt = ds / 1e-4
    tx, ty, tz, diss, sx, sy, sz = linear.tangential_force(kt, mu, gt, gt / kt, 0.0, 0.0, 1.0, *ds, *vt, fn, m, 0, 0, 0)
    t = np.array([tx, ty, tz])
    assert np.linalg.norm(t) == pytest.approx(mu * fn, rel=1e-13)
    np.testing.assert_allclose(kt * np.array([sx, sy, sz]) + m * gt * vt, t, rtol=1e-12, atol=1e-18)
    # dissipated: dashpot work plus the spring's trapezoid work kt (s_old + s') / 2 . ds (s_old = 0) less
    # its energy change (1/2) kt |s'|^2
    s_new = np.array([sx, sy, sz])
    expected = m * gt * vt @ ds + 0.5 * kt * s_new @ ds - 0.5 * kt * s_new @ s_new
    assert diss == pytest.approx(expected, rel=1e-12)


# --- Walton's tangential model (section 2.2, Eq. 1) -----------------------------------------------------
K0, MU, FN = 2.0 / 7.0 * K1, 0.5, 1e-3
LIMIT = MU * FN


@pytest.mark.parametrize("gamma", [0.0, 1.0 / 3.0, 1.0, 2.0])
@pytest.mark.parametrize("t, t_star, increasing", [(0.0, 0.0, True), (0.3 * LIMIT, 0.0, True),
                                                   (0.3 * LIMIT, 0.6 * LIMIT, False),
                                                   (-0.2 * LIMIT, 0.4 * LIMIT, False)])
def test_walton_stiffness_is_eq_1(gamma, t, t_star, increasing):
    if increasing:
        expected = K0 * (1 - (t - t_star) / (LIMIT - t_star)) ** gamma
    else:
        expected = K0 * (1 - (t_star - t) / (LIMIT + t_star)) ** gamma
    assert walton.stiffness(K0, gamma, t, t_star, LIMIT, increasing) == pytest.approx(expected, rel=1e-13)


def test_walton_gamma_0_is_a_linear_spring_with_a_cap():
    """gamma = 0: K_T = K0 (Cundall-Strack); T grows K0 ds until it reaches mu F_N."""
    hist = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    step = 0.1 * LIMIT / K0
    ts = []
    for _ in range(15):
        tx, ty, tz, _, t_star, f_prev, direction = walton.force(K0, MU, 0.0, 0.0, 0.0, 1.0, step, 0.0, 0.0, FN, *hist)
        hist = (tx, ty, tz, t_star, f_prev, direction)
        ts.append(tx)
    expected = np.minimum(K0 * step * np.arange(1, 16), LIMIT)
    np.testing.assert_allclose(ts, expected, rtol=1e-12)


def test_walton_history_rotates_with_the_contact_and_turning_point_follows_f_n():
    # T_old lies partly along the new normal: rotated into the tangent plane, magnitude kept
    t_old = np.array([3e-5, 0.0, 4e-5])
    tx, ty, tz, _, t_star, f_prev, _ = walton.force(K0, MU, 1.0 / 3.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 2 * FN,
                                                    *t_old, 1e-5, FN, 1.0)
    assert math.hypot(tx, ty, tz) == pytest.approx(5e-5, rel=1e-13) and tz == 0.0
    assert t_star == pytest.approx(2e-5, rel=1e-13)  # T* scaled by F_N^n / F_N^(n-1) = 2
    assert f_prev == 2 * FN


def test_walton_reversal_sets_the_turning_point():
    """Loading then reversing: T* = T at the reversal, and the unloading stiffness is Eq. (1)'s second form."""
    gamma = 1.0 / 3.0
    hist = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    step = 0.05 * LIMIT / K0
    for _ in range(8):
        tx, ty, tz, _, ts, fp, dr = walton.force(K0, MU, gamma, 0.0, 0.0, 1.0, step, 0.0, 0.0, FN, *hist)
        hist = (tx, ty, tz, ts, fp, dr)
    t_turn = hist[0]
    tx, ty, tz, _, ts, fp, dr = walton.force(K0, MU, gamma, 0.0, 0.0, 1.0, -step, 0.0, 0.0, FN, *hist)
    assert ts == pytest.approx(t_turn, rel=1e-14) and dr == -1.0
    k_t = K0 * (1 - (t_turn - t_turn) / (LIMIT + t_turn)) ** gamma  # = K0 at the turning point
    assert tx == pytest.approx(t_turn - k_t * step, rel=1e-12)


# --- dispatch.contact: the composition used by the engine --------------------------------------------
#: Hertz-Mindlin's parameters here: k_h (Pa), c (tsuji), kind; k_t (Pa), mu, x_t; radii (m)
HERTZ_PN, HERTZ_PT, RI, RJ = (1e7, 0.3, hertz.TSUJI, 0.0), (1.2e7, MU, 0.5, 0.0), 5e-4, 3e-4


@pytest.mark.parametrize("nlaw, tlaw, nh, th", [(dispatch.WALTON_BRAUN, dispatch.WALTON, 1, 6),
                                                (dispatch.LINEAR, dispatch.LINEAR_HISTORY, 0, 3),
                                                (dispatch.HERTZ, dispatch.MINDLIN, 0, 4)])
def test_contact_force_is_minus_fn_k_plus_t_and_couple_is_k_cross_t(nlaw, tlaw, nh, th):
    pn = {dispatch.WALTON_BRAUN: (K1, K2, 0.0, 0.0), dispatch.LINEAR: (K1, 10.0, 0.0, 0.0)}.get(nlaw, HERTZ_PN)
    pt = {dispatch.WALTON: (K0, MU, 1.0 / 3.0, 0.0), dispatch.LINEAR_HISTORY: (K0, MU, 5.0, 0.0)}.get(tlaw, HERTZ_PT)
    k = np.array([0.6, 0.0, 0.8])
    vr = np.array([0.01, 0.02, -0.02])  # approaching: v_r . k < 0
    hist = np.zeros((1, nh + th))
    dt, m = 1e-4, 0.5
    fx, fy, fz, cx, cy, cz, dn, dtan = dispatch.contact(nlaw, tlaw, nh, pn, pt, 1e-5, *k, *vr, m, RI, RJ, dt, dt,
                                                        hist, 0)
    f = np.array([fx, fy, fz])
    fn = -(f @ k)
    t = f + fn * k
    # T is orthogonal to k up to the round-off of forming f = -F_N k + T and t = f + F_N k (operands of size
    # |f|): a few ulps of |f| (an absolute 1e-18 is below one ulp of these 0.02-0.05 N forces; it failed on
    # 2026-12-17's machine with |T . k| = 6.9e-18 N, 1.2 ulp of |T|)
    assert fn > 0 and abs(t @ k) < 8 * np.finfo(float).eps * np.linalg.norm(f)
    np.testing.assert_allclose([cx, cy, cz], np.cross(k, t), rtol=1e-12, atol=1e-20)
    vt = vr - (vr @ k) * k
    np.testing.assert_allclose(t / np.linalg.norm(t), vt / np.linalg.norm(vt), rtol=1e-9)  # T along v_t
    # the composition is exactly the two laws on the contact's geometry: F_N, the normal loss, the tangential
    # force, its loss and the history each law writes (from a virgin contact)
    vn = vr @ k
    ds = (vr - vn * k) * dt
    if nlaw == dispatch.WALTON_BRAUN:
        fn_law, dn_law, a_max = walton_braun.force(K1, K2, 0.0, 1e-5, 0.0)
        assert hist[0, 0] == a_max == 1e-5
    elif nlaw == dispatch.LINEAR:
        fn_law, dn_law = linear.normal_force(K1, 10.0, 1e-5, -vn, dt, m)
    else:  # R* = r_i r_j / (r_i + r_j)
        fn_law, dn_law, a, eta = hertz.normal_force(*HERTZ_PN[:3], 1e-5, -vn, dt, m, RI * RJ / (RI + RJ))
    assert fn == pytest.approx(fn_law, rel=1e-14) and dn == dn_law
    if tlaw == dispatch.WALTON:
        tx, ty, tz, dt_law, t_star, f_prev, direction = walton.force(K0, MU, 1.0 / 3.0, *k, *ds, fn_law, 0.0, 0.0,
                                                                     0.0, 0.0, 0.0, 0.0)
        spring = np.array([tx, ty, tz])
        np.testing.assert_array_equal(hist[0, nh + 3:], [t_star, f_prev, direction])
    elif tlaw == dispatch.LINEAR_HISTORY:
        tx, ty, tz, dt_law, *spring = linear.tangential_force(K0, MU, 5.0, 0.0, *k, *ds, *(vr - vn * k), fn_law, m,
                                                              0.0, 0.0, 0.0)
    else:  # the history keeps this step's contact radius
        tx, ty, tz, dt_law, *spring = hertz.tangential_force(*HERTZ_PT[:3], *k, *ds, *(vr - vn * k), fn_law, a, eta,
                                                             0.0, 0.0, 0.0, 0.0)
        assert hist[0, nh + 3] == a
    np.testing.assert_allclose(t, [tx, ty, tz], rtol=1e-12, atol=1e-12 * np.linalg.norm(t))
    np.testing.assert_array_equal(hist[0, nh:nh + 3], spring)
    assert np.any(hist[0, nh:nh + 3] != 0.0) and dtan == dt_law
