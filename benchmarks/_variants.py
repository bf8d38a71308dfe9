"""Experimental variants of chuteflow's per-step kernels, for ``profile_kernels.py`` only.

Each is a copy of the engine's kernel (``src/chuteflow/forces.py``, ``integrate.py``) with one change, so
that its gain can be measured on the same arrays; the engine itself is not touched.  Every variant is
checked against the engine kernel for identical (or, where stated, equivalent) results before it is timed.
Not cached (``cache=False``): they compile on first use (~10 s each).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from chuteflow.contact import linear
from chuteflow.forces import contact
from chuteflow.integrate import rotate_quaternion


@njit(parallel=True)
def empty_region(x):
    """The cost of one fork-join of numba's thread pool (a trivial parallel loop)."""
    for a in prange(x.shape[0]):
        x[a] += 1.0


@njit(parallel=True)
def pair_forces_branch_image(nlaw, tlaw, tcol, nhist, pos, vel, omg, rad, mass, frozen, pair_i, pair_j, hist, pn,
                             pt, lx, ly, dt, dt_disp, pf, pc, pd):
    """Minimum image by compare-and-shift instead of ``x - L rint(x / L)`` (one division + rint per axis)."""
    npairs = pair_i.shape[0]
    hx = 0.5 * lx
    hy = 0.5 * ly
    for p in prange(npairs):
        i = pair_i[p]
        j = pair_j[p]
        dx = pos[j, 0] - pos[i, 0]
        if dx > hx:
            dx -= lx
        elif dx < -hx:
            dx += lx
        dy = pos[j, 1] - pos[i, 1]
        if dy > hy:
            dy -= ly
        elif dy < -hy:
            dy += ly
        dz = pos[j, 2] - pos[i, 2]
        rs = rad[i] + rad[j]
        r2 = dx * dx + dy * dy + dz * dz
        if r2 >= rs * rs:
            for c in range(nhist):
                hist[p, c] = 0.0
            for c in range(3):
                pf[p, c] = 0.0
                pc[p, c] = 0.0
            pd[p, 0] = 0.0
            pd[p, 1] = 0.0
            continue
        _one(nlaw, tlaw, tcol, pos, vel, omg, rad, mass, frozen, hist, pn, pt, dt, dt_disp, pf, pc, pd, p, i, j,
             dx, dy, dz, r2, rs)


@njit
def _one(nlaw, tlaw, tcol, pos, vel, omg, rad, mass, frozen, hist, pn, pt, dt, dt_disp, pf, pc, pd, p, i, j, dx, dy,
         dz, r2, rs):
    r = math.sqrt(r2)
    kx = dx / r
    ky = dy / r
    kz = dz / r
    ri = rad[i]
    rj = rad[j]
    wx = ri * omg[i, 0] + rj * omg[j, 0]
    wy = ri * omg[i, 1] + rj * omg[j, 1]
    wz = ri * omg[i, 2] + rj * omg[j, 2]
    vrx = vel[j, 0] - vel[i, 0] - (wy * kz - wz * ky)
    vry = vel[j, 1] - vel[i, 1] - (wz * kx - wx * kz)
    vrz = vel[j, 2] - vel[i, 2] - (wx * ky - wy * kx)
    if frozen[i]:
        m_eff = mass[j]
        s = 1
    elif frozen[j]:
        m_eff = mass[i]
        s = 1
    else:
        m_eff = mass[i] * mass[j] / (mass[i] + mass[j])
        s = 0
    fx, fy, fz, cx, cy, cz, dn, dtan = contact(nlaw, tlaw, tcol, pn[s], pt[s], rs - r, kx, ky, kz, vrx, vry, vrz,
                                               m_eff, dt, dt_disp, hist, p)
    pf[p, 0] = fx
    pf[p, 1] = fy
    pf[p, 2] = fz
    pc[p, 0] = cx
    pc[p, 1] = cy
    pc[p, 2] = cz
    pd[p, 0] = dn
    pd[p, 1] = dtan


