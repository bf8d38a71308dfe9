"""Neighbour search: cell list + Verlet half list with a skin, and the contact table it carries.

The pair list holds each pair (i < j) whose minimum-image distance is below r_i + r_j + s_ij when it is
built (s_ij the skin: one for all, or with ``neighbors.adaptive`` the mean of the two spheres' own); it stays
valid while no two spheres have moved by more than s_ij relative to each other, which the step loop checks
in the frame of :mod:`chuteflow.skin`.  Pairs are stored as
CSR rows by i, each sorted by the gap between the spheres (touching pairs first), then by j.  Contact
history moves with the pair at every rebuild, including across the periodic seams (the image is recomputed
each step, the pair keeps its identity).

Blocks (for deterministic parallel force sums).  Particles are split into ``block_count(N)`` fixed ranges of
indices, a number that depends on N only, never on the thread count.  The force kernel runs the blocks in
parallel; within a block it walks the pairs in order and adds each pair's force straight into both spheres'
accumulators when j lies in the same block.  A pair whose j lies in a later block ("cross pair") writes its
share for j into a slot of its own instead: slots are the accumulator rows after the N spheres' rows,
grouped by j (``cross_target_start``), so that every pair writes its j part to row ``pair_dest[p]`` without a
branch, and the gather adds each sphere's slots, in pair order, after its own row.  Every sphere's force is
therefore summed in one fixed order, whatever the number of threads.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from .builds import threaded
from .geometry import minimum_image, separation, wrap_coordinate

#: particles per block, at least; cell layers per block along the block axis, at least; the most blocks
BLOCK_MIN = 512
BLOCK_LAYERS = 3
BLOCK_MAX_COUNT = 64


def block_count(n: int, layers: int) -> int:
    """Number of particle blocks for N particles spread over ``layers`` cell layers along the block axis.

    A function of the state alone (never of the thread count), so the force sums are the same on any number
    of threads.  Thin blocks would make most pairs cross pairs, hence the minimum thickness.  More than one
    block is rounded up to an even number, so that 2 (or 4) threads share the blocks evenly: with an odd
    count one thread waits for the other's last block (benchmarks/README.md).
    """
    nb = int(max(1, min(BLOCK_MAX_COUNT, n // BLOCK_MIN, layers // BLOCK_LAYERS)))
    return nb + nb % 2 if nb > 1 else 1


def block_axis(lx: float, ly: float, n_mobile: int, diameter: float) -> int:
    """The longest extent of the bed (0 = x, 1 = y, 2 = z, the height estimated at a solids fraction of
    0.58): particles are ordered and blocked along it, so blocks are slabs with few pairs between them."""
    height = n_mobile * (math.pi / 6.0) * diameter**3 / (0.58 * lx * ly) + diameter
    return int(np.argmax([lx, ly, height]))


@dataclass
class ContactTable:
    """The contact table, any engine's: the listed pairs (i < j, CSR rows by i), their history and touch flags,
    and each pair's force at the last recorded step."""

    row_start: np.ndarray  # (N+1,) int64
    pair_i: np.ndarray  # (P,) int32
    pair_j: np.ndarray  # (P,) int32
    history: np.ndarray  # (P, H) float64
    touch: np.ndarray  # (P,) uint8: 1 if the history may be non-zero (in contact at the last evaluation)
    pair_force: np.ndarray  # (P, 3) force on i at the last recorded step (zero out of contact)

    @property
    def size(self) -> int:
        return int(self.pair_j.shape[0])


@dataclass
class SummationPlan:
    """The CPU engine's plan for summing a :class:`ContactTable`'s forces in one fixed order without atomics:
    the particle blocks, each pair's accumulator row for j, the cross slots, the kernel's scratch list of
    contacts and the accumulators (module docstring)."""

    block_start: np.ndarray  # (B+1,) int64 particle ranges
    cross_target_start: np.ndarray  # (N+1,) int64 j's cross slots are the rows N + [start[j], start[j+1]) of acc
    pair_dest: np.ndarray  # (P,) int32 the row of ``acc`` for j's part: j within i's block, N + slot beyond
    contact_pair: np.ndarray  # (P,) int32 scratch of the pair kernel: each block's pairs in contact
    acc: np.ndarray  # (N+S, 8) per-step accumulators (spheres, then cross slots), zero between steps

    @classmethod
    def of(cls, table: ContactTable, blocks: int) -> SummationPlan:
        """The plan of ``table`` in ``blocks`` blocks (:func:`_cross`)."""
        n = table.row_start.shape[0] - 1
        block_start, target_start, pair_dest = _cross(n, blocks, table.row_start, table.pair_j)
        return cls(block_start, target_start, pair_dest, np.empty(table.size, dtype=np.int32),
                   np.zeros((n + target_start[n], 8)))

    @property
    def cross_size(self) -> int:
        return int(self.cross_target_start[-1])


