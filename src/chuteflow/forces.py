"""The per-step force kernels, composed for one (normal, tangential) pair of contact laws.

Geometry of a contact (Walton 1993, section 2.2): k is the unit vector from the centre of sphere i to
that of sphere j, the overlap is alpha = r_i + r_j - |x_j - x_i| (m), and the velocity of j's surface
relative to i's at the contact point is

    v_rel = v_j - v_i - (r_i omega_i + r_j omega_j) x k                  (m/s)

(the paper prints the rotational terms with the opposite sign; this form is the one that makes a sphere
roll at a = 5/7 g sin(theta), see tests).  Its tangential part, times dt, is the surface displacement ds
fed to the tangential law.  The force on i is F = -F_N k + T, on j it is -F; the torques are
r_i k x T on i and r_j k x T on j, plus a rolling law's pair M, -M (``contact.rolling``: R* k x F_r,
R* = r_i r_j / (r_i + r_j), r_a on a wall).  The walls of the wall table (:class:`chuteflow.state.Walls`: the
base plane z = 0, k = -z, and any side walls) are contact partners of infinite mass and radius at rest, using the
same laws with their own parameters (``gather``).

Determinism: each pair is evaluated once (a half list) and each particle's force is summed in one fixed
order, block by block (see :mod:`chuteflow.neighbors`), so the result does not depend on the number of threads.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from .contact import linear, rows, walton, walton_braun
from .contact.dispatch import (
    ROLLING_NONE,
    contact,
    normal_energy,
    reduced_mass,
    rolling_contact,
    rolling_energy,
    tangential_energy,
)
from .contact.registry import get_model
from .geometry import minimum_image, separation
from .integrate import advance, store_advanced, turn_block
from .skin import frame_shift

#: Law sets whose pair kernel is compiled with their ids (``ContactModel.ids``) as constants, so that the
#: other laws' branches fold away (``pair_forces``): Walton's model (the default) and LAMMPS's
#: gran/hooke/history.  Any other set runs the generic code, the ids as arguments.
LINEAR_IDS = get_model("linear", "linear-history").ids
WALTON_IDS = get_model("walton-braun", "walton").ids
#: which block kernel ``pair_forces`` calls: chosen by the law ids at run time (this module's build), or fixed
#: at compile time in a build for one law set (``engine.kernels``: numba then compiles only that block)
BLOCK_RUNTIME, BLOCK_LINEAR, BLOCK_WALTON, BLOCK_ANY = 0, 1, 2, 3
BLOCK = BLOCK_RUNTIME
#: whether ``gather`` calls ``side_walls``: a constant to numba, False in the builds for runs without side walls
#: (``engine.kernels``), which then compile no side-wall code
SIDE_WALLS = True


def block_kind(ids: tuple) -> int:
    """The block kernel of the law ids ``ids`` (``BLOCK_LINEAR``, ``BLOCK_WALTON`` or ``BLOCK_ANY``)."""
    return BLOCK_LINEAR if tuple(ids) == LINEAR_IDS else BLOCK_WALTON if tuple(ids) == WALTON_IDS else BLOCK_ANY
_LN, _LT, _LC, _LH, _LR = LINEAR_IDS
_WN, _WT, _WC, _WH, _WR = WALTON_IDS


@njit(cache=True, inline="always", fastmath={"contract"})
def pair_kinematics(dx, dy, dz, ri, rj, vix, viy, viz, vjx, vjy, vjz, wix, wiy, wiz, wjx, wjy, wjz):
    """A pair's distance r (m), unit vector k from i to j, and the velocity of j's surface relative to i's at
    the contact, v_rel = v_j - v_i - (r_i omega_i + r_j omega_j) x k (m/s; module docstring), from the
    separation x_j - x_i = (dx, dy, dz) (m).  One definition for every engine (``gpu.kernels`` too)."""
    r = math.sqrt(dx * dx + dy * dy + dz * dz)
    inv = 1.0 / r
    kx = dx * inv
    ky = dy * inv
    kz = dz * inv
    wx = ri * wix + rj * wjx
    wy = ri * wiy + rj * wjy
    wz = ri * wiz + rj * wjz
    return (r, kx, ky, kz, vjx - vix - (wy * kz - wz * ky), vjy - viy - (wz * kx - wx * kz),
            vjz - viz - (wx * ky - wy * kx))


@njit(cache=True, inline="always", fastmath={"contract"})
def wall_velocity(vx, vy, vz, wx, wy, wz, ra, kx, ky, kz):
    """The velocity of a wall at rest relative to the surface of a sphere (velocity v, spin omega, radius r_a)
    touching it, k from the sphere's centre to the wall: v_rel = -v - r_a omega x k (m/s)."""
    return (-vx - ra * (wy * kz - wz * ky), -vy - ra * (wz * kx - wx * kz), -vz - ra * (wx * ky - wy * kx))


@njit(cache=True, inline="always", fastmath={"contract"})
def rolling_couples(cx, cy, cz, mx, my, mz, ri, rj):
    """A pair's couples divided by each sphere's radius, (on i, on j), with a rolling law's torques M on i and
    -M on j (N; the accumulators hold torques divided by the radius, which the gather multiplies back): the
    sliding part k x T is the same for both, M adds M / r_i on i and -M / r_j on j.  One definition for every
    engine (``gpu.kernels`` too)."""
    ai = 1.0 / ri
    aj = 1.0 / rj
    return cx + mx * ai, cy + my * ai, cz + mz * ai, cx - mx * aj, cy - my * aj, cz - mz * aj


