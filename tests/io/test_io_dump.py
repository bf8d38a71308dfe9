"""LAMMPS dump writer and reader: exact round trip, multi-frame files, OVITO reads them."""

import tempfile
from pathlib import Path

import numpy as np
import pytest

from chuteflow.io import dump


def test_round_trip_is_exact(tmp_path, make_state):
    st = make_state()
    path = dump.write_dump(tmp_path / "a.lammpstrj", st, step=1234, length=0.01, width=0.008, time=0.0625)
    text = path.read_text().splitlines()
    assert text[2:4] == ["ITEM: TIMESTEP", "1234"]
    assert text[4:6] == ["ITEM: NUMBER OF ATOMS", "7"]
    assert text[6] == "ITEM: BOX BOUNDS pp pp fm"
    assert text[10] == ("ITEM: ATOMS id type radius x y z ix iy iz vx vy vz omegax omegay omegaz "
                        "quatw quati quatj quatk")
    (fr,) = dump.read_dump(path)
    assert fr.timestep == 1234 and fr.time == 0.0625 and fr.n_atoms == 7
    assert fr.boundary == ("pp", "pp", "fm")
    assert fr.length == 0.01 and fr.width == 0.008
    assert fr.bounds[2, 0] == 0.0 and fr.bounds[2, 1] == pytest.approx(np.max(st.positions[:, 2] + st.radii))
    order = np.argsort(st.ids)
    np.testing.assert_array_equal(fr.ids, st.ids[order])  # rows sorted by id, 0-based again
    assert [int(x.split()[0]) for x in text[11:]] == (st.ids[order] + 1).tolist()  # the file's: from 1, as LAMMPS
    np.testing.assert_array_equal(fr.types, np.where(st.frozen, 2, 1)[order])
    np.testing.assert_array_equal(fr.frozen, st.frozen[order])
    for got, want in ((fr.positions, st.positions), (fr.velocities, st.velocities),
                      (fr.angular_velocities, st.angular_velocities), (fr.orientations, st.orientations),
                      (fr.radii, st.radii), (fr.images, st.images)):
        np.testing.assert_array_equal(got, want[order])  # bit-exact
    assert fr.images.dtype == np.int64 and np.abs(fr.images[:, :2]).max() > 0


def test_image_flags_unwrap_a_flowing_bed():
    """A sphere's unwrapped trajectory is its wrapped position plus image x cell (what OVITO unwraps)."""
    from chuteflow import Config, Simulation

    sim = Simulation(Config.from_dict({"particles": {"per_area": 2.0}, "chute": {"length": 0.005, "width": 0.005},
                                       "init": {"mean_velocity": 2.0}}))
    sim.run(duration=0.01)  # 2 m/s x 0.01 s = 4 cells
    st = sim.state
    fr = dump.read_dump_frame(dump.write_dump(Path(tempfile.mkdtemp()) / "d.lammpstrj", st, sim.step, 0.005, 0.005))
    assert fr.images[:, 0].max() >= 2 and (fr.images[:, 2] == 0).all()
    np.testing.assert_allclose(fr.unwrapped_positions, st.unwrapped_positions[np.argsort(st.ids)], atol=1e-12)
    assert ((st.positions[:, :2] >= 0) & (st.positions[:, :2] < 0.005)).all()


def test_multi_frame_append_and_layout(tmp_path, make_state):
    st = make_state()
    f = tmp_path / "all.lammpstrj"
    for k in range(3):
        dump.write_dump(f, st, step=10 * k, length=0.01, width=0.008, time=0.1 * k, append=True)
    frames = dump.read_dump(f)
    assert [fr.timestep for fr in frames] == [0, 10, 20]
    assert dump.read_dump_frame(f).time == pytest.approx(0.2)
    for step in (200, 3, 10):
        dump.write_dump(dump.dump_path(tmp_path, step), st, step, 0.01, 0.008)
    assert [p.name for p in dump.list_dumps(tmp_path)] == [
        "dump.0000000003.lammpstrj", "dump.0000000010.lammpstrj", "dump.0000000200.lammpstrj"]
    assert dump.latest_dump(tmp_path) == dump.dump_path(tmp_path, 200)
    assert dump.latest_dump(tmp_path / "nothing") is None
    assert not list((tmp_path / "snapshots").glob("*.tmp"))