@njit(cache=True)
def wrap_positions(pos, image, lx, ly):
    """Map x into [0, lx) and y into [0, ly), counting the image shifts; an axis of period ``inf`` (not
    periodic) is left as it is."""
    for a in range(pos.shape[0]):
        for c, length in ((0, lx), (1, ly)):
            x = pos[a, c]
            if (x < 0.0 or x >= length) and length < math.inf:
                x, k = wrap_coordinate(x, length)
                pos[a, c] = x
                image[a, c] += k


@njit(cache=True)
def _cell_list(pos, cell_size, lx, ly):
    """Cells of at least ``cell_size`` over the periods lx, ly in x and y; z (and an aperiodic y, period
    ``inf``) spans the spheres' extent, the cell of a sphere beyond it clamped to the last."""
    n = pos.shape[0]
    ncx = max(1, int(lx / cell_size))
    ymin = 0.0
    ey = ly
    if ly == math.inf:  # not periodic: the spheres' extent, in cells of exactly cell_size
        ymin = pos[0, 1]
        ymax = pos[0, 1]
        for a in range(n):
            ymin = min(ymin, pos[a, 1])
            ymax = max(ymax, pos[a, 1])
        ey = max(ymax - ymin, cell_size)
    ncy = max(1, int(ey / cell_size))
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
    wy = ey / ncy
    cell = np.empty((n, 3), dtype=np.int32)
    ncell = ncx * ncy * ncz
    counts = np.zeros(ncell + 1, dtype=np.int64)
    for a in range(n):
        ix = min(int(pos[a, 0] / wx), ncx - 1)
        iy = min(int((pos[a, 1] - ymin) / wy), ncy - 1)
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


@njit(cache=True, inline="always")
def _stencil(n, periodic=True):
    """The distinct neighbour offsets along a direction with n cells, as (first, how many): -1, 0, 1; 0, 1
    with two periodic cells; 0 alone with one.  An aperiodic direction has all three (``_periodic`` drops
    the cells beyond its ends).  Two integers rather than an array: the scan's loops over them then carry
    no array to count references of."""
    if n >= 3 or not periodic:
        return -1, 3
    if n == 2:
        return 0, 2
    return 0, 1


@njit(cache=True, inline="always")
def _periodic(c, n, periodic):
    """Cell index c (one cell beyond either end at most) mapped into 0 .. n-1 of a periodic direction; -1 for
    a cell beyond the ends of an aperiodic one (no such cell)."""
    if c < 0:
        return c + n if periodic else -1
    if c >= n:
        return c - n if periodic else -1
    return c


@njit(cache=True, inline="always")
def _forward(c, n, periodic):
    """The cell after c in a direction of n cells for the forward half of the stencil, or -1 where it has
    none: beyond the end of an aperiodic direction, and with 2 periodic cells from cell 1 (whose next cell,
    0, is also its previous one: the pairs between the two are found from cell 0 alone)."""
    if c + 1 < n:
        return c + 1 if (n >= 3 or not periodic or c == 0) else -1
    return 0 if (periodic and n >= 3) else -1


@njit(cache=True, inline="always")
def _take(i, lo, hi, members, pos, rad, frozen, xi, yi, zi, ri, si, skins, fi, lx, ly, out, k, cap):
    """Candidates ``members[lo:hi]`` of sphere i: each j within reach is written at ``out[i, k]`` and k counts
    it.  No branch on the outcome (a third of the candidates pass, at random): the slot is written anyway and
    k advances by the test's truth value.  Column ``cap`` of ``out`` takes the writes past the capacity (the
    scan then runs again, wider).  The reach is (r_a + s) + r_b with a the lower index of the two, whichever
    sphere finds the pair: the same number, bit for bit, as a scan of rows by the lower index.  Signed
    indices throughout: converting them to unsigned (to spare numba's negative-index wrap) made the serial
    build 3-4 times slower (``benchmarks/CHANGELOG.md``)."""
    for m in range(lo, hi):
        j = members[m]
        dx, dy = minimum_image(pos[j, 0] - xi, pos[j, 1] - yi, lx, ly)
        dz = pos[j, 2] - zi
        rj = rad[j]
        s = 0.5 * (si + skins[j])  # the pair's skin: one value whichever sphere finds it (s when all are s)
        cut = (ri + s + rj) if i < j else (rj + s + ri)
        ok = (dx * dx + dy * dy + dz * dz < cut * cut) & (not (fi & frozen[j]))
        out[i, min(k, cap)] = j
        k += ok
    return k