@njit(cache=True, inline="always", fastmath={"contract"})
def add_pair(acc, i, d, fx, fy, fz, cx, cy, cz, cx_j, cy_j, cz_j, dn, dtan, share_i, share_j):
    """Add a pair's force on i (N), its couples on i and on j (divided by the radii; ``rolling_couples``) and
    the shares of its dissipation (J) into accumulator rows i and d (j's row or its cross slot)."""
    acc[i, 0] += fx
    acc[i, 1] += fy
    acc[i, 2] += fz
    acc[i, 3] += cx
    acc[i, 4] += cy
    acc[i, 5] += cz
    acc[i, 6] += share_i * dn
    acc[i, 7] += share_i * dtan
    acc[d, 0] -= fx
    acc[d, 1] -= fy
    acc[d, 2] -= fz
    acc[d, 3] += cx_j
    acc[d, 4] += cy_j
    acc[d, 5] += cz_j
    acc[d, 6] += share_j * dn
    acc[d, 7] += share_j * dtan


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
    on the branch where a contact ends (the walls, which have no touch flags: see ``gather``).

    With ``turn`` (``integrate.turn_mode``), each block first turns its free spheres' orientations by the
    drift that brought them here (``integrate.turn_block``; the kernel reads no orientation): in a loop of
    their own the turns vectorise; fused into the gather's kick, where the paper's integrator has them, they
    do not, and cost several times as much (figures: benchmarks/README.md).

    Two passes per block.  The first tests the distance of every pair and lists those in contact
    (``contact_pair``, scratch) without branching on the outcome; the second evaluates the contacts.  In a
    dense flow about a third of the listed pairs touch, in an order no branch predictor learns: the previous
    kernel, one loop over the rows with a branch on contact, was slower, its mispredicted branches costing
    more than the second pass.

    Compiled with fused multiply-adds allowed (``fastmath={"contract"}``, for speed; no other fast-math
    licence), as are ``gather`` and the integrator: every sphere-sphere contact is evaluated here and
    every kick by the same inlined code, so the results stay the same for any thread count and any chunking
    of a run (tests); they differ from an FMA-free build in the last bits.

    Each block runs a kernel compiled for its law set, with one material in vectorised chunks: Walton's
    model through ``_walton_block`` (its ids as constants: the other laws' code folds away, which shortens
    the step; its chunks gain a little on a dense bed), ``linear`` + ``linear-history`` through
    ``_linear_block`` (whose chunks gain more); with several materials either runs ``_pair_block`` with its
    ids as constants, and any other set runs ``_pair_block`` with the ids as arguments.  The arithmetic is
    the same in every copy, and the runs of the default, frozen-base, dense Walton, linear and
    linear-on-frozen-base configurations kept their bits through each change of these kernels; where a sum
    of two products may fuse either one, LLVM's choice depends on the code around it, so the generic copy
    can differ from a specialised one in the last bit of a contact (``tests/test_forces.py``).
    """
    use_linear = LINEAR_IDS == (nlaw, tlaw, tcol, nhist, rlaw)
    use_walton = WALTON_IDS == (nlaw, tlaw, tcol, nhist, rlaw)
    for b_ in prange(plan.block_start.shape[0] - 1):
        b = np.uint64(b_)  # the parfor's own index type: typed as int64 first, each block would compile twice
        # BLOCK, a global, is a constant to numba: a build for one law set (engine.kernels) keeps one branch
        if BLOCK == BLOCK_LINEAR:
            _linear_block(sph, tab, plan, prm, dt, dt_disp, record, turn, b)
        elif BLOCK == BLOCK_WALTON:
            _walton_block(sph, tab, plan, prm, dt, dt_disp, record, turn, b)
        elif BLOCK == BLOCK_ANY:
            _any_block(nlaw, tlaw, tcol, nhist, rlaw, sph, tab, plan, prm, dt, dt_disp, record, turn, b)
        elif use_linear:  # BLOCK_RUNTIME (this module's own build): chosen by the ids at run time
            _linear_block(sph, tab, plan, prm, dt, dt_disp, record, turn, b)
        elif use_walton:
            _walton_block(sph, tab, plan, prm, dt, dt_disp, record, turn, b)
        else:
            _any_block(nlaw, tlaw, tcol, nhist, rlaw, sph, tab, plan, prm, dt, dt_disp, record, turn, b)


# One block of pair_forces, compiled apart from its parallel loop (one call per block: the parfor pass then
# sees a small loop body; with the three copies inlined into it a fresh build took far longer and far more
# memory): ``_pair_block`` for any law set (its ids as arguments, or as constants from ``_walton_block``
# and ``_linear_block`` with several materials), the chunks of those two below with one material.
@njit(cache=True, inline="always", fastmath={"contract"})
def _distance_pass(tlaw, rlaw, tcol, nhist, pos, rad, frozen, spc, pair_i, pair_j, hist, touch, pair_dest,
                   contact_pair, acc, pt, mix, lx, ly, several, p0, p1):
    """Pass 1 of a block (``pair_forces``): test the distance of pairs p0..p1-1, list those in contact in
    ``contact_pair[p0:k]`` and return k; clear the history of a contact that has ended (booking its spring's
    energy)."""
    # Unsigned copies of the indices: numba then skips its negative-index wrap, a test on every array
    # access that this kernel would otherwise pay for.
    for p_ in range(p0, p1):
        p = np.uint64(p_)
        i = np.uint64(pair_i[p])
        j = np.uint64(pair_j[p])
        dx, dy = minimum_image(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], lx, ly)
        dz = pos[j, 2] - pos[i, 2]
        rs = rad[i] + rad[j]
        on = dx * dx + dy * dy + dz * dz < rs * rs
        was = touch[p]
        touch[p] = on
        if was > on:  # the contact ended since the last step (rare): its history goes, its spring's
            # energy is booked as tangential dissipation, shared as in pass 2 (see the docstring)
            fi = frozen[i]
            fj = frozen[j]
            sp = mix[spc[i], spc[j]] if several else (1 if (fi or fj) else 0)
            e = tangential_energy(tlaw, pt[sp], hist, p, tcol)
            if rlaw != ROLLING_NONE:
                e += rolling_energy(rlaw, pt[sp], hist, p, nhist - 3)
            if fi:
                acc[np.uint64(pair_dest[p]), 7] += e
            elif fj:
                acc[i, 7] += e
            else:
                acc[i, 7] += 0.5 * e
                acc[np.uint64(pair_dest[p]), 7] += 0.5 * e
            for c in range(nhist):
                hist[p, c] = 0.0
    # the contacts listed from the flags in a loop of their own: written into the loop above, each store's
    # address waits for the previous pair's distance test, which cost more than a second loop over the
    # flags (benchmarks/README.md)
    k = p0
    for p_ in range(p0, p1):
        contact_pair[k] = p_
        k += touch[np.uint64(p_)]
    return k


@njit(cache=True, fastmath={"contract"})
def _any_block(nlaw, tlaw, tcol, nhist, rlaw, sph, tab, plan, prm, dt, dt_disp, record, turn, b):
    _pair_block(nlaw, tlaw, tcol, nhist, rlaw, sph, tab, plan, prm, dt, dt_disp, record, turn, b)


@njit(cache=True, inline="always", fastmath={"contract"})
def _pair_block(nlaw, tlaw, tcol, nhist, rlaw, sph, tab, plan, prm, dt, dt_disp, record, turn, b):
    """Block ``b`` of :func:`pair_forces`."""
    pos, vel, omg, quat, rad, mass, frozen, spc = (sph.pos, sph.vel, sph.omg, sph.quat, sph.rad, sph.mass,
                                                   sph.frozen, sph.spc)
    pair_i, pair_j, hist, touch, pf = tab.pair_i, tab.pair_j, tab.hist, tab.touch, tab.pf
    row_start = tab.row_start
    block_start, pair_dest, contact_pair, acc = plan.block_start, plan.pair_dest, plan.contact_pair, plan.acc
    pn, pt, mix, lx, ly = prm.pn, prm.pt, prm.mix, prm.lx, prm.ly
    several = mix.shape[0] > 3  # more than one material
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
    k = _distance_pass(tlaw, rlaw, tcol, nhist, pos, rad, frozen, spc, pair_i, pair_j, hist, touch, pair_dest,
                       contact_pair, acc, pt, mix, lx, ly, several, p0, p1)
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
        r, kx, ky, kz, vrx, vry, vrz = pair_kinematics(dx, dy, dz, ri, rj, vel[i, 0], vel[i, 1], vel[i, 2],
                                                       vel[j, 0], vel[j, 1], vel[j, 2], omg[i, 0], omg[i, 1],
                                                       omg[i, 2], omg[j, 0], omg[j, 1], omg[j, 2])
        m_eff = reduced_mass(mass[i], mass[j], frozen[i], frozen[j])
        if frozen[i]:
            s = mix[spc[i], spc[j]] if several else 1
            share_i = 0.0
            share_j = 1.0
        elif frozen[j]:
            s = mix[spc[i], spc[j]] if several else 1
            share_i = 1.0
            share_j = 0.0
        else:
            s = mix[spc[i], spc[j]] if several else 0
            share_i = 0.5
            share_j = 0.5
        fx, fy, fz, cx, cy, cz, dn, dtan = contact(
            nlaw, tlaw, tcol, rows.normal(pn, s), rows.tangential(pt, s), rs - r, kx, ky, kz, vrx, vry, vrz,
            m_eff, ri, rj, dt, dt_disp, hist, p)
        if rlaw != ROLLING_NONE:
            # rolling torques M on i, -M on j (contact.rolling); the accumulators hold torques divided
            # by each sphere's radius (the gather multiplies them back)
            mx, my, mz, lr = rolling_contact(
                rlaw, pt[s], kx, ky, kz, omg[i, 0] - omg[j, 0], omg[i, 1] - omg[j, 1], omg[i, 2] - omg[j, 2],
                ri * rj / rs, -(fx * kx + fy * ky + fz * kz), dt_disp, hist, p, nhist - 3)
            dtan += lr
            cx, cy, cz, cx_j, cy_j, cz_j = rolling_couples(cx, cy, cz, mx, my, mz, ri, rj)
        else:
            cx_j = cx
            cy_j = cy
            cz_j = cz
        add_pair(acc, i, np.uint64(pair_dest[p]), fx, fy, fz, cx, cy, cz, cx_j, cy_j, cz_j, dn, dtan, share_i, share_j)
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
    three.  A row that is already zero (nearly every sphere off a wall, every step) is only read: writing its
    zeros again cost a store stream of the whole table per step."""
    live = False
    for c in range(nhist):
        live |= hist[a, c] != 0.0
    if live:
        if (hist[a, tcol] != 0.0) | (hist[a, tcol + 1] != 0.0) | (hist[a, tcol + 2] != 0.0):
            dtan += tangential_energy(tlaw, pt[row], hist, a, tcol)
        if rlaw != ROLLING_NONE:
            dtan += rolling_energy(rlaw, pt[row], hist, a, nhist - 3)
        for c in range(nhist):
            hist[a, c] = 0.0
    return dtan


