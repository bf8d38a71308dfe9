"""Output files of a run: LAMMPS dumps (OVITO), VTU + PVD (ParaView), netCDF datasets (xarray)."""

from .dump import DumpFrame, dump_path, latest_dump, list_dumps, read_dump, read_dump_frame, write_dump
from .netcdf import read_dataset, write_dataset
from .snapshots import SnapshotWriter
from .vtk import add_to_pvd, read_pvd, vtu_path, write_pvd, write_vtu

__all__ = ["DumpFrame", "SnapshotWriter", "add_to_pvd", "dump_path", "latest_dump", "list_dumps",
           "read_dataset", "read_dump", "read_dump_frame", "read_pvd", "vtu_path", "write_dataset",
           "write_dump", "write_pvd", "write_vtu"]
