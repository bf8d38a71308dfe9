"""The compiled step loop: leap-frog kick-drift, skin check, pair forces, gather, in one numba function.

``run_steps`` runs up to ``nsteps`` steps and returns early, with the forces of the last step still to
compute, when the Verlet list needs rebuilding (the caller rebuilds, then calls ``compute_forces``).
The kernels take the contact laws' registry ids as their first arguments; ``engine(model)`` binds them.
"""

from __future__ import annotations

from functools import partial
from types import SimpleNamespace

from numba import njit

from .contact.registry import ContactModel
from .forces import contact, gather, pair_forces, stored_energy
from .integrate import kick_drift


def engine(model: ContactModel) -> SimpleNamespace:
    """``run_steps``, ``compute_forces``, ``stored_energy`` and ``contact`` bound to this model's laws."""
    ids = (model.normal.id, model.tangential.id, model.normal.history, model.history)
    return SimpleNamespace(run_steps=partial(run_steps, *ids), compute_forces=partial(compute_forces, *ids),
                           stored_energy=partial(stored_energy, *ids[:3]), contact=partial(contact, *ids[:3]))


@njit(cache=True)
def compute_forces(nlaw, tlaw, tcol, nhist, pos, vel, omg, rad, mass, frozen, pair_i, pair_j, row_start,
                   col_start, col_pairs, hist, pf, pc, pd, base_plane, base_hist, pn, pt, lx, ly, dt, dt_disp,
                   force, torque, energy):
    pair_forces(nlaw, tlaw, tcol, nhist, pos, vel, omg, rad, mass, frozen, pair_i, pair_j, hist, pn, pt, lx, ly,
                dt, dt_disp, pf, pc, pd)
    gather(nlaw, tlaw, tcol, nhist, pos, vel, omg, rad, mass, frozen, pair_i, pair_j, row_start, col_start,
           col_pairs, pf, pc, pd, base_plane, base_hist, pn, pt, dt, dt_disp, force, torque, energy)


@njit(cache=True)
def run_steps(nlaw, tlaw, tcol, nhist, nsteps, pos, vel, omg, quat, rad, mass, inertia, frozen, pair_i, pair_j,
              row_start, col_start, col_pairs, hist, pf, pc, pd, base_plane, base_hist, pn, pt, lx, ly, gx, gy, gz,
              dt, x_ref, drift, since, half_skin2, force, torque, energy):
    """Advance up to nsteps steps; return (steps begun, rebuild needed before this step's forces)."""
    for s in range(nsteps):
        since[0] += 1
        t = since[0] * dt
        d2 = kick_drift(pos, vel, omg, quat, force, torque, mass, inertia, frozen, gx, gy, gz, dt, x_ref,
                        drift[0] * t, drift[1] * t, drift[2] * t, energy)
        if d2 > half_skin2:
            return s + 1, True
        compute_forces(nlaw, tlaw, tcol, nhist, pos, vel, omg, rad, mass, frozen, pair_i, pair_j, row_start,
                       col_start, col_pairs, hist, pf, pc, pd, base_plane, base_hist, pn, pt, lx, ly, dt, dt,
                       force, torque, energy)
    return nsteps, False
