"""Neighbour search: cell list + Verlet half list with a skin, and the contact table it carries.

The pair list holds each pair (i < j) whose minimum-image distance is below r_i + r_j + skin when it is
built; it stays valid while no two spheres have moved by more than ``skin`` relative to each other, which
``needs_rebuild`` checks as max |dx - u| > skin / 2 for a common drift u of the whole bed.  Pairs are
stored as CSR rows by i (in a deterministic order) with a transposed index by j, so that each particle
gathers its forces in a fixed order.  Contact history moves with the pair at every rebuild, including
across the periodic seams (the image is recomputed each step, the pair keeps its identity).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from .geometry import separation


@dataclass
class PairList:
    """The contact table: pairs (CSR by i), their history, per-pair outputs and the index by j."""

    row_start: np.ndarray  # (N+1,) int64
    pair_i: np.ndarray  # (P,) int32
    pair_j: np.ndarray  # (P,) int32
    col_start: np.ndarray  # (N+1,) int64
    col_pairs: np.ndarray  # (P,) int64: pair indices sorted by j
    history: np.ndarray  # (P, H) float64
    pair_force: np.ndarray  # (P, 3) force on i
    pair_couple: np.ndarray  # (P, 3) k x T
    pair_dissipation: np.ndarray  # (P, 2)

    @property
    def size(self) -> int:
        return int(self.pair_i.shape[0])


@njit(cache=True)
def wrap_positions(pos, image, lx, ly):
    """Map x into [0, lx) and y into [0, ly), counting the image shifts."""
    for a in range(pos.shape[0]):
        for c, length in ((0, lx), (1, ly)):
            x = pos[a, c]
            if x < 0.0 or x >= length:
                k = math.floor(x / length)
                x -= k * length
                if x >= length:
                    x -= length
                    k += 1
                if x < 0.0:
                    x = 0.0
                pos[a, c] = x
                image[a, c] += k


@njit(cache=True)
def _cell_list(pos, cell_size, lx, ly):
    n = pos.shape[0]
    ncx = max(1, int(lx / cell_size))
    ncy = max(1, int(ly / cell_size))
    zmin = pos[0, 2]
    zmax = pos[0, 2]
    for a in range(n):
        zmin = min(zmin, pos[a, 2])
        zmax = max(zmax, pos[a, 2])
    ncz = int((zmax - zmin) / cell_size) + 1
    cz = cell_size
    cap = 4 * n + 8
    if ncz > cap:  # spheres flung far up: coarser z cells keep the grid small
        ncz = cap
        cz = (zmax - zmin) / (ncz - 1) * (1.0 + 1e-12)
    wx = lx / ncx
    wy = ly / ncy
    cell = np.empty((n, 3), dtype=np.int64)
    ncell = ncx * ncy * ncz
    counts = np.zeros(ncell + 1, dtype=np.int64)
    for a in range(n):
        ix = min(int(pos[a, 0] / wx), ncx - 1)
        iy = min(int(pos[a, 1] / wy), ncy - 1)
        iz = min(int((pos[a, 2] - zmin) / cz), ncz - 1)
        ix = max(ix, 0)
        iy = max(iy, 0)
        iz = max(iz, 0)
        cell[a, 0] = ix
        cell[a, 1] = iy
        cell[a, 2] = iz
        counts[(iz * ncy + iy) * ncx + ix + 1] += 1
    for c in range(ncell):
        counts[c + 1] += counts[c]
    fill = counts[:-1].copy()
    members = np.empty(n, dtype=np.int64)
    for a in range(n):
        c = (cell[a, 2] * ncy + cell[a, 1]) * ncx + cell[a, 0]
        members[fill[c]] = a
        fill[c] += 1
    return cell, counts, members, ncx, ncy, ncz


@njit(cache=True)
def _stencil(n):
    """Distinct neighbour offsets in a periodic direction with n cells."""
    if n >= 3:
        return np.array([-1, 0, 1])
    if n == 2:
        return np.array([0, 1])
    return np.array([0])


@njit(cache=True, parallel=True)
def _scan(pos, rad, frozen, skin, lx, ly, cell, counts, members, ncx, ncy, ncz, row_start, out_j, fill):
    """Count (fill=False) or write (fill=True) the neighbours j > i of every i."""
    n = pos.shape[0]
    sx = _stencil(ncx)
    sy = _stencil(ncy)
    for i in prange(n):
        k = 0
        base = row_start[i]
        for oz in range(-1, 2):
            iz = cell[i, 2] + oz
            if iz < 0 or iz >= ncz:
                continue
            for oy in sy:
                iy = (cell[i, 1] + oy) % ncy
                for ox in sx:
                    ix = (cell[i, 0] + ox) % ncx
                    c = (iz * ncy + iy) * ncx + ix
                    for m in range(counts[c], counts[c + 1]):
                        j = members[m]
                        if j <= i or (frozen[i] and frozen[j]):
                            continue
                        dx, dy, dz = separation(pos, i, j, lx, ly)
                        cut = rad[i] + rad[j] + skin
                        if dx * dx + dy * dy + dz * dz < cut * cut:
                            if fill:
                                out_j[base + k] = j
                            k += 1
        if not fill:
            row_start[i + 1] = k


@njit(cache=True, parallel=True)
def _transfer(row_start, pair_j, old_row_start, old_pair_j, old_hist, hist, pair_i):
    n = row_start.shape[0] - 1
    for i in prange(n):
        for p in range(row_start[i], row_start[i + 1]):
            pair_i[p] = i
            j = pair_j[p]
            for q in range(old_row_start[i], old_row_start[i + 1]):
                if old_pair_j[q] == j:
                    for c in range(hist.shape[1]):
                        hist[p, c] = old_hist[q, c]
                    break


@njit(cache=True)
def _transpose(n, pair_j):
    col_start = np.zeros(n + 1, dtype=np.int64)
    for p in range(pair_j.shape[0]):
        col_start[pair_j[p] + 1] += 1
    for a in range(n):
        col_start[a + 1] += col_start[a]
    fill = col_start[:-1].copy()
    col_pairs = np.empty(pair_j.shape[0], dtype=np.int64)
    for p in range(pair_j.shape[0]):
        j = pair_j[p]
        col_pairs[fill[j]] = p
        fill[j] += 1
    return col_start, col_pairs


def reindexed(old: PairList, inverse: np.ndarray, vector_columns: tuple[int, ...]) -> PairList:
    """``old`` with particle indices mapped through ``inverse`` (for a spatial re-ordering)."""
    rs, pj, h = _remap(old.row_start, inverse, old.pair_i, old.pair_j, old.history,
                       np.array(vector_columns, dtype=np.int64))
    return PairList(rs, np.empty(0, np.int32), pj, rs, np.empty(0, np.int64), h, old.pair_force[:0],
                    old.pair_couple[:0], old.pair_dissipation[:0])


def build(pos: np.ndarray, rad: np.ndarray, frozen: np.ndarray, skin: float, lx: float, ly: float,
          nhist: int, old: PairList | None = None) -> PairList:
    """Build the Verlet half list for the (already wrapped) positions, carrying ``old``'s history.

    ``old`` needs only ``row_start``, ``pair_j`` and ``history`` (CSR rows by i in the current indexing).
    """
    n = pos.shape[0]
    cell_size = 2.0 * float(rad.max()) + skin
    cell, counts, members, ncx, ncy, ncz = _cell_list(pos, cell_size, lx, ly)
    row_start = np.zeros(n + 1, dtype=np.int64)
    dummy = np.empty(0, dtype=np.int32)
    _scan(pos, rad, frozen, skin, lx, ly, cell, counts, members, ncx, ncy, ncz, row_start, dummy, False)
    np.cumsum(row_start, out=row_start)
    npairs = int(row_start[-1])
    pair_j = np.empty(npairs, dtype=np.int32)
    _scan(pos, rad, frozen, skin, lx, ly, cell, counts, members, ncx, ncy, ncz, row_start, pair_j, True)
    pair_i = np.empty(npairs, dtype=np.int32)
    hist = np.zeros((npairs, nhist))
    if old is None:
        old_rs = np.zeros(n + 1, dtype=np.int64)
        old_j = np.empty(0, dtype=np.int32)
        old_h = np.zeros((0, nhist))
    else:
        old_rs, old_j, old_h = old.row_start, old.pair_j, old.history
    _transfer(row_start, pair_j, old_rs, old_j, old_h, hist, pair_i)
    col_start, col_pairs = _transpose(n, pair_j)
    return PairList(row_start, pair_i, pair_j, col_start, col_pairs, hist,
                    np.zeros((npairs, 3)), np.zeros((npairs, 3)), np.zeros((npairs, 2)))


def from_table(n: int, pair_i: np.ndarray, pair_j: np.ndarray, history: np.ndarray) -> PairList:
    """Rebuild the index arrays of a saved contact table (pairs must be sorted by i, as built)."""
    pair_i = np.ascontiguousarray(pair_i, dtype=np.int32)
    pair_j = np.ascontiguousarray(pair_j, dtype=np.int32)
    row_start = np.zeros(n + 1, dtype=np.int64)
    np.add.at(row_start, pair_i.astype(np.int64) + 1, 1)
    np.cumsum(row_start, out=row_start)
    col_start, col_pairs = _transpose(n, pair_j)
    npairs = pair_i.shape[0]
    return PairList(row_start, pair_i, pair_j, col_start, col_pairs, np.ascontiguousarray(history),
                    np.zeros((npairs, 3)), np.zeros((npairs, 3)), np.zeros((npairs, 2)))


@njit(cache=True)
def first_overlap(pos, rad, pair_i, pair_j, lx, ly, tol):
    """Index of the first listed pair that overlaps by more than ``tol`` (m), or -1."""
    for p in range(pair_i.shape[0]):
        i = pair_i[p]
        j = pair_j[p]
        dx, dy, dz = separation(pos, i, j, lx, ly)
        rs = rad[i] + rad[j] - tol
        if dx * dx + dy * dy + dz * dz < rs * rs:
            return p
    return -1


def spatial_order(pos: np.ndarray, rad: np.ndarray, skin: float, lx: float, ly: float) -> np.ndarray:
    """A permutation that lists particles cell by cell (z-major), so neighbours sit close in memory."""
    cell_size = 2.0 * float(rad.max()) + skin
    _, _, members, _, _, _ = _cell_list(pos, cell_size, lx, ly)
    return members


@njit(cache=True)
def _remap(old: np.ndarray, inverse, pair_i, pair_j, hist, vector_columns):
    """Old contact table re-indexed by ``inverse`` (old -> new), as CSR rows by the new first index.

    Pairs whose order flips (new i > new j) swap roles: vector history columns change sign.
    """
    n = inverse.shape[0]
    npairs = pair_i.shape[0]
    a = np.empty(npairs, dtype=np.int64)
    b = np.empty(npairs, dtype=np.int32)
    flip = np.zeros(npairs, dtype=np.bool_)
    counts = np.zeros(n + 1, dtype=np.int64)
    for p in range(npairs):
        i = inverse[pair_i[p]]
        j = inverse[pair_j[p]]
        if i > j:
            i, j = j, i
            flip[p] = True
        a[p] = i
        b[p] = j
        counts[i + 1] += 1
    for k in range(n):
        counts[k + 1] += counts[k]
    fill = counts[:-1].copy()
    new_j = np.empty(npairs, dtype=np.int32)
    new_h = np.empty_like(hist)
    for p in range(npairs):
        q = fill[a[p]]
        fill[a[p]] += 1
        new_j[q] = b[p]
        for c in range(hist.shape[1]):
            new_h[q, c] = hist[p, c]
        if flip[p]:
            for c in vector_columns:
                new_h[q, c] = -new_h[q, c]
    return counts, new_j, new_h
