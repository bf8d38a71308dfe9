"""Walton's two-dimensional tangential (friction) force (Walton 1993, section 2.2).

History per contact: the tangential force T (N, vector, the force on sphere i), the turning point T*
(N, signed), F_N of the previous step (N) and the loading direction (+1 increasing, -1 decreasing,
0 new contact).  Each step:

1. T_old is projected onto the current tangent plane and rescaled to its old magnitude,
   T = |T_old| T0/|T0| with T0 = T_old - k (k . T_old); t = T/|T|.
2. T* is scaled with the normal force, T*' = T* |F_N^n / F_N^(n-1)|.
3. The relative surface displacement ds (m) of j with respect to i is split into
   ds_par = (ds . t) t and ds_perp = ds - ds_par.  A change of the sign of ds . t is a turning point:
   T* = T.
4. Incremental stiffness of the parallel part, Eq. (1), with mu F_N the friction limit:

   .. math::

      K_T = K_0 \\left(1 - \\frac{T - T^*}{\\mu F_N - T^*}\\right)^\\gamma  \\text{ (T increasing)},\\qquad
      K_T = K_0 \\left(1 - \\frac{T^* - T}{\\mu F_N + T^*}\\right)^\\gamma  \\text{ (T decreasing)}

   T_par = T + K_T (ds . t).  If ds . t < 0 and T_par < 0 the force has reversed: T* -> -T*.
5. The perpendicular part is new displacement with stiffness K0: T_perp = K0 ds_perp.
6. T' = T_par t + T_perp, scaled back to magnitude mu F_N if larger.

gamma = 0 gives K_T = K0: the linear Cundall-Strack spring with a Coulomb cap.  Dissipated energy per step
is the work (1/2)(T + T') . ds minus the change of |T|^2 / (2 K0).
"""

import math

import numpy as np
from numba import njit

from . import rows
from .cube_root import cube_root

NAME = "walton"
HISTORY = 6  # Tx, Ty, Tz, T*, F_N(previous), direction
VECTOR_COLUMNS = (0, 1, 2)
#: the parameter row (rows.TANGENTIAL_WIDTH), as ``force`` takes it: K0 (N/m), mu, gamma (Eq. (1))
PARAMETERS = ("k0", "friction", "gamma")
K0 = PARAMETERS.index("k0")
FRICTION = PARAMETERS.index("friction")
GAMMA = PARAMETERS.index("gamma")
ONE_THIRD = 1.0 / 3.0


def parameters(species) -> np.ndarray:
    """The row of ``PARAMETERS``: K0 (N/m), mu, gamma."""
    return rows.row(PARAMETERS, rows.TANGENTIAL_WIDTH, k0=species.k_tangential, friction=species.friction,
                    gamma=species.gamma)


@njit(cache=True, inline="always")
def stiffness(k0, gamma, t, t_star, limit, increasing):
    """Eq. (1): the incremental tangential stiffness K_T (N/m) at force magnitude t (N)."""
    if gamma == 0.0:
        return k0
    if increasing:
        den = limit - t_star
        base = 1.0 - (t - t_star) / den if den > 0.0 else 0.0
    else:
        den = limit + t_star
        base = 1.0 - (t_star - t) / den if den > 0.0 else 0.0
    if base <= 0.0:
        return 0.0
    if base >= 1.0:
        return k0
    if gamma == ONE_THIRD:  # the default: a cube root is cheaper than a general power
        return k0 * np.cbrt(base)
    return k0 * base**gamma


@njit(cache=True, inline="always")
def stiffness_one_third(k0, t, t_star, limit, increasing):
    """:func:`stiffness` for gamma = 1/3 (the default), value for value, in a form a loop vectorises: both
    directions' ratios evaluated and the case selected, the cube root :func:`cube_root.cube_root`'s
    (libm's ``cbrt``, bit for bit): the same result for every finite input."""
    den = limit - t_star if increasing else limit + t_star
    num = t - t_star if increasing else t_star - t
    base = 1.0 - num / den
    root = k0 * cube_root(base)
    inside = root if base < 1.0 else k0
    return inside if (den > 0.0 and base > 0.0) else 0.0