@njit(cache=True)
def _slots(members):
    """Each sphere's position in ``members`` (its cell's run, in increasing index)."""
    slot = np.empty(members.shape[0], dtype=np.int64)
    for m in range(members.shape[0]):
        slot[members[m]] = m
    return slot


@njit(cache=True, parallel=True)
def _scan(pos, rad, frozen, skins, lx, ly, cell, counts, members, slot, ncx, ncy, ncz, out, found):
    """The neighbours of every sphere i in the forward half of its stencil into ``out[i, :found[i]]``
    (``found`` may exceed the capacity, ``out.shape[1] - 1``): the 9 cells of the layer above, the 3 of the
    next row in its own layer, the spheres after i in its own cell and the next cell in x.  Every pair is
    found once, by one of its two spheres (either index first); :func:`_transpose` files it under the lower.
    Half the candidates of the full 27-cell stencil, and so a much faster scan (benchmarks/README.md).

    Cells are numbered x fastest, so the three x-neighbours of a cell away from the periodic seam are one
    run of ``members`` (and a sphere's successors in its cell run on into the next cell): five runs per
    sphere (the scan's short loops were its cost).
    """
    n = pos.shape[0]
    cap = out.shape[1] - 1  # the last column is scratch (see _take)
    sx0, nsx = _stencil(ncx)
    py = ly < math.inf
    sy0, nsy = _stencil(ncy, py)
    for i in prange(n):
        k = 0
        xi = pos[i, 0]
        yi = pos[i, 1]
        zi = pos[i, 2]
        ri = rad[i]
        si = skins[i]
        fi = frozen[i]
        cx = cell[i, 0]
        cy = cell[i, 1]
        cz = cell[i, 2]
        inner = ncx >= 3 and 0 < cx < ncx - 1
        # the layer above (nine cells: three rows of three), then the next row of this layer (three cells): one
        # loop over the four rows, so that _take is inlined at one level (an inlined helper calling it left
        # those calls as calls, with their arrays' reference counts, most of the serial build's time)
        for q in range(nsy + 1):
            if q < nsy:
                if cz + 1 >= ncz:
                    continue
                cyy = _periodic(cy + sy0 + q, ncy, py)
                layer = cz + 1
            else:
                cyy = _forward(cy, ncy, py)
                layer = cz
            if cyy < 0:
                continue
            row = (layer * ncy + cyy) * ncx
            if inner:  # cx - 1 .. cx + 1: one run of members
                k = _take(i, counts[row + cx - 1], counts[row + cx + 2], members, pos, rad, frozen, xi, yi, zi, ri, si,
                          skins, fi, lx, ly, out, k, cap)
            else:  # across the periodic seam: cell by cell
                for ox in range(nsx):
                    c = row + _periodic(cx + sx0 + ox, ncx, True)
                    k = _take(i, counts[c], counts[c + 1], members, pos, rad, frozen, xi, yi, zi, ri, si, skins, fi,
                              lx, ly, out, k, cap)
        row = (cz * ncy + cy) * ncx
        after = slot[i] + 1
        if inner:  # the spheres after i in its cell, and the next cell
            k = _take(i, after, counts[row + cx + 2], members, pos, rad, frozen, xi, yi, zi, ri, si, skins, fi, lx, ly,
                      out, k, cap)
        else:
            k = _take(i, after, counts[row + cx + 1], members, pos, rad, frozen, xi, yi, zi, ri, si, skins, fi, lx, ly,
                      out, k, cap)
            cxx = _forward(cx, ncx, True)
            if cxx >= 0:
                c = row + cxx
                k = _take(i, counts[c], counts[c + 1], members, pos, rad, frozen, xi, yi, zi, ri, si, skins, fi, lx, ly,
                          out, k, cap)
        found[i] = k