@njit(cache=True, inline="always", fastmath={"contract"})
def wall_contact(nlaw, tlaw, tcol, nhist, rlaw, pn, pt, b, w, ax, sd, at, k, a, pos, vel, omg, mass, ra, dt, dt_disp,
                 kick, whist, wforce, totals):
    """Free sphere ``a``'s contact with wall ``w`` of the wall table (geometry: ``gather``; axis ``ax``, side
    ``sd``, position ``at``, k = (kx, ky, kz) = sd e_ax, parameters row ``b``), added to its ``totals`` (force
    (N), torque (N m), normal and tangential dissipation (J)), which it returns; at the kept steps (not
    ``kick``) the wall's force on the sphere goes to ``wforce[w, a]``.  Its history is row w N + a of
    ``whist``.  (Totals and k are tuples: CPython passes a call of more than 30 arguments as ``*args``, which
    numba cannot inline.)"""
    fx, fy, fz, tx, ty, tz, dn, dtan = totals
    kx, ky, kz = k
    overlap = (sd * pos[a, ax] + ra) - sd * at
    h = np.uint64(w * pos.shape[0] + a)
    if overlap > 0.0:
        pn1 = rows.normal(pn, b)
        pt1 = rows.tangential_rolling(pt, b)
        vrx, vry, vrz = wall_velocity(vel[a, 0], vel[a, 1], vel[a, 2], omg[a, 0], omg[a, 1], omg[a, 2], ra, kx, ky,
                                      kz)
        bfx, bfy, bfz, cx, cy, cz, bdn, bdt = contact(nlaw, tlaw, tcol, pn1, pt1, overlap, kx, ky, kz, vrx, vry, vrz,
                                                      mass[a], ra, 0.0, dt, dt_disp, whist, h)
        fx += bfx
        fy += bfy
        fz += bfz
        if not kick:
            wforce[w, a, 0] = bfx
            wforce[w, a, 1] = bfy
            wforce[w, a, 2] = bfz
        tx += ra * cx
        ty += ra * cy
        tz += ra * cz
        dn += bdn
        dtan += bdt
        if rlaw != ROLLING_NONE:  # omega_j = 0, R* = r_a, F_N = -F . k
            mx, my, mz, lr = rolling_contact(rlaw, pt1, kx, ky, kz, omg[a, 0], omg[a, 1], omg[a, 2], ra,
                                             -(bfx * kx + bfy * ky + bfz * kz), dt_disp, whist, h, nhist - 3)
            tx += mx
            ty += my
            tz += mz
            dtan += lr
    else:
        # off the wall: the history goes.  A tangential spring still in it (the contact ended since the last
        # step, rare) takes its energy along: booked as dissipation (``gather``)
        dtan = release(tlaw, rlaw, tcol, nhist, pt, b, whist, h, dtan)
        if not kick:
            for c in range(3):
                wforce[w, a, c] = 0.0
    return fx, fy, fz, tx, ty, tz, dn, dtan


