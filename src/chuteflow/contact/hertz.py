"""Hertz normal force and Mindlin tangential force, as LAMMPS ``pair_style granular`` ``hertz/material`` with
``tangential mindlin`` (Hertz 1882, Mindlin 1949; Johnson, *Contact Mechanics*, 1985, sections 4.2 and 7.2;
Tsuji, Tanaka & Ishida, Powder Technol. 71, 239 (1992); LAMMPS ``pair_granular`` docs).

Material and mixing (LAMMPS ``mix_stiffnessE``, ``mix_stiffnessG``; Johnson eqs. 4.22 and 7.29):

    1/E* = (1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j            effective Young's modulus (Pa)
    1/G* = 2 (2 - nu_i)(1 + nu_i)/E_i + 2 (2 - nu_j)(1 + nu_j)/E_j   effective shear modulus (Pa)

with E the Young's modulus (Pa) and nu the Poisson ratio of each partner (the base plane and frozen spheres:
``[base]``'s material).  Contact radius a = sqrt(R* delta) (m), R* = r_i r_j / (r_i + r_j), R* = r_i on the
plane; delta the overlap (m).

Normal (``hertz``):

    F_N = k_h a delta + eta v_n ,   k_h = (4/3) E*                                         (N)

with v_n = d delta/dt (m/s) and one of two dashpots (LAMMPS ``damping``):

- ``tsuji`` (default): eta = c sqrt(m* k_h a), c dimensionless (LAMMPS's tsuji / coeff_restitution
  prefactor, damp sqrt(m* F_ne / delta)).  The force is then the Hertz spring scaled in time and length by
  the impact speed, so a binary impact rebounds at one restitution e(c) at every speed;
  ``restitution_damping`` gives the c of the configured e (exact: ``chuteflow verify``).
- ``viscoelastic``: eta = eta_0 m* a, eta_0 in 1/(m s) (LAMMPS's default damping, and
  ``gran/hertz/history``'s gamma_n); e then falls with the impact speed (Brilliantov et al. 1996).

Tangential (``mindlin``, Mindlin's no-slip stiffness with Coulomb's cap, LAMMPS ``mindlin``):

    T = k_t a s + x_t eta v_t,   k_t = 8 G*,   |T| <= mu |F_N|                              (N)

s the elastic shear displacement (m, history: added v_t dt, projected onto the tangent plane, reset on the
cap as :mod:`chuteflow.contact.linear` does) and x_t the tangential damping as a fraction of the normal one
(LAMMPS's x_gamma,t).  The spring k_t a stiffens and softens with the overlap while s is kept (LAMMPS
``mindlin``, not ``mindlin_rescale``), so its energy (1/2) k_t a |s|^2 changes without work where a does; the
law books the change as dissipation of either sign, the history keeping the a of the last step, so that the
energy balance W - D_n - D_t - dK - dE_s closes exactly as for the other laws.
"""

import math

import numpy as np
from numba import njit

from . import rows
from .linear import tangential_force as element

NORMAL_NAME = "hertz"
NORMAL_HISTORY = 0
#: the dashpot can pull as the spheres part (LAMMPS without ``limit_damping``)
NORMAL_REPULSIVE = False
TANGENTIAL_NAME = "mindlin"
TANGENTIAL_HISTORY = 4  # shear displacement s (vector, m), contact radius a of the last step (m)
TANGENTIAL_VECTOR_COLUMNS = (0, 1, 2)
#: the normal parameter row (rows.NORMAL_WIDTH), as ``normal_force`` takes it: k_h = (4/3) E* (Pa), the
#: dashpot's coefficient (c, tsuji; eta_0 (1/(m s)), viscoelastic) and the dashpot kind
NORMAL_PARAMETERS = ("k_h", "damp", "kind")
K_H = NORMAL_PARAMETERS.index("k_h")
DAMP = NORMAL_PARAMETERS.index("damp")
KIND = NORMAL_PARAMETERS.index("kind")
#: the tangential parameter row (rows.TANGENTIAL_WIDTH), as ``tangential_force`` takes it: k_t = 8 G* (Pa), mu,
#: x_t
TANGENTIAL_PARAMETERS = ("k_t", "friction", "x_t")
K_T = TANGENTIAL_PARAMETERS.index("k_t")
FRICTION = TANGENTIAL_PARAMETERS.index("friction")
X_T = TANGENTIAL_PARAMETERS.index("x_t")
#: the dashpot kinds (the normal row's ``kind``)
TSUJI = 0.0
VISCOELASTIC = 1.0
DAMPING_KINDS = {"tsuji": TSUJI, "viscoelastic": VISCOELASTIC}
#: the [contact] fields only this law reads (config refuses them with any other normal law)
CONFIG_FIELDS = ("youngs_modulus", "poisson", "damping_model", "impact_speed")
#: the fields of [contact] and of the tables with contact parameters of their own ([base], [walls],
#: [materials.NAME], [[mixed]]) that this law does not read: its stiffnesses follow from the moduli
UNUSED_FIELDS = ("k_load", "k_unload", "k_tangential", "gamma")