@njit(cache=True)
def _transpose(out, found, row_start, raw_j):
    """The scan's pairs filed under their lower index: ``row_start`` (CSR) and the higher index of each in
    ``raw_j``, rows unsorted (serial: two sweeps of the pairs, cheaper than what the half stencil saves)."""
    n = found.shape[0]
    row_start[:] = 0
    for i in range(n):
        for q in range(found[i]):
            row_start[min(i, out[i, q]) + 1] += 1
    for a in range(n):
        row_start[a + 1] += row_start[a]
    fill = row_start[:-1].copy()
    for i in range(n):
        for q in range(found[i]):
            j = out[i, q]
            a = min(i, j)
            raw_j[fill[a]] = i + j - a
            fill[a] += 1


@njit(cache=True, parallel=True)
def _compact(raw_j, row_start, pair_j, pair_i, pos, rad, lx, ly, gap):
    """Each row sorted by the gap |x_j - x_i| - r_i - r_j (then by j): a canonical order, whatever the order
    the scan found the pairs in, in which the pairs in contact come first.  It paid when the force kernel
    walked rows with a branch on contact; the two-pass kernel no longer depends on it (the sort, paid once
    per rebuild, is a small share of a step), and the order of the pairs fixes each sphere's order of
    summation."""
    for i in prange(row_start.shape[0] - 1):
        base = row_start[i]
        end = row_start[i + 1]
        for q in range(base, end):
            j = raw_j[q]
            dx, dy, dz = separation(pos, i, j, lx, ly)
            g = math.sqrt(dx * dx + dy * dy + dz * dz) - rad[i] - rad[j]
            r = q
            while r > base and (gap[r - 1] > g or (gap[r - 1] == g and pair_j[r - 1] > j)):
                gap[r] = gap[r - 1]
                pair_j[r] = pair_j[r - 1]
                r -= 1
            gap[r] = g
            pair_j[r] = j
            pair_i[q] = i


@njit(cache=True, parallel=True)
def _transfer(row_start, pair_j, old_row_start, old_pair_j, old_hist, old_touch, hist, touch, gap):
    """Carry the history of pairs present in both lists and in contact now (``gap < 0``; a pair out of contact
    would clear it at its first evaluation anyway).  Rows are short: a search of the old row."""
    n = row_start.shape[0] - 1
    for i in prange(n):
        for p in range(row_start[i], row_start[i + 1]):
            if gap[p] >= 0.0:
                continue
            j = pair_j[p]
            for q in range(old_row_start[i], old_row_start[i + 1]):
                if old_pair_j[q] == j:
                    if old_touch[q]:
                        touch[p] = 1
                        for c in range(hist.shape[1]):
                            hist[p, c] = old_hist[q, c]
                    break


@njit(cache=True)
def _cross(n, nb, row_start, pair_j):
    """Blocks of particles, the accumulator row of every pair's j part and, for every particle, where its
    cross slots start.

    Block boundaries split the pairs evenly (the work of a block is its pairs), at particle boundaries.
    A pair whose j lies beyond its block's end is a cross pair: its j part goes to a slot of its own, an
    accumulator row after the N spheres' rows.  The slots are grouped by j (in pair order within each j):
    sphere a's are the rows N + ``cross_target_start[a]`` ... N + ``cross_target_start[a + 1]`` - 1, which its
    gather reads in one sweep (slots in pair order, scattered, made the gather slower).
    Other pairs write to row j.
    """
    block_start = np.empty(nb + 1, dtype=np.int64)
    npairs = row_start[n]
    i = 0
    for b in range(nb):
        target = (b * npairs) // nb
        while i < n and row_start[i] < target:
            i += 1
        block_start[b] = i
    block_start[nb] = n
    target_start = np.zeros(n + 1, dtype=np.int64)
    for b in range(nb):
        hi = block_start[b + 1]
        for p in range(row_start[block_start[b]], row_start[hi]):
            j = pair_j[p]
            if j >= hi:
                target_start[j + 1] += 1
    for a in range(n):
        target_start[a + 1] += target_start[a]
    fill = target_start[:-1].copy()
    pair_dest = pair_j.copy()
    for b in range(nb):
        hi = block_start[b + 1]
        for p in range(row_start[block_start[b]], row_start[hi]):
            j = pair_j[p]
            if j >= hi:
                pair_dest[p] = n + fill[j]
                fill[j] += 1
    return block_start, target_start, pair_dest