@njit(cache=True, fastmath={"contract"})
def side_walls(nlaw, tlaw, tcol, nhist, rlaw, pn, pt, mix, axis, side, at, normal, column, a, spc, pos, vel, omg, mass,
               ra, dt, dt_disp, kick, whist, wforce, totals):
    """:func:`wall_contact` for every wall of the table after the plane (row 0), in table order.  Not inlined
    into ``gather``: numba's parfor pass fails ("unexpected cycle in lookup()") on this loop inside its prange,
    and a call per sphere-step is paid only by runs with side walls."""
    for w in range(1, axis.shape[0]):
        totals = wall_contact(nlaw, tlaw, tcol, nhist, rlaw, pn, pt, mix[spc[a], column[w]], w, axis[w], side[w], at[w],
                              (normal[w, 0], normal[w, 1], normal[w, 2]), a, pos, vel, omg, mass, ra, dt, dt_disp, kick,
                              whist, wforce, totals)
    return totals


@njit(cache=True, parallel=True, fastmath={"contract"})
def gather(nlaw, tlaw, tcol, nhist, rlaw, sph, plan, wal, prm, dt, dt_disp, kick, gx, gy, gz, frame, skin_scale):
    """Each sphere's total: its accumulator, then its cross slots in order, then its contacts with the walls of
    the wall table ``wal`` (:class:`chuteflow.state.Walls`: the base plane, then any side walls).  Clears the
    accumulator and the slots for the next step (a slot whose pair is out of contact holds zeros, which add
    nothing).

    Wall w is a partner of infinite mass and radius at rest, k = side e_axis from the sphere's centre towards
    it, overlap alpha = (side x_axis + r_a) - side at (m), relative surface velocity
    v_rel = -v_a - r_a omega_a x k (m/s; for the plane, k = -z: (-v_x + r omega_y, -v_y - r omega_x, -v_z)),
    parameters row ``mix[spc[a], column[w]]`` of ``pn``/``pt`` (the base's species B for the plane, B + 1 for
    the side walls), the same ``contact`` kernel as the pairs with r_j = 0, and a rolling law's R* = r_a,
    F_N = -F . k.  Every product with a component of k is exact (0 or +-1), so the general wall computes the
    plane's contact with the plane's own arithmetic.  Frozen spheres meet no wall.

    ``energy[:, 1]`` and ``energy[:, 2]`` accumulate the normal and tangential dissipation (J).  A sphere
    whose contact with a wall has ended since the last step books the energy still held in that contact's
    tangential spring (J) as tangential dissipation when the history is cleared, as ``pair_forces`` does for
    the pairs (why: see there).  Every tangential law's spring energy is a function of its first three
    history columns (the spring's vector) that vanishes with them: a sphere off a wall whose history is
    already zero (nearly all of them, every step) only reads its row (walls have no touch flags; ``release``).
    Without ``kick`` (the steps whose totals are kept: the last of a
    run's chunk, where measurements read them) the totals go to ``force`` and ``torque`` and ``wal.force[w,
    a]`` receives wall w's force on sphere a (N; zero off the wall and for frozen spheres), recorded directly
    rather than recovered from the total by subtraction.  With ``kick``, each free sphere instead takes its
    next leap-frog step at once (as ``integrate.kick_drift``, whose arguments follow; ``force`` and
    ``torque`` are left as they are, which spares 48 B of stores per sphere-step), and the result is
    max |x - c|^2 q (m^2) for the skin check (c: each sphere's reference in ``frame``, q its ``skin_scale``,
    :mod:`chuteflow.skin`; None: q = 1, one skin for all).
    """
    pos, vel, omg, rad, mass, reciprocal, frozen, spc = (sph.pos, sph.vel, sph.omg, sph.rad, sph.mass,
                                                         sph.reciprocal, sph.frozen, sph.spc)
    force, torque, energy, x_ref = sph.force, sph.torque, sph.energy, sph.x_ref
    acc, cross_target_start = plan.acc, plan.cross_target_start
    # the wall table's arrays, taken apart once: inside the prange the kernel must not reach one array by two
    # names (the table and a field of it), or a store through one may be lost (seen: the plane's rolling history)
    waxis, wside, wat, wnormal, wcolumn, whist, wforce = wal.axis, wal.side, wal.at, wal.normal, wal.column, \
        wal.hist, wal.force
    pn, pt, mix = prm.pn, prm.pt, prm.mix
    n = pos.shape[0]
    nw = wforce.shape[0]
    dmax = 0.0
    plane_column = wcolumn[0]
    for a_ in prange(n):
        # the parfor's unsigned index in the serial build too (engine): no negative-index wrap on every access
        a = np.uint64(a_)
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
        ux, uy, uz = frame_shift(frame, x_ref[a, 2])
        if frozen[a]:
            if not kick:
                for c in range(3):
                    force[a, c] = 0.0
                    torque[a, c] = 0.0
                for v in range(nw):
                    for c in range(3):
                        wforce[v, a, c] = 0.0
            d2 = ux * ux + uy * uy + uz * uz
        else:
            ra = rad[a]
            tx *= ra
            ty *= ra
            tz *= ra
            # the base plane, row 0 (z = 0, k = -z, the base's species column), with its constants
            totals = wall_contact(nlaw, tlaw, tcol, nhist, rlaw, pn, pt, mix[spc[a], plane_column], 0, 2, -1.0, 0.0,
                                  (0.0, 0.0, -1.0), a, pos, vel, omg, mass, ra, dt, dt_disp, kick, whist, wforce,
                                  (fx, fy, fz, tx, ty, tz, dn, dtan))
            if SIDE_WALLS:  # (a global: False in builds for runs without side walls, which prune the call)
                if nw > 1:
                    totals = side_walls(nlaw, tlaw, tcol, nhist, rlaw, pn, pt, mix, waxis, wside, wat, wnormal,
                                        wcolumn, a, spc, pos, vel, omg, mass, ra, dt, dt_disp, kick, whist,
                                        wforce, totals)
            fx, fy, fz, tx, ty, tz, dn, dtan = totals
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
        if skin_scale is not None:  # per-sphere skins (None: one for all, this branch compiled away)
            d2 *= skin_scale[a]
        dmax = max(dmax, d2)
    return dmax


