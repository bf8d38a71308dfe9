"""Particle snapshots of a run: a LAMMPS dump and a VTU per snapshot, and the PVD series over them.

Layout in the run directory::

    snapshots/dump.<step>.lammpstrj     (OVITO: open dump.*.lammpstrj)
    snapshots/particles.<step>.vtu
    snapshots/contacts.<step>.lammpstrj (output.contact_dump: the touching pairs, OVITO reads them as bonds)
    particles.pvd                       (ParaView: the VTU series with their times)
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .contacts_dump import write_contacts
from .dump import SNAPSHOT_DIR, ParticleState, dump_path, write_dump
from .vtk import PVD_NAME, add_to_pvd, vtu_path, write_vtu


class SnapshotWriter:
    """Writes the snapshots of one run into ``run_dir`` (cell ``length`` x ``width`` in m; y periodic unless
    side walls bound it, ``periodic_y`` false)."""

    def __init__(self, run_dir: str | os.PathLike, length: float, width: float, *, dump: bool = True,
                 vtu: bool = True, periodic_y: bool = True):
        self.run_dir = Path(run_dir)
        self.periodic_y = periodic_y
        self.length = float(length)
        self.width = float(width)
        self.dump = dump
        self.vtu = vtu

    @property
    def pvd_path(self) -> Path:
        return self.run_dir / PVD_NAME

    def contacts_path(self, step: int) -> Path:
        return self.run_dir / SNAPSHOT_DIR / f"contacts.{int(step):010d}.lammpstrj"

    def write(self, state: ParticleState, step: int, time: float, contacts: np.ndarray | None = None) -> list[Path]:
        """Write the snapshot of ``state`` at ``step`` / ``time`` (s), and the contact table ``contacts``
        (:func:`chuteflow.io.contacts_dump.contact_table`) where given; returns the files written."""
        out: list[Path] = []
        if contacts is not None:
            pos, rad = np.asarray(state.positions), np.asarray(state.radii)
            top = float((pos[:, 2] + rad).max()) if len(rad) else 0.0
            self.contacts_path(step).parent.mkdir(parents=True, exist_ok=True)
            out.append(write_contacts(self.contacts_path(step), contacts, step, self.length, self.width, top,
                                      self.periodic_y))
        if self.dump:
            out.append(write_dump(dump_path(self.run_dir, step), state, step, self.length, self.width,
                                  time=time, periodic_y=self.periodic_y))
        if self.vtu:
            out.append(write_vtu(vtu_path(self.run_dir, step), state))
            out.append(add_to_pvd(self.pvd_path, time, out[-1]))
        return out