def _half_pairs(pos, rad, frozen, skin, lx, ly, cap=16):
    """Pairs j > i closer than r_i + r_j + s_ij as CSR rows by i, rows sorted by gap; the gaps (float32, m:
    the build's history transfer reads them) and the cell grid.  ``skin``: one skin (m) for all, or each
    sphere's (N,), s_ij = (s_i + s_j) / 2 (:mod:`chuteflow.skin`)."""
    n = pos.shape[0]
    # a writable array either way: numba types a read-only one (np.broadcast_to's view) apart, and compiled
    # _scan a second time, a needless compile, for within()'s scalar skin
    skins = np.asarray(skin, dtype=float)
    if skins.ndim == 0:
        skins = np.full(n, float(skins))
    elif skins.shape != (n,):
        raise ValueError(f"skin: one value or one per sphere ({n}), not shape {skins.shape}")
    elif not (skins.flags.writeable and skins.flags.c_contiguous):
        skins = skins.copy()
    widest = float(skins.max()) if n else float(np.max(skin))
    cell_size = 2.0 * float(rad.max()) + widest if n else widest
    cell, counts, members, ncx, ncy, ncz = _cell_list(pos, cell_size, lx, ly)
    slot = _slots(members)
    found = np.zeros(n, dtype=np.int64)
    while True:
        out = np.empty((n, cap + 1), dtype=np.int32)
        threaded(_scan)(pos, rad, frozen, skins, lx, ly, cell, counts, members, slot, ncx, ncy, ncz, out, found)
        most = int(found.max()) if n else 0
        if most <= cap:
            break
        cap = most
    del cell, counts, members, slot
    npairs = int(found.sum())
    row_start = np.empty(n + 1, dtype=np.int64)
    raw_j = np.empty(npairs, dtype=np.int32)
    _transpose(out, found, row_start, raw_j)
    del out
    pair_j = np.empty(npairs, dtype=np.int32)
    pair_i = np.empty(npairs, dtype=np.int32)
    gap = np.empty(npairs, dtype=np.float32)  # float32: 4 B per pair
    threaded(_compact)(raw_j, row_start, pair_j, pair_i, pos, rad, lx, ly, gap)
    return row_start, pair_i, pair_j, gap, (ncx, ncy, ncz)


def build(pos: np.ndarray, rad: np.ndarray, frozen: np.ndarray, skin: float | np.ndarray, lx: float, ly: float,
          nhist: int, old: ContactTable | None = None, axis: int = 2) -> tuple[ContactTable, SummationPlan]:
    """Build the Verlet half list for the (already wrapped) positions, carrying ``old``'s history, and its
    summation plan.

    ``old`` needs only ``row_start``, ``pair_j``, ``history`` and ``touch`` (rows by i in the current indexing);
    ``axis`` is the block axis (see :func:`block_axis`).
    """
    n = pos.shape[0]
    cap = 16
    if old is not None and old.size:
        cap = max(cap, int(np.diff(old.row_start).max()) + 4)
    row_start, pair_i, pair_j, gap, dims = _half_pairs(pos, rad, frozen, skin, lx, ly, cap)
    npairs = pair_j.shape[0]
    hist = np.zeros((npairs, nhist))
    touch = np.zeros(npairs, dtype=np.uint8)
    if old is not None:
        threaded(_transfer)(row_start, pair_j, old.row_start, old.pair_j, old.history, old.touch, hist, touch, gap)
    table = ContactTable(row_start, pair_i, pair_j, hist, touch, np.zeros((npairs, 3)))
    return table, SummationPlan.of(table, block_count(n, dims[axis]))


def within(pos: np.ndarray, cutoff: float, lx: float, ly: float) -> tuple[np.ndarray, np.ndarray]:
    """Every particle's neighbours closer than ``cutoff`` (m) between centres: a full CSR list
    (``start`` (N+1,), ``neighbours``), each row sorted by index.  ``pos`` must be wrapped into the cell."""
    n = pos.shape[0]
    row_start, pair_i, pair_j, _, _ = _half_pairs(pos, np.zeros(n), np.zeros(n, dtype=np.bool_), cutoff, lx, ly)
    return _symmetrize(n, row_start, pair_i, pair_j)


