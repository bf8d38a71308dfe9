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

import numpy as np
from numba import njit

NAME = "walton-braun"
HISTORY = 1  # alpha_max
VECTOR_COLUMNS = ()


def parameters(species) -> np.ndarray:
    """[K1, K2] in N/m."""
    return np.array([species.k_load, species.k_unload, 0.0, 0.0])


@njit(cache=True, fastmath=False)
def force(params, overlap, approach_speed, dt, m_eff, hist, row, col):
    """Return (F_N, dissipated energy this step) and update alpha_max in ``hist[row, col]``."""
    k1 = params[0]
    k2 = params[1]
    a_max = hist[row, col]
    if overlap >= a_max:
        fn = k1 * overlap
        diss = 0.5 * k1 * (1.0 - k1 / k2) * (overlap * overlap - a_max * a_max)
        hist[row, col] = overlap
    else:
        a0 = a_max * (1.0 - k1 / k2)
        fn = k2 * (overlap - a0)
        if fn < 0.0:
            fn = 0.0
        diss = 0.0
    return fn, diss


@njit(cache=True)
def energy(params, overlap, hist, row, col):
    """Elastic energy (J) the contact would return on unloading: (1/2) K2 (alpha - alpha_0)^2."""
    k1 = params[0]
    k2 = params[1]
    a_max = max(hist[row, col], overlap)
    a0 = a_max * (1.0 - k1 / k2)
    if overlap <= a0:
        return 0.0
    return 0.5 * k2 * (overlap - a0) ** 2
