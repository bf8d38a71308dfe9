"""The compiled step loop: leap-frog kick-drift, skin check, pair forces, gather, in one numba function.

``run_steps`` runs up to ``nsteps`` steps and returns early, with the forces of the last step still to
compute, when the Verlet list needs rebuilding (the caller rebuilds, then calls ``compute_forces``).
The kernels take the contact laws' registry ids as their first arguments; ``engine(model)`` binds them.
A step costs two parallel regions: pair forces (by blocks), then gather + the next kick-drift (by particles).

A run compiles what it uses (:func:`engine`): the step loop of its law set, whose pair pass calls only that
set's block kernel (``forces.pair_forces``'s ``BLOCK``: a compile-time constant, so numba prunes the other
blocks before typing them).  Measured on the 2-core machine with an empty cache: the default case's
``compute_forces`` compiled in 182 s at 1.5 GB peak with every block, 56 s with the Walton block alone.  A
build is a copy of ``pair_forces``, ``run_steps`` and ``compute_forces`` under names of their own (numba's
disk cache keys a kernel on its module and qualified name) whose globals name the build's ``BLOCK`` and pair
pass; the arithmetic is the same code, so every build gives the same bits (the block kernels are compiled
apart; benchmarks/bits.py).  The parallel kernels are also built parallel on one thread: a serial build
compiled in a third of the memory but stepped 2.7-3.8x slower (its ``gather`` alone, measured by mixing the
builds).
"""

from __future__ import annotations

import types
from functools import partial
from types import SimpleNamespace

import numpy as np
from numba import njit

from . import forces
from .contact.registry import ContactModel
from .forces import contact, gather, pair_forces, stored_energy
from .integrate import kick_drift, turn_mode
from .skin import skin_check

#: the builds made so far, by block kernel, and the bound ones by ("bound", law ids)
_VARIANTS: dict[tuple, SimpleNamespace] = {}


def _variant(kernel, name: str, **globals_):
    """A copy of the numba kernel ``kernel`` named ``name`` (numba's disk cache keys a kernel on its module and
    qualified name), with ``globals_`` replacing module globals it reads (its callees, ``BLOCK``)."""
    f = kernel.py_func
    g = dict(f.__globals__)
    g.update(globals_)
    copy = types.FunctionType(f.__code__, g, name, f.__defaults__, f.__closure__)
    copy.__qualname__ = name
    copy.__module__ = f.__module__
    copy.__doc__ = f.__doc__
    # the kernel's own options (``cache`` is not one of them: njit turns caching on apart, so it is set here)
    options = {k: v for k, v in kernel.targetoptions.items() if k in ("parallel", "fastmath", "error_model",
                                                                       "boundscheck")}
    return njit(cache=True, **options)(copy)


def kernels(ids: tuple) -> SimpleNamespace:
    """The step loop and forces pass for the law ids ``ids``: their pair pass calls only their block kernel."""
    # keyed by the block kernel, not the ids: every law set of the generic block shares one build (its ids
    # stay run-time arguments), so a suite of many law sets compiles three step loops, not one per set
    block = forces.block_kind(ids)
    if (block,) in _VARIANTS:
        return _VARIANTS[(block,)]
    law = {forces.BLOCK_LINEAR: "linear", forces.BLOCK_WALTON: "walton", forces.BLOCK_ANY: "any"}[block]
    pf = _variant(forces.pair_forces, f"pair_forces__{law}", BLOCK=block)
    v = SimpleNamespace(run_steps=_variant(run_steps, f"run_steps__{law}", pair_forces=pf),
                        compute_forces=_variant(compute_forces, f"compute_forces__{law}", pair_forces=pf))
    _VARIANTS[(block,)] = v
    return v


def engine(model: ContactModel) -> SimpleNamespace:
    """``run_steps``, ``compute_forces``, ``stored_energy`` and ``contact`` bound to this model's laws, built
    for its law set (:func:`kernels`)."""
    ids = model.ids
    key = ("bound", tuple(ids))
    if key not in _VARIANTS:
        k = kernels(ids)
        _VARIANTS[key] = SimpleNamespace(
            run_steps=partial(k.run_steps, *ids), compute_forces=partial(k.compute_forces, *ids),
            stored_energy=partial(stored_energy, *ids), contact=partial(contact, *ids[:3]))
    return _VARIANTS[key]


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
