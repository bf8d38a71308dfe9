"""Leap-frog integration of all six degrees of freedom (Walton 1993, section 2).

    v^(n+1/2) = v^(n-1/2) + (F^n / m + g) dt          (m/s)
    x^(n+1)   = x^n + v^(n+1/2) dt                     (m)
    w^(n+1/2) = w^(n-1/2) + (N^n / I) dt               (rad/s)

The orientation quaternion q (scalar first, body -> space) turns by the exact rotation of the half-step
angular velocity over dt, q <- exp(w dt / 2) q (the quaternion form of Evans 1977), and is renormalised.
The synchronous velocity at step n, for output, is v^n = v^(n-1/2) + (F^n/m + g) dt / 2.
"""

from __future__ import annotations

import math

from numba import njit, prange


@njit(cache=True)
def rotate_quaternion(q, a, wx, wy, wz, dt):
    """q[a] <- exp(omega dt / 2) q[a], renormalised (omega in the space frame, rad/s)."""
    w2 = wx * wx + wy * wy + wz * wz
    if w2 == 0.0:
        return
    h2 = 0.25 * w2 * dt * dt  # (|w| dt / 2)^2
    if h2 < 1e-4:
        # cos(h) and sin(h)/|w| by their series, exact to ~h^8/8! (< 1e-20 here): spares the trig calls
        c = 1.0 - h2 * (0.5 - h2 * (1.0 / 24.0 - h2 / 720.0))
        s = 0.5 * dt * (1.0 - h2 * (1.0 / 6.0 - h2 * (1.0 / 120.0 - h2 / 5040.0)))
    else:
        w = math.sqrt(w2)
        half = 0.5 * w * dt
        c = math.cos(half)
        s = math.sin(half) / w
    rw = c
    rx = s * wx
    ry = s * wy
    rz = s * wz
    qw = q[a, 0]
    qx = q[a, 1]
    qy = q[a, 2]
    qz = q[a, 3]
    nw = rw * qw - rx * qx - ry * qy - rz * qz
    nx = rw * qx + rx * qw + ry * qz - rz * qy
    ny = rw * qy - rx * qz + ry * qw + rz * qx
    nz = rw * qz + rx * qy - ry * qx + rz * qw
    inv = 1.0 / math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
    q[a, 0] = nw * inv
    q[a, 1] = nx * inv
    q[a, 2] = ny * inv
    q[a, 3] = nz * inv


@njit(cache=True, parallel=True)
def kick_drift(pos, vel, omg, quat, force, torque, mass, inertia, frozen, gx, gy, gz, dt, x_ref,
               ux, uy, uz, energy):
    """One leap-frog step for every free sphere; returns max |x - x_ref - u|^2 (m^2) for the skin check.

    ``energy[:, 0]`` accumulates the work done by gravity (J).
    """
    n = pos.shape[0]
    dmax = 0.0
    for a in prange(n):
        if frozen[a]:
            d2 = ux * ux + uy * uy + uz * uz
        else:
            im = 1.0 / mass[a]
            vx = vel[a, 0] + (force[a, 0] * im + gx) * dt
            vy = vel[a, 1] + (force[a, 1] * im + gy) * dt
            vz = vel[a, 2] + (force[a, 2] * im + gz) * dt
            vel[a, 0] = vx
            vel[a, 1] = vy
            vel[a, 2] = vz
            energy[a, 0] += mass[a] * (gx * vx + gy * vy + gz * vz) * dt
            pos[a, 0] += vx * dt
            pos[a, 1] += vy * dt
            pos[a, 2] += vz * dt
            ii = 1.0 / inertia[a]
            wx = omg[a, 0] + torque[a, 0] * ii * dt
            wy = omg[a, 1] + torque[a, 1] * ii * dt
            wz = omg[a, 2] + torque[a, 2] * ii * dt
            omg[a, 0] = wx
            omg[a, 1] = wy
            omg[a, 2] = wz
            rotate_quaternion(quat, a, wx, wy, wz, dt)
            ex = pos[a, 0] - x_ref[a, 0] - ux
            ey = pos[a, 1] - x_ref[a, 1] - uy
            ez = pos[a, 2] - x_ref[a, 2] - uz
            d2 = ex * ex + ey * ey + ez * ez
        dmax = max(dmax, d2)
    return dmax
