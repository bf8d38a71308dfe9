"""Contact dumps: one row per touching pair, as LAMMPS ``compute pair/local`` + ``dump local`` writes them.

One frame::

    ITEM: TIMESTEP
    12500
    ITEM: NUMBER OF ENTRIES
    1830
    ITEM: BOX BOUNDS pp pp fm
    0 0.01
    0 0.01
    0 0.0123
    ITEM: ENTRIES id1 id2 overlap fnx fny fnz ftx fty ftz fn ft

``id1 id2`` are the spheres' ids as in the particle dumps (from 1, as LAMMPS numbers atoms: a sphere's
0-based id + 1), so that OVITO's "Load trajectory" or a LAMMPS ``read_dump``-style reader can make them bonds
for force chains; :func:`read_contacts` gives the 0-based ids back.  (Contact dumps of chuteflow 0.1 before
this numbering hold the 0-based ids, which :func:`read_contacts` returns 1 lower: add 1 to read one of those.)
``overlap`` r_1 + r_2 - |x_2 - x_1| (m), the
force on sphere 1 split into its normal part (along the unit vector k from 1 to 2, minimum image) and its
tangential rest (N), and their magnitudes ``fn`` (>= 0 pushes apart) and ``ft``.  SI units; floats written
with ``repr`` (exact).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from .atomic import write_text

COLUMNS = ("id1", "id2", "overlap", "fnx", "fny", "fnz", "ftx", "fty", "ftz", "fn", "ft")


def contact_table(positions, radii, ids, pair_i, pair_j, pair_force, length: float, width: float) -> np.ndarray:
    """(P, 11) rows of :data:`COLUMNS` for the pairs with a non-zero force; ``length``, ``width``: the periods
    in x and y (m; inf: not periodic, :mod:`chuteflow.geometry`)."""
    pos = np.asarray(positions, dtype=float)
    pf = np.asarray(pair_force, dtype=float)
    on = np.any(pf != 0.0, axis=1)
    i, j, f = np.asarray(pair_i)[on], np.asarray(pair_j)[on], pf[on]
    d = pos[j] - pos[i]
    for c, period in ((0, length), (1, width)):  # the minimum image along each periodic axis (inf: none)
        if period < math.inf:
            d[:, c] -= period * np.round(d[:, c] / period)
    dist = np.linalg.norm(d, axis=1)
    k = d / np.where(dist > 0, dist, 1.0)[:, None]
    fk = np.einsum("ij,ij->i", f, k)
    fn = fk[:, None] * k
    ft = f - fn
    ids = np.asarray(ids)
    return np.column_stack([ids[i], ids[j], np.asarray(radii)[i] + np.asarray(radii)[j] - dist, fn, ft, -fk,
                            np.linalg.norm(ft, axis=1)])


def write_contacts(path: str | os.PathLike, table: np.ndarray, step: int, length: float, width: float,
                   z_top: float, periodic_y: bool = True) -> Path:
    """Write one contact frame (atomically; the boundary flags as :func:`chuteflow.io.dump.boundary`)."""
    from .dump import boundary

    head = ["ITEM: TIMESTEP", str(int(step)), "ITEM: NUMBER OF ENTRIES", str(len(table)),
            "ITEM: BOX BOUNDS " + " ".join(boundary(periodic_y)), f"{0.0!r} {float(length)!r}",
            f"{0.0!r} {float(width)!r}",
            f"{0.0!r} {float(z_top)!r}", "ITEM: ENTRIES " + " ".join(COLUMNS)]
    body = [f"{int(r[0]) + 1} {int(r[1]) + 1} " + " ".join(map(repr, r[2:].tolist())) for r in table]
    return write_text(path, "\n".join(head + body) + "\n")


def read_contacts(path: str | os.PathLike) -> tuple[int, np.ndarray]:
    """(timestep, (P, 11) table) of a contact frame written by :func:`write_contacts` (0-based ids)."""
    lines = Path(path).read_text().splitlines()
    step, n = int(lines[1]), int(lines[3])
    if lines[8].split()[2:] != list(COLUMNS):
        raise ValueError(f"{path}: not a chuteflow contact dump (columns {lines[8]!r})")
    rows = [list(map(float, line.split())) for line in lines[9:9 + n]]
    table = np.array(rows, dtype=float).reshape(n, len(COLUMNS))
    table[:, :2] -= 1.0  # the file's ids are LAMMPS's, from 1
    return step, table
