"""Device kernels of the GPU engine: one thread per sphere, no atomics, the same contact laws.

Determinism without float atomics (issue 15): each sphere sums its own contacts, in the fixed order of its
row of a *full* neighbour list (every pair of the half list :class:`chuteflow.neighbors.ContactTable` listed
under both spheres, by partner index), then its walls (:mod:`chuteflow.walls`, table order).  A pair is
evaluated by both of its spheres from the same inputs in the same orientation (i -> j of the half list, as
``forces.pair_forces`` does), so both get bit-identical forces and each keeps its own side:
F on i, -F on j; torques r_i k x T and r_j k x T (plus a rolling law's M, -M).  The pair's history is owned by
one side, i (j when i is frozen): both read the history of the last step (``hist_old``), only the owner writes
the new one (``hist_new``), so no thread reads what another writes in the same launch; the engine swaps the two
buffers every step.  Every launch of the same state gives the same bits, on any device and block size.

The physics is that of the CPU kernels (``forces.pair_forces`` and ``forces.gather``, whose docstrings give
the geometry and the energy book-keeping, Walton 1993 section 2.2): the same ``contact.dispatch`` functions of
scalars, called with a per-thread copy of a contact's history (a local array; CUDA device functions take no
global arrays from the simulator), and ``integrate.advance`` / ``integrate.rotate`` for the step.  The sums run
in another order than the CPU engine's blocks, so the two engines agree to round-off, not bit for bit.
"""

from __future__ import annotations

import math

from numba import cuda, float64

from ..contact import rows
from ..contact.dispatch import ROLLING_NONE, contact, reduced_mass, rolling_contact, rolling_energy, tangential_energy
from ..errors import ChuteflowError
from ..forces import pair_kinematics, rolling_couples, wall_velocity
from ..geometry import minimum_image
from ..integrate import advance, drift, rotate
from ..skin import frame_shift

#: the widest contact history of any registered law pair, rolling included (``ContactModel.history``)
HIST_MAX = 12


def check_history(sim) -> None:
    """Refuse a Simulation whose contact model keeps more history columns than the kernels hold."""
    if sim.model.history > HIST_MAX:
        raise ChuteflowError(f"run.engine = 'gpu': the contact model's history has {sim.model.history} "
                             f"columns, more than the GPU kernels' {HIST_MAX}")


#: a contact's rows copied into tuples (``contact.rows``), as device functions: the simulator calls no numba
#: function on a device array
_normal_row = cuda.jit(device=True, inline=True)(rows.normal.py_func)
_tangential_row = cuda.jit(device=True, inline=True)(rows.tangential_rolling.py_func)


@cuda.jit(device=True, inline=True)
def _load(src, row, h, nhist):
    for c in range(nhist):
        h[0, c] = src[row, c]


@cuda.jit(device=True, inline=True)
def _store(h, dst, row, nhist):
    for c in range(nhist):
        dst[row, c] = h[0, c]