@njit(parallel=True)
def pair_forces_skip_idle(nlaw, tlaw, tcol, nhist, pos, vel, omg, rad, mass, frozen, pair_i, pair_j, hist, pn, pt,
                          lx, ly, dt, dt_disp, pf, pc, pd, touching):
    """Pairs out of contact that were already out of contact last step write nothing (``touching``: uint8)."""
    npairs = pair_i.shape[0]
    for p in prange(npairs):
        i = pair_i[p]
        j = pair_j[p]
        dx = pos[j, 0] - pos[i, 0]
        dx -= lx * np.rint(dx / lx)
        dy = pos[j, 1] - pos[i, 1]
        dy -= ly * np.rint(dy / ly)
        dz = pos[j, 2] - pos[i, 2]
        rs = rad[i] + rad[j]
        r2 = dx * dx + dy * dy + dz * dz
        if r2 >= rs * rs:
            if touching[p]:
                for c in range(nhist):
                    hist[p, c] = 0.0
                for c in range(3):
                    pf[p, c] = 0.0
                    pc[p, c] = 0.0
                pd[p, 0] = 0.0
                pd[p, 1] = 0.0
                touching[p] = 0
            continue
        touching[p] = 1
        _one(nlaw, tlaw, tcol, pos, vel, omg, rad, mass, frozen, hist, pn, pt, dt, dt_disp, pf, pc, pd, p, i, j,
             dx, dy, dz, r2, rs)


@njit(parallel=True)
def pair_forces_linear_only(nlaw, tlaw, tcol, nhist, pos, vel, omg, rad, mass, frozen, pair_i, pair_j, hist, pn, pt,
                            lx, ly, dt, dt_disp, pf, pc, pd):
    """The linear laws called directly (no law-id dispatch), min image by compare, no dissipation output."""
    npairs = pair_i.shape[0]
    hx = 0.5 * lx
    hy = 0.5 * ly
    for p in prange(npairs):
        i = pair_i[p]
        j = pair_j[p]
        dx = pos[j, 0] - pos[i, 0]
        if dx > hx:
            dx -= lx
        elif dx < -hx:
            dx += lx
        dy = pos[j, 1] - pos[i, 1]
        if dy > hy:
            dy -= ly
        elif dy < -hy:
            dy += ly
        dz = pos[j, 2] - pos[i, 2]
        rs = rad[i] + rad[j]
        r2 = dx * dx + dy * dy + dz * dz
        if r2 >= rs * rs:
            for c in range(3):
                hist[p, c] = 0.0
                pf[p, c] = 0.0
                pc[p, c] = 0.0
            continue
        r = math.sqrt(r2)
        kx = dx / r
        ky = dy / r
        kz = dz / r
        ri = rad[i]
        rj = rad[j]
        wx = ri * omg[i, 0] + rj * omg[j, 0]
        wy = ri * omg[i, 1] + rj * omg[j, 1]
        wz = ri * omg[i, 2] + rj * omg[j, 2]
        vrx = vel[j, 0] - vel[i, 0] - (wy * kz - wz * ky)
        vry = vel[j, 1] - vel[i, 1] - (wz * kx - wx * kz)
        vrz = vel[j, 2] - vel[i, 2] - (wx * ky - wy * kx)
        if frozen[i]:
            m_eff = mass[j]
            s = 1
        elif frozen[j]:
            m_eff = mass[i]
            s = 1
        else:
            m_eff = mass[i] * mass[j] / (mass[i] + mass[j])
            s = 0
        vn = vrx * kx + vry * ky + vrz * kz
        fn, _ = linear.normal_force(pn[s], rs - r, -vn, dt, m_eff, hist, p, 0)
        vtx = vrx - vn * kx
        vty = vry - vn * ky
        vtz = vrz - vn * kz
        tx, ty, tz, _ = linear.tangential_force(pt[s], kx, ky, kz, vtx * dt_disp, vty * dt_disp, vtz * dt_disp,
                                                vtx, vty, vtz, fn, m_eff, hist, p, 0)
        pf[p, 0] = tx - fn * kx
        pf[p, 1] = ty - fn * ky
        pf[p, 2] = tz - fn * kz
        pc[p, 0] = ky * tz - kz * ty
        pc[p, 1] = kz * tx - kx * tz
        pc[p, 2] = kx * ty - ky * tx


@njit(parallel=True)
def kick_drift_no_quaternion(pos, vel, omg, quat, force, torque, mass, inertia, frozen, gx, gy, gz, dt, x_ref,
                             ux, uy, uz, energy):
    """kick_drift without the orientation update (LAMMPS's nve/sphere keeps no orientation)."""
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
            omg[a, 0] += torque[a, 0] * ii * dt
            omg[a, 1] += torque[a, 1] * ii * dt
            omg[a, 2] += torque[a, 2] * ii * dt
            ex = pos[a, 0] - x_ref[a, 0] - ux
            ey = pos[a, 1] - x_ref[a, 1] - uy
            ez = pos[a, 2] - x_ref[a, 2] - uz
            d2 = ex * ex + ey * ey + ez * ez
        dmax = max(dmax, d2)
    return dmax


