"""Host side of the GPU engine: a ``Simulation``'s arrays on the device, the step loop, and back.

``CudaEngine(sim).advance(steps)`` does what the CPU engine's ``Simulation._advance`` does, step for step
(Walton 1993 section 2's leap-frog; :mod:`chuteflow.engine`): kick-drift and turn, the skin check, the forces
at the new positions (recorded on the last step), and hands the state back in the Simulation's own arrays, so
measurements, checkpoints and outputs are the CPU engine's (a run can move between engines at a checkpoint).
When the skin check asks for it the neighbour list is rebuilt on the device (:mod:`.rebuild`: the host's
list and bits, the state never leaving the device), and the GPU's full list (each pair under both spheres) is
laid out from the half list.  The step loop is that of :class:`.ensemble.Ensemble`, of which one Simulation is
the smallest case (ensembles of several rebuild each system on the host).

Without a CUDA GPU, ``NUMBA_ENABLE_CUDASIM=1`` (set before numba is imported) runs the same kernels on numba's
CUDA simulator: slow (Python per thread), for tests on small beds.
"""

from __future__ import annotations

import numpy as np

from ..errors import ChuteflowError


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
        from . import kernels

        kernels.check_history(sim)
        self.sim = sim
        self.device = why

    def advance(self, steps: int) -> None:
        """``steps`` leap-frog steps; on return the Simulation holds x^n, v^(n-1/2) and F^n with the pair
        forces recorded, as after the CPU engine's ``run``.  An ensemble of one (:mod:`.ensemble`), or, in a
        case thread of an ensemble run, a request to its coordinator."""
        from .ensemble import Ensemble, coordinator_of_this_thread

        coordinator = coordinator_of_this_thread()
        if coordinator is not None:
            coordinator.advance(self.sim, steps)
        else:
            Ensemble([self.sim]).advance([steps])
