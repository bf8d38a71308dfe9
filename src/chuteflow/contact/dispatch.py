"""The per-contact kernel: calls the contact laws by their registry ids and keeps their history.

numba's disk cache cannot key a kernel on the compiled functions it closes over (their pickled form
changes from process to process), so the kernels take the law ids as arguments instead and branch here.
The laws are pure functions of scalars (parameters, geometry, history in -> force, dissipation, history
out); this module alone reads and writes the history table (a law call that takes the history array costs a
large share of the pair kernel: ``benchmarks/README.md``).  ``contact`` and the laws' force functions are
inlined into the kernels by numba (``inline="always"``, which the pair kernel's time shows).  A law's
parameters are read from its row by the law's own index constants (:mod:`chuteflow.contact.rows`).  A new
law gets an id here, its entry in ``registry.py`` and a branch in each function below.  Because kernels inline code from
other files, the compiled kernels are cached by a hash of all sources (:mod:`chuteflow._kernel_cache`).
"""

from numba import njit

from . import hertz, linear, rolling, walton, walton_braun

WALTON_BRAUN = 0
LINEAR = 1
HERTZ = 2
WALTON = 0
LINEAR_HISTORY = 1
MINDLIN = 2
ROLLING_NONE = 0
ROLLING_SDS = 1


@njit(cache=True, inline="always")
def contact(nlaw, tlaw, tcol, pn, pt, overlap, kx, ky, kz, vrx, vry, vrz, m_eff, ri, rj, dt, dt_disp, hist, row):
    """One contact: returns force on i (3), k x T (3), normal and tangential dissipation (J).

    Geometry (Walton 1993, section 2.2): k the unit vector from i to j, ``overlap`` alpha (m), v_r the
    velocity of j's surface relative to i's at the contact (m/s); the surface displacement fed to the
    tangential law is v_t dt_disp (m).  ``ri``, ``rj`` the radii (m; rj = 0 for the base plane), from which
    a law that needs it takes R* = ri rj / (ri + rj) (R* = ri on the plane).  ``pn`` and ``pt`` are the
    laws' parameter rows (:mod:`chuteflow.contact.rows`, read by each law's names); ``hist[row, :tcol]`` is
    the normal law's history, ``hist[row, tcol:]`` the tangential law's.
    """
    vn = vrx * kx + vry * ky + vrz * kz
    a = 0.0  # the contact radius and the normal dashpot's coefficient (hertz), for mindlin
    eta = 0.0
    if nlaw == WALTON_BRAUN:
        fn, dn, a_max = walton_braun.force(pn[walton_braun.K_LOAD], pn[walton_braun.K_UNLOAD], pn[walton_braun.LOSS],
                                           overlap, hist[row, 0])
        hist[row, 0] = a_max
    elif nlaw == LINEAR:
        fn, dn = linear.normal_force(pn[linear.K_N], pn[linear.GAMMA_N], overlap, -vn, dt, m_eff)
    else:
        fn, dn, a, eta = hertz.normal_force(pn[hertz.K_H], pn[hertz.DAMP], pn[hertz.KIND], overlap, -vn, dt, m_eff,
                                            reduced_radius(ri, rj))
    vtx = vrx - vn * kx
    vty = vry - vn * ky
    vtz = vrz - vn * kz
    dsx = vtx * dt_disp
    dsy = vty * dt_disp
    dsz = vtz * dt_disp
    c = tcol
    if tlaw == WALTON:
        tx, ty, tz, dtan, t_star, f_prev, direction = walton.force(
            pt[walton.K0], pt[walton.FRICTION], pt[walton.GAMMA], kx, ky, kz, dsx, dsy, dsz, fn, hist[row, c],
            hist[row, c + 1], hist[row, c + 2], hist[row, c + 3], hist[row, c + 4], hist[row, c + 5])
        hist[row, c + 3] = t_star
        hist[row, c + 4] = f_prev
        hist[row, c + 5] = direction
        sx = tx
        sy = ty
        sz = tz
    elif tlaw == MINDLIN:
        tx, ty, tz, dtan, sx, sy, sz = hertz.tangential_force(
            pt[hertz.K_T], pt[hertz.FRICTION], pt[hertz.X_T], kx, ky, kz, dsx, dsy, dsz, vtx, vty, vtz, fn, a, eta,
            hist[row, c], hist[row, c + 1], hist[row, c + 2], hist[row, c + 3])
        hist[row, c + 3] = a
    else:
        tx, ty, tz, dtan, sx, sy, sz = linear.tangential_force(
            pt[linear.K_T], pt[linear.FRICTION], pt[linear.GAMMA_T], pt[linear.GAMMA_PER_K], kx, ky, kz, dsx, dsy,
            dsz, vtx, vty, vtz, fn, m_eff, hist[row, c], hist[row, c + 1], hist[row, c + 2])
    hist[row, c] = sx
    hist[row, c + 1] = sy
    hist[row, c + 2] = sz
    cx = ky * tz - kz * ty
    cy = kz * tx - kx * tz
    cz = kx * ty - ky * tx
    return (tx - fn * kx, ty - fn * ky, tz - fn * kz, cx, cy, cz, dn, dtan)