@njit(cache=True)
def stored_energy(nlaw, tlaw, tcol, nhist, rlaw, sph, tab, wal, prm):
    """Elastic energy held in all contacts (J): normal and tangential (sliding and rolling springs) parts, of
    the pairs and of the walls (``gather``'s overlap and rows)."""
    pos, rad, frozen, spc = sph.pos, sph.rad, sph.frozen, sph.spc
    pair_i, pair_j, hist = tab.pair_i, tab.pair_j, tab.hist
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
            et += tangential_energy(tlaw, pt[s], hist, p, tcol) + rolling_energy(rlaw, pt[s], hist, p, nhist - 3)
    n = pos.shape[0]
    for w in range(wal.axis.shape[0]):
        sd = wal.side[w]
        for a in range(n):
            overlap = (sd * pos[a, wal.axis[w]] + rad[a]) - sd * wal.at[w]
            if overlap > 0.0 and not frozen[a]:
                b = mix[spc[a], wal.column[w]]
                h = w * n + a
                en += normal_energy(nlaw, pn[b], overlap, rad[a], 0.0, wal.hist, h)
                et += tangential_energy(tlaw, pt[b], wal.hist, h, tcol) + rolling_energy(rlaw, pt[b], wal.hist, h,
                                                                                         nhist - 3)
    return en, et


# -- the linear law set, evaluated in chunks of structure-of-arrays (``_linear_block``) -----------------------
#: contacts per chunk; the columns of a chunk's scratch are STRIDE apart (a constant, so that LLVM sees the
#: columns of the flat scratch as disjoint and vectorises the evaluation loop without run-time alias checks)
CHUNK = 32
STRIDE = 36
(_DX, _DY, _DZ, _RS, _DVX, _DVY, _DVZ, _WX, _WY, _WZ, _SX, _SY, _SZ, _ROW, _ME,
 _FX, _FY, _FZ, _CX, _CY, _CZ, _DN, _DT) = range(23)
_COLUMNS = 23


@njit(cache=True, inline="always")
def _pair_code(fi, fj):
    """A listed pair's frozen sphere: 0.0 none, 1.0 j, 2.0 i (never both: frozen pairs are not listed)."""
    return 2.0 if fi else (1.0 if fj else 0.0)


@njit(cache=True, inline="always")
def _share_i(code):
    """i's share of a contact's dissipation from its ``_pair_code``: a free sphere touching a frozen one books
    all of it (``pair_forces``)."""
    return 0.5 if code == 0.0 else (1.0 if code == 1.0 else 0.0)


@njit(cache=True, inline="always", fastmath={"contract"})
def _gather_pair(buf, c, pos, vel, omg, rad, frozen, hist, p, i, j, lx, ly, tc):
    """Contact ``c`` of a chunk's scratch: pair p = (i, j)'s separation, contact distance r_i + r_j, v_j - v_i,
    r_i omega_i + r_j omega_j, its tangential spring vector (history columns tc..tc+2) and ``_pair_code``."""
    S = STRIDE
    dx, dy = minimum_image(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], lx, ly)
    ri = rad[i]
    rj = rad[j]
    buf[_DX * S + c] = dx
    buf[_DY * S + c] = dy
    buf[_DZ * S + c] = pos[j, 2] - pos[i, 2]
    buf[_RS * S + c] = ri + rj
    buf[_DVX * S + c] = vel[j, 0] - vel[i, 0]
    buf[_DVY * S + c] = vel[j, 1] - vel[i, 1]
    buf[_DVZ * S + c] = vel[j, 2] - vel[i, 2]
    buf[_WX * S + c] = ri * omg[i, 0] + rj * omg[j, 0]
    buf[_WY * S + c] = ri * omg[i, 1] + rj * omg[j, 1]
    buf[_WZ * S + c] = ri * omg[i, 2] + rj * omg[j, 2]
    buf[_SX * S + c] = hist[p, tc]
    buf[_SY * S + c] = hist[p, tc + 1]
    buf[_SZ * S + c] = hist[p, tc + 2]
    buf[_ROW * S + c] = _pair_code(frozen[i], frozen[j])


@njit(cache=True, inline="always", fastmath={"contract"})
def _chunk_geometry(buf, q):
    """Contact q of a chunk: (r (m), k (3), v_rel (3, m/s), v_rel . k (m/s)) as ``pair_kinematics`` computes
    them, from the gathered separation, v_j - v_i and r_i omega_i + r_j omega_j."""
    S = STRIDE
    dx = buf[_DX * S + q]
    dy = buf[_DY * S + q]
    dz = buf[_DZ * S + q]
    r = math.sqrt(dx * dx + dy * dy + dz * dz)
    inv = 1.0 / r
    kx = dx * inv
    ky = dy * inv
    kz = dz * inv
    wx = buf[_WX * S + q]
    wy = buf[_WY * S + q]
    wz = buf[_WZ * S + q]
    vrx = buf[_DVX * S + q] - (wy * kz - wz * ky)
    vry = buf[_DVY * S + q] - (wz * kx - wx * kz)
    vrz = buf[_DVZ * S + q] - (wx * ky - wy * kx)
    return r, kx, ky, kz, vrx, vry, vrz, vrx * kx + vry * ky + vrz * kz


