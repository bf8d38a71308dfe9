"""Rolling resistance: LAMMPS's ``rolling sds`` (spring-dashpot-slider on the rolling displacement).

LAMMPS ``pair_style granular`` docs (rolling sds; Luding, Granular Matter 10, 235 (2008); Wang et al.,
Particuology 23, 49 (2015), eq. 31 for the rolling velocity).  In this code's convention (k the unit vector
from sphere i to j, R* = r_i r_j / (r_i + r_j), R* = r_i against the base plane or a wall):

    u   = R* k x (omega_i - omega_j)                        rolling velocity (m/s)
    h  += u dt,  h projected onto the tangent plane         rolling displacement (m, history)
    F_r = k_r h + gamma_r u,   |F_r| <= mu_r |F_N|          rolling "force" (N)
    M_i = R* k x F_r,   M_j = -M_i                          rolling torques (N m)

k_r in N/m, gamma_r in N s/m (LAMMPS: force/velocity, not per unit mass), mu_r dimensionless.  When the cap
acts, h is reset to the value that gives the capped F_r, as for the tangential spring.  The pair of torques
has no net moment (angular momentum is kept), and it does work on the relative rotation only:
M_i . omega_i + M_j . omega_j = -F_r . u.  So the SDS element is the linear-history tangential element of
:mod:`chuteflow.contact.linear` with the slip v_t dt replaced by u dt and m* gamma_t by gamma_r, and its
loss is booked the same way (the trapezoid work less the change of (1/2) k_r |h|^2); it goes to the
tangential column of the energy books (sliding and rolling friction), and its spring energy to the stored
tangential energy.  Swapping i and j flips both k and omega_i - omega_j: u and h keep their sign (no vector
columns).

A sphere rolling on a level plane whose slider has saturated decelerates at (5/7) mu_r g; on an incline it
stays at rest while tan(theta) <= mu_r, else rolls down at (5/7) g (sin theta - mu_r cos theta)
(``chuteflow verify``: torque balance M = mu_r r m g cos theta with rolling without slip).
"""

import numpy as np
from numba import njit

from . import rows
from .linear import tangential_energy, tangential_force

NONE_NAME = "none"
SDS_NAME = "sds"
HISTORY = 3  # the rolling displacement h (m)
VECTOR_COLUMNS = ()
NONE_PARAMETERS = ()
#: the sds parameter row (rows.ROLLING_WIDTH), as ``sds_torque`` takes it: k_r (N/m), mu_r, gamma_r (N s/m),
#: gamma_r / k_r (s)
SDS_PARAMETERS = ("k_r", "mu_r", "gamma_r", "gamma_per_k")
#: where the kernels read each in a contact's tangential row, after the tangential law's parameters (from
#: rows.ROLLING_OFFSET): one constant each, as numba folds an index only where it is one
K_R = rows.ROLLING_OFFSET + SDS_PARAMETERS.index("k_r")
MU_R = rows.ROLLING_OFFSET + SDS_PARAMETERS.index("mu_r")
GAMMA_R = rows.ROLLING_OFFSET + SDS_PARAMETERS.index("gamma_r")
GAMMA_PER_K = rows.ROLLING_OFFSET + SDS_PARAMETERS.index("gamma_per_k")


def none_parameters(species) -> np.ndarray:
    """No rolling resistance: a row of zeros."""
    return rows.row(NONE_PARAMETERS, rows.ROLLING_WIDTH)


def sds_parameters(species) -> np.ndarray:
    """The row of ``SDS_PARAMETERS``: k_r (N/m), mu_r, gamma_r (N s/m), gamma_r / k_r (s)."""
    return rows.row(SDS_PARAMETERS, rows.ROLLING_WIDTH, k_r=species.k_rolling, mu_r=species.rolling_friction,
                    gamma_r=species.damping_rolling, gamma_per_k=species.damping_rolling / species.k_rolling)


@njit(cache=True, inline="always")
def sds_torque(k_r, mu_r, gamma_r, gamma_per_k, kx, ky, kz, dwx, dwy, dwz, r_eff, fn, dt_disp, hx, hy, hz):
    """Return (M_x, M_y, M_z, dissipated energy (J), h') for one contact: M the rolling torque on i (N m),
    dw = omega_i - omega_j (rad/s), r_eff = R* (m), fn = F_N (N), h the rolling displacement (m)."""
    ux = r_eff * (ky * dwz - kz * dwy)
    uy = r_eff * (kz * dwx - kx * dwz)
    uz = r_eff * (kx * dwy - ky * dwx)
    # the linear-history element with unit "mass": F_r = k_r h + gamma_r u, capped at mu_r |F_N|
    fx, fy, fz, loss, hx, hy, hz = tangential_force(k_r, mu_r, gamma_r, gamma_per_k, kx, ky, kz, ux * dt_disp,
                                                    uy * dt_disp, uz * dt_disp, ux, uy, uz, fn, 1.0, hx, hy, hz)
    mx = r_eff * (ky * fz - kz * fy)
    my = r_eff * (kz * fx - kx * fz)
    mz = r_eff * (kx * fy - ky * fx)
    return mx, my, mz, loss, hx, hy, hz


@njit(cache=True)
def sds_energy(k_r, hx, hy, hz):
    """Elastic energy of the rolling spring (J): (1/2) k_r |h|^2."""
    return tangential_energy(k_r, hx, hy, hz)
