"""xarray datasets on disk (netCDF4/HDF5 via h5netcdf), written atomically: a temporary file in the same
directory, then ``os.replace``, so readers see the old file or the new one, never a partial one.

Attributes (``units``, ``description``, ...) of the dataset and of each variable are kept.  HDF5 cannot
store ``None`` or ``bool`` attributes: ``None`` ones are left out and ``bool`` ones stored as 0/1.
"""

from __future__ import annotations

import os
from pathlib import Path

import xarray as xr

from .atomic import atomic_path

ENGINE = "h5netcdf"


def _clean(attrs: dict) -> dict:
    return {k: (int(v) if isinstance(v, bool) else v) for k, v in attrs.items() if v is not None}


def write_dataset(ds: xr.Dataset, path: str | os.PathLike) -> Path:
    """Write ``ds`` to ``path`` with h5netcdf, atomically (temp file in the same folder, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    out = ds.copy(deep=False)
    out.attrs = _clean(ds.attrs)
    for name in out.variables:
        out[name].attrs = _clean(ds[name].attrs)
    with atomic_path(path) as tmp:
        out.to_netcdf(tmp, engine=ENGINE)
    return path


def read_dataset(path: str | os.PathLike) -> xr.Dataset:
    """Load a dataset written by :func:`write_dataset` fully into memory (the file is closed again)."""
    return xr.load_dataset(Path(path), engine=ENGINE)
