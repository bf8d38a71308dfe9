"""The compiled step loop: leap-frog kick-drift, skin check, pair forces, gather, in one numba function.

It runs up to ``nsteps`` steps and returns early, with the forces of the last step still to compute,
when the Verlet list needs rebuilding (the caller rebuilds, then calls ``forces``).
"""

from __future__ import annotations

from types import SimpleNamespace

from numba import njit

from . import forces as _forces
from .contact.registry import ContactModel
from .integrate import kick_drift

_CACHE: dict[tuple[str, str], SimpleNamespace] = {}


def engine(model: ContactModel) -> SimpleNamespace:
    key = model.key
    if key not in _CACHE:
        _CACHE[key] = _build(model)
    return _CACHE[key]


def _build(model: ContactModel) -> SimpleNamespace:
    k = _forces.kernels(model)
    pair_forces = k.pair_forces
    gather = k.gather

    @njit(cache=True)
    def compute_forces(pos, vel, omg, rad, mass, frozen, pair_i, pair_j, row_start, col_start, col_pairs,
                       hist, pf, pc, pd, base_plane, base_hist, pn, pt, lx, ly, dt, dt_disp, force, torque,
                       energy):
        pair_forces(pos, vel, omg, rad, mass, frozen, pair_i, pair_j, hist, pn, pt, lx, ly, dt, dt_disp,
                    pf, pc, pd)
        gather(pos, vel, omg, rad, mass, frozen, row_start, col_start, col_pairs, pf, pc, pd, base_plane,
               base_hist, pn, pt, dt, dt_disp, force, torque, energy)

    @njit(cache=True)
    def run_steps(nsteps, pos, vel, omg, quat, rad, mass, inertia, frozen, pair_i, pair_j, row_start,
                  col_start, col_pairs, hist, pf, pc, pd, base_plane, base_hist, pn, pt, lx, ly, gx, gy, gz,
                  dt, x_ref, drift, since, half_skin2, force, torque, energy):
        """Advance up to nsteps steps; return (steps begun, rebuild needed before this step's forces)."""
        for s in range(nsteps):
            since[0] += 1
            t = since[0] * dt
            d2 = kick_drift(pos, vel, omg, quat, force, torque, mass, inertia, frozen, gx, gy, gz, dt, x_ref,
                            drift[0] * t, drift[1] * t, drift[2] * t, energy)
            if d2 > half_skin2:
                return s + 1, True
            compute_forces(pos, vel, omg, rad, mass, frozen, pair_i, pair_j, row_start, col_start, col_pairs,
                           hist, pf, pc, pd, base_plane, base_hist, pn, pt, lx, ly, dt, dt, force, torque,
                           energy)
        return nsteps, False

    return SimpleNamespace(run_steps=run_steps, compute_forces=compute_forces,
                           stored_energy=k.stored_energy, contact=k.contact)
