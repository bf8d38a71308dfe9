"""VTU particle files (written by meshio) and the PVD series file that ParaView opens as a time series.

Each VTU holds the sphere centres as points (one ``vertex`` cell each) with point data ``radius`` (m),
``velocity`` (m/s, 3), ``angular_velocity`` (rad/s, 3), ``orientation`` (quaternion w, i, j, k), ``id`` and
``type`` (1 free, 2 frozen), where the state carries them (``output.dump_columns``) ``force`` (N, 3),
``torque`` (N m, 3) and ``coordination``, and with several materials ``material``.  In ParaView: open
``particles.pvd``, representation *Point Gaussian*, scale by ``radius`` (or the *Glyph* filter with sphere
glyphs scaled by ``radius``).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

import meshio
import numpy as np

from .atomic import atomic_path, write_bytes
from .dump import EXTRA_COLUMNS, FREE, FROZEN, SNAPSHOT_DIR, ParticleState

PVD_NAME = "particles.pvd"


def vtu_path(run_dir: str | os.PathLike, step: int) -> Path:
    """``run_dir/snapshots/particles.<step:010d>.vtu``: where a run keeps the VTU of ``step``."""
    return Path(run_dir) / SNAPSHOT_DIR / f"particles.{int(step):010d}.vtu"


def particle_mesh(state: ParticleState) -> meshio.Mesh:
    """The meshio mesh of a particle state: points, vertex cells and the per-particle point data."""
    pos = np.ascontiguousarray(state.positions, dtype=float)
    n = pos.shape[0]
    data = {
        "radius": np.asarray(state.radii, dtype=float),
        "velocity": np.asarray(state.velocities, dtype=float),
        "angular_velocity": np.asarray(state.angular_velocities, dtype=float),
        "orientation": np.asarray(state.orientations, dtype=float),
        "id": np.asarray(state.ids, dtype=np.int64),
        "type": np.where(np.asarray(state.frozen, dtype=bool), FROZEN, FREE).astype(np.int32),
    }
    for name, (attr, _) in EXTRA_COLUMNS.items():
        value = getattr(state, attr, None)
        if value is not None:
            data[name] = np.asarray(value)
    for name, arr in data.items():
        if arr.shape[0] != n:
            raise ValueError(f"state.{name}: {arr.shape[0]} values for {n} particles")
    return meshio.Mesh(pos, [("vertex", np.arange(n, dtype=np.int64).reshape(-1, 1))], point_data=data)


def write_vtu(path: str | os.PathLike, state: ParticleState) -> Path:
    """Write ``state`` as a VTU file at ``path`` (binary, zlib-compressed; atomically replaced).

    meshio writes only to a path (not to memory): it writes the temporary file of :func:`atomic_path`, which
    removes it and turns a full disk or any other OSError into one clear error, the previous file intact.
    """
    path = Path(path)
    mesh = particle_mesh(state)  # a bad state is refused before anything is written
    with atomic_path(path) as tmp:
        meshio.write(tmp, mesh, file_format="vtu")
    return path


def write_pvd(path: str | os.PathLike, entries: Sequence[tuple[float, str | os.PathLike]]) -> Path:
    """Write a PVD collection listing ``(time in s, VTU file)`` entries; files are stored relative to it."""
    path = Path(path)
    root = ET.Element("VTKFile", type="Collection", version="0.1", byte_order="LittleEndian")
    coll = ET.SubElement(root, "Collection")
    for t, f in sorted(entries, key=lambda e: float(e[0])):
        f = Path(f)
        rel = os.path.relpath(f, path.parent) if f.is_absolute() else str(f)
        ET.SubElement(coll, "DataSet", timestep=repr(float(t)), group="", part="0",
                      file=Path(rel).as_posix())
    ET.indent(root)
    # built in memory and written by write_bytes: the XML is small, and one code path handles a full disk
    return write_bytes(path, ET.tostring(root, encoding="utf-8", xml_declaration=True))


def read_pvd(path: str | os.PathLike) -> list[tuple[float, Path]]:
    """The ``(time in s, absolute VTU path)`` entries of a PVD collection, in the file's order."""
    path = Path(path)
    root = ET.parse(path).getroot()
    return [(float(ds.get("timestep", "0")), (path.parent / ds.get("file", "")).resolve())
            for ds in root.iter("DataSet")]


def add_to_pvd(path: str | os.PathLike, time: float, vtu_file: str | os.PathLike) -> Path:
    """Add ``vtu_file`` at ``time`` to the PVD at ``path`` (created if missing).

    Entries at or after ``time`` are dropped first, so a resumed run replaces the frames it rewrites.
    """
    path = Path(path)
    entries = [(t, f) for t, f in read_pvd(path) if t < time] if path.exists() else []
    entries.append((float(time), Path(vtu_file).resolve()))
    return write_pvd(path, entries)
