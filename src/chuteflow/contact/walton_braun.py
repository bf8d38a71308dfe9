"""Walton-Braun hysteretic normal force (Walton 1993, section 2.1; Walton & Braun 1986).

.. math::

    F_N = \\begin{cases} K_1 \\alpha & \\text{loading } (\\alpha \\ge \\alpha_{max}) \\\\
                        \\max(0, K_2 (\\alpha - \\alpha_0)) & \\text{unloading / reloading} \\end{cases}
    \\qquad \\alpha_0 = \\alpha_{max} (1 - K_1/K_2)

with the overlap alpha (m), K1 <= K2 (N/m), F_N (N, repulsive).  A binary impact has the restitution
e = sqrt(K1/K2) at any impact speed.  History: alpha_max, the largest overlap of the contact so far.
Dissipated energy (J) is booked when alpha_max grows: a contact loaded to alpha_max loses
(1/2) K1 (1 - K1/K2) alpha_max^2 in its loading-unloading loop.
"""

import math

import numpy as np
from numba import njit

from . import rows

NAME = "walton-braun"
HISTORY = 1  # alpha_max
#: F_N >= 0 always (Walton 1993, section 2.1: unloading ends at alpha_0, never attractive)
REPULSIVE = True
VECTOR_COLUMNS = ()
#: the parameter row (rows.NORMAL_WIDTH): K1, K2 (N/m) and 1 - K1/K2, as ``force`` takes them
PARAMETERS = ("k_load", "k_unload", "loss")
K_LOAD = PARAMETERS.index("k_load")
K_UNLOAD = PARAMETERS.index("k_unload")
LOSS = PARAMETERS.index("loss")


def default_damping(e: float, k: float, m_eff: float) -> float:
    """No dashpot: the hysteresis K1 < K2 dissipates (contact.damping_normal unset: 0)."""
    return 0.0


def restitution(e: float, k_load: float, k_unload: float) -> float:
    """The restitution the law gives, sqrt(K1/K2) (Walton 1993, section 2.1), whatever ``e`` asked."""
    return math.sqrt(k_load / k_unload)


def from_restitution(e: float, k_load: float, m_eff: float) -> tuple[str, float]:
    """The parameter a restitution e sets: K2 = K1 / e^2 (N/m)."""
    return "k_unload", k_load / e**2


def contact_time(species, m_eff: float, r_eff: float = 0.0, speed: float = 0.0) -> float:
    """Binary contact duration t_c (s): the half periods of loading and unloading,
    (pi/2) (sqrt(m*/K1) + sqrt(m*/K2)) (Walton 1993, section 2.3), whatever the impact speed."""
    return 0.5 * math.pi * (math.sqrt(m_eff / species.k_load) + math.sqrt(m_eff / species.k_unload))


def parameters(species) -> np.ndarray:
    """The row of ``PARAMETERS``: K1, K2 (N/m), 1 - K1/K2 (given: no division per contact)."""
    return rows.row(PARAMETERS, rows.NORMAL_WIDTH, k_load=species.k_load, k_unload=species.k_unload,
                    loss=1.0 - species.k_load / species.k_unload)


@njit(cache=True, inline="always")
def force(k_load, k_unload, loss, overlap, alpha_max):
    """Return (F_N (N), energy dissipated this step (J), the new alpha_max (m)).

    k_load = K1 and k_unload = K2 in N/m, ``loss`` = 1 - K1/K2 (given: no division per contact), overlap
    and alpha_max (the history) in m.
    """
    if overlap >= alpha_max:
        fn = k_load * overlap
        diss = 0.5 * k_load * loss * (overlap * overlap - alpha_max * alpha_max)
        return fn, diss, overlap
    a0 = alpha_max * loss
    fn = k_unload * (overlap - a0)
    if fn < 0.0:
        fn = 0.0
    return fn, 0.0, alpha_max


@njit(cache=True)
def energy(k_load, k_unload, overlap, alpha_max):
    """Elastic energy (J) the contact would return on unloading: (1/2) K2 (alpha - alpha_0)^2."""
    a_max = max(alpha_max, overlap)
    a0 = a_max * (1.0 - k_load / k_unload)
    if overlap <= a0:
        return 0.0
    return 0.5 * k_unload * (overlap - a0) ** 2
