"""The per-step force kernels, composed for one (normal, tangential) pair of contact laws.

Geometry of a contact (Walton 1993, section 2.2): k is the unit vector from the centre of sphere i to
that of sphere j, the overlap is alpha = r_i + r_j - |x_j - x_i| (m), and the velocity of j's surface
relative to i's at the contact point is

    v_rel = v_j - v_i - (r_i omega_i + r_j omega_j) x k                  (m/s)

(the paper prints the rotational terms with the opposite sign; this form is the one that makes a sphere
roll at a = 5/7 g sin(theta), see tests).  Its tangential part, times dt, is the surface displacement ds
fed to the tangential law.  The force on i is F = -F_N k + T, on j it is -F; the torques are
r_i k x T on i and r_j k x T on j, plus a rolling law's pair M, -M (``contact.rolling``: R* k x F_r,
R* = r_i r_j / (r_i + r_j), r_a on the plane).  The base plane is a contact partner of infinite mass and radius at
rest (k = -z), using the same laws with the base's own parameters.

Determinism: each pair is evaluated once (a half list) and each particle's force is summed in one fixed
order, block by block (see :mod:`chuteflow.neighbors`), so the result does not depend on the number of threads.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .contact.dispatch import ROLLING_NONE, contact, normal_energy, rolling_contact, rolling_energy, tangential_energy
from .geometry import minimum_image, separation
from .integrate import advance, store_advanced, turn_block


@njit(cache=True, parallel=True, fastmath={"contract"})
def pair_forces(nlaw, tlaw, tcol, nhist, rlaw, sph, tab, plan, prm, dt, dt_disp, record, turn):
    """Evaluate every listed pair of the contact table ``tab``, block by block (``plan``), and add its force
    into ``plan.acc`` (the arguments: :mod:`chuteflow.state`; the names below are their fields).

    A pair's parameters are row ``mix[spc[i], spc[j]]`` of ``pn``/``pt`` (``spc``: each sphere's species,
    its material or the base's for a frozen sphere; ``config.Resolved.mix``).  With one material (``mix`` is
    3 x 3: the material, the base, the walls) that row is 1 for a pair with a frozen sphere and 0 otherwise,
    which the kernel takes from the frozen flags it has already read rather than from ``spc[j]``, a load of
    its own at a random j per contact.

    ``acc[a]`` (zero on entry) receives [force (3), sum of k x T (3), normal and tangential dissipation (2)]
    from the pairs of a's block, in pair order; j's part goes to row ``pair_dest[p]``: j itself, or, for a
    j in a later block, the pair's cross slot (see :mod:`chuteflow.neighbors`).  Pairs out of contact clear
    their history.  With ``record``, ``pf[p]`` gets the force on i of every pair (zero out of contact).

    A contact's dissipation is shared equally by its two spheres; a free sphere touching a frozen one
    books all of it (frozen spheres book nothing).

    A contact that has ended since the last step (pass 1, rare) loses its history, and with it the energy
    still held in its tangential spring, ``dispatch.tangential_energy`` (J: (1/2) k_t |s|^2 for
    ``linear-history``, |T|^2 / (2 K0) for ``walton``).  ``stored_energy`` counts only the contacts that
    touch, so that energy has left the stored energy E_s without any force doing work on it: it is booked as
    tangential dissipation (J), split between the two spheres as above, or the balance
    W - D_n - D_t - dK - dE_s would not close.  The laws cannot book it: they do not see a contact open.
    With ``walton-braun`` F_N is zero before the spheres part and |T| <= mu F_N leaves (nearly) nothing;
    with the ``linear`` normal law the dashpot makes F_N attractive as they part, the cap |T| <= mu |F_N|
    then leaves the spring loaded (with a tangential dashpot it resets s to -m* gamma_t v_t / k_t where
    F_N = 0), and the unbooked loss was 4e-4 to 2e-2 of a chute bed's throughput, whatever dt
    (tests/contact/test_energy_balance.py; what is left there is first order in dt).  Only the energy
    columns change: forces, positions and histories are bit-for-bit the same, and the pairs do the work only
    on the branch where a contact ends (the base plane, which has no touch flag: see ``gather``).

    With ``turn`` (``integrate.turn_mode``), each block first turns its free spheres' orientations by the
    drift that brought them here (``integrate.turn_block``; the kernel reads no orientation): in a loop of
    their own the turns vectorise (~2.5 ns per sphere-step up to 10^5 spheres); fused into the gather's
    kick, where the paper's integrator has them, they cost ~11.

    Two passes per block.  The first tests the distance of every pair and lists those in contact
    (``contact_pair``, scratch) without branching on the outcome; the second evaluates the contacts.  In a
    dense flow about a third of the listed pairs touch, in an order no branch predictor learns: the previous
    kernel, one loop over the rows with a branch on contact, cost 13 % more (chute, 1 thread).

    Compiled with fused multiply-adds allowed (``fastmath={"contract"}``, no other fast-math licence: 10 %
    of this kernel), as are ``gather`` and the integrator: every sphere-sphere contact is evaluated here and
    every kick by the same inlined code, so the results stay the same for any thread count and any chunking
    of a run (tests); they differ from an FMA-free build in the last bits.
    """
    pos, vel, omg, quat, rad, mass, frozen, spc = (sph.pos, sph.vel, sph.omg, sph.quat, sph.rad, sph.mass,
                                                   sph.frozen, sph.spc)
    pair_i, pair_j, hist, touch, pf = tab.pair_i, tab.pair_j, tab.hist, tab.touch, tab.pf
    row_start = tab.row_start
    block_start, pair_dest, contact_pair, acc = plan.block_start, plan.pair_dest, plan.contact_pair, plan.acc
    pn, pt, mix, lx, ly = prm.pn, prm.pt, prm.mix, prm.lx, prm.ly
    several = mix.shape[0] > 3  # more than one material
    for b in prange(block_start.shape[0] - 1):
        hi = block_start[b + 1]
        if turn:
            turn_block(quat, omg, frozen, dt, block_start[b], hi, turn)
        p0 = row_start[block_start[b]]
        p1 = row_start[hi]
        if record:
            for p in range(p0, p1):
                pf[p, 0] = 0.0
                pf[p, 1] = 0.0
                pf[p, 2] = 0.0
        # pass 1.  Unsigned copies of the indices: numba then skips its negative-index wrap on every array
        # access (measured 5 % of this kernel).
        k = p0
        for p_ in range(p0, p1):
            p = np.uint64(p_)
            i = np.uint64(pair_i[p])
            j = np.uint64(pair_j[p])
            dx, dy = minimum_image(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], lx, ly)
            dz = pos[j, 2] - pos[i, 2]
            rs = rad[i] + rad[j]
            on = dx * dx + dy * dy + dz * dz < rs * rs
            contact_pair[k] = p_
            k += on
            was = touch[p]
            touch[p] = on
            if was > on:  # the contact ended since the last step (rare): its history goes, its spring's
                # energy is booked as tangential dissipation, shared as in pass 2 (see the docstring)
                fi = frozen[i]
                fj = frozen[j]
                sp = mix[spc[i], spc[j]] if several else (1 if (fi or fj) else 0)
                e = tangential_energy(tlaw, pt[sp], hist, p, tcol)
                if rlaw != ROLLING_NONE:
                    e += rolling_energy(rlaw, pt[sp, 4], hist, p, nhist - 3)
                if fi:
                    acc[np.uint64(pair_dest[p]), 7] += e
                elif fj:
                    acc[i, 7] += e
                else:
                    acc[i, 7] += 0.5 * e
                    acc[np.uint64(pair_dest[p]), 7] += 0.5 * e
                for c in range(nhist):
                    hist[p, c] = 0.0
        # pass 2: the contacts, in pair order
        for q in range(p0, k):
            p_ = contact_pair[q]
            p = np.uint64(p_)
            i = np.uint64(pair_i[p])
            j = np.uint64(pair_j[p])
            dx, dy = minimum_image(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], lx, ly)
            dz = pos[j, 2] - pos[i, 2]
            ri = rad[i]
            rj = rad[j]
            rs = ri + rj
            r = math.sqrt(dx * dx + dy * dy + dz * dz)
            inv = 1.0 / r
            kx = dx * inv
            ky = dy * inv
            kz = dz * inv
            wx = ri * omg[i, 0] + rj * omg[j, 0]
            wy = ri * omg[i, 1] + rj * omg[j, 1]
            wz = ri * omg[i, 2] + rj * omg[j, 2]
            vrx = vel[j, 0] - vel[i, 0] - (wy * kz - wz * ky)
            vry = vel[j, 1] - vel[i, 1] - (wz * kx - wx * kz)
            vrz = vel[j, 2] - vel[i, 2] - (wx * ky - wy * kx)
            if frozen[i]:
                m_eff = mass[j]
                s = mix[spc[i], spc[j]] if several else 1
                share_i = 0.0
                share_j = 1.0
            elif frozen[j]:
                m_eff = mass[i]
                s = mix[spc[i], spc[j]] if several else 1
                share_i = 1.0
                share_j = 0.0
            else:
                mi = mass[i]
                mj = mass[j]
                # equal masses (every monodisperse bed): m/2 exactly, and no division
                m_eff = 0.5 * mi if mi == mj else mi * mj / (mi + mj)
                s = mix[spc[i], spc[j]] if several else 0
                share_i = 0.5
                share_j = 0.5
            fx, fy, fz, cx, cy, cz, dn, dtan = contact(
                nlaw, tlaw, tcol, (pn[s, 0], pn[s, 1], pn[s, 2], pn[s, 3]),
                (pt[s, 0], pt[s, 1], pt[s, 2], pt[s, 3]), rs - r, kx, ky, kz, vrx, vry, vrz, m_eff, ri, rj,
                dt, dt_disp, hist, p)
            if rlaw != ROLLING_NONE:
                # rolling torques M on i, -M on j (contact.rolling); the accumulators hold torques divided
                # by each sphere's radius (the gather multiplies them back)
                mx, my, mz, lr = rolling_contact(
                    rlaw, pt[s], kx, ky, kz, omg[i, 0] - omg[j, 0], omg[i, 1] - omg[j, 1], omg[i, 2] - omg[j, 2],
                    ri * rj / rs, -(fx * kx + fy * ky + fz * kz), dt_disp, hist, p, nhist - 3)
                dtan += lr
                ai = 1.0 / ri
                aj = 1.0 / rj
                cx_j = cx - mx * aj
                cy_j = cy - my * aj
                cz_j = cz - mz * aj
                cx += mx * ai
                cy += my * ai
                cz += mz * ai
            else:
                cx_j = cx
                cy_j = cy
                cz_j = cz
            acc[i, 0] += fx
            acc[i, 1] += fy
            acc[i, 2] += fz
            acc[i, 3] += cx
            acc[i, 4] += cy
            acc[i, 5] += cz
            acc[i, 6] += share_i * dn
            acc[i, 7] += share_i * dtan
            d = np.uint64(pair_dest[p])
            acc[d, 0] -= fx
            acc[d, 1] -= fy
            acc[d, 2] -= fz
            acc[d, 3] += cx_j
            acc[d, 4] += cy_j
            acc[d, 5] += cz_j
            acc[d, 6] += share_j * dn
            acc[d, 7] += share_j * dtan
            if record:
                pf[p, 0] = fx
                pf[p, 1] = fy
                pf[p, 2] = fz


@njit(cache=True, inline="always")
def release(tlaw, rlaw, tcol, nhist, pt, row, hist, a, dtan):
    """Clear row ``a`` of a sphere-wall (or sphere-plane) history whose contact has ended, and return ``dtan``
    plus the spring energy it still held (J: tangential, then rolling; parameters ``pt[row]``), booked as
    tangential dissipation (why: ``gather``).  Every tangential law's spring energy is a function of its first
    three history columns that vanishes with them, so a sphere whose history is already zero only tests those
    three."""
    if (hist[a, tcol] != 0.0) | (hist[a, tcol + 1] != 0.0) | (hist[a, tcol + 2] != 0.0):
        dtan += tangential_energy(tlaw, pt[row], hist, a, tcol)
    if rlaw != ROLLING_NONE:
        dtan += rolling_energy(rlaw, pt[row, 4], hist, a, nhist - 3)
    for c in range(nhist):
        hist[a, c] = 0.0
    return dtan


@njit(cache=True, fastmath={"contract"})  # not inlined into gather: see contact/hertz.py on compile cost
def side_wall(nlaw, tlaw, tcol, nhist, rlaw, pn, pt, w, side, overlap, a, ra, vel, omg, mass, dt, dt_disp, hist):
    """The contact of sphere ``a`` with the side wall whose outward normal from the sphere is k = (0, side, 0)
    (side = -1: the wall y = 0; +1: y = W), a partner at rest like the base plane: v_rel = -v_a - r_a omega_a
    x k = (-v_x + side r omega_z, -v_y, -v_z - side r omega_x); parameters: row ``w`` of ``pn``/``pt``.
    Returns the force on the sphere (3), its torque (3, N m), normal and tangential dissipation (J); with
    ``overlap`` <= 0 it clears the history and books the tangential spring energy it held (as ``gather``
    does for the plane), force zero."""
    if overlap > 0.0:
        pn2 = (pn[w, 0], pn[w, 1], pn[w, 2], pn[w, 3])
        pt2 = (pt[w, 0], pt[w, 1], pt[w, 2], pt[w, 3], pt[w, 4], pt[w, 5], pt[w, 6], pt[w, 7])
        vrx = -vel[a, 0] + side * ra * omg[a, 2]
        vry = -vel[a, 1]
        vrz = -vel[a, 2] - side * ra * omg[a, 0]
        fx, fy, fz, cx, cy, cz, dn, dt_ = contact(nlaw, tlaw, tcol, pn2, pt2, overlap, 0.0, side, 0.0, vrx, vry,
                                                  vrz, mass[a], ra, 0.0, dt, dt_disp, hist, a)
        tx = ra * cx
        ty = ra * cy
        tz = ra * cz
        if rlaw != ROLLING_NONE:  # F_N = -F . k = -side F_y; R* = r_a
            mx, my, mz, lr = rolling_contact(rlaw, pt2, 0.0, side, 0.0, omg[a, 0], omg[a, 1], omg[a, 2], ra,
                                             -side * fy, dt_disp, hist, a, nhist - 3)
            tx += mx
            ty += my
            tz += mz
            dt_ += lr
        return fx, fy, fz, tx, ty, tz, dn, dt_
    return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, release(tlaw, rlaw, tcol, nhist, pt, w, hist, a, 0.0)


@njit(cache=True, parallel=True, fastmath={"contract"})
def gather(nlaw, tlaw, tcol, nhist, rlaw, sph, plan, bnd, prm, dt, dt_disp, kick, gx, gy, gz, ux, uy, uz):
    """Each sphere's total: its accumulator, then its cross slots in order, then its contact with the base
    plane.  Clears the accumulator and the slots for the next step (a slot whose pair is out of contact
    holds zeros, which add nothing).

    ``energy[:, 1]`` and ``energy[:, 2]`` accumulate the normal and tangential dissipation (J).  A sphere
    whose contact with the base plane has ended since the last step books the energy still held in that
    contact's tangential spring (J) as tangential dissipation when the history is cleared, as
    ``pair_forces`` does for the pairs (why: see there).  Every tangential law's spring energy is a function
    of its first three history columns (the spring's vector) that vanishes with them: a sphere off the
    plane whose history is already zero (nearly all of them, every step) only tests those three columns,
    which the clearing then writes (there is no touch flag for the plane).  Without
    ``kick`` the totals go to ``force`` and ``torque``.  With ``kick``, each free sphere instead takes its
    next leap-frog step at once (as ``integrate.kick_drift``, whose arguments follow; ``force`` and
    ``torque`` are left as they are, which spares 48 B of stores per sphere-step), and the result is
    max |x - x_ref - u|^2 (m^2) for the skin check.

    With ``side_walls``, each free sphere also meets the walls y = 0 and y = ``wall_w`` (histories
    ``wall_lo``/``wall_hi``, :func:`side_wall`), and ``wall_force[a]`` receives the force of each wall on it
    (N; columns 0-2 the wall y = 0, 3-5 the wall y = W), written every step.  Without ``kick`` (the steps
    whose totals are kept: the last of a run's chunk, where measurements read them), ``base_force[a]``
    receives the plane's force on each sphere (N; zero off the plane and for frozen spheres), recorded
    directly rather than recovered from the total by subtraction.  The plane's parameters are row
    ``mix[spc[a], B]`` of ``pn``/``pt`` and the walls' ``mix[spc[a], B + 1]``, B the base's species (the
    last two of ``mix``).
    """
    pos, vel, omg, rad, mass, reciprocal, frozen, spc = (sph.pos, sph.vel, sph.omg, sph.rad, sph.mass,
                                                         sph.reciprocal, sph.frozen, sph.spc)
    force, torque, energy, x_ref = sph.force, sph.torque, sph.energy, sph.x_ref
    acc, cross_target_start = plan.acc, plan.cross_target_start
    base_plane, base_hist, base_force = bnd.base_plane, bnd.base_hist, bnd.base_force
    side_walls, wall_w, wall_lo, wall_hi = bnd.side_walls, bnd.wall_w, bnd.wall_lo, bnd.wall_hi
    wall_force = bnd.wall_force
    pn, pt, mix = prm.pn, prm.pt, prm.mix
    n = pos.shape[0]
    nb = mix.shape[0] - 2
    dmax = 0.0
    for a in prange(n):
        fx = acc[a, 0]
        fy = acc[a, 1]
        fz = acc[a, 2]
        tx = acc[a, 3]
        ty = acc[a, 4]
        tz = acc[a, 5]
        dn = acc[a, 6]
        dtan = acc[a, 7]
        for c in range(8):
            acc[a, c] = 0.0
        for s_ in range(n + cross_target_start[a], n + cross_target_start[a + 1]):
            s = np.uint64(s_)
            fx += acc[s, 0]
            fy += acc[s, 1]
            fz += acc[s, 2]
            tx += acc[s, 3]
            ty += acc[s, 4]
            tz += acc[s, 5]
            dn += acc[s, 6]
            dtan += acc[s, 7]
            for c in range(8):
                acc[s, c] = 0.0
        if frozen[a]:
            if not kick:
                for c in range(3):
                    force[a, c] = 0.0
                    torque[a, c] = 0.0
                    base_force[a, c] = 0.0
            d2 = ux * ux + uy * uy + uz * uz
        else:
            ra = rad[a]
            tx *= ra
            ty *= ra
            tz *= ra
            if base_plane:
                overlap = ra - pos[a, 2]
                b = mix[spc[a], nb]
                if overlap > 0.0:
                    pn1 = (pn[b, 0], pn[b, 1], pn[b, 2], pn[b, 3])
                    pt1 = (pt[b, 0], pt[b, 1], pt[b, 2], pt[b, 3], pt[b, 4], pt[b, 5], pt[b, 6], pt[b, 7])
                    # partner: the plane, at rest; k points from the sphere's centre down to the plane
                    # v_rel = -v_a - r_a omega_a x k with k = -z
                    vrx = -vel[a, 0] + ra * omg[a, 1]
                    vry = -vel[a, 1] - ra * omg[a, 0]
                    vrz = -vel[a, 2]
                    bfx, bfy, bfz, cx, cy, cz, bdn, bdt = contact(nlaw, tlaw, tcol, pn1, pt1, overlap, 0.0, 0.0,
                                                                  -1.0, vrx, vry, vrz, mass[a], ra, 0.0, dt,
                                                                  dt_disp, base_hist, a)
                    fx += bfx
                    fy += bfy
                    fz += bfz
                    if not kick:
                        base_force[a, 0] = bfx
                        base_force[a, 1] = bfy
                        base_force[a, 2] = bfz
                    tx += ra * cx
                    ty += ra * cy
                    tz += ra * cz
                    dn += bdn
                    dtan += bdt
                    if rlaw != ROLLING_NONE:  # the plane at rest: omega_j = 0, R* = r_a, F_N = -F . k = F_z
                        mx, my, mz, lr = rolling_contact(rlaw, pt1, 0.0, 0.0, -1.0, omg[a, 0], omg[a, 1], omg[a, 2],
                                                         ra, bfz, dt_disp, base_hist, a, nhist - 3)
                        tx += mx
                        ty += my
                        tz += mz
                        dtan += lr
                else:
                    # off the plane: the history goes.  A tangential spring still in it (the contact ended
                    # since the last step, rare) takes its energy along: booked as dissipation (docstring)
                    dtan = release(tlaw, rlaw, tcol, nhist, pt, b, base_hist, a, dtan)
                    if not kick:
                        for c in range(3):
                            base_force[a, c] = 0.0
            if side_walls:
                ya = pos[a, 1]
                sw = mix[spc[a], nb + 1]
                for w in range(2):  # the wall y = 0 (k = -y), then y = W (k = +y)
                    side = 2.0 * w - 1.0
                    overlap = ra - ya if w == 0 else ya + ra - wall_w
                    wh = wall_lo if w == 0 else wall_hi
                    wfx, wfy, wfz, wtx, wty, wtz, wdn, wdt = side_wall(nlaw, tlaw, tcol, nhist, rlaw, pn, pt, sw, side,
                                                                       overlap, a, ra, vel, omg, mass, dt, dt_disp, wh)
                    wall_force[a, 3 * w] = wfx
                    wall_force[a, 3 * w + 1] = wfy
                    wall_force[a, 3 * w + 2] = wfz
                    fx += wfx
                    fy += wfy
                    fz += wfz
                    tx += wtx
                    ty += wty
                    tz += wtz
                    dn += wdn
                    dtan += wdt
            energy[a, 1] += dn
            energy[a, 2] += dtan
            if kick:
                vx, vy, vz, wx, wy, wz, work = advance(vel[a, 0], vel[a, 1], vel[a, 2], omg[a, 0], omg[a, 1],
                                                       omg[a, 2], fx, fy, fz, tx, ty, tz, mass[a], reciprocal[a, 0],
                                                       reciprocal[a, 1], gx, gy, gz, dt)
                d2 = store_advanced(a, vx, vy, vz, wx, wy, wz, work, pos, vel, omg, dt, x_ref, ux, uy, uz, energy)
            else:
                force[a, 0] = fx
                force[a, 1] = fy
                force[a, 2] = fz
                torque[a, 0] = tx
                torque[a, 1] = ty
                torque[a, 2] = tz
                d2 = 0.0
        dmax = max(dmax, d2)
    return dmax


@njit(cache=True)
def stored_energy(nlaw, tlaw, tcol, nhist, rlaw, sph, tab, bnd, prm):
    """Elastic energy held in all contacts (J): normal and tangential (sliding and rolling springs) parts."""
    pos, rad, frozen, spc = sph.pos, sph.rad, sph.frozen, sph.spc
    pair_i, pair_j, hist = tab.pair_i, tab.pair_j, tab.hist
    base_plane, base_hist, side_walls, wall_w, wall_lo, wall_hi = (bnd.base_plane, bnd.base_hist, bnd.side_walls,
                                                                   bnd.wall_w, bnd.wall_lo, bnd.wall_hi)
    pn, pt, mix, lx, ly = prm.pn, prm.pt, prm.mix, prm.lx, prm.ly
    en = 0.0
    et = 0.0
    for p in range(pair_i.shape[0]):
        i = pair_i[p]
        j = pair_j[p]
        dx, dy, dz = separation(pos, i, j, lx, ly)
        rs = rad[i] + rad[j]
        r = math.sqrt(dx * dx + dy * dy + dz * dz)
        if r < rs:
            s = mix[spc[i], spc[j]]
            en += normal_energy(nlaw, pn[s], rs - r, rad[i], rad[j], hist, p)
            et += tangential_energy(tlaw, pt[s], hist, p, tcol) + rolling_energy(rlaw, pt[s, 4], hist, p, nhist - 3)
    nb = mix.shape[0] - 2
    if base_plane:
        for a in range(pos.shape[0]):
            overlap = rad[a] - pos[a, 2]
            if overlap > 0.0 and not frozen[a]:
                b = mix[spc[a], nb]
                en += normal_energy(nlaw, pn[b], overlap, rad[a], 0.0, base_hist, a)
                et += tangential_energy(tlaw, pt[b], base_hist, a, tcol) + rolling_energy(rlaw, pt[b, 4], base_hist,
                                                                                          a, nhist - 3)
    if side_walls:
        for a in range(pos.shape[0]):
            if frozen[a]:
                continue
            w = mix[spc[a], nb + 1]
            for overlap, wh in ((rad[a] - pos[a, 1], wall_lo), (pos[a, 1] + rad[a] - wall_w, wall_hi)):
                if overlap > 0.0:
                    en += normal_energy(nlaw, pn[w], overlap, rad[a], 0.0, wh, a)
                    et += tangential_energy(tlaw, pt[w], wh, a, tcol) + rolling_energy(rlaw, pt[w, 4], wh, a,
                                                                                       nhist - 3)
    return en, et
