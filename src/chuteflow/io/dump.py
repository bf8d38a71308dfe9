"""LAMMPS text dumps of the particle state, the format OVITO (and LAMMPS ``read_dump``) opens.

One frame::

    ITEM: TIME
    0.25
    ITEM: TIMESTEP
    12500
    ITEM: NUMBER OF ATOMS
    1250
    ITEM: BOX BOUNDS pp pp fm
    0 0.01
    0 0.01
    0 0.0123
    ITEM: ATOMS id type radius x y z ix iy iz vx vy vz omegax omegay omegaz quatw quati quatj quatk
    ...

``ITEM: TIME`` (simulated time, s) is written first, as LAMMPS does with ``dump_modify time yes``.  x and y
are periodic (``pp``; between side walls y is ``ff``, fixed and not periodic: :func:`boundary`), z is free
(``f`` fixed lower bound at ``min(0, min(z - r))``, ``m`` upper bound shrink-wrapped to the top of the
highest sphere).  ``ix iy iz`` are the periodic image flags (as LAMMPS writes them), so OVITO's "unwrap
trajectories" follows a sphere across the periodic cell (one crosses it ~40 times between default
snapshots).  ``type`` is 1 for free spheres and 2 for frozen ones; with several materials a ``material``
column gives each sphere's (its index in ``particles.materials``' order of first mention; the base's,
the number of materials, for a frozen sphere).
Rows are sorted by id; floats are printed with ``repr`` (shortest exact form) so reading a dump back is
exact.  SI units.

Atom ids start at 1, as LAMMPS numbers atoms: the file's ``id`` is a sphere's id + 1 (chuteflow's own ids,
``Simulation.ids``, start at 0), and :func:`read_dump` gives the 0-based ids back (:attr:`DumpFrame.ids`, the
``id`` column), so a round trip keeps them.  Dumps written before this change hold the 0-based ids
themselves; the reader tells them apart frame by frame by the smallest id: a frame whose smallest id is 0 is
such an old one and is read as it is (a new frame has no id below 1).  A run's spheres are numbered 0 .. N-1,
so every old frame of a run holds id 0; only an old dump of a hand-made state whose ids left out 0 (a
:class:`ParticleState` built by hand and given to :func:`write_dump`) would read one too low.

Layout chosen for runs: one file per snapshot, ``snapshots/dump.<step, 10 digits>.lammpstrj``
(:func:`dump_path`); OVITO opens the series through the wildcard ``dump.*.lammpstrj``.  A file is written
to a temporary name and renamed, so a crash never leaves half a frame.  ``append=True`` adds a frame to an
existing multi-frame file instead (OVITO reads that too); :func:`read_dump` reads both.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Protocol

import numpy as np

from .atomic import append_text, write_error, write_text

COLUMNS = ("id", "type", "radius", "x", "y", "z", "ix", "iy", "iz", "vx", "vy", "vz", "omegax", "omegay",
           "omegaz", "quatw", "quati", "quatj", "quatk")
#: optional per-atom columns (``output.dump_columns`` name -> the state attribute that holds them and their dump
#: columns), named as LAMMPS dumps them (OVITO maps ``fx`` to Force, ``tqx`` to Torque): the summed contact force
#: (N; gravity excluded), its torque (N m) and the coordination number (touching partners, the base plane
#: counting as one), from :meth:`Simulation.contact_state`; the one list (dump, VTU, runner)
EXTRA_COLUMNS = {"force": ("forces", ("fx", "fy", "fz")), "torque": ("torques", ("tqx", "tqy", "tqz")),
                 "coordination": ("coordination", ("coordination",)),
                 # not an output.dump_columns choice: written whenever the spheres are of several materials
                 "material": ("materials", ("material",))}
BOUNDARY = ("pp", "pp", "fm")


def boundary(periodic_y: bool = True) -> tuple[str, str, str]:
    """LAMMPS's boundary flags of the cell: x periodic, y periodic or (between side walls) fixed, z free
    with its top shrink-wrapped (LAMMPS ``boundary`` command)."""
    return BOUNDARY if periodic_y else ("pp", "ff", "fm")
FREE, FROZEN = 1, 2
SNAPSHOT_DIR = "snapshots"
_NAME = re.compile(r"dump\.(\d+)\.lammpstrj$")
_INT_COLUMNS = ("id", "type", "ix", "iy", "iz", "coordination", "material")


class ParticleState(Protocol):
    """What the writers read: :class:`chuteflow.simulation.StateView` has all of it (SI units)."""

    positions: np.ndarray  # (N, 3) m, wrapped into the cell
    velocities: np.ndarray  # (N, 3) m/s
    angular_velocities: np.ndarray  # (N, 3) rad/s
    orientations: np.ndarray  # (N, 4) unit quaternion (w, i, j, k)
    radii: np.ndarray  # (N,) m
    frozen: np.ndarray  # (N,) bool
    ids: np.ndarray  # (N,) int
    images: np.ndarray | None  # (N, 3) int periodic images (None: all zero)
    # optional (None: not written): forces (N, 3) N, torques (N, 3) N m, coordination (N,) int


@dataclass
class DumpFrame:
    """One frame of a dump: header values and the per-atom columns by name, in the file's row order."""

    timestep: int
    bounds: np.ndarray  # (3, 2) lo, hi per axis (m)
    boundary: tuple[str, str, str]
    columns: dict[str, np.ndarray] = field(default_factory=dict)
    time: float | None = None

    def _vec(self, *names: str) -> np.ndarray:
        return np.stack([self.columns[n] for n in names], axis=1)

    @property
    def n_atoms(self) -> int:
        return int(self.columns["id"].shape[0]) if "id" in self.columns else 0

    @property
    def ids(self) -> np.ndarray:
        """The spheres' 0-based ids (the file's ids start at 1, as LAMMPS's)."""
        return self.columns["id"]

    @property
    def types(self) -> np.ndarray:
        return self.columns["type"]

    @property
    def frozen(self) -> np.ndarray:
        return self.columns["type"] == FROZEN

    @property
    def radii(self) -> np.ndarray:
        return self.columns["radius"]

    @property
    def positions(self) -> np.ndarray:
        return self._vec("x", "y", "z")

    @property
    def images(self) -> np.ndarray:
        """(N, 3) int periodic image flags (zeros for a dump written without them)."""
        if "ix" not in self.columns:
            return np.zeros((self.n_atoms, 3), dtype=np.int64)
        return self._vec("ix", "iy", "iz")

    @property
    def unwrapped_positions(self) -> np.ndarray:
        return self.positions + self.images * np.array([self.length, self.width, 0.0])

    @property
    def velocities(self) -> np.ndarray:
        return self._vec("vx", "vy", "vz")

    @property
    def angular_velocities(self) -> np.ndarray:
        return self._vec("omegax", "omegay", "omegaz")

    @property
    def orientations(self) -> np.ndarray:
        return self._vec("quatw", "quati", "quatj", "quatk")

    @property
    def forces(self) -> np.ndarray:
        return self._vec("fx", "fy", "fz")

    @property
    def torques(self) -> np.ndarray:
        return self._vec("tqx", "tqy", "tqz")

    @property
    def coordination(self) -> np.ndarray:
        return self.columns["coordination"]

    @property
    def length(self) -> float:
        return float(self.bounds[0, 1] - self.bounds[0, 0])

    @property
    def width(self) -> float:
        return float(self.bounds[1, 1] - self.bounds[1, 0])


