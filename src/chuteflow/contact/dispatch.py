"""Calls a contact law by its registry id.

numba's disk cache cannot key a kernel on the compiled functions it closes over (their pickled form
changes from process to process), so the kernels take the law ids as arguments instead and branch here.
The ids are loop-invariant, so the branch costs one well-predicted compare per contact (LLVM can unswitch
it out of the pair loop).  A new law gets an id in ``registry.py`` and a branch in each function below.
"""

from numba import njit

from . import linear, walton, walton_braun

WALTON_BRAUN = 0
LINEAR = 1
WALTON = 0
LINEAR_HISTORY = 1


@njit(cache=True)
def normal_force(law, params, overlap, approach_speed, dt, m_eff, hist, row, col):
    if law == WALTON_BRAUN:
        return walton_braun.force(params, overlap, approach_speed, dt, m_eff, hist, row, col)
    return linear.normal_force(params, overlap, approach_speed, dt, m_eff, hist, row, col)


@njit(cache=True)
def normal_energy(law, params, overlap, hist, row, col):
    if law == WALTON_BRAUN:
        return walton_braun.energy(params, overlap, hist, row, col)
    return linear.normal_energy(params, overlap, hist, row, col)


@njit(cache=True)
def tangential_force(law, params, kx, ky, kz, dsx, dsy, dsz, vtx, vty, vtz, fn, m_eff, hist, row, col):
    if law == WALTON:
        return walton.force(params, kx, ky, kz, dsx, dsy, dsz, vtx, vty, vtz, fn, m_eff, hist, row, col)
    return linear.tangential_force(params, kx, ky, kz, dsx, dsy, dsz, vtx, vty, vtz, fn, m_eff, hist, row, col)


@njit(cache=True)
def tangential_energy(law, params, hist, row, col):
    if law == WALTON:
        return walton.energy(params, hist, row, col)
    return linear.tangential_energy(params, hist, row, col)
