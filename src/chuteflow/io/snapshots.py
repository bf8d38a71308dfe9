"""Particle snapshots of a run: a LAMMPS dump and a VTU per snapshot, and the PVD series over them.

Layout in the run directory::

    snapshots/dump.<step>.lammpstrj     (OVITO: open dump.*.lammpstrj)
    snapshots/particles.<step>.vtu
    particles.pvd                       (ParaView: the VTU series with their times)
"""

from __future__ import annotations

import os
from pathlib import Path

from .dump import ParticleState, dump_path, write_dump
from .vtk import PVD_NAME, add_to_pvd, vtu_path, write_vtu


class SnapshotWriter:
    """Writes the snapshots of one run into ``run_dir`` (cell ``length`` x ``width`` in m)."""

    def __init__(self, run_dir: str | os.PathLike, length: float, width: float, *, dump: bool = True,
                 vtu: bool = True):
        self.run_dir = Path(run_dir)
        self.length = float(length)
        self.width = float(width)
        self.dump = dump
        self.vtu = vtu

    @property
    def pvd_path(self) -> Path:
        return self.run_dir / PVD_NAME

    def write(self, state: ParticleState, step: int, time: float) -> list[Path]:
        """Write the snapshot of ``state`` at ``step`` / ``time`` (s); returns the files written."""
        out: list[Path] = []
        if self.dump:
            out.append(write_dump(dump_path(self.run_dir, step), state, step, self.length, self.width,
                                  time=time))
        if self.vtu:
            out.append(write_vtu(vtu_path(self.run_dir, step), state))
            out.append(add_to_pvd(self.pvd_path, time, out[-1]))
        return out