@njit(cache=True, inline="always")
def reduced_mass(mi, mj, fi, fj):
    """m* (kg) of a pair of spheres of masses mi, mj (kg), ``fi``/``fj`` whether each is frozen (infinite
    mass): mj when i is frozen, mi when j is, else mi mj / (mi + mj), which for equal masses (every
    monodisperse bed) is mi / 2 exactly, without a division."""
    if fi:
        return mj
    if fj:
        return mi
    return 0.5 * mi if mi == mj else mi * mj / (mi + mj)


@njit(cache=True, inline="always")
def reduced_radius(ri, rj):
    """R* = ri rj / (ri + rj) (m); ri against the base plane (rj = 0)."""
    if rj == 0.0:
        return ri
    return ri * rj / (ri + rj)


@njit(cache=True)
def normal_energy(law, params, overlap, ri, rj, hist, row):
    """Elastic energy of the normal spring (J) at ``overlap`` (m), radii ri, rj (m; rj = 0: the plane);
    ``params`` the normal row."""
    if law == WALTON_BRAUN:
        return walton_braun.energy(params[walton_braun.K_LOAD], params[walton_braun.K_UNLOAD], overlap, hist[row, 0])
    if law == LINEAR:
        return linear.normal_energy(params[linear.K_N], overlap)
    return hertz.normal_energy(params[hertz.K_H], overlap, reduced_radius(ri, rj))


@njit(cache=True)
def tangential_energy(law, params, hist, row, col):
    """Elastic energy of the tangential spring (J); ``params`` the tangential row."""
    if law == WALTON:
        return walton.energy(params[walton.K0], hist[row, col], hist[row, col + 1], hist[row, col + 2])
    if law == MINDLIN:
        return hertz.tangential_energy(params[hertz.K_T], hist[row, col], hist[row, col + 1], hist[row, col + 2],
                                       hist[row, col + 3])
    return linear.tangential_energy(params[linear.K_T], hist[row, col], hist[row, col + 1], hist[row, col + 2])


@njit(cache=True, inline="always")
def rolling_contact(rlaw, pt, kx, ky, kz, dwx, dwy, dwz, r_eff, fn, dt_disp, hist, row, col):
    """Rolling resistance of one contact: returns the torque on i (3, N m) and the dissipated energy (J).

    ``pt`` is the whole tangential row, the rolling law's parameters from ``rows.ROLLING_OFFSET`` (its index
    constants count from there), ``hist[row, col:col + 3]`` its history; dw = omega_i - omega_j (rad/s),
    r_eff = R* (m), fn = F_N (N).  Called only when ``rlaw`` is not ROLLING_NONE.
    """
    mx, my, mz, loss, hx, hy, hz = rolling.sds_torque(pt[rolling.K_R], pt[rolling.MU_R], pt[rolling.GAMMA_R],
                                                      pt[rolling.GAMMA_PER_K], kx, ky, kz, dwx, dwy, dwz, r_eff, fn,
                                                      dt_disp, hist[row, col], hist[row, col + 1], hist[row, col + 2])
    hist[row, col] = hx
    hist[row, col + 1] = hy
    hist[row, col + 2] = hz
    return mx, my, mz, loss


@njit(cache=True)
def rolling_energy(rlaw, pt, hist, row, col):
    """Elastic energy of the rolling spring (J); 0 without rolling resistance.  ``pt`` is the whole tangential
    row (as for ``rolling_contact``)."""
    if rlaw == ROLLING_NONE:
        return 0.0
    return rolling.sds_energy(pt[rolling.K_R], hist[row, col], hist[row, col + 1], hist[row, col + 2])
