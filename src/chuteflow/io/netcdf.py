"""xarray datasets on disk (netCDF4/HDF5 via h5netcdf), written atomically: built in memory, written to a
temporary file in the same directory, then ``os.replace``, so readers see the old file or the new one, never a
partial one, and a full disk is one clear error (HDF5 never meets it) with the old file intact.

Attributes (``units``, ``description``, ...) of the dataset and of each variable are kept.  HDF5 cannot
store ``None`` or ``bool`` attributes: ``None`` ones are left out and ``bool`` ones stored as 0/1.
"""

from __future__ import annotations

import io
import os
from pathlib import Path

import xarray as xr

from .atomic import write_buffer

ENGINE = "h5netcdf"


def _clean(attrs: dict) -> dict:
    return {k: (int(v) if isinstance(v, bool) else v) for k, v in attrs.items() if v is not None}


def write_dataset(ds: xr.Dataset, path: str | os.PathLike) -> Path:
    """Write ``ds`` to ``path`` with h5netcdf, atomically (in memory, then :func:`~.atomic.write_buffer`)."""
    out = ds.copy(deep=False)
    out.attrs = _clean(ds.attrs)
    for name in out.variables:
        out[name].attrs = _clean(ds[name].attrs)
    image = io.BytesIO()
    out.to_netcdf(image, engine=ENGINE)
    return write_buffer(Path(path), image)


def read_dataset(path: str | os.PathLike) -> xr.Dataset:
    """Load a dataset written by :func:`write_dataset` fully into memory (the file is closed again)."""
    return xr.load_dataset(Path(path), engine=ENGINE)
