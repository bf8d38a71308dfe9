"""Contact dumps (LAMMPS compute pair/local style): every touching pair, its overlap, its force split."""

import subprocess
import sys

import numpy as np

from chuteflow import Config, Simulation
from chuteflow.io.contacts_dump import COLUMNS, contact_table, read_contacts, write_contacts


def test_contact_table_splits_each_pair_force_exactly(tmp_path):
    sim = Simulation(Config.from_dict({"particles": {"per_area": 3.0}, "chute": {"length": 0.005, "width": 0.005}}))
    sim.run(duration=0.05)  # the column has landed: many contacts
    p, pl = sim.params, sim.pairs
    table = contact_table(sim.pos, sim.radius, sim.ids, pl.pair_i, pl.pair_j, pl.pair_force, p.length, p.width)
    touching = np.any(pl.pair_force != 0, axis=1)
    assert len(table) == touching.sum() > 2
    f = pl.pair_force[touching]
    np.testing.assert_allclose(table[:, 3:6] + table[:, 6:9], f, rtol=1e-12, atol=1e-18)
    assert (table[:, 2] > 0).all() and (table[:, 2] < 0.05 * p.diameter).all()  # overlaps of touching pairs
    assert (table[:, 9] >= 0).all()  # a repulsive normal force
    np.testing.assert_allclose(table[:, 9], np.linalg.norm(table[:, 3:6], axis=1), rtol=1e-12)
    path = write_contacts(tmp_path / "c.lammpstrj", table, sim.step, p.length, p.width, 0.01)
    step, back = read_contacts(path)
    assert step == sim.step and np.array_equal(back, table) and path.read_text().splitlines()[8].split()[2:] == \
        list(COLUMNS)
    raw = np.loadtxt(path, skiprows=9, usecols=(0, 1))  # the file's ids are LAMMPS's, from 1
    assert np.array_equal(raw, table[:, :2] + 1) and raw.min() >= 1


def test_cli_writes_the_contacts_of_a_checkpoint(tmp_path):
    out = tmp_path / "r"
    run = [sys.executable, "-m", "chuteflow.cli", "run", "--out", str(out), "--quiet", "--set", "particles.per_area=3",
           "--set", "chute.length=0.005", "--set", "chute.width=0.005", "--set", "run.duration=0.05",
           "--set", "output.plots=false", "--set", "output.order=false"]
    assert subprocess.run(run, capture_output=True, text=True, timeout=600).returncode == 0
    proc = subprocess.run([sys.executable, "-m", "chuteflow.cli", "contacts", str(out)], capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    (path,) = out.glob("contacts.*.lammpstrj")
    _, table = read_contacts(path)
    # the particle dump's ids and the contact dump's are the same numbers in the files (both from 1)
    ids = set(np.loadtxt(sorted((out / "snapshots").glob("dump.*"))[-1], skiprows=11, usecols=0).astype(int))
    raw = np.loadtxt(path, skiprows=9, usecols=(0, 1)).astype(int)
    assert len(table) > 2 and set(raw.ravel()) <= ids and min(ids) == 1


def test_snapshot_columns_and_contact_dump_agree_with_each_other(tmp_path):
    """output.dump_columns + output.contact_dump: per sphere off the plane, the dumped force is the sum of its
    contact-dump rows (F on id1, -F on id2), the torque r k x T for both spheres (forces.py's convention), and
    the coordination the number of rows it appears in; VTU point data carry the same arrays."""
    import meshio

    from chuteflow.io import read_dump
    from chuteflow.runner import Runner

    cfg = Config.from_dict({"particles": {"per_area": 3.0},  # a level bed that has landed: an enduring packing
                            "chute": {"length": 0.005, "width": 0.005, "angle": 0.0}, "run": {"duration": 0.1},
                            "init": {"mean_velocity": 0.0, "solids_fraction": 0.4},
                            "output": {"snapshot_interval": 0.05, "plots": False, "order": False,
                                       "dump_columns": ["force", "torque", "coordination"], "contact_dump": True}})
    Runner(Simulation(cfg), tmp_path).run()
    dump = sorted((tmp_path / "snapshots").glob("dump.*.lammpstrj"))[-1]
    step = int(dump.name.split(".")[1])
    (frame,) = read_dump(dump)
    cstep, table = read_contacts(tmp_path / "snapshots" / f"contacts.{step:010d}.lammpstrj")
    assert cstep == step and len(table) > 100
    ids = frame.ids
    row = {int(i): r for r, i in enumerate(ids)}
    f_sum = np.zeros((len(ids), 3))
    t_sum = np.zeros((len(ids), 3))
    count = np.zeros(len(ids), dtype=int)
    fn_vec, ft_vec = table[:, 3:6], table[:, 6:9]
    k = -fn_vec / table[:, 9:10]  # fn on sphere 1 points along -k
    for c, (a, b) in enumerate(table[:, :2].astype(int)):
        ia, ib = row[a], row[b]
        f = fn_vec[c] + ft_vec[c]
        f_sum[ia] += f
        f_sum[ib] -= f
        t_sum[ia] += frame.radii[ia] * np.cross(k[c], ft_vec[c])
        t_sum[ib] += frame.radii[ib] * np.cross(k[c], ft_vec[c])
        count[ia] += 1
        count[ib] += 1
    off = frame.positions[:, 2] > frame.radii  # off the plane: all contacts are in the contact dump
    assert off.sum() > 0.5 * len(ids)
    scale = np.abs(frame.forces).max()
    np.testing.assert_allclose(frame.forces[off], f_sum[off], rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(frame.torques[off], t_sum[off], rtol=0, atol=1e-12 * scale * frame.radii.max())
    assert np.array_equal(frame.coordination[off], count[off])
    on = ~off & ~frame.frozen
    assert np.array_equal(frame.coordination[on], count[on] + 1)  # the plane counts as one partner
    assert frame.coordination.dtype.kind == "i" and count.sum() == 2 * len(table)
    vtu = meshio.read(tmp_path / "snapshots" / f"particles.{step:010d}.vtu")
    order = np.argsort(vtu.point_data["id"])
    np.testing.assert_array_equal(vtu.point_data["force"][order], frame.forces)
    np.testing.assert_array_equal(vtu.point_data["coordination"][order], frame.coordination)


def test_dump_columns_are_checked_and_left_out_of_sweep_keys_when_unused():
    from chuteflow.errors import ChuteflowError
    from chuteflow.sweep import LATER_FIELDS, case_hash

    for bad in (["force", "force"], ["stress"]):
        try:
            Config.from_dict({"output": {"dump_columns": bad}})
        except ChuteflowError as e:
            assert "output.dump_columns" in str(e)
        else:
            raise AssertionError(f"dump_columns = {bad} accepted")
    defaults = Config().output.model_dump()
    assert all(defaults[k] == v for k, v in LATER_FIELDS["output"].items())
    assert case_hash(Config()) == case_hash(Config.from_dict({"output": {"contact_dump": False}}))
    assert case_hash(Config()) != case_hash(Config.from_dict({"output": {"contact_dump": True}}))