def dump_path(run_dir: str | os.PathLike, step: int) -> Path:
    """``run_dir/snapshots/dump.<step:010d>.lammpstrj``: where a run keeps the snapshot of ``step``."""
    return Path(run_dir) / SNAPSHOT_DIR / f"dump.{int(step):010d}.lammpstrj"


def list_dumps(run_dir: str | os.PathLike) -> list[Path]:
    """Snapshot dumps of a run (in ``run_dir/snapshots`` or ``run_dir``), in step order."""
    run_dir = Path(run_dir)
    found = {}
    for folder in (run_dir, run_dir / SNAPSHOT_DIR):
        if folder.is_dir():
            for p in folder.iterdir():
                m = _NAME.match(p.name)
                if m and p.is_file():
                    found[int(m.group(1))] = p
    return [found[k] for k in sorted(found)]


def dump_step(path: str | os.PathLike) -> int:
    """The step of a run's snapshot dump from its name (:func:`dump_path`)."""
    m = _NAME.match(Path(path).name)
    if m is None:
        raise ValueError(f"{str(path)!r}: not a snapshot dump's name (dump.<step>.lammpstrj)")
    return int(m.group(1))


def latest_dump(run_dir: str | os.PathLike) -> Path | None:
    """The dump of the highest step in a run directory, or None."""
    dumps = list_dumps(run_dir)
    return dumps[-1] if dumps else None


