"""Linear spring-dashpot normal force and linear-history tangential force, as LAMMPS
``pair_style gran/hooke/history`` (Silbert et al. 2001, Phys. Rev. E 64, 051302; Cundall & Strack 1979).

Normal:  F_N = k_n delta + m* gamma_n d(delta)/dt   (N; k_n N/m, gamma_n 1/s, m* kg)

Tangential: the elastic shear displacement s (m) is history.  Each step s += v_t dt, s is projected onto
the current tangent plane (no rescaling, as LAMMPS does), and the force on sphere i is

    T = k_t s + m* gamma_t v_t ,   |T| <= mu |F_N|

where v_t is the tangential velocity of sphere j's surface relative to i's at the contact.  When the cap
acts, s is reset to the value that gives the capped force (LAMMPS's rescaling).
"""

import math

import numpy as np
from numba import njit

NORMAL_NAME = "linear"
NORMAL_HISTORY = 0
TANGENTIAL_NAME = "linear-history"
TANGENTIAL_HISTORY = 3  # shear displacement s (vector)
TANGENTIAL_VECTOR_COLUMNS = (0, 1, 2)


def normal_parameters(species) -> np.ndarray:
    """[k_n (N/m), gamma_n (1/s)]."""
    return np.array([species.k_load, species.damping_normal, 0.0, 0.0])


def tangential_parameters(species) -> np.ndarray:
    """[k_t (N/m), mu, gamma_t (1/s)]."""
    return np.array([species.k_tangential, species.friction, species.damping_tangential, 0.0])


@njit(cache=True)
def normal_force(params, overlap, approach_speed, dt, m_eff, hist, row, col):
    """Return (F_N, energy dissipated by the dashpot this step: m* gamma_n (d delta/dt)^2 dt)."""
    kn = params[0]
    gn = params[1]
    damp = m_eff * gn * approach_speed
    return kn * overlap + damp, damp * approach_speed * dt


@njit(cache=True)
def normal_energy(params, overlap, hist, row, col):
    """Elastic energy (J): (1/2) k_n delta^2."""
    return 0.5 * params[0] * overlap * overlap


@njit(cache=True)
def tangential_force(params, kx, ky, kz, dsx, dsy, dsz, vtx, vty, vtz, fn, m_eff, hist, row, col):
    """Return (Tx, Ty, Tz, dissipated energy) for the force T on sphere i; update s in ``hist``."""
    kt = params[0]
    mu = params[1]
    gt = params[2]
    sx = hist[row, col] + dsx
    sy = hist[row, col + 1] + dsy
    sz = hist[row, col + 2] + dsz
    sn = sx * kx + sy * ky + sz * kz
    sx -= sn * kx
    sy -= sn * ky
    sz -= sn * kz
    cvisc = m_eff * gt
    tx = kt * sx + cvisc * vtx
    ty = kt * sy + cvisc * vty
    tz = kt * sz + cvisc * vtz
    # dissipation: the dashpot's work on this step's slip, plus the spring energy the cap removes
    diss = cvisc * (vtx * dsx + vty * dsy + vtz * dsz)
    e_before = 0.5 * kt * (sx * sx + sy * sy + sz * sz)
    tmag = math.sqrt(tx * tx + ty * ty + tz * tz)
    fmax = mu * abs(fn)
    if tmag > fmax:
        if sx != 0.0 or sy != 0.0 or sz != 0.0:
            scale = fmax / tmag
            a = cvisc / kt
            sx = scale * (sx + a * vtx) - a * vtx
            sy = scale * (sy + a * vty) - a * vty
            sz = scale * (sz + a * vtz) - a * vtz
            tx *= scale
            ty *= scale
            tz *= scale
        else:
            tx = 0.0
            ty = 0.0
            tz = 0.0
        diss += e_before - 0.5 * kt * (sx * sx + sy * sy + sz * sz)
    hist[row, col] = sx
    hist[row, col + 1] = sy
    hist[row, col + 2] = sz
    return tx, ty, tz, diss


@njit(cache=True)
def tangential_energy(params, hist, row, col):
    """Elastic energy of the tangential spring (J): (1/2) k_t |s|^2."""
    sx = hist[row, col]
    sy = hist[row, col + 1]
    sz = hist[row, col + 2]
    return 0.5 * params[0] * (sx * sx + sy * sy + sz * sz)
