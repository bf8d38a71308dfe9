"""Atomic netCDF writes keep data, units and descriptions."""

import numpy as np
import pytest
import xarray as xr

from chuteflow.io import read_dataset, write_dataset


def test_round_trip_keeps_attributes(tmp_path):
    z = np.linspace(0, 0.01, 5)
    ds = xr.Dataset(
        {"solids_fraction": ("z", np.linspace(0.6, 0.0, 5), {"units": "1", "description": "volume fraction"}),
         "velocity_x": ("z", np.array([0.0, 0.1, np.nan, 0.3, 0.4]), {"units": "m/s", "note": None})},
        coords={"z": ("z", z, {"units": "m", "description": "bin centre height"})},
        attrs={"diameter": 1e-3, "steady": True, "steady_from": None, "regime": "steady"})
    path = write_dataset(ds, tmp_path / "profiles.nc")
    back = read_dataset(path)
    xr.testing.assert_identical(back.drop_attrs(), ds.drop_attrs())
    assert back["solids_fraction"].attrs == {"units": "1", "description": "volume fraction"}
    assert back["velocity_x"].attrs == {"units": "m/s"}
    assert ds["velocity_x"].attrs["note"] is None  # the caller's dataset is not changed
    assert back["z"].attrs["description"] == "bin centre height"
    assert back.attrs == {"diameter": 1e-3, "steady": 1, "regime": "steady"}  # None left out, bool as int
    # overwrite in place; no temporary file is left
    write_dataset(ds.isel(z=slice(0, 2)), path)
    assert read_dataset(path).sizes["z"] == 2
    assert [p.name for p in tmp_path.iterdir()] == ["profiles.nc"]


def test_failed_write_leaves_old_file(tmp_path):
    path = write_dataset(xr.Dataset({"a": ("t", [1.0, 2.0])}), tmp_path / "ts.nc")
    with pytest.raises(Exception):  # noqa: B017 - whatever h5netcdf raises for an unstorable attribute
        write_dataset(xr.Dataset({"a": ("t", [3.0])}, attrs={"bad": {"nested": 1}}), path)
    assert read_dataset(path)["a"].values.tolist() == [1.0, 2.0]
    assert [p.name for p in tmp_path.iterdir()] == ["ts.nc"]