def _extras(state: ParticleState, n: int) -> tuple[list[str], list[np.ndarray]]:
    """The optional columns ``state`` carries (:data:`EXTRA_COLUMNS`), names and (N, k) arrays."""
    names, arrays = [], []
    for attr, cols in EXTRA_COLUMNS.values():
        value = getattr(state, attr, None)
        if value is not None:
            names += list(cols)
            arrays.append(np.asarray(value).reshape(n, len(cols)))
    return names, arrays


def format_frame(state: ParticleState, step: int, length: float, width: float,
                 time: float | None = None, periodic_y: bool = True) -> str:
    """The text of one dump frame of ``state`` in the cell ``[0, length) x [0, width)`` (m; y not periodic
    between side walls, ``periodic_y`` false), with the optional columns the state carries (``forces``,
    ``torques``, ``coordination``) after the standard ones."""
    pos = np.asarray(state.positions, dtype=float)
    n = pos.shape[0]
    rad = np.asarray(state.radii, dtype=float)
    ids = np.asarray(state.ids, dtype=np.int64)
    types = np.where(np.asarray(state.frozen, dtype=bool), FROZEN, FREE)
    floats = np.column_stack([rad, pos, np.asarray(state.velocities, dtype=float),
                              np.asarray(state.angular_velocities, dtype=float),
                              np.asarray(state.orientations, dtype=float)])
    if floats.shape != (n, 14):
        raise ValueError(f"state arrays do not fit {n} particles: per-atom table has shape {floats.shape}")
    extra_names, extra_arrays = _extras(state, n)
    order = np.argsort(ids, kind="stable")
    zlo = min(0.0, float(np.min(pos[:, 2] - rad))) if n else 0.0
    zhi = float(np.max(pos[:, 2] + rad)) if n else 0.0
    zhi = max(zhi, zlo)
    head = []
    if time is not None:
        head += ["ITEM: TIME", repr(float(time))]
    head += ["ITEM: TIMESTEP", str(int(step)), "ITEM: NUMBER OF ATOMS", str(n),
             "ITEM: BOX BOUNDS " + " ".join(boundary(periodic_y)),
             f"{0.0!r} {float(length)!r}", f"{0.0!r} {float(width)!r}", f"{zlo!r} {zhi!r}",
             "ITEM: ATOMS " + " ".join(COLUMNS + tuple(extra_names))]
    img = getattr(state, "images", None)
    img = np.zeros((n, 3), dtype=np.int64) if img is None else np.asarray(img, dtype=np.int64).reshape(n, 3)
    rows = zip((ids[order] + 1).tolist(), types[order].tolist(), floats[order].tolist(), img[order].tolist(),
               strict=True)  # ids from 1, as LAMMPS
    body = [f"{i} {t} " + " ".join(map(repr, row[:4])) + f" {im[0]} {im[1]} {im[2]} " + " ".join(map(repr, row[4:]))
            for i, t, row, im in rows]
    if extra_names:
        cols = []
        for a in extra_arrays:
            a = a[order]
            cols.append([" ".join(str(int(v)) for v in r) if a.dtype.kind in "iu" else " ".join(map(repr, r))
                         for r in a.tolist()])
        body = [b + " " + " ".join(parts) for b, *parts in zip(body, *cols, strict=True)]
    return "\n".join(head + body) + "\n"


