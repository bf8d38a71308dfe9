"""Initial states: no overlaps, inside the cell, above the base, at any areal density (Walton 1993, section 1)."""

import numpy as np
import pytest

from chuteflow import Config, Simulation, initial


def _min_distance(pos, lx, ly):
    d = pos[:, None, :] - pos[None, :, :]
    d[..., 0] -= lx * np.rint(d[..., 0] / lx)
    d[..., 1] -= ly * np.rint(d[..., 1] / ly)
    r = np.sqrt((d * d).sum(-1))
    r[np.diag_indices(len(pos))] = np.inf
    return r.min()


@pytest.mark.parametrize("per_area", [0.5, 1.0, 2.0, 5.0])
@pytest.mark.parametrize("solids_fraction", [0.2, 0.4])
def test_random_packing_never_overlaps(per_area, solids_fraction):
    """1 sphere per d^2 in a 10 d cell fills a 10 x 10 lattice layer exactly: its sites must still be apart."""
    d, lx, ly = 1e-3, 1e-2, 1e-2
    n = int(per_area * 100)
    pos = initial.random_packing(n, d, lx, ly, 0.0, solids_fraction, np.random.default_rng(1))
    assert pos.shape == (n, 3)
    assert _min_distance(pos, lx, ly) >= d
    assert np.all(pos[:, 2] >= 0.5 * d) and np.all((pos[:, :2] >= 0) & (pos[:, :2] < [lx, ly]))


@pytest.mark.parametrize("per_area", [1.0, 2.0])
def test_sparse_beds_start(per_area):
    """The paper's 1-2 spheres per d^2 (section 3) start and run."""
    sim = Simulation(Config.from_dict({"particles": {"per_area": per_area}}))
    sim.run(steps=10)
    assert sim.n_mobile == int(per_area * 100)
