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
    ids = set(np.loadtxt(sorted((out / "snapshots").glob("dump.*"))[-1], skiprows=11, usecols=0).astype(int))
    assert len(table) > 2 and set(table[:, 0].astype(int)) | set(table[:, 1].astype(int)) <= ids