def write_dump(path: str | os.PathLike, state: ParticleState, step: int, length: float, width: float, *,
               time: float | None = None, append: bool = False, periodic_y: bool = True) -> Path:
    """Write one frame of ``state`` to ``path`` (atomically replaced; or appended with ``append=True``)."""
    path = Path(path)
    text = format_frame(state, step, length, width, time, periodic_y)
    if append:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise write_error(path, exc) from None
        append_text(path, text)
        return path
    return write_text(path, text)


def _zero_based(ids: np.ndarray) -> np.ndarray:
    """The 0-based ids of a frame's ``id`` column: the file's ids - 1 (LAMMPS's, from 1), unless the frame's
    smallest id is 0 (a dump of an older chuteflow, which wrote the 0-based ids)."""
    if ids.size and ids.min() > 0:
        return ids - 1
    return ids


def read_dump(path: str | os.PathLike) -> list[DumpFrame]:
    """Parse every frame of a LAMMPS text dump (any columns; ``id`` and ``type`` as int, others float).

    ``id`` comes back 0-based, as chuteflow numbers spheres: the file's ids start at 1 (LAMMPS's), or at 0 in a
    dump of an older chuteflow (see the module's notes)."""
    lines = Path(path).read_text().splitlines()
    frames: list[DumpFrame] = []
    i, n_lines = 0, len(lines)
    time: float | None = None
    cur: dict = {}

    def bad(msg: str) -> ValueError:
        return ValueError(f"{path}: line {i + 1}: {msg}")

    while i < n_lines:
        line = lines[i].strip()
        if not line:
            i += 1
            continue
        if not line.startswith("ITEM:"):
            raise bad(f"expected an 'ITEM:' line, found {line[:60]!r}")
        item = line[5:].strip()
        if item == "TIME":
            time = float(lines[i + 1])
            i += 2
        elif item == "UNITS":
            i += 2
        elif item == "TIMESTEP":
            cur = {"timestep": int(lines[i + 1]), "time": time}
            time = None
            i += 2
        elif item == "NUMBER OF ATOMS":
            cur["n"] = int(lines[i + 1])
            i += 2
        elif item.startswith("BOX BOUNDS"):
            words = item.split()[2:]
            flags = tuple(w for w in words if w not in ("xy", "xz", "yz"))
            if len(flags) != 3:
                raise bad(f"BOX BOUNDS needs three boundary flags, found {words}")
            cur["boundary"] = flags
            cur["bounds"] = np.array([[float(v) for v in lines[i + 1 + a].split()[:2]] for a in range(3)])
            i += 4
        elif item.startswith("ATOMS"):
            if "n" not in cur or "timestep" not in cur:
                raise bad("ATOMS before TIMESTEP and NUMBER OF ATOMS")
            names = item.split()[1:]
            n = cur["n"]
            rows = lines[i + 1: i + 1 + n]
            if len(rows) != n:
                raise bad(f"frame of timestep {cur['timestep']} has {len(rows)} atom lines, expected {n}")
            table = np.array([r.split() for r in rows], dtype=object).reshape(n, len(names))
            cols = {}
            for c, name in enumerate(names):
                cols[name] = table[:, c].astype(np.int64 if name in _INT_COLUMNS else float)
            if "id" in cols:
                cols["id"] = _zero_based(cols["id"])
            frames.append(DumpFrame(cur["timestep"], cur.get("bounds", np.zeros((3, 2))),
                                    cur.get("boundary", ("pp", "pp", "pp")), cols, cur["time"]))
            cur = {}
            i += 1 + n
        else:
            raise bad(f"unknown item {item!r}")
    return frames


def read_dump_frame(path: str | os.PathLike, index: int = -1) -> DumpFrame:
    """One frame of a dump file (the last by default)."""
    frames = read_dump(path)
    if not frames:
        raise ValueError(f"{path}: no frame in the file")
    return frames[index]
