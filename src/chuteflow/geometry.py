"""Geometry of the chute cell: periodic in x (down-slope) and y, the base plane at z = 0, free top."""

from numba import njit


@njit(cache=True, inline="always")
def separation(pos, i, j, lx, ly):
    """x_j - x_i (m) with the minimum image in x and y.

    Valid for contacts because the cell is at least two diameters wide (Config refuses narrower ones), so at
    most one image of a sphere can touch another.  Positions are wrapped into the cell at every neighbour
    rebuild and move less than a skin between rebuilds, so |x_j - x_i| < 1.5 L and one compare-and-shift
    gives the same result as ``dx - L rint(dx / L)``, without the division.
    """
    dx = pos[j, 0] - pos[i, 0]
    if dx > 0.5 * lx:
        dx -= lx
    elif dx < -0.5 * lx:
        dx += lx
    dy = pos[j, 1] - pos[i, 1]
    if dy > 0.5 * ly:
        dy -= ly
    elif dy < -0.5 * ly:
        dy += ly
    return dx, dy, pos[j, 2] - pos[i, 2]