@cuda.jit
def forces(nlaw, tlaw, tcol, nhist, rlaw, n, sysid, live, rec, pos, vel, omg, rad, mass, frozen, spc, start, stop,
           entry, pair_i, pair_j, hist_old, hist_new, touch_old, touch_new, pf, waxis, wside, wat, wnormal, wcolumn,
           whist, wforce, pn, pt, mix, box, dts, force, torque, energy):
    """Sphere a = thread's contact force F^n (N), torque (N m) and dissipation (J) at the current positions.

    Sphere a belongs to system k = ``sysid[a]`` (one Simulation of an ensemble, :mod:`chuteflow.gpu.ensemble`),
    whose periodic cell is ``box[k]`` (m), step ``dts[k]`` (s), walls at ``wat[k]`` with species ``wcolumn[k]``.
    A system that is not ``live[k]`` takes no step: its owners carry the pair histories over to the new buffer.
    ``start``/``stop``/``entry``: the full list (sphere a's pairs are ``entry[start[a]:stop[a]]``, indices of the
    half table ``pair_i``, ``pair_j``); ``hist_old`` -> ``hist_new`` and ``touch_old`` -> ``touch_new`` as the
    module docstring says; with ``rec[k]``, the owner writes the pair's force on i to ``pf`` and each wall's
    force on a goes to ``wforce[w, a]`` (zero out of contact).  Walls: ``waxis``, ``wside``, ``wnormal``
    (:class:`chuteflow.state.Walls`, the same for every system), histories ``whist`` (row w N + a, owned by a).
    """
    a = cuda.grid(1)
    if a >= n:
        return
    k = sysid[a]
    if not live[k]:  # no step: the histories this sphere owns stay as they are, in the buffer read next
        for q in range(start[a], stop[a]):
            p = entry[q]
            i = pair_i[p]
            mine = i == a
            if mine if not frozen[i] else not mine:  # the owner, as below
                touch_new[p] = touch_old[p]
                for c in range(nhist):
                    hist_new[p, c] = hist_old[p, c]
        return
    record = rec[k]
    lx = box[k, 0]
    ly = box[k, 1]
    dt = dts[k]
    dt_disp = dt
    nw = waxis.shape[0]
    if frozen[a]:
        for c in range(3):
            force[a, c] = 0.0
            torque[a, c] = 0.0
        for w in range(nw):
            for c in range(3):
                wforce[w, a, c] = 0.0
        return  # a frozen sphere owns no pair (its free partner does) and meets no wall
    h = cuda.local.array((1, HIST_MAX), float64)
    fx = 0.0
    fy = 0.0
    fz = 0.0
    tx = 0.0
    ty = 0.0
    tz = 0.0
    dn = 0.0
    dtan = 0.0
    for q in range(start[a], stop[a]):
        p = entry[q]
        i = pair_i[p]
        j = pair_j[p]
        fi = frozen[i]
        fj = frozen[j]
        mine = i == a  # a is the pair's i; else its j
        owner = mine if not fi else not mine
        s = mix[spc[i], spc[j]]
        if fi:
            share_i = 0.0
            share_j = 1.0
        elif fj:
            share_i = 1.0
            share_j = 0.0
        else:
            share_i = 0.5
            share_j = 0.5
        share = share_i if mine else share_j
        dx, dy = minimum_image(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], lx, ly)
        dz = pos[j, 2] - pos[i, 2]
        ri = rad[i]
        rj = rad[j]
        rs = ri + rj
        r2 = dx * dx + dy * dy + dz * dz
        pt8 = _tangential_row(pt, s)
        if not r2 < rs * rs:
            if touch_old[p]:  # the contact ended since the last step: its spring's energy is booked (pair_forces)
                _load(hist_old, p, h, nhist)
                e = tangential_energy(tlaw, pt8, h, 0, tcol)
                if rlaw != ROLLING_NONE:
                    e += rolling_energy(rlaw, pt8, h, 0, nhist - 3)
                dtan += share * e
            if owner:
                touch_new[p] = 0
                for c in range(nhist):
                    hist_new[p, c] = 0.0
                if record:
                    for c in range(3):
                        pf[p, c] = 0.0
            continue
        _load(hist_old, p, h, nhist)
        r, kx, ky, kz, vrx, vry, vrz = pair_kinematics(dx, dy, dz, ri, rj, vel[i, 0], vel[i, 1], vel[i, 2], vel[j, 0],
                                                       vel[j, 1], vel[j, 2], omg[i, 0], omg[i, 1], omg[i, 2],
                                                       omg[j, 0], omg[j, 1], omg[j, 2])
        m_eff = reduced_mass(mass[i], mass[j], fi, fj)
        # (the whole tangential row: contact reads the tangential law's columns, rolling_contact the rest)
        cfx, cfy, cfz, cx, cy, cz, cdn, cdt = contact(nlaw, tlaw, tcol, _normal_row(pn, s), pt8, rs - r, kx, ky, kz,
                                                      vrx, vry, vrz, m_eff, ri, rj, dt, dt_disp, h, 0)
        cx_j = cx
        cy_j = cy
        cz_j = cz
        if rlaw != ROLLING_NONE:  # torques M on i, -M on j; stored divided by each radius, as pair_forces does
            mx, my, mz, lr = rolling_contact(rlaw, pt8, kx, ky, kz, omg[i, 0] - omg[j, 0], omg[i, 1] - omg[j, 1],
                                             omg[i, 2] - omg[j, 2], ri * rj / rs, -(cfx * kx + cfy * ky + cfz * kz),
                                             dt_disp, h, 0, nhist - 3)
            cdt += lr
            cx, cy, cz, cx_j, cy_j, cz_j = rolling_couples(cx, cy, cz, mx, my, mz, ri, rj)
        if mine:
            fx += cfx
            fy += cfy
            fz += cfz
            tx += cx
            ty += cy
            tz += cz
        else:
            fx -= cfx
            fy -= cfy
            fz -= cfz
            tx += cx_j
            ty += cy_j
            tz += cz_j
        dn += share * cdn
        dtan += share * cdt
        if owner:
            touch_new[p] = 1
            _store(h, hist_new, p, nhist)
            if record:
                pf[p, 0] = cfx
                pf[p, 1] = cfy
                pf[p, 2] = cfz
    ra = rad[a]
    tx *= ra
    ty *= ra
    tz *= ra
    for w in range(nw):  # the walls, as forces.wall_contact: the plane first
        ax = waxis[w]
        sd = wside[w]
        overlap = (sd * pos[a, ax] + ra) - sd * wat[k, w]
        b = mix[spc[a], wcolumn[k, w]]
        row = w * n + a
        pt8 = _tangential_row(pt, b)
        if overlap > 0.0:
            _load(whist, row, h, nhist)
            kx = wnormal[w, 0]
            ky = wnormal[w, 1]
            kz = wnormal[w, 2]
            vrx, vry, vrz = wall_velocity(vel[a, 0], vel[a, 1], vel[a, 2], omg[a, 0], omg[a, 1], omg[a, 2], ra, kx,
                                          ky, kz)
            bfx, bfy, bfz, cx, cy, cz, bdn, bdt = contact(nlaw, tlaw, tcol, _normal_row(pn, b), pt8, overlap, kx, ky,
                                                          kz, vrx, vry, vrz, mass[a], ra, 0.0, dt, dt_disp, h, 0)
            fx += bfx
            fy += bfy
            fz += bfz
            if record:
                wforce[w, a, 0] = bfx
                wforce[w, a, 1] = bfy
                wforce[w, a, 2] = bfz
            tx += ra * cx
            ty += ra * cy
            tz += ra * cz
            dn += bdn
            dtan += bdt
            if rlaw != ROLLING_NONE:
                mx, my, mz, lr = rolling_contact(rlaw, pt8, kx, ky, kz, omg[a, 0], omg[a, 1], omg[a, 2], ra,
                                                 -(bfx * kx + bfy * ky + bfz * kz), dt_disp, h, 0, nhist - 3)
                tx += mx
                ty += my
                tz += mz
                dtan += lr
            _store(h, whist, row, nhist)
        else:  # off the wall: the history goes, with the energy its spring still held (forces.release); the
            # history is read only where a spring may hold some (nearly every sphere is off every wall)
            loaded = (whist[row, tcol] != 0.0) or (whist[row, tcol + 1] != 0.0) or (whist[row, tcol + 2] != 0.0)
            if loaded or rlaw != ROLLING_NONE:
                _load(whist, row, h, nhist)
            if loaded:
                dtan += tangential_energy(tlaw, pt8, h, 0, tcol)
            if rlaw != ROLLING_NONE:
                dtan += rolling_energy(rlaw, pt8, h, 0, nhist - 3)
            for c in range(nhist):
                whist[row, c] = 0.0
            if record:
                for c in range(3):
                    wforce[w, a, c] = 0.0
    force[a, 0] = fx
    force[a, 1] = fy
    force[a, 2] = fz
    torque[a, 0] = tx
    torque[a, 1] = ty
    torque[a, 2] = tz
    energy[a, 1] += dn
    energy[a, 2] += dtan


