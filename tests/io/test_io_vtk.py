"""VTU files (meshio) and the PVD series."""

import meshio
import numpy as np
import pytest

from chuteflow.io import SnapshotWriter, add_to_pvd, read_pvd, vtk, write_pvd, write_vtu


def test_vtu_round_trip(tmp_path, make_state):
    st = make_state()
    path = write_vtu(tmp_path / "p.vtu", st)
    mesh = meshio.read(path)
    np.testing.assert_array_equal(mesh.points, st.positions)
    assert mesh.cells[0].type == "vertex" and mesh.cells[0].data.shape == (7, 1)
    d = mesh.point_data
    np.testing.assert_array_equal(d["radius"], st.radii)
    np.testing.assert_array_equal(d["velocity"], st.velocities)
    np.testing.assert_array_equal(d["angular_velocity"], st.angular_velocities)
    np.testing.assert_array_equal(d["orientation"], st.orientations)
    np.testing.assert_array_equal(d["id"], st.ids)
    np.testing.assert_array_equal(d["type"], np.where(st.frozen, 2, 1))


def test_pvd_lists_snapshots_with_times(tmp_path):
    files = [tmp_path / "snapshots" / f"particles.{k}.vtu" for k in range(3)]
    write_pvd(tmp_path / "s.pvd", [(0.2, files[2]), (0.0, files[0]), (0.1, files[1])])
    text = (tmp_path / "s.pvd").read_text()
    assert 'type="Collection"' in text and 'file="snapshots/particles.0.vtu"' in text
    entries = read_pvd(tmp_path / "s.pvd")
    assert [t for t, _ in entries] == [0.0, 0.1, 0.2]
    assert [f for _, f in entries] == [f.resolve() for f in files]
    # a resumed run that rewrites t = 0.1 drops the later entries
    add_to_pvd(tmp_path / "s.pvd", 0.1, files[1])
    assert [t for t, _ in read_pvd(tmp_path / "s.pvd")] == [0.0, 0.1]


def test_snapshot_writer_layout(tmp_path, make_state):
    st = make_state()
    w = SnapshotWriter(tmp_path, 0.01, 0.008)
    w.write(st, 0, 0.0)
    w.write(st, 100, 0.05)
    assert sorted(p.name for p in (tmp_path / "snapshots").iterdir()) == [
        "dump.0000000000.lammpstrj", "dump.0000000100.lammpstrj",
        "particles.0000000000.vtu", "particles.0000000100.vtu"]
    entries = read_pvd(w.pvd_path)
    assert entries == [(0.0, vtk.vtu_path(tmp_path, 0).resolve()),
                       (0.05, vtk.vtu_path(tmp_path, 100).resolve())]
    assert meshio.read(entries[1][1]).points.shape == (7, 3)


def test_vtu_rejects_mismatched_state(tmp_path, make_state):
    st = make_state()
    bad = type(st)(**{**st.__dict__, "radii": st.radii[:3]})
    with pytest.raises(ValueError, match="radius"):
        write_vtu(tmp_path / "p.vtu", bad)