@njit(cache=True)
def _symmetrize(n, row_start, pair_i, pair_j):
    start = np.zeros(n + 1, dtype=np.int64)
    for p in range(pair_j.shape[0]):
        start[pair_i[p] + 1] += 1
        start[pair_j[p] + 1] += 1
    for a in range(n):
        start[a + 1] += start[a]
    fill = start[:-1].copy()
    nbr = np.empty(start[n], dtype=np.int32)
    for p in range(pair_j.shape[0]):  # partners below a, in increasing order (rows are visited by i)
        j = pair_j[p]
        nbr[fill[j]] = pair_i[p]
        fill[j] += 1
    for a in range(n):  # then those above a (its own row), sorted
        for p in range(row_start[a], row_start[a + 1]):
            j = pair_j[p]
            r = fill[a]
            while r > start[a] and nbr[r - 1] > j:
                nbr[r] = nbr[r - 1]
                r -= 1
            nbr[r] = j
            fill[a] += 1
    return start, nbr


def from_table(n: int, pair_i: np.ndarray, pair_j: np.ndarray, history: np.ndarray,
               block_start: np.ndarray | None = None) -> tuple[ContactTable, SummationPlan]:
    """Rebuild the index arrays of a saved contact table (pairs sorted by i, then j, as built), and its plan.

    ``block_start`` restores the saved blocks (the force sums' order); without it one block is used.
    """
    pair_i = np.ascontiguousarray(pair_i, dtype=np.int32)
    pair_j = np.ascontiguousarray(pair_j, dtype=np.int32)
    history = np.ascontiguousarray(history, dtype=float)
    row_start = np.zeros(n + 1, dtype=np.int64)
    np.add.at(row_start, pair_i.astype(np.int64) + 1, 1)
    np.cumsum(row_start, out=row_start)
    # a pair whose history is all zero behaves the same whether it touched or not
    touch = np.any(history != 0.0, axis=1).astype(np.uint8) if history.shape[1] else \
        np.zeros(pair_j.shape[0], dtype=np.uint8)
    table = ContactTable(row_start, pair_i, pair_j, history, touch, np.zeros((pair_j.shape[0], 3)))
    plan = SummationPlan.of(table, 1 if block_start is None else len(block_start) - 1)
    if block_start is not None and not np.array_equal(plan.block_start, block_start):
        raise ValueError("saved blocks do not match the contact table")
    return table, plan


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


def spatial_order(pos: np.ndarray, rad: np.ndarray, skin: float, lx: float, ly: float, axis: int = 2) -> np.ndarray:
    """A permutation that lists particles cell by cell, ``axis`` the slowest-varying cell index, so that
    neighbours sit close in memory and the particle blocks are slabs across ``axis`` (few cross pairs)."""
    cell_size = 2.0 * float(rad.max()) + skin
    cell, _, _, ncx, ncy, ncz = _cell_list(pos, cell_size, lx, ly)
    dims = (ncx, ncy, ncz)
    minor = [c for c in (0, 1, 2) if c != axis]
    c = cell.astype(np.int64)
    key = (c[:, axis] * dims[minor[1]] + c[:, minor[1]]) * dims[minor[0]] + c[:, minor[0]]
    return np.argsort(key, kind="stable")


def reindexed(old: ContactTable, inverse: np.ndarray, vector_columns: tuple[int, ...]) -> ContactTable:
    """``old``'s pairs and history with particle indices mapped through ``inverse`` (old -> new), as rows by
    the new first index: enough for :func:`build` to carry the history over."""
    rs, pj, h, t = _remap(old.row_start, inverse, old.pair_i, old.pair_j, old.history, old.touch,
                          np.array(vector_columns, dtype=np.int64))
    return ContactTable(rs, np.empty(0, np.int32), pj, h, t, np.empty((0, 3)))


@njit(cache=True)
def _remap(old: np.ndarray, inverse, pair_i, pair_j, hist, touch, vector_columns):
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
    new_t = np.empty_like(touch)
    for p in range(npairs):
        q = fill[a[p]]
        fill[a[p]] += 1
        new_j[q] = b[p]
        new_t[q] = touch[p]
        for c in range(hist.shape[1]):
            new_h[q, c] = hist[p, c]
        if flip[p]:
            for c in vector_columns:
                new_h[q, c] = -new_h[q, c]
    return counts, new_j, new_h, new_t
