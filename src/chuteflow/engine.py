"""The compiled step loop: leap-frog kick-drift, skin check, pair forces, gather, in one numba function.

``run_steps`` runs up to ``nsteps`` steps and returns early, with the forces of the last step still to
compute, when the Verlet list needs rebuilding (the caller rebuilds, then calls ``compute_forces``).
The kernels take the contact laws' registry ids as their first arguments; ``engine(model, parallel)`` binds
them.  A step costs two parallel regions: pair forces (by blocks), then gather + the next kick-drift (by
particles).

A run compiles what it uses (:func:`engine`): the step loop of its law set, whose pair pass calls only that
set's block kernel (``forces.pair_forces``'s ``BLOCK``: a compile-time constant, so numba prunes the other
blocks before typing them).  :func:`kernels` can also build the parallel kernels serially; a run does not use
that build (``Simulation._eng``): it gives the same bits but ran 2.7-3.8x slower on one thread than the
parallel build.  Measured on the 2-core machine with an empty cache: the default case's ``compute_forces``
compiled in 182 s at 1.5 GB peak with every block and the parallel kernels, 119 s / 470 MB serial with every
block, 57 s / 430 MB serial with the Walton block alone.  Each variant is a copy of the kernel's function under
a name of its own (so numba's disk cache keeps them apart) whose globals name the variant's callees; the
arithmetic is the same code, so every variant gives the same bits (the block kernels are compiled apart, and a
parallel loop on one thread does what the serial loop does; benchmarks/bits.py, tests/test_threads.py).
"""

from __future__ import annotations

import types
from functools import partial
from types import SimpleNamespace

import numpy as np
from numba import njit

from . import forces, integrate
from .contact.registry import ContactModel
from .forces import contact, gather, pair_forces, stored_energy
from .integrate import kick_drift, turn_mode
from .skin import skin_check

#: the builds made so far, by (block kernel, parallel), and the bound ones by ("bound", law ids, parallel)
_VARIANTS: dict[tuple, SimpleNamespace] = {}


def _variant(kernel, name: str, parallel: bool | None = None, **globals_):
    """A copy of the numba kernel ``kernel`` named ``name`` (numba's disk cache keys a kernel on its module and
    qualified name), with ``globals_`` replacing module globals it reads (its callees, ``BLOCK``) and, unless
    None, ``parallel`` replacing its own option."""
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
    if parallel is not None and options.get("parallel"):
        options["parallel"] = parallel
    return njit(cache=True, **options)(copy)


def kernels(ids: tuple, parallel: bool) -> SimpleNamespace:
    """The step loop and forces pass for the law ids ``ids``, with the parallel kernels (``pair_forces``,
    ``gather``, ``kick_drift``) built parallel or serial."""
    # keyed by the block kernel, not the ids: every law set of the generic block shares one build (its ids
    # stay run-time arguments), so a suite of many law sets compiles three step loops, not one per set
    block = forces.block_kind(ids)
    key = (block, bool(parallel))
    if key in _VARIANTS:
        return _VARIANTS[key]
    mode = "parallel" if parallel else "serial"
    law = {forces.BLOCK_LINEAR: "linear", forces.BLOCK_WALTON: "walton", forces.BLOCK_ANY: "any"}[block]
    pf = _variant(forces.pair_forces, f"pair_forces__{law}_{mode}", parallel, BLOCK=block)
    ga = _variant(forces.gather, f"gather__{mode}", parallel)
    kd = _variant(integrate.kick_drift, f"kick_drift__{mode}", parallel)
    callees = {"pair_forces": pf, "gather": ga, "kick_drift": kd}
    v = SimpleNamespace(run_steps=_variant(run_steps, f"run_steps__{law}_{mode}", **callees),
                        compute_forces=_variant(compute_forces, f"compute_forces__{law}_{mode}", **callees))
    _VARIANTS[key] = v
    return v


def engine(model: ContactModel, parallel: bool = True) -> SimpleNamespace:
    """``run_steps``, ``compute_forces``, ``stored_energy`` and ``contact`` bound to this model's laws, built
    for it (:func:`kernels`): parallel, or serial for a run on one thread."""
    ids = model.ids
    key = ("bound", tuple(ids), bool(parallel))
    if key not in _VARIANTS:
        k = kernels(ids, parallel)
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
