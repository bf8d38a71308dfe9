"""Linear spring-dashpot normal force and linear-history tangential force, as LAMMPS
``pair_style gran/hooke/history`` (Silbert et al. 2001, Phys. Rev. E 64, 051302; Cundall & Strack 1979).

Normal:  F_N = k_n delta + m* gamma_n d(delta)/dt   (N; k_n N/m, gamma_n 1/s, m* kg)

Tangential: the elastic shear displacement s (m) is history.  Each step s += v_t dt, s is projected onto
the current tangent plane (no rescaling, as LAMMPS does), and the force on sphere i is

    T = k_t s + m* gamma_t v_t ,   |T| <= mu |F_N|

where v_t is the tangential velocity of sphere j's surface relative to i's at the contact.  When the cap
acts, s is reset to the value that gives the capped force (LAMMPS's rescaling).

Dissipation booked by the tangential law (J per contact-step; see ``tangential_force``): the leap-frog's own
work of the contact force, the trapezoid (1/2)(T_old + T_new) . ds, less the change of the stored spring
energy (1/2) k_t |s|^2, as the ``walton`` law books it.
"""

import math

import numpy as np
from numba import njit

from . import rows

NORMAL_NAME = "linear"
NORMAL_HISTORY = 0
#: F_N may turn negative (the dashpot pulls as the spheres part), as in LAMMPS without ``limit_damping``
NORMAL_REPULSIVE = False
#: the normal parameter row (rows.NORMAL_WIDTH), as ``normal_force`` takes it: k_n (N/m), gamma_n (1/s)
NORMAL_PARAMETERS = ("k_n", "gamma_n")
K_N = NORMAL_PARAMETERS.index("k_n")
GAMMA_N = NORMAL_PARAMETERS.index("gamma_n")
TANGENTIAL_NAME = "linear-history"
TANGENTIAL_HISTORY = 3  # shear displacement s (vector)
TANGENTIAL_VECTOR_COLUMNS = (0, 1, 2)
#: the tangential parameter row (rows.TANGENTIAL_WIDTH), as ``tangential_force`` takes it: k_t (N/m), mu,
#: gamma_t (1/s), gamma_t / k_t (s/kg)
TANGENTIAL_PARAMETERS = ("k_t", "friction", "gamma_t", "gamma_per_k")
K_T = TANGENTIAL_PARAMETERS.index("k_t")
FRICTION = TANGENTIAL_PARAMETERS.index("friction")
GAMMA_T = TANGENTIAL_PARAMETERS.index("gamma_t")
GAMMA_PER_K = TANGENTIAL_PARAMETERS.index("gamma_per_k")


def damping_for_restitution(e: float, k: float, m_eff: float) -> float:
    """gamma_n (1/s) of the linear spring-dashpot m* x'' + m* gamma_n x' + k x = 0 with restitution e:
    2 omega_0 ln(1/e) / sqrt(pi^2 + ln^2 e), omega_0 = sqrt(k / m*) (the damped oscillator's half period;
    LAMMPS ``pair granular`` damping ``viscoelastic`` / gran/hooke's e(gamma_n)); 0 for e >= 1."""
    if e >= 1.0:
        return 0.0
    w0 = math.sqrt(k / m_eff)
    ln = -math.log(e)
    return 2.0 * w0 * ln / math.sqrt(math.pi**2 + ln**2)


def default_normal_damping(e: float, k: float, m_eff: float) -> float:
    """contact.damping_normal when unset: the dashpot that gives the restitution e (:func:`damping_for_restitution`)."""
    return damping_for_restitution(e, k, m_eff)


def from_restitution(e: float, k_load: float, m_eff: float) -> tuple[str, float]:
    """The parameter a restitution e sets: gamma_n (1/s), :func:`damping_for_restitution`."""
    return "damping_normal", damping_for_restitution(e, k_load, m_eff)


def default_tangential_damping(damping_normal: float) -> float:
    """contact.damping_tangential when unset: gamma_n / 2 (LAMMPS ``gran/hooke/history``'s NULL)."""
    return 0.5 * damping_normal


def contact_time(species, m_eff: float, r_eff: float = 0.0, speed: float = 0.0) -> float:
    """Binary contact duration t_c (s) of the damped spring, pi / sqrt(k/m* - gamma_n^2 / 4) (LAMMPS
    ``pair gran/hooke``'s collision time), whatever the impact speed; an overdamped contact never ends."""
    from ..errors import ConfigError

    w2 = species.k_load / m_eff - 0.25 * species.damping_normal**2
    if w2 <= 0:
        raise ConfigError("contact.damping_normal", species.damping_normal, "overdamped: the contact never ends")
    return math.pi / math.sqrt(w2)


