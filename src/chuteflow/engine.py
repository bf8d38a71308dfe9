"""The compiled step loop: leap-frog kick-drift, skin check, pair forces, gather, in one numba function.

``run_steps`` runs up to ``nsteps`` steps and returns early, with the forces of the last step still to
compute, when the Verlet list needs rebuilding (the caller rebuilds, then calls ``compute_forces``).
The kernels take the contact laws' registry ids as their first arguments; ``engine(model)`` binds them.
A step costs two parallel regions: pair forces (by blocks), then gather + the next kick-drift (by particles).
"""

from __future__ import annotations

from functools import partial
from types import SimpleNamespace

import numpy as np
from numba import njit

from .contact.registry import ContactModel
from .forces import contact, gather, pair_forces, stored_energy
from .integrate import kick_drift, turn_mode
from .skin import skin_check


def engine(model: ContactModel) -> SimpleNamespace:
    """``run_steps``, ``compute_forces``, ``stored_energy`` and ``contact`` bound to this model's laws."""
    ids = model.ids
    return SimpleNamespace(run_steps=partial(run_steps, *ids), compute_forces=partial(compute_forces, *ids),
                           stored_energy=partial(stored_energy, *ids), contact=partial(contact, *ids[:3]))


@njit(cache=True)
def compute_forces(nlaw, tlaw, tcol, nhist, rlaw, sph, tab, plan, wal, prm, dt, dt_disp, record, turn):
    """F^n at the current positions into ``sph.force`` and ``sph.torque`` (no kick); ``turn``: the pending
    turn of the orientations (``integrate.turn_mode``; 0 if no drift came before).  The state:
    :mod:`chuteflow.state`."""
    pair_forces(nlaw, tlaw, tcol, nhist, rlaw, sph, tab, plan, prm, dt, dt_disp, record, turn)
    # kick as a bool, not the literal False: run_steps's compiled gather, not a second build of it (and of
    # its side walls) specialised on the constant
    gather(nlaw, tlaw, tcol, nhist, rlaw, sph, plan, wal, prm, dt, dt_disp, np.bool_(False), 0.0, 0.0, 0.0,
           (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0), None)


@njit(cache=True)
def run_steps(nlaw, tlaw, tcol, nhist, rlaw, nsteps, sph, tab, plan, wal, prm, gx, gy, gz, dt, drift, since,
              skin, reach, record, orientations, step, skin_scale):
    """Advance up to nsteps steps; return (steps begun, rebuild needed before this step's forces).

    Each step is kick-drift, then the pair forces (whose pass also turns the orientations by the step just
    made); the gather of one step's forces and the next step's kick-drift are one pass.  With ``record``, the
    last step's pair forces go to ``tab.pf``; ``orientations``: update the quaternions; ``step``: the number
    of steps done before this call (the quaternions are renormalised on fixed step numbers, so that neither
    chunking nor restarts change a bit).  After an early return, the turn of the last step begun is still
    to make (by ``compute_forces``).  The skin check: ``drift``, the frame of :mod:`chuteflow.skin` (7
    numbers), ``since``: steps since the last rebuild, ``skin`` (m; with per-sphere skins the smallest),
    ``reach``: the largest contact distance (m), ``skin_scale``: each sphere's factor on its squared
    displacement, or None with one skin for all (:mod:`chuteflow.skin`).  The state: :mod:`chuteflow.state`.
    """
    if nsteps <= 0:
        return 0, False
    since[0] += 1
    t = since[0] * dt
    frame, lim2 = skin_check(drift, t, reach, skin)
    d2 = kick_drift(sph.pos, sph.vel, sph.omg, sph.force, sph.torque, sph.mass, sph.reciprocal, sph.frozen, gx, gy,
                    gz, dt, sph.x_ref, frame, sph.energy, skin_scale)
    for s in range(nsteps):
        if d2 > lim2:
            return s + 1, True
        last = s == nsteps - 1
        rec = record and last
        turn = turn_mode(orientations, step + s)
        pair_forces(nlaw, tlaw, tcol, nhist, rlaw, sph, tab, plan, prm, dt, dt, rec, turn)
        if not last:
            since[0] += 1
        t = since[0] * dt
        frame, lim2 = skin_check(drift, t, reach, skin)
        d2 = gather(nlaw, tlaw, tcol, nhist, rlaw, sph, plan, wal, prm, dt, dt, not last, gx, gy, gz, frame,
                    skin_scale)
    return nsteps, False