@njit(cache=True, inline="always", fastmath={"contract"})
def _linear_chunk(buf, pn, pt, m_uniform, dt, dt_disp):
    """``linear`` + ``linear-history`` for the CHUNK contacts of a chunk's scratch: the geometry of
    ``pair_kinematics`` (from v_j - v_i and r_i omega_i + r_j omega_j, gathered) and the laws of
    ``contact.linear`` as ``dispatch.contact`` calls them, in a loop without calls or division checks that
    LLVM vectorises (the cap's branch if-converted): the contacts' chains of dependent square roots and
    divisions run side by side instead of one after another.  A contact's ``_ROW`` column says which of
    its spheres is frozen (``_pair_code``); its parameters are row 0 or 1 of ``pn``/``pt`` (one material:
    between free spheres, with a frozen one), selected from the two rows' values held in registers, and its
    reduced mass, when every sphere has mass ``m_uniform`` (> 0), is m/2 or m (with a frozen sphere); else
    the ``_ME`` column.  One column gathered instead of eight."""
    S = STRIDE
    kn0, gn0 = pn[0, linear.K_N], pn[0, linear.GAMMA_N]
    kt0, mu0, gt0, gk0 = pt[0, linear.K_T], pt[0, linear.FRICTION], pt[0, linear.GAMMA_T], pt[0, linear.GAMMA_PER_K]
    kn1, gn1 = pn[1, linear.K_N], pn[1, linear.GAMMA_N]
    kt1, mu1, gt1, gk1 = pt[1, linear.K_T], pt[1, linear.FRICTION], pt[1, linear.GAMMA_T], pt[1, linear.GAMMA_PER_K]
    half = 0.5 * m_uniform
    for q in range(CHUNK):
        base = buf[_ROW * S + q] != 0.0
        r, kx, ky, kz, vrx, vry, vrz, vn = _chunk_geometry(buf, q)
        m_eff = (m_uniform if base else half) if m_uniform > 0.0 else buf[_ME * S + q]
        fn, dn = linear.normal_force(kn1 if base else kn0, gn1 if base else gn0, buf[_RS * S + q] - r, -vn, dt,
                                     m_eff)
        vtx = vrx - vn * kx
        vty = vry - vn * ky
        vtz = vrz - vn * kz
        tx, ty, tz, dtan, sx, sy, sz = linear.tangential_force(
            kt1 if base else kt0, mu1 if base else mu0, gt1 if base else gt0, gk1 if base else gk0, kx, ky, kz,
            vtx * dt_disp,
            vty * dt_disp, vtz * dt_disp, vtx, vty, vtz, fn, m_eff, buf[_SX * S + q], buf[_SY * S + q],
            buf[_SZ * S + q])
        buf[_SX * S + q] = sx
        buf[_SY * S + q] = sy
        buf[_SZ * S + q] = sz
        buf[_DN * S + q] = dn
        buf[_DT * S + q] = dtan
        buf[_CX * S + q] = ky * tz - kz * ty
        buf[_CY * S + q] = kz * tx - kx * tz
        buf[_CZ * S + q] = kx * ty - ky * tx
        buf[_FX * S + q] = tx - fn * kx
        buf[_FY * S + q] = ty - fn * ky
        buf[_FZ * S + q] = tz - fn * kz


@njit(cache=True, fastmath={"contract"}, error_model="numpy")
def _linear_block(sph, tab, plan, prm, dt, dt_disp, record, turn, b):
    """Block ``b`` of :func:`pair_forces` for ``linear`` + ``linear-history`` without rolling.  With one
    material: pass 1 as ``_pair_block``, then the contacts in chunks of CHUNK, their inputs gathered into a
    structure of arrays, evaluated by ``_linear_chunk`` (vectorised), their forces added in pair order;
    the same arithmetic in the same order as ``_pair_block``, which runs with several materials.
    ``error_model="numpy"`` spares the division-by-zero checks that keep LLVM from vectorising.

    A pair's reduced mass is m/2 (or m with a frozen sphere) when every sphere has mass m
    (``prm.m_uniform``), with the bits of the general expression, without loading the masses."""
    if prm.mix.shape[0] > 3:
        _pair_block(_LN, _LT, _LC, _LH, _LR, sph, tab, plan, prm, dt, dt_disp, record, turn, b)
        return
    pos, vel, omg, quat, rad, mass, frozen, spc = (sph.pos, sph.vel, sph.omg, sph.quat, sph.rad, sph.mass,
                                                   sph.frozen, sph.spc)
    pair_i, pair_j, hist, touch, pf = tab.pair_i, tab.pair_j, tab.hist, tab.touch, tab.pf
    row_start = tab.row_start
    block_start, pair_dest, contact_pair, acc = plan.block_start, plan.pair_dest, plan.contact_pair, plan.acc
    pn, pt, mix, lx, ly = prm.pn, prm.pt, prm.mix, prm.lx, prm.ly
    m_uniform = prm.m_uniform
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
    k = _distance_pass(_LT, _LR, _LC, _LH, pos, rad, frozen, spc, pair_i, pair_j, hist, touch, pair_dest,
                       contact_pair, acc, pt, mix, lx, ly, False, p0, p1)
    C = CHUNK
    S = STRIDE
    buf = np.zeros(_COLUMNS * S)
    for q0 in range(p0, k, C):
        m = min(C, k - q0)
        for c in range(m):
            p = np.uint64(contact_pair[q0 + c])
            i = np.uint64(pair_i[p])
            j = np.uint64(pair_j[p])
            dx, dy = minimum_image(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], lx, ly)
            ri = rad[i]
            rj = rad[j]
            fi = frozen[i]
            fj = frozen[j]
            if m_uniform == 0.0:
                buf[_ME * S + c] = reduced_mass(mass[i], mass[j], fi, fj)
            buf[_DX * S + c] = dx
            buf[_DY * S + c] = dy
            buf[_DZ * S + c] = pos[j, 2] - pos[i, 2]
            buf[_RS * S + c] = ri + rj
            buf[_DVX * S + c] = vel[j, 0] - vel[i, 0]
            buf[_DVY * S + c] = vel[j, 1] - vel[i, 1]
            buf[_DVZ * S + c] = vel[j, 2] - vel[i, 2]
            buf[_WX * S + c] = ri * omg[i, 0] + rj * omg[j, 0]
            buf[_WY * S + c] = ri * omg[i, 1] + rj * omg[j, 1]
            buf[_WZ * S + c] = ri * omg[i, 2] + rj * omg[j, 2]
            buf[_SX * S + c] = hist[p, _LC]
            buf[_SY * S + c] = hist[p, _LC + 1]
            buf[_SZ * S + c] = hist[p, _LC + 2]
            buf[_ROW * S + c] = _pair_code(fi, fj)
        _linear_chunk(buf, pn, pt, m_uniform, dt, dt_disp)
        if record:  # a loop of its own: the branch inside the next loop cost more than this loop
            for c in range(m):
                p = np.uint64(contact_pair[q0 + c])
                pf[p, 0] = buf[_FX * S + c]
                pf[p, 1] = buf[_FY * S + c]
                pf[p, 2] = buf[_FZ * S + c]
        for c in range(m):
            p = np.uint64(contact_pair[q0 + c])
            i = np.uint64(pair_i[p])
            share_i = _share_i(buf[_ROW * S + c])
            share_j = 1.0 - share_i  # exact for 0, 1/2, 1
            hist[p, _LC] = buf[_SX * S + c]
            hist[p, _LC + 1] = buf[_SY * S + c]
            hist[p, _LC + 2] = buf[_SZ * S + c]
            fx = buf[_FX * S + c]
            fy = buf[_FY * S + c]
            fz = buf[_FZ * S + c]
            cx = buf[_CX * S + c]
            cy = buf[_CY * S + c]
            cz = buf[_CZ * S + c]
            dn = buf[_DN * S + c]
            dtan = buf[_DT * S + c]
            add_pair(acc, i, np.uint64(pair_dest[p]), fx, fy, fz, cx, cy, cz, cx, cy, cz, dn, dtan, share_i, share_j)


