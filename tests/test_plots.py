"""Figures: PNGs from synthetic datasets and a synthetic run directory (small sizes)."""

import json
from types import SimpleNamespace

import numpy as np
import pytest
import xarray as xr

from chuteflow import plots
from chuteflow.errors import ChuteflowError
from chuteflow.io import SnapshotWriter, write_dataset

D = 1e-3
PNG = b"\x89PNG\r\n\x1a\n"


def spheres(n=40, seed=0):
    rng = np.random.default_rng(seed)
    pos = rng.random((n, 3)) * [8 * D, 6 * D, 5 * D] + [0, 0, D / 2]
    frozen = pos[:, 2] < D
    vel = np.column_stack([pos[:, 2] * 100, rng.normal(size=n) * 0.01, rng.normal(size=n) * 0.01])
    vel[frozen] = 0.0
    q = np.tile([1.0, 0, 0, 0], (n, 1))
    return SimpleNamespace(positions=pos, velocities=vel, angular_velocities=np.zeros((n, 3)),
                           orientations=q, radii=np.full(n, D / 2), frozen=frozen, ids=np.arange(n))


def profiles():
    """The chuteflow.measure layout: dimensions kind (instantaneous, cumulative) and axis (x, y, z)."""
    z = np.arange(0.1, 6, 0.2) * D
    phi = 0.55 + 0.2 * np.cos(2 * np.pi * z / (0.9 * D))
    vel = np.stack([np.stack([z * 100, 0 * z, 0 * z], axis=1)] * 2) * np.array([1.0, 0.95])[:, None, None]
    return xr.Dataset({"velocity": (("kind", "z", "axis"), vel, {"units": "m s-1"}),
                       "solids_fraction": (("kind", "z"), np.stack([phi, 0.98 * phi]), {"units": "1"})},
                      coords={"kind": ["instantaneous", "cumulative"], "z": ("z", z, {"units": "m"}),
                              "axis": ["x", "y", "z"]},
                      attrs={"t_start_s": 0.5, "t_end_s": 1.0})


def timeseries():
    """The chuteflow.measure names; the cumulative dissipations are differenced when no interval_* ones."""
    t = np.linspace(0.01, 1.0, 30)
    w = 1e-5 * (1 - np.exp(-t / 0.2))
    return xr.Dataset({"mean_velocity": ("time", 0.5 * (1 - np.exp(-t / 0.2))),
                       "kinetic_translational": ("time", w), "kinetic_rotational": ("time", 0.1 * w),
                       "interval_gravity_work": ("time", w), "interval_residual": ("time", 0.01 * w),
                       "dissipation_normal": ("time", np.cumsum(0.6 * w)),
                       "dissipation_tangential": ("time", np.cumsum(0.4 * w))},
                      coords={"time": ("time", t, {"units": "s"})})


def test_profile_layouts_agree():
    flat = xr.Dataset({"velocity_x": ("z", [1.0, 2.0]), "velocity_x_mean": ("z", [3.0, 4.0])},
                      coords={"z": [0.0, 1.0]})
    assert [v.tolist() for v in plots._profile_pair(flat, "velocity_x")] == [[1.0, 2.0], [3.0, 4.0]]
    inst, mean = plots._profile_pair(profiles(), "velocity_x")
    np.testing.assert_allclose(mean, 0.95 * inst)
    assert plots._profile_pair(profiles(), "temperature") == (None, None)


def is_png(path):
    return path.is_file() and path.stat().st_size > 1000 and path.read_bytes()[:8] == PNG


def test_render_spheres_paints_far_to_near():
    # two overlapping discs: the one drawn last covers the overlap
    img = plots.render_spheres(np.array([1.0, 1.5]), np.array([1.0, 1.0]), np.array([0.6, 0.6]),
                               np.array([[1.0, 0, 0], [0, 0, 1.0]]), (0, 3, 0, 2), scale=20)
    assert img.shape == (40, 60, 3)
    mid = img[20, 25]  # x = 1.25, inside both
    assert mid[2] > mid[0]
    assert np.allclose(img[0, 0], 1.0)  # background


def test_missing_optional_variables(tmp_path):
    # instantaneous velocity only, no attributes, no snapshot
    prof = xr.Dataset({"velocity_x": ("z", [0.0, 0.1, 0.2])}, coords={"z": [0.5 * D, 1.5 * D, 2.5 * D]})
    assert is_png(plots.plot_figure1(prof, None, tmp_path / "a.png", dpi=40))
    # no profile variable at all, snapshot without a box
    empty = xr.Dataset(coords={"z": [0.0, D]})
    assert is_png(plots.plot_figure1(empty, spheres(12), tmp_path / "b.png", dpi=40))
    ts = xr.Dataset({"mean_velocity": ("time", [0.1, 0.2])}, coords={"time": [0.5, 1.0]})
    assert is_png(plots.plot_timeseries(ts, tmp_path / "c.png", dpi=40))


def test_plot_run_redraws_from_files(tmp_path):
    summary = {"steady_from": 0.4, "config": {"particles": {"diameter": D}}}
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    write_dataset(profiles(), tmp_path / "profiles.nc")
    write_dataset(timeseries(), tmp_path / "timeseries.nc")
    w = SnapshotWriter(tmp_path, 8 * D, 6 * D, vtu=False)
    w.write(spheres(20, seed=1), 10, 0.5)
    w.write(spheres(20, seed=2), 20, 1.0)
    written = plots.plot_run(tmp_path, dpi=50)  # the latest dump (step 20) is drawn
    assert [p.name for p in written] == [plots.FIG1, plots.TIMESERIES]
    assert plots._from_summary(tmp_path / "summary.json") == (0.4, D)
    assert all(is_png(p) for p in written)


def test_plot_run_without_files(tmp_path):
    with pytest.raises(ChuteflowError, match="nothing|no profiles"):
        plots.plot_run(tmp_path)
    with pytest.raises(ChuteflowError, match="no such run directory"):
        plots.plot_run(tmp_path / "missing")
