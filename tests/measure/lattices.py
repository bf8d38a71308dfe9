"""Hand-built lattices for the measurement tests (unit sphere diameter d unless given)."""

import numpy as np


def simple_cubic(nx, ny, nz, d=1.0):
    """Touching spheres on a cubic lattice of spacing d, centres at (i + 1/2) d; box (nx d, ny d)."""
    g = np.array([(i, j, k) for k in range(nz) for j in range(ny) for i in range(nx)], float)
    return (g + 0.5) * d, (nx * d, ny * d)


def fcc(n, nz, d=1.0):
    """fcc of nearest-neighbour distance d: n x n x nz conventional cells (a = sqrt(2) d), z from a/4."""
    a = np.sqrt(2.0) * d
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]]) * a
    g = np.array([(i, j, k) for k in range(nz) for j in range(n) for i in range(n)], float) * a
    return (g[:, None, :] + basis[None]).reshape(-1, 3) + 0.25 * a, (n * a, n * a), a


def hcp(nx, nrow, nlayer, d=1.0):
    """hcp (ABAB) of nearest-neighbour distance d; nrow even; box (nx d, nrow sqrt(3)/2 d)."""
    h = np.sqrt(3.0) / 2.0 * d
    c2 = np.sqrt(2.0 / 3.0) * d
    pts = []
    for k in range(nlayer):
        sx, sy = (0.0, 0.0) if k % 2 == 0 else (0.5 * d, h / 3.0)
        for r in range(nrow):
            for i in range(nx):
                pts.append(((i + 0.5 * (r % 2)) * d + sx, r * h + sy, 1.0 + k * c2))
    return np.array(pts), (nx * d, nrow * h)
