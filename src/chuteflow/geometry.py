"""Geometry of the chute cell: periodic in x (down-slope) and in y unless side walls bound it, the base plane at
z = 0, free top.

A period per axis: ``lx``, ``ly`` (m), where ``inf`` marks an axis that is not periodic (``config.Resolved.periodic``;
y between side walls: ``Resolved.period_y = inf``).  Every minimum image, cell list and wrap takes the periods and
nothing else about the boundaries: the half period of an aperiodic axis is infinite, so its separations are never
shifted, with no branch of their own.
"""

import math

import numpy as np
from numba import njit


def wrapped(positions: np.ndarray, lx: float, ly: float) -> np.ndarray:
    """A copy of (N, 3) ``positions`` (m) with x in [0, lx) and y in [0, ly), each along a periodic axis only."""
    pos = np.array(positions, dtype=float, copy=True)
    for c, length in ((0, lx), (1, ly)):
        if length < math.inf:
            pos[:, c] %= length
    return pos


@njit(cache=True, inline="always")
def wrap_coordinate(x, length):
    """A coordinate x (m) outside [0, length) of a periodic axis mapped into it, and the image shift k with
    x = x' + k length (LAMMPS's image flags); one floor and the corrections of its round-off at the ends."""
    k = math.floor(x / length)
    x -= k * length
    if x >= length:
        x -= length
        k += 1
    if x < 0.0:
        x = 0.0
    return x, k


@njit(cache=True, inline="always")
def minimum_image(dx, dy, lx, ly):
    """(dx, dy) (m) shifted to the nearest periodic image in x and y (an axis of period ``inf`` is not shifted).

    Valid for contacts because the cell is at least two diameters wide (Config refuses narrower ones), so at
    most one image of a sphere can touch another.  Positions are wrapped into the cell at every neighbour
    rebuild and move less than a skin between rebuilds, so |dx| < 1.5 L and one compare-and-shift gives the
    same result as ``dx - L rint(dx / L)``, without the division.
    """
    if dx > 0.5 * lx:
        dx -= lx
    elif dx < -0.5 * lx:
        dx += lx
    if dy > 0.5 * ly:
        dy -= ly
    elif dy < -0.5 * ly:
        dy += ly
    return dx, dy


@njit(cache=True, inline="always")
def separation(pos, i, j, lx, ly):
    """x_j - x_i (m) with the minimum image in x and y (see :func:`minimum_image`)."""
    dx, dy = minimum_image(pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1], lx, ly)
    return dx, dy, pos[j, 2] - pos[i, 2]