def effective_modulus(e_i: float, nu_i: float, e_j: float, nu_j: float) -> float:
    """E* (Pa): 1/E* = (1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j (Johnson 1985, eq. 4.22)."""
    return 1.0 / ((1.0 - nu_i**2) / e_i + (1.0 - nu_j**2) / e_j)


def effective_shear_modulus(e_i: float, nu_i: float, e_j: float, nu_j: float) -> float:
    """G* (Pa): 1/G* = 2 (2 - nu_i)(1 + nu_i)/E_i + 2 (2 - nu_j)(1 + nu_j)/E_j (LAMMPS mix_stiffnessG)."""
    return 1.0 / (2.0 * (2.0 - nu_i) * (1.0 + nu_i) / e_i + 2.0 * (2.0 - nu_j) * (1.0 + nu_j) / e_j)


def moduli(e_i: float, nu_i: float, e_j: float, nu_j: float) -> tuple[float, float]:
    """(k_h, k_t) (Pa) of two materials of Young's moduli E (Pa) and Poisson ratios nu: k_h = (4/3) E*,
    k_t = 8 G* (LAMMPS ``hertz/material`` and ``mindlin`` with mix_stiffnessE / mix_stiffnessG)."""
    return 4.0 / 3.0 * effective_modulus(e_i, nu_i, e_j, nu_j), 8.0 * effective_shear_modulus(e_i, nu_i, e_j, nu_j)


def default_damping(e: float, k: float, m_eff: float) -> float:
    """contact.damping_normal when unset: the tsuji dashpot's c for the restitution e
    (:func:`restitution_damping`; the viscoelastic dashpot has no default: :func:`check_config`)."""
    return restitution_damping(e)


def check_config(contact) -> None:
    """Refuse, with a one-line ValueError, a [contact] table (``config.schema.Contact``) this law cannot run: a
    viscoelastic dashpot without its eta_0, rolling resistance without its k_r (N/m; the default k_tangential
    is a Mindlin modulus in Pa)."""
    if contact.damping_model == "viscoelastic" and contact.damping_normal is None:
        raise ValueError("contact.damping_model = 'viscoelastic': needs contact.damping_normal (eta_0, "
                         "1/(m s): eta = eta_0 m* a)")
    if contact.rolling != "none" and contact.k_rolling is None:
        raise ValueError(f"contact.rolling = {contact.rolling!r} with contact.normal = {NORMAL_NAME!r}: needs "
                         "contact.k_rolling (N/m; the default k_tangential is a Mindlin modulus in Pa)")


def normal_parameters(species) -> np.ndarray:
    """The row of ``NORMAL_PARAMETERS``: k_h = (4/3) E* (Pa), c (tsuji, 1) or eta_0 (viscoelastic, 1/(m s)),
    the dashpot kind."""
    return rows.row(NORMAL_PARAMETERS, rows.NORMAL_WIDTH, k_h=species.k_load, damp=species.damping_normal,
                    kind=DAMPING_KINDS[species.damping_kind])


def tangential_parameters(species) -> np.ndarray:
    """The row of ``TANGENTIAL_PARAMETERS``: k_t = 8 G* (Pa), mu, x_t."""
    return rows.row(TANGENTIAL_PARAMETERS, rows.TANGENTIAL_WIDTH, k_t=species.k_tangential,
                    friction=species.friction, x_t=species.damping_tangential)


# Not inlined (unlike the other laws): the per-contact kernel is inlined into three kernels, and LLVM's time
# and memory to compile them grow much faster than their size (with these and the side walls inlined, a fresh
# build of the default run took many times the time and memory: benchmarks/README.md); a Hertz run pays a
# call per contact instead.
@njit(cache=True)
def normal_force(k_h, damp, kind, overlap, approach_speed, dt, m_eff, r_eff):
    """Return (F_N (N), dashpot loss eta v_n^2 dt (J), contact radius a (m), dashpot coefficient eta (kg/s)).

    k_h in Pa, ``damp`` c (tsuji) or eta_0 (1/(m s), viscoelastic), overlap delta and R* in m, v_n in m/s.
    """
    a = math.sqrt(r_eff * overlap)
    ka = k_h * a
    if kind == TSUJI:
        eta = damp * math.sqrt(m_eff * ka)
    else:
        eta = damp * m_eff * a
    return ka * overlap + eta * approach_speed, eta * approach_speed * approach_speed * dt, a, eta


@njit(cache=True)
def normal_energy(k_h, overlap, r_eff):
    """Elastic energy (J): the integral of k_h sqrt(R*) delta^(3/2), (2/5) k_h sqrt(R*) delta^(5/2)."""
    return 0.4 * k_h * math.sqrt(r_eff * overlap) * overlap * overlap