@njit(parallel=True)
def gather_kick_drift(nlaw, tlaw, tcol, nhist, pos, vel, omg, quat, rad, mass, inertia, frozen, row_start, col_start,
                      col_pairs, pf, pc, pd, base_hist, pn, pt, gx, gy, gz, dt, x_ref, force, torque, energy):
    """gather (with the base plane) fused with the next step's kick-drift of the same sphere: one parallel
    region and one sweep over the particle arrays instead of two.  Returns the skin-check displacement^2.

    (Correct only with the pair forces of all spheres already evaluated: the positions move here.)
    """
    n = pos.shape[0]
    dmax = 0.0
    for a in prange(n):
        if frozen[a]:
            for c in range(3):
                force[a, c] = 0.0
                torque[a, c] = 0.0
            continue
        fx = 0.0
        fy = 0.0
        fz = 0.0
        tx = 0.0
        ty = 0.0
        tz = 0.0
        dn = 0.0
        dtan = 0.0
        for p in range(row_start[a], row_start[a + 1]):
            fx += pf[p, 0]
            fy += pf[p, 1]
            fz += pf[p, 2]
            tx += pc[p, 0]
            ty += pc[p, 1]
            tz += pc[p, 2]
            dn += pd[p, 0]
            dtan += pd[p, 1]
        for q in range(col_start[a], col_start[a + 1]):
            p = col_pairs[q]
            fx -= pf[p, 0]
            fy -= pf[p, 1]
            fz -= pf[p, 2]
            tx += pc[p, 0]
            ty += pc[p, 1]
            tz += pc[p, 2]
            dn += pd[p, 0]
            dtan += pd[p, 1]
        ra = rad[a]
        tx *= ra
        ty *= ra
        tz *= ra
        overlap = ra - pos[a, 2]
        if overlap > 0.0:
            vrx = -vel[a, 0] + ra * omg[a, 1]
            vry = -vel[a, 1] - ra * omg[a, 0]
            vrz = -vel[a, 2]
            bfx, bfy, bfz, cx, cy, cz, bdn, bdt = contact(nlaw, tlaw, tcol, pn[1], pt[1], overlap, 0.0, 0.0, -1.0,
                                                          vrx, vry, vrz, mass[a], dt, dt, base_hist, a)
            fx += bfx
            fy += bfy
            fz += bfz
            tx += ra * cx
            ty += ra * cy
            tz += ra * cz
            dn += bdn
            dtan += bdt
        else:
            for c in range(nhist):
                base_hist[a, c] = 0.0
        energy[a, 1] += 0.5 * dn
        energy[a, 2] += 0.5 * dtan
        force[a, 0] = fx
        force[a, 1] = fy
        force[a, 2] = fz
        torque[a, 0] = tx
        torque[a, 1] = ty
        torque[a, 2] = tz
        # kick-drift of the next step
        im = 1.0 / mass[a]
        vx = vel[a, 0] + (fx * im + gx) * dt
        vy = vel[a, 1] + (fy * im + gy) * dt
        vz = vel[a, 2] + (fz * im + gz) * dt
        vel[a, 0] = vx
        vel[a, 1] = vy
        vel[a, 2] = vz
        energy[a, 0] += mass[a] * (gx * vx + gy * vy + gz * vz) * dt
        pos[a, 0] += vx * dt
        pos[a, 1] += vy * dt
        pos[a, 2] += vz * dt
        ii = 1.0 / inertia[a]
        wx = omg[a, 0] + tx * ii * dt
        wy = omg[a, 1] + ty * ii * dt
        wz = omg[a, 2] + tz * ii * dt
        omg[a, 0] = wx
        omg[a, 1] = wy
        omg[a, 2] = wz
        rotate_quaternion(quat, a, wx, wy, wz, dt)
        ex = pos[a, 0] - x_ref[a, 0]
        ey = pos[a, 1] - x_ref[a, 1]
        ez = pos[a, 2] - x_ref[a, 2]
        dmax = max(dmax, ex * ex + ey * ey + ez * ez)
    return dmax


__all__ = ["empty_region", "pair_forces_branch_image", "pair_forces_skip_idle", "pair_forces_linear_only",
           "kick_drift_no_quaternion", "gather_kick_drift"]
