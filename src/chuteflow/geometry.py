"""Geometry of the chute cell: periodic in x (down-slope) and y, the base plane at z = 0, free top."""

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def separation(pos, i, j, lx, ly):
    """x_j - x_i (m) with the minimum image in x and y.

    Valid for contacts because the cell is at least two diameters wide (Config refuses narrower ones), so at
    most one image of a sphere can touch another.
    """
    dx = pos[j, 0] - pos[i, 0]
    dx -= lx * np.rint(dx / lx)
    dy = pos[j, 1] - pos[i, 1]
    dy -= ly * np.rint(dy / ly)
    return dx, dy, pos[j, 2] - pos[i, 2]