def test_reader_rejects_a_truncated_frame(tmp_path, make_state):
    f = dump.write_dump(tmp_path / "a.lammpstrj", make_state(), 1, 0.01, 0.008)
    f.write_text("\n".join(f.read_text().splitlines()[:-2]) + "\n")
    with pytest.raises(ValueError, match="atom lines"):
        dump.read_dump(f)


def test_ovito_reads_the_dump(tmp_path, make_state):
    ovito_io = pytest.importorskip("ovito.io")
    st = make_state()
    f = dump.write_dump(tmp_path / "a.lammpstrj", st, step=50, length=0.01, width=0.008, time=0.5)
    data = ovito_io.import_file(str(f)).compute()
    assert data.attributes["Timestep"] == 50
    assert tuple(data.cell.pbc) == (True, True, False)
    np.testing.assert_allclose(np.diag(np.asarray(data.cell[...])[:, :3])[:2], [0.01, 0.008])
    p = data.particles
    order = np.argsort(np.asarray(p["Particle Identifier"]))
    ref = np.argsort(st.ids)
    np.testing.assert_array_equal(np.asarray(p["Particle Identifier"])[order], np.sort(st.ids) + 1)  # LAMMPS's
    np.testing.assert_allclose(np.asarray(p["Position"])[order], st.positions[ref], rtol=1e-15)
    # OVITO may keep per-particle properties other than positions in single precision
    np.testing.assert_allclose(np.asarray(p["Radius"])[order], st.radii[ref], rtol=1e-6)
    np.testing.assert_allclose(np.asarray(p["Velocity"])[order], st.velocities[ref], rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(np.asarray(p["Angular Velocity"])[order], st.angular_velocities[ref],
                               rtol=1e-6)
    q = np.asarray(p["Orientation"])[order]  # OVITO stores (x, y, z, w)
    np.testing.assert_allclose(q[:, [3, 0, 1, 2]], st.orientations[ref], rtol=1e-6)
    np.testing.assert_array_equal(np.asarray(p["Particle Type"])[order], np.where(st.frozen, 2, 1)[ref])


def _file_ids(path):
    lines = path.read_text().splitlines()
    head = next(i for i, x in enumerate(lines) if x.startswith("ITEM: ATOMS"))
    return [int(x.split()[0]) for x in lines[head + 1:]]


def test_ids_in_the_file_start_at_1_as_in_lammps(tmp_path):
    from chuteflow import Config, Simulation

    st = Simulation(Config.from_dict({"particles": {"per_area": 1.0}})).state  # ids 0 .. n-1
    n = len(st.ids)
    assert sorted(st.ids.tolist()) == list(range(n))
    f = dump.write_dump(tmp_path / "a.lammpstrj", st, 0, 0.01, 0.01)
    assert _file_ids(f) == list(range(1, n + 1))
    (fr,) = dump.read_dump(f)
    np.testing.assert_array_equal(fr.ids, np.arange(n))  # 0-based again
    np.testing.assert_array_equal(fr.columns["id"], np.arange(n))
    np.testing.assert_array_equal(fr.positions, st.positions[np.argsort(st.ids)])


def test_old_dumps_with_ids_from_0_still_read(tmp_path, make_state):
    """A dump of an older chuteflow holds the 0-based ids: a frame whose smallest id is 0 is read as it is."""
    st = make_state()
    st.ids[:] = np.arange(len(st.ids))[::-1]
    new = dump.write_dump(tmp_path / "new.lammpstrj", st, 5, 0.01, 0.008)
    lines = new.read_text().splitlines()
    head = next(i for i, x in enumerate(lines) if x.startswith("ITEM: ATOMS"))
    old_lines = lines[:head + 1] + [" ".join([str(int(x.split()[0]) - 1), *x.split()[1:]]) for x in lines[head + 1:]]
    old = tmp_path / "old.lammpstrj"
    old.write_text("\n".join(old_lines) + "\n")
    assert min(_file_ids(old)) == 0 and min(_file_ids(new)) == 1
    (a,), (b,) = dump.read_dump(old), dump.read_dump(new)
    np.testing.assert_array_equal(a.ids, np.arange(len(st.ids)))
    np.testing.assert_array_equal(a.ids, b.ids)
    for name in a.columns:
        np.testing.assert_array_equal(a.columns[name], b.columns[name])
    both = tmp_path / "both.lammpstrj"  # frames told apart one by one
    both.write_text(old.read_text() + new.read_text())
    assert [fr.ids.min() for fr in dump.read_dump(both)] == [0, 0]