@njit(cache=True)
def tangential_force(k_t, friction, x_t, kx, ky, kz, dsx, dsy, dsz, vtx, vty, vtz, fn, a, eta, sx, sy, sz, a_old):
    """Return (Tx, Ty, Tz, dissipated energy (J), sx', sy', sz') for the force T (N) on sphere i.

    k_t in Pa, a this step's contact radius (m), eta the normal dashpot's coefficient (kg/s), s the history
    (m) and a_old the contact radius it was stored with (0 for a new contact).  The element is the linear
    history element (:func:`chuteflow.contact.linear.tangential_force`, which books the trapezoid work less
    the change of the stored energy) with stiffness k_t a and dashpot x_t eta; that booking takes the stored
    energy before the step to be (1/2) k_t a |s_old|^2 and the spring force before it k_t a s_old, where
    they were k_t a_old s_old, so the difference (1/2) k_t (a_old - a) s_old . (s_old + ds) is added.
    """
    k = k_t * a
    c = x_t * eta
    tx, ty, tz, diss, nx, ny, nz = element(k, friction, c, c / k, kx, ky, kz, dsx, dsy, dsz, vtx, vty, vtz, fn,
                                           1.0, sx, sy, sz)
    diss += 0.5 * k_t * (a_old - a) * (sx * (sx + dsx) + sy * (sy + dsy) + sz * (sz + dsz))
    return tx, ty, tz, diss, nx, ny, nz


@njit(cache=True)
def tangential_energy(k_t, sx, sy, sz, a):
    """Elastic energy of the tangential spring (J): (1/2) k_t a |s|^2, a the contact radius it was set at."""
    return 0.5 * k_t * a * (sx * sx + sy * sy + sz * sz)


# --- the binary impact -------------------------------------------------------------------------------------
# m* delta'' = -K delta^(3/2) - c sqrt(m* K) delta^(1/4) delta',  K = k_h sqrt(R*).  With delta = D x and
# t = tau s, D = (m* v^2 / K)^(2/5) and tau = D / v (v the impact speed): x'' = -x^(3/2) - c x^(1/4) x',
# x(0) = 0, x'(0) = 1, whatever v, m*, K: the rebound speed -x'(s_end) / 1 is e(c) at every speed.

#: the elastic impact's peak overlap in units of D: x_max = (5/4)^(2/5) (energy: 1/2 = (2/5) x_max^(5/2))
ELASTIC_PEAK = 1.25**0.4


def elastic_impact(k_h: float, r_eff: float, m_eff: float, speed: float) -> tuple[float, float]:
    """(peak overlap (m), duration (s)) of an undamped Hertz impact at ``speed`` (m/s) (Johnson 1985, section
    11.1): delta_max = (5 m* v^2 / (4 k_h sqrt(R*)))^(2/5) and t_c = 2 (delta_max / v) integral_0^1 du /
    sqrt(1 - u^(5/2)) = 2 (2/5) B(2/5, 1/2) delta_max / v = 2.9432 delta_max / v."""
    from scipy.special import beta

    d = (m_eff * speed**2 / (k_h * math.sqrt(r_eff))) ** 0.4
    peak = ELASTIC_PEAK * d
    return peak, 2.0 * 0.4 * float(beta(0.4, 0.5)) * peak / speed


def contact_time(species, m_eff: float, r_eff: float = 0.0, speed: float = 0.0) -> float:
    """Binary contact duration t_c (s) of the undamped impact at ``speed`` (m/s) with R* = ``r_eff`` (m):
    2.9432 delta_max / v (:func:`elastic_impact`; Johnson 1985, sec. 11.4; a dashpot lengthens it)."""
    return elastic_impact(species.k_load, r_eff, m_eff, speed)[1]


def from_restitution(e: float, k_load: float, m_eff: float) -> tuple[str, float]:
    """The parameter a restitution e sets: the dashpot's coefficient (:func:`restitution_damping`)."""
    return "damping_normal", restitution_damping(e)


def restitution_damping(e: float) -> float:
    """c of the tsuji dashpot for which a binary Hertz impact rebounds at restitution ``e``:

        c = sqrt(5) (-ln e) / sqrt(pi^2 + ln^2 e)

    LAMMPS's ``damping coeff_restitution`` for Hertz laws (-sqrt(3/2) 2 sqrt(5/6) ln e / sqrt(pi^2 + ln^2 e)),
    which is exact for this dashpot (Antypov & Elliott, EPL 94, 50004 (2011); tests/contact/test_hertz.py
    integrates the dimensionless impact and finds e to 1e-8 over e = 0.1 ... 0.99).
    """
    if e >= 1.0:
        return 0.0
    ln = math.log(e)
    return -math.sqrt(5.0) * ln / math.sqrt(math.pi**2 + ln**2)