def normal_parameters(species) -> np.ndarray:
    """The row of ``NORMAL_PARAMETERS``: k_n (N/m), gamma_n (1/s)."""
    return rows.row(NORMAL_PARAMETERS, rows.NORMAL_WIDTH, k_n=species.k_load, gamma_n=species.damping_normal)


def tangential_parameters(species) -> np.ndarray:
    """The row of ``TANGENTIAL_PARAMETERS``: k_t (N/m), mu, gamma_t (1/s), gamma_t / k_t (s/kg)."""
    return rows.row(TANGENTIAL_PARAMETERS, rows.TANGENTIAL_WIDTH, k_t=species.k_tangential,
                    friction=species.friction, gamma_t=species.damping_tangential,
                    gamma_per_k=species.damping_tangential / species.k_tangential)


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

    Dissipated energy (J).  The engine's ds is v_t^(n+1/2) dt, the slip from x^n to x^(n+1), and leap-frog
    changes the kinetic energy by the force of each step times the mean of the displacements on either side
    of it, so the work the spheres put into the contact over the step is the trapezoid (1/2)(T^n + T^(n+1))
    . ds.  T = k_t s + m* gamma_t v_t holds after the cap too (that is how s is reset), so, with s_old the
    history in (normal to the previous k) and s_new the history out,

        D = m* gamma_t v_t . ds                                           (dashpot)
          + k_t (s_old + s_new)/2 . ds - [(1/2) k_t |s_new|^2 - (1/2) k_t |s_old|^2]   (spring)

    The dashpot term pairs v_t^(n+1/2) with itself instead of the mean of this and the previous step's v_t
    (not kept): the two differ by O(dt) per contact, at its ends.  Nor does the law see a contact open: the
    spring energy still in s then (with a dashpot the cap leaves s = -m* gamma_t v_t / k_t where F_N = 0)
    is booked by ``forces`` when it clears the history.  The spring term is evaluated without s_old:

    - a sticking step, s_new = s_p + ds with s_p = s_old - (s_old . k) k the projection onto the new tangent
      plane: the spring term is (1/2) k_t (s_old . k)^2.  The projection (LAMMPS's; Walton's law rotates
      instead) shortens s without any force doing work, O((omega dt)^2 |s|^2) per step; that spring energy
      leaves the system, so it is booked here, or the balance W - D_n - D_t - dK - dE_s would not close.
    - a sliding step, s_new = s_trial + (scale - 1)(s_trial + a v_t) with s_trial = s_p + ds: the spring
      term is that projection loss plus (1/2) k_t (|s_trial|^2 - |s_new|^2) + (1/2)(scale - 1) T_trial . ds.
      The first two alone (what was booked before) take the spring's work to be the uncapped
      (1/2) k_t (|s_p + ds|^2 - |s_p|^2) and over-count the loss by about (1/2) k_t |ds|^2 per sliding step
      (1.5-5 % of the throughput of a mu = 1 / 0.4 chute bed); the last term, (1/2) k_t (s_new - s_trial) . ds,
      is the correction, paid by the sliding contacts only.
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
    # dissipation (see the docstring): the dashpot's work on this step's slip, plus the spring energy the
    # projection removed, (1/2) k_t (s_old . k)^2 (sn = s_old . k: ds is normal to k)
    diss = cvisc * (vtx * dsx + vty * dsy + vtz * dsz) + 0.5 * k_t * sn * sn
    t2 = tx * tx + ty * ty + tz * tz
    fmax = friction * abs(fn)
    # The cap, as LAMMPS: T scaled onto the cone and s reset so that k_t s + m* gamma_t v_t is that T,
    #     s' = s + (scale - 1)(s + a v_t),  a = m* gamma_t / k_t,  scale = F_max / |T|.
    # The test compares squares: the square root and the division are paid only by the contacts that slide
    # (a third of a dense flow's, at random): faster, the mispredicted branch included, than computing them
    # for every contact and selecting (benchmarks/README.md).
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
            # the spring's trapezoid work less its energy change: (1/2) k_t (|s_trial|^2 - |s'|^2) and
            # (1/2) k_t (s' - s_trial) . ds = (1/2)(scale - 1) T_trial . ds
            diss += 0.5 * (k_t * (e_before - (sx * sx + sy * sy + sz * sz)) + f * (tx * dsx + ty * dsy + tz * dsz))
            keep = scale
        else:
            keep = 0.0  # no spring: LAMMPS drops the force altogether
    return tx * keep, ty * keep, tz * keep, diss, sx, sy, sz


@njit(cache=True)
def tangential_energy(k_t, sx, sy, sz):
    """Elastic energy of the tangential spring (J): (1/2) k_t |s|^2."""
    return 0.5 * k_t * (sx * sx + sy * sy + sz * sz)
