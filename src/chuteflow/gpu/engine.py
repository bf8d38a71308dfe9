"""Host side of the GPU engine: a ``Simulation``'s arrays on the device, the step loop, and back.

``CudaEngine(sim).advance(steps)`` does what the CPU engine's ``Simulation._advance`` does, step for step
(Walton 1993 section 2's leap-frog; :mod:`chuteflow.engine`): kick-drift and turn, the skin check, the forces
at the new positions (recorded on the last step), and hands the state back in the Simulation's own arrays, so
measurements, checkpoints and outputs are the CPU engine's (a run can move between engines at a checkpoint).
The neighbour list is rebuilt on the host (``Simulation._rebuild``, the same contact table) when the skin check
asks for it, and its full list (each pair under both spheres) is made from the half list here.

Without a CUDA GPU, ``NUMBA_ENABLE_CUDASIM=1`` (set before numba is imported) runs the same kernels on numba's
CUDA simulator: slow (Python per thread), for tests on small beds.
"""

from __future__ import annotations

import numpy as np

from ..errors import ChuteflowError
from ..integrate import turn_mode

#: threads per block of every launch (the results do not depend on it)
THREADS = 128


def available() -> tuple[bool, str]:
    """Whether the GPU engine can run here, and if not why (a sentence)."""
    try:
        from numba import config as nconfig
        from numba import cuda
    except Exception as exc:  # pragma: no cover - numba always has its CUDA target or simulator
        return False, f"numba.cuda cannot be imported ({type(exc).__name__}: {exc})"
    if nconfig.ENABLE_CUDASIM:
        return True, "numba's CUDA simulator (NUMBA_ENABLE_CUDASIM=1)"
    try:
        ok = cuda.is_available()
    except Exception as exc:  # pragma: no cover - a driver that fails to load
        return False, f"the CUDA driver fails ({type(exc).__name__}: {exc})"
    if not ok:
        return False, "no CUDA GPU is available (numba.cuda.is_available() is False)"
    name = cuda.get_current_device().name
    return True, name.decode() if isinstance(name, bytes) else str(name)


def full_list(n: int, pair_i: np.ndarray, pair_j: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each sphere's pairs of the half list, by partner index: CSR (``start`` (n+1,), ``entry`` (2P,) pair
    indices).  A sphere's row is the fixed order in which the force kernel sums its contacts."""
    p = pair_i.shape[0]
    owner = np.concatenate([pair_i, pair_j]).astype(np.int64)
    partner = np.concatenate([pair_j, pair_i]).astype(np.int64)
    order = np.lexsort((partner, owner))
    entry = np.concatenate([np.arange(p), np.arange(p)])[order].astype(np.int64)
    start = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(owner, minlength=n), out=start[1:])
    return start, entry


