"""Initial states (Walton 1993, section 1): spheres placed at random, without overlap, above the base at a
solids fraction of at most ``init.solids_fraction``; small random velocities plus a mean down-slope speed.
Also the frozen base layer of the Silbert et al. (2001) rough chute.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .errors import ChuteflowError


@njit(cache=True)
def _rsa(candidates, radii, lx, ly, z_lo, z_hi, dims, cap):
    """Random sequential addition of spheres (dims=3) or discs in a plane (dims=2) of ``radii`` (m), placed
    in that order: the k-th accepted candidate gets radius ``radii[k]``.

    ``candidates`` holds uniform numbers in [0, 1); returns the accepted centres (m).  Cells are one largest
    diameter wide and hold up to ``cap`` centres (a candidate in a full cell is rejected).
    """
    n_target = radii.shape[0]
    cs = 2.0 * radii.max()
    ncx = max(1, int(lx / cs))
    ncy = max(1, int(ly / cs))
    ncz = max(1, int((z_hi - z_lo) / cs) + 1) if dims == 3 else 1
    wx = lx / ncx
    wy = ly / ncy
    grid = -np.ones((ncx, ncy, ncz, cap), dtype=np.int64)
    out = np.empty((n_target, 3))
    count = 0
    sx = np.array([-1, 0, 1]) if ncx >= 3 else (np.array([0, 1]) if ncx == 2 else np.array([0]))
    sy = np.array([-1, 0, 1]) if ncy >= 3 else (np.array([0, 1]) if ncy == 2 else np.array([0]))
    for t in range(candidates.shape[0]):
        if count == n_target:
            break
        rc = radii[count]
        x = candidates[t, 0] * lx
        y = candidates[t, 1] * ly
        z = z_lo + candidates[t, 2] * (z_hi - z_lo) if dims == 3 else z_lo
        ix = min(int(x / wx), ncx - 1)
        iy = min(int(y / wy), ncy - 1)
        iz = min(int((z - z_lo) / cs), ncz - 1) if dims == 3 else 0
        ok = True
        for oz in range(-1, 2):
            jz = iz + oz
            if jz < 0 or jz >= ncz:
                continue
            for oy in sy:
                jy = (iy + oy) % ncy
                for ox in sx:
                    jx = (ix + ox) % ncx
                    for m in range(cap):
                        b = grid[jx, jy, jz, m]
                        if b < 0:
                            break
                        dx = out[b, 0] - x
                        dx -= lx * np.rint(dx / lx)
                        dy = out[b, 1] - y
                        dy -= ly * np.rint(dy / ly)
                        dz = out[b, 2] - z
                        reach = rc + radii[b]
                        if dx * dx + dy * dy + dz * dz < reach * reach:
                            ok = False
                            break
                    if not ok:
                        break
                if not ok:
                    break
            if not ok:
                break
        if not ok:
            continue
        placed = False
        for m in range(cap):
            if grid[ix, iy, iz, m] < 0:
                grid[ix, iy, iz, m] = count
                placed = True
                break
        if not placed:
            continue
        out[count, 0] = x
        out[count, 1] = y
        out[count, 2] = z
        count += 1
    return out[:count]


def _lattice(n, diameter, lx, ly, z_lo, z_hi, rng):
    """Fallback for dense starts: a random choice of sites of a simple lattice, each jittered.

    Sites are at least ``diameter * (1 + 1e-6)`` apart: a spacing of exactly one diameter (a cell length that
    is a whole number of diameters) would leave neighbours touching, and round-off would make them overlap.
    """
    spacing = diameter * (1.0 + 1e-6)
    nx = max(1, int(lx / spacing))
    ny = max(1, int(ly / spacing))
    nz_needed = math.ceil(n / (nx * ny))
    nz = max(nz_needed, int((z_hi - z_lo) / spacing) + 1)
    ax, ay = lx / nx, ly / ny
    az = max(spacing, (z_hi - z_lo) / max(nz - 1, 1)) if nz > 1 else spacing
    sites = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), -1).reshape(-1, 3)
    pick = rng.choice(sites.shape[0], size=n, replace=False)
    pick.sort()
    s = sites[pick].astype(float)
    jit = 0.5 * np.array([ax - diameter, ay - diameter, az - diameter]) * 0.999
    pos = np.empty((n, 3))
    pos[:, 0] = (s[:, 0] + 0.5) * ax + rng.uniform(-1, 1, n) * jit[0]
    pos[:, 1] = (s[:, 1] + 0.5) * ay + rng.uniform(-1, 1, n) * jit[1]
    pos[:, 2] = z_lo + s[:, 2] * az + rng.uniform(0, 1, n) * max(jit[2], 0.0)
    return pos


def random_packing(diameters: np.ndarray, lx: float, ly: float, z_floor: float, solids_fraction: float,
                   rng: np.random.Generator) -> np.ndarray:
    """Centres (m) of spheres of these ``diameters`` (m), without overlap, above ``z_floor``, filling a
    layer at ``solids_fraction``; row k is the centre of the sphere of ``diameters[k]``.

    Random sequential addition, largest spheres first (small ones fill the gaps between them); a dense
    start, or one that does not fit, falls back to jittered lattice sites one largest diameter apart.
    """
    diam = np.asarray(diameters, dtype=float)
    n = diam.shape[0]
    dmax = float(diam.max())
    order = np.argsort(-diam, kind="stable")  # the identity for equal spheres
    radii = 0.5 * diam[order]
    equal = float(diam.min()) == dmax
    volume = n * math.pi / 6.0 * dmax**3 if equal else math.pi / 6.0 * float(np.sum(diam**3))
    height = max(volume / (lx * ly * solids_fraction), dmax)
    z_lo = z_floor + 0.5 * dmax
    z_hi = z_floor + height - 0.5 * dmax
    if z_hi < z_lo:
        z_hi = z_lo
    # centres per cell of one largest diameter: 8 for equal spheres, more for small ones among large
    cap = int(min(64, max(8, math.ceil(8 * (dmax / float(diam.min())) ** 3))))
    placed = None
    if solids_fraction <= 0.3:
        for _ in range(5):
            cand = rng.random((20 * n + 10000, 3))
            pos = _rsa(cand, radii, lx, ly, z_lo, z_hi, 3, cap)
            if pos.shape[0] == n:
                placed = pos
                break
    if placed is None:
        placed = _lattice(n, dmax, lx, ly, z_lo, z_hi, rng)
        if placed.shape[0] != n:
            raise ChuteflowError(f"init.solids_fraction = {solids_fraction}: could not place {n} spheres")
    out = np.empty_like(placed)
    out[order] = placed
    return out


def frozen_base(diameter: float, lx: float, ly: float, layout: str, rng: np.random.Generator,
                coverage: float = 1.0) -> np.ndarray:
    """Centres (m) of a monolayer of frozen spheres resting on z = 0 (Silbert et al. 2001 rough base).

    ``ordered``: a hexagonal layer; ``random``: random sequential addition of discs to saturation, which
    leaves no hole a sphere of the same size can pass.  ``coverage`` < 1 keeps round(coverage N) of them,
    chosen at random (in their order of placement); 1 draws nothing more from ``rng``.
    """
    full = _monolayer(diameter, lx, ly, layout, rng)
    if coverage >= 1.0:
        return full
    keep = max(1, int(round(coverage * full.shape[0])))
    return full[np.sort(rng.choice(full.shape[0], size=keep, replace=False))]


def _monolayer(diameter: float, lx: float, ly: float, layout: str, rng: np.random.Generator) -> np.ndarray:
    r = 0.5 * diameter
    if layout == "ordered":
        nx = max(1, int(lx / diameter))
        ny = max(2, 2 * int(ly / (diameter * math.sqrt(3.0))))
        ax, ay = lx / nx, ly / ny
        pts = [((ix + 0.5 * (iy % 2) + 0.25) * ax, (iy + 0.5) * ay, r) for iy in range(ny) for ix in range(nx)]
        return np.array(pts, dtype=float)
    target = int(lx * ly / (math.pi * r * r)) + 1
    # random trials, then every point of a fine grid (in random order) to fill the remaining holes
    nx = int(lx / diameter * 20) + 1
    ny = int(ly / diameter * 20) + 1
    grid = np.stack(np.meshgrid((np.arange(nx) + 0.5) / nx, (np.arange(ny) + 0.5) / ny, [0.0],
                                indexing="ij"), -1).reshape(-1, 3)
    cand = np.concatenate([rng.random((50 * target, 3)), grid[rng.permutation(grid.shape[0])]])
    return _rsa(cand, np.full(target, r), lx, ly, r, r, 2, 8)


def velocities(n: int, mean: float, spread: float, rng: np.random.Generator) -> np.ndarray:
    """Gaussian velocities (m/s) with standard deviation ``spread`` per component, plus ``mean`` along x."""
    v = rng.normal(0.0, 1.0, (n, 3)) * spread
    v[:, 0] += mean
    return v