@njit(cache=True, inline="always")
def force(k0, friction, gamma, kx, ky, kz, dsx, dsy, dsz, fn, tx, ty, tz, t_star, f_prev, direction):
    """Return (Tx, Ty, Tz, dissipated energy, T*', F_N', direction') for the force T (N) on sphere i.

    k0 = K0 (N/m), friction = mu, gamma (dimensionless); k the contact normal, ds the surface displacement
    this step (m), fn = F_N (N); the history is T_old (N, vector), T* (N), F_N of the previous step (N) and
    the loading direction.  The new T is also the new history vector.  Steps 1-3 (``project``), Eq. (1)
    (``stiffness``), steps 4-6 (``load``): apart, so that a vectorised kernel can evaluate the two ends for
    many contacts at once and the stiffness's libm power in a loop of its own.
    """
    ux, uy, uz, tx, ty, tz, t_mag, t_star, direction, d_par, limit, fabs = project(
        friction, kx, ky, kz, dsx, dsy, dsz, fn, tx, ty, tz, t_star, f_prev, direction)
    k_t = stiffness(k0, gamma, t_mag, t_star, limit, direction > 0.0) if t_mag > 0.0 else k0
    return load(k0, k_t, ux, uy, uz, dsx, dsy, dsz, tx, ty, tz, t_mag, t_star, direction, d_par, limit, fabs)


@njit(cache=True, inline="always")
def project(friction, kx, ky, kz, dsx, dsy, dsz, fn, tx, ty, tz, t_star, f_prev, direction):
    """Steps 1-3 of ``force``: return (t (3), T_old rotated into the tangent plane (3, N), |T_old| (N), T* (N)
    scaled with F_N and turned, the loading direction, ds . t (m), mu |F_N| (N), |F_N| (N)); t = 0, |T| = 0
    and ds . t = 0 for a contact without tangential force."""
    mu = friction
    fabs = abs(fn)
    limit = mu * fabs

    # 1. rotate T_old into the current tangent plane, keeping its magnitude
    t_mag = math.sqrt(tx * tx + ty * ty + tz * tz)
    kt_dot = tx * kx + ty * ky + tz * kz
    px = tx - kt_dot * kx
    py = ty - kt_dot * ky
    pz = tz - kt_dot * kz
    p_mag = math.sqrt(px * px + py * py + pz * pz)
    if p_mag > 0.0:
        inv = 1.0 / p_mag
        ux = px * inv  # t = T / |T|: one division for the unit vector and the rescaled T
        uy = py * inv
        uz = pz * inv
        tx = ux * t_mag
        ty = uy * t_mag
        tz = uz * t_mag
    else:
        ux = uy = uz = 0.0
        tx = 0.0
        ty = 0.0
        tz = 0.0
        t_mag = 0.0

    # 2. T* follows the normal force
    if f_prev > 0.0:
        t_star *= fabs / f_prev
    else:
        t_star = 0.0

    d_par = 0.0
    if t_mag > 0.0:
        d_par = dsx * ux + dsy * uy + dsz * uz
        # 3. turning points
        if d_par > 0.0:
            new_dir = 1.0
        elif d_par < 0.0:
            new_dir = -1.0
        else:
            new_dir = direction if direction != 0.0 else 1.0
        if direction != 0.0 and new_dir != direction:
            t_star = t_mag
        direction = new_dir
    return ux, uy, uz, tx, ty, tz, t_mag, t_star, direction, d_par, limit, fabs


@njit(cache=True, inline="always")
def load(k0, k_t, ux, uy, uz, dsx, dsy, dsz, tx, ty, tz, t_mag, t_star, direction, d_par, limit, fabs):
    """Steps 4-6 of ``force`` from ``project``'s results and K_T (N/m, Eq. (1); unused where |T_old| = 0):
    return what ``force`` returns."""
    if t_mag > 0.0:
        # 4. Eq. (1)
        t_par = t_mag + k_t * d_par
        if d_par < 0.0 and t_par < 0.0:
            t_star = -t_star
            direction = 1.0
        # 5. perpendicular part: new displacement with stiffness K0
        qx = dsx - d_par * ux
        qy = dsy - d_par * uy
        qz = dsz - d_par * uz
        nx = t_par * ux + k0 * qx
        ny = t_par * uy + k0 * qy
        nz = t_par * uz + k0 * qz
    else:
        # no force yet: the whole displacement is new
        t_star = 0.0
        direction = 1.0
        nx = k0 * dsx
        ny = k0 * dsy
        nz = k0 * dsz

    # 6. Coulomb cap
    n_mag = math.sqrt(nx * nx + ny * ny + nz * nz)
    if n_mag > limit:
        if n_mag > 0.0:
            c = limit / n_mag
            nx *= c
            ny *= c
            nz *= c
            n_mag = limit
    work = 0.5 * ((tx + nx) * dsx + (ty + ny) * dsy + (tz + nz) * dsz)
    diss = work - (n_mag * n_mag - t_mag * t_mag) / (2.0 * k0)

    return nx, ny, nz, diss, t_star, fabs, direction


@njit(cache=True)
def energy(k0, tx, ty, tz):
    """Elastic energy of the tangential spring (J), |T|^2 / (2 K0)."""
    return (tx * tx + ty * ty + tz * tz) / (2.0 * k0)