class CudaEngine:
    """The GPU engine of one Simulation (``run.engine = "gpu"``)."""

    def __init__(self, sim) -> None:
        ok, why = available()
        if not ok:
            raise ChuteflowError(f"run.engine = 'gpu': {why}; use run.engine = 'cpu' (or, to test the GPU engine "
                                 "without a GPU, set NUMBA_ENABLE_CUDASIM=1 before starting: slow)")
        from numba import cuda

        from . import kernels

        if sim.model.history > kernels.HIST_MAX:
            raise ChuteflowError(f"run.engine = 'gpu': the contact model's history has {sim.model.history} "
                                 f"columns, more than the GPU kernels' {kernels.HIST_MAX}")
        self.sim = sim
        self.cuda = cuda
        self.k = kernels
        self.device = why

    # ---- transfers ---------------------------------------------------------------------------------------
    def _upload(self) -> None:
        """Every array the kernels read or write, from the Simulation (after its start or a rebuild)."""
        sim, to = self.sim, self.cuda.to_device
        p = sim.params
        tab, wal = sim.pairs, sim.walls.kernel()
        n = sim.pos.shape[0]
        start, entry = full_list(n, tab.pair_i, tab.pair_j)
        d = {name: to(np.ascontiguousarray(getattr(sim, name))) for name in
             ("pos", "vel", "omg", "quat", "force", "torque", "energy", "x_ref", "radius", "mass", "reciprocal",
              "species", "pn", "pt", "mix")}
        d["frozen"] = to(sim.frozen.astype(np.uint8))
        d.update(start=to(start), entry=to(entry), pair_i=to(tab.pair_i), pair_j=to(tab.pair_j),
                 hist=[to(tab.history), to(tab.history.copy())], touch=[to(tab.touch), to(tab.touch.copy())],
                 pf=to(tab.pair_force), waxis=to(wal.axis), wside=to(wal.side), wat=to(wal.at),
                 wnormal=to(wal.normal), wcolumn=to(wal.column), whist=to(wal.hist), wforce=to(wal.force),
                 flag=to(np.zeros(1, dtype=np.int32)))
        self.d = d
        self.cur = 0  # which history buffer holds the last step's
        self.box = (float(p.length), float(p.period_y))

    def _download(self) -> None:
        """The device's state back into the Simulation's arrays (in place: views stay valid)."""
        sim, d = self.sim, self.d
        for name in ("pos", "vel", "omg", "quat", "force", "torque", "energy"):
            getattr(sim, name)[...] = d[name].copy_to_host()
        tab = sim.pairs
        tab.history[...] = d["hist"][self.cur].copy_to_host()
        tab.touch[...] = d["touch"][self.cur].copy_to_host()
        tab.pair_force[...] = d["pf"].copy_to_host()
        sim.walls.hist[...] = d["whist"].copy_to_host().reshape(sim.walls.hist.shape)
        sim.walls.force[...] = d["wforce"].copy_to_host()

    # ---- the loop ----------------------------------------------------------------------------------------
    def advance(self, steps: int) -> None:
        """``steps`` leap-frog steps; on return the Simulation holds x^n, v^(n-1/2) and F^n with the pair
        forces recorded, as after the CPU engine's ``run``."""
        sim = self.sim
        p = sim.params
        gx, gy, gz = p.gravity
        half_skin2 = (0.5 * p.skin) ** 2
        self._upload()
        n = sim.pos.shape[0]
        from numba import config as nconfig

        # the simulator runs a Python thread per CUDA thread: no idle ones there
        threads = min(THREADS, max(n, 1)) if nconfig.ENABLE_CUDASIM else THREADS
        grid = (max(n, 1) + threads - 1) // threads
        m = sim.model
        ids = m.ids
        d = self.d
        for s in range(steps):
            sim.since[0] += 1
            t = sim.since[0] * sim.dt
            u = sim.drift * t
            d["flag"].copy_to_device(np.zeros(1, dtype=np.int32))
            self.k.kick_drift[grid, threads](n, d["pos"], d["vel"], d["omg"], d["quat"], d["force"], d["torque"],
                                             d["mass"], d["reciprocal"], d["frozen"], gx, gy, gz, sim.dt, d["x_ref"],
                                             u[0], u[1], u[2], d["energy"],
                                             turn_mode(sim.config.run.orientations, sim.step), half_skin2, d["flag"])
            sim.step += 1
            if d["flag"].copy_to_host()[0]:
                self._download()
                sim._rebuild()
                self._upload()
                d = self.d
            old, new = self.cur, 1 - self.cur
            lx, ly = self.box
            self.k.forces[grid, threads](*ids, n, d["pos"], d["vel"], d["omg"], d["radius"], d["mass"], d["frozen"],
                                         d["species"], d["start"], d["entry"], d["pair_i"], d["pair_j"],
                                         d["hist"][old], d["hist"][new], d["touch"][old], d["touch"][new], d["pf"],
                                         s == steps - 1, d["waxis"], d["wside"], d["wat"], d["wnormal"],
                                         d["wcolumn"], d["whist"], d["wforce"], d["pn"], d["pt"], d["mix"], lx, ly,
                                         sim.dt, sim.dt, d["force"], d["torque"], d["energy"])
            self.cur = new
        self._download()
