"""Closed-form results the engine is checked against (SI units throughout).

Normal impacts (head-on, no gravity; m* = m/2 for two equal spheres, m* = m against the base plane):

* Walton-Braun (Walton 1993, section 2.1): loading F = K1 alpha is a half oscillation of angular frequency
  sqrt(K1/m*), unloading F = K2 (alpha - alpha_0) another of sqrt(K2/m*), so

  - peak overlap         alpha_max = v sqrt(m*/K1)                                   (m)
  - zero-force overlap   alpha_0   = alpha_max (1 - K1/K2)                            (m)
  - contact duration     t_c = (pi/2) (sqrt(m*/K1) + sqrt(m*/K2))                     (s)
  - restitution          e = sqrt(K1/K2), whatever the impact speed v                 (-)
  - energy lost          (1/2) K1 (1 - K1/K2) alpha_max^2 = (1/2) m* v^2 (1 - e^2)    (J), the loop area

* Linear spring-dashpot (Cundall & Strack 1979; Silbert et al. 2001; Chung & Ooi 2011, test 1):
  m* x'' + m* gamma_n x' + k x = 0 with w0 = sqrt(k/m*), wd = sqrt(w0^2 - gamma_n^2/4):
  t_c = pi / wd and e = exp(-gamma_n t_c / 2) (contact ends when the overlap returns to zero).

Tangential force, Walton (1993, section 2.2), Eq. (1), at constant normal force F_N.  In one dimension
(T signed, s the displacement), a branch starts at a turning point (s*, T*) and moves in direction
d = +1 (T increasing, towards +mu F_N) or d = -1 (towards -mu F_N).  With L = mu F_N, x = d (s - s*) >= 0,
D = L - d T* and u = (L - d T) / D (u = 1 at the turning point, 0 at full sliding), both lines of Eq. (1)
read dT/ds = K0 u^gamma, i.e. du/dx = -(K0/D) u^gamma, u(0) = 1, whose integral is

    u(x) = [1 - (1 - gamma) K0 x / D]_+^(1/(1-gamma))     (gamma != 1),    u(x) = exp(-K0 x / D)  (gamma = 1)

    T(x) = d (L - D u(x)).

First loading is the branch T* = 0, d = +1: T = L [1 - (1 - (1-gamma) K0 s/L)^(1/(1-gamma))], which reaches
full sliding at s = L / ((1-gamma) K0) for gamma < 1 (3 L / (2 K0) for gamma = 1/3) and only tends to L for
gamma >= 1.  gamma = 0 gives T = T* + d K0 x capped at +-L: the linear spring with a Coulomb cap.  The
two-dimensional model reduces to these branches along a straight path (T* -> -T* when the force reverses,
section 2.2, is the same curve written for the magnitude |T|).

Rigid sphere (I = (2/5) m r^2) on a plane inclined at theta, friction mu:

* rolling without slip when tan(theta) <= 7 mu / 2:  a = (5/7) g sin(theta)
* sliding:  a = g (sin(theta) - mu cos(theta)),  d(omega)/dt = 5 mu g cos(theta) / (2 r)
* launched at v0 without spin on a slope with tan(theta) < 7 mu / 2 it slides until v = omega r, at
  t* = v0 / (g (7/2 mu cos(theta) - sin(theta))), with v* = v0 (5/2) mu cos(theta) / ((7/2) mu cos(theta)
  - sin(theta)), then rolls.

Oblique impact on the plane, sliding throughout (Chung & Ooi 2011, tests 6-7): normal impulse
J = (1 + e) m v_n, tangential impulse mu J, so v_t' = v_t - mu (1 + e) v_n, omega' = 5 mu (1 + e) v_n / (2 r),
tan(rebound angle) = v_t' / (e v_n), and the frictional work is mu J (v_t - (7/4) mu J / m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# ---- normal impacts --------------------------------------------------------------------------------


@dataclass(frozen=True)
class ImpactPrediction:
    restitution: float  # -
    duration: float  # s
    peak_overlap: float  # m (walton-braun only; nan otherwise)
    zero_force_overlap: float  # m (walton-braun only)
    energy_lost: float  # J


def walton_braun_impact(k1: float, k2: float, m_eff: float, speed: float) -> ImpactPrediction:
    """Head-on Walton-Braun impact at approach speed ``speed`` (m/s); K1, K2 in N/m, m* in kg."""
    peak = speed * math.sqrt(m_eff / k1)
    return ImpactPrediction(
        restitution=math.sqrt(k1 / k2),
        duration=0.5 * math.pi * (math.sqrt(m_eff / k1) + math.sqrt(m_eff / k2)),
        peak_overlap=peak,
        zero_force_overlap=peak * (1.0 - k1 / k2),
        energy_lost=0.5 * k1 * (1.0 - k1 / k2) * peak**2,
    )


def linear_impact(k: float, damping: float, m_eff: float, speed: float) -> ImpactPrediction:
    """Head-on impact of the linear spring-dashpot (k N/m, gamma_n 1/s, m* kg) at ``speed`` (m/s)."""
    w0 = math.sqrt(k / m_eff)
    wd = math.sqrt(w0 * w0 - 0.25 * damping * damping)
    tc = math.pi / wd
    e = math.exp(-0.5 * damping * tc)
    return ImpactPrediction(
        restitution=e,
        duration=tc,
        peak_overlap=math.nan,
        zero_force_overlap=math.nan,
        energy_lost=0.5 * m_eff * speed**2 * (1.0 - e * e),
    )


# ---- Eq. (1) ------------------------------------------------------------------------------------------


def eq1_u(y: np.ndarray | float, gamma: float) -> np.ndarray:
    """u(y) = [1 - (1-gamma) y]_+^(1/(1-gamma)) (exp(-y) for gamma = 1), y = K0 x / D >= 0."""
    y = np.asarray(y, dtype=float)
    if gamma == 1.0:
        return np.exp(-y)
    b = 1.0 - (1.0 - gamma) * y
    if gamma < 1.0:
        return np.where(b > 0.0, np.maximum(b, 0.0) ** (1.0 / (1.0 - gamma)), 0.0)
    return b ** (1.0 / (1.0 - gamma))


def eq1_y(u: float, gamma: float) -> float:
    """Inverse of :func:`eq1_u`: the reduced distance y at which a branch has reached u (0 < u <= 1)."""
    if gamma == 1.0:
        return -math.log(u)
    return (1.0 - u ** (1.0 - gamma)) / (1.0 - gamma)


def eq1_branch(
    x: np.ndarray | float, t_star: float, direction: int, limit: float, k0: float, gamma: float
) -> np.ndarray:
    """T (N) after a displacement x >= 0 (m) along a branch of Eq. (1) from the turning point T* (N).

    ``direction`` +1 moves towards +limit, -1 towards -limit; ``limit`` = mu F_N (N), ``k0`` (N/m).
    """
    d = float(direction)
    big_d = limit - d * t_star
    return d * (limit - big_d * eq1_u(k0 * np.asarray(x, dtype=float) / big_d, gamma))


def eq1_branch_distance(t: float, t_star: float, direction: int, limit: float, k0: float, gamma: float) -> float:
    """Displacement (m) along the branch from T* at which the force is ``t`` (inverse of eq1_branch)."""
    d = float(direction)
    big_d = limit - d * t_star
    u = (limit - d * t) / big_d
    return big_d / k0 * eq1_y(u, gamma)


def first_loading(s: np.ndarray | float, limit: float, k0: float, gamma: float) -> np.ndarray:
    """T (N) after a first monotonic displacement s (m) from T = 0: the closed-form integral of Eq. (1)."""
    return eq1_branch(s, 0.0, 1, limit, k0, gamma)


def sliding_onset(limit: float, k0: float, gamma: float) -> float:
    """Displacement (m) at which first loading reaches full sliding: L / ((1-gamma) K0), inf if gamma >= 1."""
    return limit / ((1.0 - gamma) * k0) if gamma < 1.0 else math.inf


def piecewise_path(
    waypoints: list[float], samples: np.ndarray, limit: float, k0: float, gamma: float
) -> tuple[np.ndarray, list[float]]:
    """Closed-form T along a one-dimensional displacement path through ``waypoints`` (m, starting at 0).

    ``samples`` are the displacements (m) at which T is wanted, in path order, given as (segment index,
    s) pairs in an (n, 2) array.  Returns T (N) there and the force at each waypoint (the turning points).
    """
    turning = [0.0]
    t_star = 0.0
    for a, b in zip(waypoints[:-1], waypoints[1:], strict=True):
        d = 1 if b > a else -1
        t_star = float(eq1_branch(abs(b - a), t_star, d, limit, k0, gamma))
        turning.append(t_star)
    out = np.empty(samples.shape[0])
    for n, (seg, s) in enumerate(samples):
        k = int(seg)
        a, b = waypoints[k], waypoints[k + 1]
        d = 1 if b > a else -1
        out[n] = eq1_branch(abs(s - a), turning[k], d, limit, k0, gamma)
    return out, turning


# ---- rigid-body motion -----------------------------------------------------------------------------------


def rolling_acceleration(g: float, theta: float) -> float:
    """a = (5/7) g sin(theta) (m/s^2) of a solid sphere rolling without slip; theta in radians."""
    return 5.0 / 7.0 * g * math.sin(theta)


def sliding_acceleration(g: float, theta: float, mu: float) -> float:
    """a = g (sin(theta) - mu cos(theta)) (m/s^2) of a sliding sphere."""
    return g * (math.sin(theta) - mu * math.cos(theta))


def sliding_spin_up(g: float, theta: float, mu: float, radius: float) -> float:
    """d(omega)/dt = 5 mu g cos(theta) / (2 r) (rad/s^2) of a sliding sphere."""
    return 2.5 * mu * g * math.cos(theta) / radius


def rolls(theta: float, mu: float) -> bool:
    """True when a sphere started from rest rolls without slip: tan(theta) <= 7 mu / 2."""
    return math.tan(theta) <= 3.5 * mu


def rolling_onset(v0: float, g: float, theta: float, mu: float) -> tuple[float, float]:
    """(t*, v*) at which a sphere launched at v0 (m/s) without spin stops slipping (tan(theta) < 7 mu/2)."""
    c = 3.5 * mu * math.cos(theta) - math.sin(theta)
    if c <= 0.0:
        return math.inf, math.nan
    return v0 / (g * c), v0 * 2.5 * mu * math.cos(theta) / c


@dataclass(frozen=True)
class ObliqueSliding:
    tangential_velocity: float  # m/s, of the centre after the impact
    spin: float  # rad/s, about the axis normal to the plane of incidence
    rebound_angle: float  # degrees from the normal
    frictional_work: float  # J


def oblique_sliding(
    speed: float, incidence_deg: float, e: float, mu: float, mass: float, radius: float
) -> ObliqueSliding:
    """Rigid-body rebound of a sphere that slides throughout its impact on a plane (Chung & Ooi 2011)."""
    psi = math.radians(incidence_deg)
    vn = speed * math.cos(psi)
    vt = speed * math.sin(psi)
    j = (1.0 + e) * mass * vn
    vt1 = vt - mu * j / mass
    spin = 2.5 * mu * j / (mass * radius)
    return ObliqueSliding(vt1, spin, math.degrees(math.atan2(vt1, e * vn)), mu * j * (vt - 1.75 * mu * j / mass))


def oblique_gross_sliding(incidence_deg: float, e: float, mu: float) -> bool:
    """Rigid-body criterion for sliding throughout: tan(psi) > (7/2) mu (1 + e)."""
    return math.tan(math.radians(incidence_deg)) > 3.5 * mu * (1.0 + e)
