"""The one place that reads a ``Simulation``: a snapshot of plain numpy arrays for the measurements.

Everything else in ``chuteflow.measure`` works on plain arrays; ``Snapshot.from_simulation(sim)`` gathers
them (copies, synchronous velocities, the base plane's force on each sphere as the engine recorded it,
``sim.base_force``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import wrapped


@dataclass(frozen=True)
class Snapshot:
    """State of one step in SI units; the contact table is the engine's (pairs i < j, force on i)."""

    time: float
    positions: np.ndarray  # (N, 3) m, x and y wrapped into the cell
    velocities: np.ndarray  # (N, 3) m/s, synchronous with positions
    angular_velocities: np.ndarray  # (N, 3) rad/s, synchronous
    radii: np.ndarray  # (N,) m
    masses: np.ndarray  # (N,) kg
    inertia: np.ndarray  # (N,) kg m^2
    frozen: np.ndarray  # (N,) bool
    box: tuple[float, float]  # (L_x, L_y) m: the periods of the minimum image (L_y = inf between side walls)
    pair_i: np.ndarray  # (P,) int
    pair_j: np.ndarray  # (P,) int
    pair_force: np.ndarray  # (P, 3) N, force on i, zero out of contact
    base_force: np.ndarray | None  # (N, 3) N, force of the base plane (None without a flat base)
    contact_force: np.ndarray  # (N, 3) N, the engine's contact force on each sphere (gravity excluded)
    energy: np.ndarray  # (N, 3) J cumulative: gravity work, normal, tangential dissipation
    stored_energy: tuple[float, float]  # J, normal and tangential springs
    base_plane: bool
    #: the base's area (m^2): L_x times the width (with side walls less than the y period)
    area: float | None = None
    #: (2, 3) N, the side walls' total forces (rows y = 0, y = W); None without side walls
    wall_force: np.ndarray | None = None

    @classmethod
    def from_simulation(cls, sim) -> Snapshot:
        """Arrays in the simulation's internal particle order, consistent with its contact table."""
        pl = sim.pairs
        lx, ly = float(sim.params.length), float(sim.params.period_y)
        pos = wrapped(sim.pos, lx, ly)
        vel, omg = sim.synchronous_velocities()
        pf = pl.pair_force.copy()
        base = None
        walls = sim.wall_forces() if sim.side_walls else None
        if sim.base_plane:
            base = np.asarray(sim.base_force, dtype=float).copy()  # recorded by the engine (forces.gather)
        return cls(time=float(sim.time), positions=pos, velocities=vel, angular_velocities=omg,
                   radii=sim.radius.copy(), masses=sim.mass.copy(),
                   inertia=np.asarray(sim.inertia, dtype=float).copy(), frozen=sim.frozen.copy(), box=(lx, ly),
                   pair_i=pl.pair_i.copy(), pair_j=pl.pair_j.copy(), pair_force=pf, base_force=base,
                   contact_force=np.asarray(sim.force, dtype=float).copy(),
                   energy=np.asarray(sim.energy, dtype=float).copy(), stored_energy=sim.stored_energy(),
                   base_plane=bool(sim.base_plane), area=float(sim.params.length * sim.params.width),
                   wall_force=walls)

    def profile_args(self) -> dict:
        """Keyword arguments of ``Profiles.compute``."""
        return dict(positions=self.positions, velocities=self.velocities,
                    angular_velocities=self.angular_velocities, radii=self.radii, masses=self.masses,
                    frozen=self.frozen, box=self.box, pair_i=self.pair_i, pair_j=self.pair_j,
                    pair_force=self.pair_force, base_force=self.base_force, inertia=self.inertia, area=self.area)

    def series_args(self) -> dict:
        """Keyword arguments of ``TimeSeries.record``."""
        return dict(time=self.time, positions=self.positions, velocities=self.velocities,
                    angular_velocities=self.angular_velocities, radii=self.radii, masses=self.masses,
                    frozen=self.frozen, pair_i=self.pair_i, pair_j=self.pair_j, pair_force=self.pair_force,
                    energy=self.energy, stored_energy=self.stored_energy, inertia=self.inertia,
                    contact_force=self.contact_force, wall_force=self.wall_force)