@cuda.jit
def kick_drift(n, sysid, live, pos, vel, omg, quat, force, torque, mass, reciprocal, frozen, grav, dts, x_ref, drifts,
               energy, turns, flag):
    """One leap-frog kick and drift of each free sphere (``integrate.advance``), the turn of its orientation by
    the new half-step angular velocity (``integrate.rotate``; ``turn`` as ``integrate.turn_mode``: 2 also
    renormalises), and the skin check of :mod:`chuteflow.skin`: ``flag[k]`` = 1 when any sphere of system k is
    farther than R_lim from its reference in the system's frame since its last rebuild.  Per system k =
    ``sysid[a]``: gravity ``grav[k]`` (m/s^2), step ``dts[k]`` (s), ``drifts[k]``: the frame at this step
    (``skin.skin_check``: u t (m), g t, z0 (m)) and R_lim^2 (m^2), ``turns[k]``; a system that is not
    ``live[k]`` takes no step."""
    a = cuda.grid(1)
    if a >= n:
        return
    k = sysid[a]
    if not live[k]:
        return
    gx = grav[k, 0]
    gy = grav[k, 1]
    gz = grav[k, 2]
    dt = dts[k]
    ux, uy, uz = frame_shift((drifts[k, 0], drifts[k, 1], drifts[k, 2], drifts[k, 3], drifts[k, 4], drifts[k, 5],
                              drifts[k, 6]), x_ref[a, 2])
    turn = turns[k]
    if frozen[a]:
        d2 = ux * ux + uy * uy + uz * uz
    else:
        vx, vy, vz, wx, wy, wz, work = advance(vel[a, 0], vel[a, 1], vel[a, 2], omg[a, 0], omg[a, 1], omg[a, 2],
                                               force[a, 0], force[a, 1], force[a, 2], torque[a, 0], torque[a, 1],
                                               torque[a, 2], mass[a], reciprocal[a, 0], reciprocal[a, 1], gx, gy, gz,
                                               dt)
        vel[a, 0] = vx
        vel[a, 1] = vy
        vel[a, 2] = vz
        energy[a, 0] += work
        x, y, z, d2 = drift(pos[a, 0], pos[a, 1], pos[a, 2], vx, vy, vz, dt, x_ref[a, 0], x_ref[a, 1], x_ref[a, 2],
                            ux, uy, uz)
        pos[a, 0] = x
        pos[a, 1] = y
        pos[a, 2] = z
        omg[a, 0] = wx
        omg[a, 1] = wy
        omg[a, 2] = wz
        if turn:
            qw, qx, qy, qz = rotate(quat[a, 0], quat[a, 1], quat[a, 2], quat[a, 3], wx, wy, wz, dt)
            if turn == 2:
                inv = 1.0 / math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
                qw *= inv
                qx *= inv
                qy *= inv
                qz *= inv
            quat[a, 0] = qw
            quat[a, 1] = qx
            quat[a, 2] = qy
            quat[a, 3] = qz
    if d2 > drifts[k, 7]:
        flag[k] = 1
