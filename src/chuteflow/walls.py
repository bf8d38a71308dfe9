"""The wall table: every flat wall of the cell as a contact partner, the base plane first, then the side walls.

A wall is a plane at rest normal to a coordinate axis (LAMMPS ``fix wall/gran``'s ``xplane``/``yplane``/``zplane``,
which meets the spheres with the same laws as the pairs); each has a species (the base's, B, for the plane; B + 1
for the side walls: ``config.Resolved.mix``), a history per sphere and the force it puts on each sphere at the kept
steps.  The contact itself is ``forces.gather``'s (its docstring gives the geometry); this module holds the table,
moves it with the spheres, and maps it onto the checkpoint's arrays.

Rows: 0 the plane z = 0 (k = -z), then with ``[walls] kind = "flat"`` 1 the wall y = 0 (k = -y) and 2 the wall
y = W (k = +y).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import Resolved
from .state import Walls

#: the checkpoint's names for the table's arrays (format 2, unchanged since before the table): the plane's
#: history and force, and with side walls their histories and forces (N, 6: y = 0, then y = W)
PLANE_ARRAYS = ("base_hist", "base_force")
SIDE_ARRAYS = ("wall_lo", "wall_hi", "wall_force")


@dataclass
class WallTable:
    axis: np.ndarray  # (W,) int64
    side: np.ndarray  # (W,) float64, -1 or +1
    at: np.ndarray  # (W,) m
    column: np.ndarray  # (W,) int64 species
    hist: np.ndarray  # (W, N, H)
    force: np.ndarray  # (W, N, 3) N, at the kept steps

    @classmethod
    def of(cls, p: Resolved, n: int, history: int) -> WallTable:
        """The walls of a cell with ``n`` spheres and contact histories of width ``history``, all apart."""
        base = p.base_species  # the side walls' species is the next
        rows = [(2, -1.0, 0.0, base)]
        if p.walls is not None:
            rows += [(1, -1.0, 0.0, base + 1), (1, 1.0, float(p.width), base + 1)]
        axis, side, at, column = zip(*rows, strict=True)
        w = len(rows)
        return cls(np.array(axis, dtype=np.int64), np.array(side), np.array(at), np.array(column, dtype=np.int64),
                   np.zeros((w, n, history)), np.zeros((w, n, 3)))

    @property
    def count(self) -> int:
        return int(self.axis.shape[0])

    def kernel(self) -> Walls:
        """The kernels' view (shares memory): histories as rows w N + a of one (W N, H) array."""
        w, n, h = self.hist.shape
        normal = np.zeros((w, 3))
        normal[np.arange(w), self.axis] = self.side
        return Walls(self.axis, self.side, self.at, normal, self.column, self.hist.reshape(w * n, h), self.force)

    def permute(self, perm: np.ndarray) -> None:
        """Follow a re-ordering of the spheres (new sphere k is old ``perm[k]``)."""
        self.hist = np.ascontiguousarray(self.hist[:, perm])
        self.force = np.ascontiguousarray(self.force[:, perm])

    def overlaps(self, pos: np.ndarray, radius: np.ndarray, frozen: np.ndarray) -> np.ndarray:
        """(W, N) bool: which free spheres touch which wall (``gather``'s test, alpha > 0)."""
        sd = self.side[:, None]
        return ((sd * pos[:, self.axis].T + radius) - sd * self.at[:, None] > 0.0) & ~frozen

    def saved(self) -> dict[str, np.ndarray]:
        """The checkpoint's arrays (:data:`PLANE_ARRAYS`, and :data:`SIDE_ARRAYS` with side walls)."""
        out = {"base_hist": self.hist[0], "base_force": self.force[0]}
        if self.count > 1:
            out.update(wall_lo=self.hist[1], wall_hi=self.hist[2],
                       wall_force=np.concatenate([self.force[1], self.force[2]], axis=1))
        return out

    def load(self, arrays: dict[str, np.ndarray]) -> None:
        """Take a checkpoint's arrays (those it has: ``base_force`` may be missing, see ``Simulation.restore``)."""
        if "base_hist" in arrays:
            self.hist[0] = arrays["base_hist"]
        if "base_force" in arrays:
            self.force[0] = arrays["base_force"]
        if self.count > 1:
            self.hist[1] = arrays["wall_lo"]
            self.hist[2] = arrays["wall_hi"]
            f = np.asarray(arrays["wall_force"])
            self.force[1] = f[:, :3]
            self.force[2] = f[:, 3:]

    def side_forces(self) -> np.ndarray:
        """(2, 3) N: the total force of each side wall on the spheres (rows y = 0, y = W); zero without them."""
        if self.count == 1:
            return np.zeros((2, 3))
        return self.force[1:].sum(axis=1)