@njit(cache=True, fastmath={"contract"}, error_model="numpy")
def _walton_block(sph, tab, plan, prm, dt, dt_disp, record, turn, b):
    """Block ``b`` of :func:`pair_forces` for Walton's model (``walton-braun`` + ``walton``, no rolling).  With
    one material: pass 1 as ``_pair_block``, then the contacts in chunks of CHUNK, their inputs gathered into
    a structure of arrays (``_gather_pair`` and the normal law's and Walton's scalar history), evaluated by
    ``_walton_chunk`` (vectorised), their forces added in pair order: the same arithmetic in the same order
    as ``_pair_block``, which runs with several materials.  ``error_model="numpy"`` spares the
    division-by-zero checks that keep LLVM from vectorising.  (``_linear_block`` keeps a copy of this frame
    rather than sharing it, and its own gather rather than ``_gather_pair``: inlined into one frame for both
    law sets, or given ``_gather_pair`` (with the frozen flags loaded in it or before it), the linear block
    was compiled otherwise, its chunk's reduced-mass choice no longer hoisted out of the loop but evaluated
    per contact with masked loads and blends; with ``_chunk_geometry`` its machine code is unchanged.)"""
    if prm.mix.shape[0] > 3:
        _pair_block(_WN, _WT, _WC, _WH, _WR, sph, tab, plan, prm, dt, dt_disp, record, turn, b)
        return
    pos, vel, omg, quat, rad, frozen, spc = sph.pos, sph.vel, sph.omg, sph.quat, sph.rad, sph.frozen, sph.spc
    pair_i, pair_j, hist, touch, pf = tab.pair_i, tab.pair_j, tab.hist, tab.touch, tab.pf
    block_start, pair_dest, contact_pair, acc = plan.block_start, plan.pair_dest, plan.contact_pair, plan.acc
    hi = block_start[b + 1]
    if turn:
        turn_block(quat, omg, frozen, dt, block_start[b], hi, turn)
    p0 = tab.row_start[block_start[b]]
    p1 = tab.row_start[hi]
    if record:
        pf[p0:p1] = 0.0
    k = _distance_pass(_WT, _WR, _WC, _WH, pos, rad, frozen, spc, pair_i, pair_j, hist, touch, pair_dest,
                       contact_pair, acc, prm.pt, prm.mix, prm.lx, prm.ly, False, p0, p1)
    S = STRIDE
    c3 = _WC + 3
    buf = np.zeros(_WALTON_COLUMNS * S)
    for q0 in range(p0, k, CHUNK):
        m = min(CHUNK, k - q0)
        for c in range(m):
            p = np.uint64(contact_pair[q0 + c])
            _gather_pair(buf, c, pos, vel, omg, rad, frozen, hist, p, np.uint64(pair_i[p]), np.uint64(pair_j[p]),
                         prm.lx, prm.ly, _WC)
            buf[_AM * S + c] = hist[p, 0]
            buf[_TS * S + c] = hist[p, c3]
            buf[_FP * S + c] = hist[p, c3 + 1]
            buf[_DIR * S + c] = hist[p, c3 + 2]
        _walton_chunk(buf, prm.pn, prm.pt, m, dt_disp)
        if record:  # a loop of its own, as in _linear_block
            for c in range(m):
                p = np.uint64(contact_pair[q0 + c])
                pf[p, 0] = buf[_FX * S + c]
                pf[p, 1] = buf[_FY * S + c]
                pf[p, 2] = buf[_FZ * S + c]
        for c in range(m):
            p = np.uint64(contact_pair[q0 + c])
            hist[p, 0] = buf[_AM * S + c]
            hist[p, _WC] = buf[_SX * S + c]
            hist[p, _WC + 1] = buf[_SY * S + c]
            hist[p, _WC + 2] = buf[_SZ * S + c]
            hist[p, c3] = buf[_TS * S + c]
            hist[p, c3 + 1] = buf[_FP * S + c]
            hist[p, c3 + 2] = buf[_DIR * S + c]
            cx = buf[_CX * S + c]
            cy = buf[_CY * S + c]
            cz = buf[_CZ * S + c]
            share_i = _share_i(buf[_ROW * S + c])
            add_pair(acc, np.uint64(pair_i[p]), np.uint64(pair_dest[p]), buf[_FX * S + c], buf[_FY * S + c],
                     buf[_FZ * S + c], cx, cy, cz, cx, cy, cz, buf[_DN * S + c], buf[_DT * S + c], share_i,
                     1.0 - share_i)


