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
    """[k_t (N/m), mu, gamma_t (1/s), gamma_t / k_t (s/kg)]."""
    return np.array([species.k_tangential, species.friction, species.damping_tangential,
                     species.damping_tangential / species.k_tangential])


@njit(cache=True, inline="always")
def normal_force(k_n, gamma_n, overlap, approach_speed, dt, m_eff):
    """Return (F_N (N), energy dissipated by the dashpot this step, m* gamma_n (d delta/dt)^2 dt (J)).

    k_n in N/m, gamma_n in 1/s, overlap in m, approach_speed = d delta/dt in m/s, dt in s, m_eff in kg.
    """
    damp = m_eff * gamma_n * approach_speed
    return k_n * overlap + damp, damp * approach_speed * dt


@njit(cache=True)
def normal_energy(k_n, overlap):
    """Elastic energy (J): (1/2) k_n delta^2."""
    return 0.5 * k_n * overlap * overlap


@njit(cache=True, inline="always")
def tangential_force(k_t, friction, gamma_t, gamma_per_k, kx, ky, kz, dsx, dsy, dsz, vtx, vty, vtz, fn, m_eff,
                     sx, sy, sz):
    """Return (Tx, Ty, Tz, dissipated energy, sx', sy', sz') for the force T (N) on sphere i.

    ``gamma_per_k`` = gamma_t / k_t (s/kg), given so that the kernel needs no division for the cap.

    k = (kx, ky, kz) the contact normal, ds the surface displacement this step (m), v_t the tangential
    relative velocity (m/s), fn = F_N (N), s = (sx, sy, sz) the shear displacement (history, m).
    """
    sx += dsx
    sy += dsy
    sz += dsz
    sn = sx * kx + sy * ky + sz * kz
    sx -= sn * kx
    sy -= sn * ky
    sz -= sn * kz
    cvisc = m_eff * gamma_t
    tx = k_t * sx + cvisc * vtx
    ty = k_t * sy + cvisc * vty
    tz = k_t * sz + cvisc * vtz
    # dissipation: the dashpot's work on this step's slip, plus the spring energy the cap removes
    diss = cvisc * (vtx * dsx + vty * dsy + vtz * dsz)
    t2 = tx * tx + ty * ty + tz * tz
    fmax = friction * abs(fn)
    # The cap, as LAMMPS: T scaled onto the cone and s reset so that k_t s + m* gamma_t v_t is that T,
    #     s' = s + (scale - 1)(s + a v_t),  a = m* gamma_t / k_t,  scale = F_max / |T|.
    # The test compares squares: the square root and the division are paid only by the contacts that slide
    # (a third of a dense flow's, at random; measured against computing them for every contact and
    # selecting: -1.5 ns per sphere-step on the chute, the mispredicted branch included).
    keep = 1.0
    if t2 > fmax * fmax:
        if (sx != 0.0) | (sy != 0.0) | (sz != 0.0):
            scale = fmax / math.sqrt(t2)
            a = m_eff * gamma_per_k
            e_before = sx * sx + sy * sy + sz * sz
            f = scale - 1.0
            sx += f * (sx + a * vtx)
            sy += f * (sy + a * vty)
            sz += f * (sz + a * vtz)
            diss += 0.5 * k_t * (e_before - (sx * sx + sy * sy + sz * sz))
            keep = scale
        else:
            keep = 0.0  # no spring: LAMMPS drops the force altogether
    return tx * keep, ty * keep, tz * keep, diss, sx, sy, sz


@njit(cache=True)
def tangential_energy(k_t, sx, sy, sz):
    """Elastic energy of the tangential spring (J): (1/2) k_t |s|^2."""
    return 0.5 * k_t * (sx * sx + sy * sy + sz * sz)
