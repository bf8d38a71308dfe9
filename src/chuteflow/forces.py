"""The per-step force kernels, composed for one (normal, tangential) pair of contact laws.

Geometry of a contact (Walton 1993, section 2.2): k is the unit vector from the centre of sphere i to
that of sphere j, the overlap is alpha = r_i + r_j - |x_j - x_i| (m), and the velocity of j's surface
relative to i's at the contact point is

    v_rel = v_j - v_i - (r_i omega_i + r_j omega_j) x k                  (m/s)

(the paper prints the rotational terms with the opposite sign; this form is the one that makes a sphere
roll at a = 5/7 g sin(theta), see tests).  Its tangential part, times dt, is the surface displacement ds
fed to the tangential law.  The force on i is F = -F_N k + T, on j it is -F; the torques are
r_i k x T on i and r_j k x T on j.  The base plane is a contact partner of infinite mass and radius at
rest (k = -z), using the same laws with the base's own parameters.

Determinism: each pair is evaluated once into per-pair arrays (a half list), and each particle sums its
pairs in a fixed order (CSR rows), so the result does not depend on the number of threads.
"""

from __future__ import annotations

import math

from numba import njit, prange

from .contact.dispatch import normal_energy, normal_force, tangential_energy, tangential_force
from .geometry import separation


@njit(cache=True)
def contact(nlaw, tlaw, tcol, pn, pt, overlap, kx, ky, kz, vrx, vry, vrz, m_eff, dt, dt_disp, hist, row):
    """One contact: returns force on i (3), k x T (3), normal and tangential dissipation (J)."""
    vn = vrx * kx + vry * ky + vrz * kz
    fn, dn = normal_force(nlaw, pn, overlap, -vn, dt, m_eff, hist, row, 0)
    vtx = vrx - vn * kx
    vty = vry - vn * ky
    vtz = vrz - vn * kz
    tx, ty, tz, dtan = tangential_force(tlaw, pt, kx, ky, kz, vtx * dt_disp, vty * dt_disp, vtz * dt_disp,
                                        vtx, vty, vtz, fn, m_eff, hist, row, tcol)
    cx = ky * tz - kz * ty
    cy = kz * tx - kx * tz
    cz = kx * ty - ky * tx
    return (tx - fn * kx, ty - fn * ky, tz - fn * kz, cx, cy, cz, dn, dtan)

@njit(cache=True, parallel=True)
def pair_forces(nlaw, tlaw, tcol, nhist, pos, vel, omg, rad, mass, frozen, pair_i, pair_j, hist, pn, pt, lx, ly,
                dt, dt_disp, pf, pc, pd):
    """Evaluate every listed pair; pairs out of contact get zero force and a cleared history."""
    npairs = pair_i.shape[0]
    for p in prange(npairs):
        i = pair_i[p]
        j = pair_j[p]
        dx, dy, dz = separation(pos, i, j, lx, ly)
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

@njit(cache=True, parallel=True)
def gather(nlaw, tlaw, tcol, nhist, pos, vel, omg, rad, mass, frozen, pair_i, pair_j, row_start, col_start,
           col_pairs, pf, pc, pd, base_plane, base_hist, pn, pt, dt, dt_disp, force, torque, energy):
    """Sum each particle's pair forces in a fixed order and add its contact with the base plane.

    ``energy[:, 1]`` and ``energy[:, 2]`` accumulate the normal and tangential dissipation (J),
    each pair's share split equally between its spheres (all to a free sphere touching a frozen one).
    """
    n = pos.shape[0]
    for a in prange(n):
        fx = 0.0
        fy = 0.0
        fz = 0.0
        tx = 0.0
        ty = 0.0
        tz = 0.0
        dn = 0.0
        dtan = 0.0
        if frozen[a]:
            for c in range(3):
                force[a, c] = 0.0
                torque[a, c] = 0.0
            continue
        # a contact's dissipation is shared equally by its two spheres; a free sphere touching a frozen
        # one books all of it (frozen spheres book nothing)
        for p in range(row_start[a], row_start[a + 1]):
            fx += pf[p, 0]
            fy += pf[p, 1]
            fz += pf[p, 2]
            tx += pc[p, 0]
            ty += pc[p, 1]
            tz += pc[p, 2]
            share = 1.0 if frozen[pair_j[p]] else 0.5
            dn += share * pd[p, 0]
            dtan += share * pd[p, 1]
        for q in range(col_start[a], col_start[a + 1]):
            p = col_pairs[q]
            fx -= pf[p, 0]
            fy -= pf[p, 1]
            fz -= pf[p, 2]
            tx += pc[p, 0]
            ty += pc[p, 1]
            tz += pc[p, 2]
            share = 1.0 if frozen[pair_i[p]] else 0.5
            dn += share * pd[p, 0]
            dtan += share * pd[p, 1]
        ra = rad[a]
        tx *= ra
        ty *= ra
        tz *= ra
        if base_plane:
            overlap = ra - pos[a, 2]
            if overlap > 0.0:
                # partner: the plane, at rest; k points from the sphere's centre down to the plane
                # v_rel = -v_a - r_a omega_a x k with k = -z
                vrx = -vel[a, 0] + ra * omg[a, 1]
                vry = -vel[a, 1] - ra * omg[a, 0]
                vrz = -vel[a, 2]
                bfx, bfy, bfz, cx, cy, cz, bdn, bdt = contact(nlaw, tlaw, tcol, pn[1], pt[1], overlap, 0.0, 0.0, -1.0,
                                                              vrx, vry, vrz, mass[a], dt, dt_disp,
                                                              base_hist, a)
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
        force[a, 0] = fx
        force[a, 1] = fy
        force[a, 2] = fz
        torque[a, 0] = tx
        torque[a, 1] = ty
        torque[a, 2] = tz
        energy[a, 1] += dn
        energy[a, 2] += dtan

@njit(cache=True)
def stored_energy(nlaw, tlaw, tcol, pos, rad, frozen, pair_i, pair_j, hist, pn, pt, lx, ly, base_plane, base_hist):
    """Elastic energy held in all contacts (J): normal and tangential parts."""
    en = 0.0
    et = 0.0
    for p in range(pair_i.shape[0]):
        i = pair_i[p]
        j = pair_j[p]
        dx, dy, dz = separation(pos, i, j, lx, ly)
        rs = rad[i] + rad[j]
        r = math.sqrt(dx * dx + dy * dy + dz * dz)
        if r < rs:
            s = 1 if (frozen[i] or frozen[j]) else 0
            en += normal_energy(nlaw, pn[s], rs - r, hist, p, 0)
            et += tangential_energy(tlaw, pt[s], hist, p, tcol)
    if base_plane:
        for a in range(pos.shape[0]):
            overlap = rad[a] - pos[a, 2]
            if overlap > 0.0 and not frozen[a]:
                en += normal_energy(nlaw, pn[1], overlap, base_hist, a, 0)
                et += tangential_energy(tlaw, pt[1], base_hist, a, tcol)
    return en, et