# -- Walton's model in chunks: the same scratch, its own columns after the shared ones (_SX.._SZ hold T) --------
(_AM, _TS, _FP, _DIR, _KX, _KY, _KZ, _FN, _UX, _UY, _UZ, _DSX, _DSY, _DSZ, _TM, _DPAR, _LIM, _KT) = (
    _ME, *range(_COLUMNS, _COLUMNS + 17))
_WALTON_COLUMNS = _COLUMNS + 17


@njit(cache=True, inline="always", fastmath={"contract"})
def _walton_chunk(buf, pn, pt, m, dt_disp):
    """``walton-braun`` + ``walton`` for the CHUNK contacts of a chunk's scratch, in three loops: the geometry
    (``_chunk_geometry``), the normal force and ``walton.project`` (vectorised: square roots and divisions of
    four contacts per instruction); Eq. (1)'s stiffness: at the default gamma = 1/3 vectorised
    (``walton.stiffness_one_third``, whose ``cube_root`` is libm's ``cbrt`` bit for bit and, vectorised,
    several times faster than the call), at any other gamma ``walton.stiffness`` for the first ``m`` (a general
    power is a libm call, which no loop around it vectorises); ``walton.load`` (vectorised).  The parameters
    are row 0 or 1 of ``pn``/``pt`` by the contact's ``_ROW`` (as ``_linear_chunk``).  The arithmetic of
    ``dispatch.contact``'s call of the same functions, value for value."""
    S = STRIDE
    k10, k20, ls0 = pn[0, walton_braun.K_LOAD], pn[0, walton_braun.K_UNLOAD], pn[0, walton_braun.LOSS]
    k00, mu0, ga0 = pt[0, walton.K0], pt[0, walton.FRICTION], pt[0, walton.GAMMA]
    k11, k21, ls1 = pn[1, walton_braun.K_LOAD], pn[1, walton_braun.K_UNLOAD], pn[1, walton_braun.LOSS]
    k01, mu1, ga1 = pt[1, walton.K0], pt[1, walton.FRICTION], pt[1, walton.GAMMA]
    for q in range(CHUNK):
        base = buf[_ROW * S + q] != 0.0
        r, kx, ky, kz, vrx, vry, vrz, vn = _chunk_geometry(buf, q)
        fn, dn, a_max = walton_braun.force(k11 if base else k10, k21 if base else k20, ls1 if base else ls0,
                                           buf[_RS * S + q] - r, buf[_AM * S + q])
        dsx = (vrx - vn * kx) * dt_disp
        dsy = (vry - vn * ky) * dt_disp
        dsz = (vrz - vn * kz) * dt_disp
        ux, uy, uz, tx, ty, tz, t_mag, t_star, direction, d_par, limit, fabs = walton.project(
            mu1 if base else mu0, kx, ky, kz, dsx, dsy, dsz, fn, buf[_SX * S + q], buf[_SY * S + q],
            buf[_SZ * S + q], buf[_TS * S + q], buf[_FP * S + q], buf[_DIR * S + q])
        buf[_AM * S + q] = a_max
        buf[_DN * S + q] = dn
        buf[_FN * S + q] = fn
        buf[_KX * S + q] = kx
        buf[_KY * S + q] = ky
        buf[_KZ * S + q] = kz
        buf[_DSX * S + q] = dsx
        buf[_DSY * S + q] = dsy
        buf[_DSZ * S + q] = dsz
        buf[_UX * S + q] = ux
        buf[_UY * S + q] = uy
        buf[_UZ * S + q] = uz
        buf[_SX * S + q] = tx
        buf[_SY * S + q] = ty
        buf[_SZ * S + q] = tz
        buf[_TM * S + q] = t_mag
        buf[_TS * S + q] = t_star
        buf[_DIR * S + q] = direction
        buf[_DPAR * S + q] = d_par
        buf[_LIM * S + q] = limit
        buf[_FP * S + q] = fabs
    if ga0 == walton.ONE_THIRD and ga1 == walton.ONE_THIRD:  # the default gamma, vectorised (stiffness_one_third)
        for q in range(CHUNK):
            k0 = k01 if buf[_ROW * S + q] != 0.0 else k00
            kt = walton.stiffness_one_third(k0, buf[_TM * S + q], buf[_TS * S + q], buf[_LIM * S + q],
                                            buf[_DIR * S + q] > 0.0)
            buf[_KT * S + q] = k0 if buf[_TM * S + q] <= 0.0 else kt
    else:
        for q in range(m):
            base = buf[_ROW * S + q] != 0.0
            t_mag = buf[_TM * S + q]
            k0 = k01 if base else k00
            buf[_KT * S + q] = k0 if t_mag <= 0.0 else walton.stiffness(
                k0, ga1 if base else ga0, t_mag, buf[_TS * S + q], buf[_LIM * S + q], buf[_DIR * S + q] > 0.0)
    for q in range(CHUNK):
        base = buf[_ROW * S + q] != 0.0
        kx = buf[_KX * S + q]
        ky = buf[_KY * S + q]
        kz = buf[_KZ * S + q]
        fn = buf[_FN * S + q]
        tx, ty, tz, dtan, t_star, _, direction = walton.load(  # its F_N' is |F_N|, stored at _FP above
            k01 if base else k00, buf[_KT * S + q], buf[_UX * S + q], buf[_UY * S + q], buf[_UZ * S + q],
            buf[_DSX * S + q], buf[_DSY * S + q], buf[_DSZ * S + q], buf[_SX * S + q], buf[_SY * S + q],
            buf[_SZ * S + q], buf[_TM * S + q], buf[_TS * S + q], buf[_DIR * S + q], buf[_DPAR * S + q],
            buf[_LIM * S + q], buf[_FP * S + q])
        buf[_SX * S + q] = tx
        buf[_SY * S + q] = ty
        buf[_SZ * S + q] = tz
        buf[_TS * S + q] = t_star
        buf[_DIR * S + q] = direction
        buf[_DT * S + q] = dtan
        buf[_CX * S + q] = ky * tz - kz * ty
        buf[_CY * S + q] = kz * tx - kx * tz
        buf[_CZ * S + q] = kx * ty - ky * tx
        buf[_FX * S + q] = tx - fn * kx
        buf[_FY * S + q] = ty - fn * ky
        buf[_FZ * S + q] = tz - fn * kz
