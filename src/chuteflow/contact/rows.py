"""The kernels' parameter rows: each law's parameters by name, in rows of fixed width.

A law declares its parameter names once, in row order (``walton_braun.PARAMETERS = ("k_load", "k_unload",
"loss")``), with an index constant per name derived from them (``K_LOAD = PARAMETERS.index("k_load")``), and
builds its row by those names (:func:`row`).  The kernels read a row by the constants
(``pn[walton_braun.K_LOAD]``): an integer global of a module is a compile-time constant to numba (a static
getitem), so the compiled arithmetic is that of a literal index.

A contact's parameters are two rows (``Simulation.pn``, ``Simulation.pt``, one per kind of contact): ``pn``
the normal law's (NORMAL_WIDTH columns), ``pt`` the tangential law's (TANGENTIAL_WIDTH) followed, from
ROLLING_OFFSET, by the rolling law's (ROLLING_WIDTH); columns a law does not use hold 0.  The functions below
copy a row into the tuples the per-contact kernel takes (a tuple of loads: no array view per contact).
"""

import numpy as np
from numba import njit

NORMAL_WIDTH = 4
TANGENTIAL_WIDTH = 4
ROLLING_WIDTH = 4
#: the column of ``pt`` where the rolling law's parameters start (its index constants count from there)
ROLLING_OFFSET = TANGENTIAL_WIDTH


def row(names: tuple[str, ...], width: int, **values: float) -> np.ndarray:
    """A law's parameter row: ``values`` by name, in the order of ``names``, padded with 0 to ``width``."""
    if set(values) != set(names) or len(names) > width:
        raise ValueError(f"a row of {width} parameters {names}: got {sorted(values)}")
    out = np.zeros(width)
    for c, name in enumerate(names):
        out[c] = values[name]
    return out


@njit(cache=True, inline="always")
def normal(pn, s):
    """Row ``s`` of the normal parameters ``pn``, its NORMAL_WIDTH columns as a tuple."""
    return (pn[s, 0], pn[s, 1], pn[s, 2], pn[s, 3])


@njit(cache=True, inline="always")
def tangential(pt, s):
    """Row ``s`` of the tangential parameters ``pt``: the tangential law's TANGENTIAL_WIDTH columns."""
    return (pt[s, 0], pt[s, 1], pt[s, 2], pt[s, 3])


@njit(cache=True, inline="always")
def tangential_rolling(pt, s):
    """Row ``s`` of ``pt`` whole: the tangential law's columns, then the rolling law's from ROLLING_OFFSET."""
    return (pt[s, 0], pt[s, 1], pt[s, 2], pt[s, 3], pt[s, 4], pt[s, 5], pt[s, 6], pt[s, 7])
