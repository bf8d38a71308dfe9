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

from chuteflow.forces import contact
from chuteflow.integrate import rotate_quaternion


@njit(parallel=True)
def empty_region(x):
    """The cost of one fork-join of numba's thread pool (a trivial parallel loop)."""
    for a in prange(x.shape[0]):
        x[a] += 1.0


_PAIR_TEMPLATE = """
def {name}(nlaw, tlaw, tcol, nhist, pos, vel, omg, rad, mass, frozen, pair_i, pair_j, hist, pn, pt, lx, ly, dt,
           dt_disp, pf, pc, pd, touching):
    npairs = pair_i.shape[0]
    hx = 0.5 * lx
    hy = 0.5 * ly
    kn0 = pn[0, 0]; gn0 = pn[0, 1]; kt0 = pt[0, 0]; mu0 = pt[0, 1]; gt0 = pt[0, 2]
    kn1 = pn[1, 0]; gn1 = pn[1, 1]; kt1 = pt[1, 0]; mu1 = pt[1, 1]; gt1 = pt[1, 2]
    for p in prange(npairs):
        i = pair_i[p]
        j = pair_j[p]
        dx = pos[j, 0] - pos[i, 0]
        dy = pos[j, 1] - pos[i, 1]
{image}
        dz = pos[j, 2] - pos[i, 2]
        rs = rad[i] + rad[j]
        r2 = dx * dx + dy * dy + dz * dz
        if r2 >= rs * rs:
{idle}
            continue
{touch}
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
{law}
        pf[p, 0] = fx
        pf[p, 1] = fy
        pf[p, 2] = fz
        pc[p, 0] = cx
        pc[p, 1] = cy
        pc[p, 2] = cz
{diss}
"""

_IMAGE = {
    "rint": """        dx -= lx * np.rint(dx / lx)
        dy -= ly * np.rint(dy / ly)""",
    "branch": """        if dx > hx:
            dx -= lx
        elif dx < -hx:
            dx += lx
        if dy > hy:
            dy -= ly
        elif dy < -hy:
            dy += ly""",
}
_IDLE_WRITE = """            for c in range(nhist):
                hist[p, c] = 0.0
            for c in range(3):
                pf[p, c] = 0.0
                pc[p, c] = 0.0
            pd[p, 0] = 0.0
            pd[p, 1] = 0.0"""
_IDLE = {
    "write": (_IDLE_WRITE, ""),
    "skip": ("            if touching[p]:\n                touching[p] = 0\n" + "\n".join(
        "    " + line for line in _IDLE_WRITE.splitlines()), "        touching[p] = 1"),
}
_LAW = {
    "dispatch": """        fx, fy, fz, cx, cy, cz, dn, dtan = contact(
            nlaw, tlaw, tcol, pn[s], pt[s], rs - r, kx, ky, kz, vrx, vry, vrz, m_eff, dt, dt_disp, hist, p)""",
    # linear + linear-history written out, parameters as scalars (no array views in the loop)
    "inline": """        if s == 0:
            kn = kn0; gn = gn0; kt = kt0; mu = mu0; gt = gt0
        else:
            kn = kn1; gn = gn1; kt = kt1; mu = mu1; gt = gt1
        vn = vrx * kx + vry * ky + vrz * kz
        damp = m_eff * gn * (-vn)
        fn = kn * (rs - r) + damp
        dn = damp * (-vn) * dt
        vtx = vrx - vn * kx
        vty = vry - vn * ky
        vtz = vrz - vn * kz
        dsx = vtx * dt_disp
        dsy = vty * dt_disp
        dsz = vtz * dt_disp
        sx = hist[p, 0] + dsx
        sy = hist[p, 1] + dsy
        sz = hist[p, 2] + dsz
        sn = sx * kx + sy * ky + sz * kz
        sx -= sn * kx
        sy -= sn * ky
        sz -= sn * kz
        cvisc = m_eff * gt
        tx = kt * sx + cvisc * vtx
        ty = kt * sy + cvisc * vty
        tz = kt * sz + cvisc * vtz
        dtan = cvisc * (vtx * dsx + vty * dsy + vtz * dsz)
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
            dtan += e_before - 0.5 * kt * (sx * sx + sy * sy + sz * sz)
        hist[p, 0] = sx
        hist[p, 1] = sy
        hist[p, 2] = sz
        cx = ky * tz - kz * ty
        cy = kz * tx - kx * tz
        cz = kx * ty - ky * tx
        fx = tx - fn * kx
        fy = ty - fn * ky
        fz = tz - fn * kz""",
}
# the same, but the parameters read through per-pair array views pn[s], pt[s] as the engine does
_LAW["inline_view"] = _LAW["inline"].replace(
    """        if s == 0:
            kn = kn0; gn = gn0; kt = kt0; mu = mu0; gt = gt0
        else:
            kn = kn1; gn = gn1; kt = kt1; mu = mu1; gt = gt1""",
    """        prn = pn[s]
        prt = pt[s]
        kn = prn[0]; gn = prn[1]; kt = prt[0]; mu = prt[1]; gt = prt[2]""")
_DISS = {True: "        pd[p, 0] = dn\n        pd[p, 1] = dtan", False: ""}


def make_pair_forces(image: str = "rint", idle: str = "write", law: str = "dispatch", diss: bool = True):
    """A pair_forces variant (extra last argument ``touching``: uint8 per pair, used by idle='skip').

    ``rint``/``write``/``dispatch``/``diss=True`` is a copy of the engine's kernel (the control).
    """
    name = f"pair_forces_{image}_{idle}_{law}_{int(diss)}"
    idle_code, touch_code = _IDLE[idle]
    src = _PAIR_TEMPLATE.format(name=name, image=_IMAGE[image], idle=idle_code, touch=touch_code, law=_LAW[law],
                                diss=_DISS[diss])
    ns = dict(math=math, np=np, prange=prange, contact=contact)
    exec(compile(src, f"<{name}>", "exec"), ns)
    return njit(parallel=True)(ns[name])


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
def gather_kick_drift(nlaw, tlaw, tcol, nhist, pos, vel, omg, quat, rad, mass, inertia, frozen, pair_i, pair_j,
                      row_start, col_start, col_pairs, pf, pc, pd, base_hist, pn, pt, gx, gy, gz, dt, x_ref, force,
                      torque, energy):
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
        energy[a, 1] += dn
        energy[a, 2] += dtan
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


__all__ = ["empty_region", "make_pair_forces", "kick_drift_no_quaternion", "gather_kick_drift"]
