"""Steinhardt q6 against the lattice values (Steinhardt et al. 1983) and the crystal-like criterion."""

import numpy as np
import pytest

from chuteflow.measure import Steinhardt

from .lattices import fcc, hcp, simple_cubic


def _inner(z, lo, hi):
    return (z > lo) & (z < hi)


def test_q6_of_fcc_hcp_and_simple_cubic():
    """Nearest-neighbour q6: fcc 0.57452, hcp 0.48476, simple cubic 0.35355 (abs 1e-5), interior spheres."""
    pos, box, a = fcc(3, 3, 1.0)
    s = Steinhardt(1.2).compute(pos, box)
    inner = _inner(pos[:, 2], 0.9, 3 * a - 0.9)
    np.testing.assert_allclose(s.ql[inner], 0.57452, atol=1e-5)
    np.testing.assert_array_equal(s.num_neighbors[inner], 12)
    assert s.crystalline[inner].all()

    pos, box = hcp(4, 4, 5)
    s.compute(pos, box)
    inner = _inner(pos[:, 2], 1.5, pos[:, 2].max() - 0.5)
    np.testing.assert_allclose(s.ql[inner], 0.48476, atol=1e-5)
    np.testing.assert_array_equal(s.num_neighbors[inner], 12)

    pos, box = simple_cubic(4, 4, 4)
    s.compute(pos, box)
    inner = _inner(pos[:, 2], 1.0, 3.0)
    np.testing.assert_allclose(s.ql[inner], np.sqrt(2) / 4, atol=1e-12)  # 0.35355


def test_q6_is_rotation_invariant(rng):
    """A rotated isolated fcc cluster (centre + 12 neighbours) keeps q6 = 0.57452 at its centre."""
    shell = np.array([[1, 1, 0], [1, -1, 0], [-1, 1, 0], [-1, -1, 0], [1, 0, 1], [1, 0, -1], [-1, 0, 1],
                      [-1, 0, -1], [0, 1, 1], [0, 1, -1], [0, -1, 1], [0, -1, -1]]) / np.sqrt(2)
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    pts = np.vstack([[0, 0, 0], shell]) @ q.T + 20.0
    s = Steinhardt(1.2).compute(pts, (40.0, 40.0))
    assert s.ql[0] == pytest.approx(0.5745243, abs=1e-6)


def test_random_gas_is_not_crystalline_and_isolated_spheres_have_no_q6(rng):
    pts = rng.uniform(0, 8, (600, 3))
    s = Steinhardt(1.2).compute(pts, (8.0, 8.0))
    assert s.crystalline.mean() < 0.02
    lone = Steinhardt(1.2).compute(np.array([[1.0, 1.0, 1.0], [4.0, 4.0, 4.0]]), (8.0, 8.0))
    assert np.all(np.isnan(lone.ql)) and not lone.crystalline.any()


def test_periodic_in_x_y_only():
    """Two layers a cell height apart are neighbours across x but never across z."""
    pts = np.array([[0.1, 2.0, 0.5], [3.6, 2.0, 0.5], [2.0, 2.0, 3.4]])
    s = Steinhardt(1.2).compute(pts, (4.0, 4.0))
    np.testing.assert_array_equal(s.num_neighbors, [1, 1, 0])
    with pytest.raises(ValueError, match="2 r_max"):
        s.compute(pts, (2.0, 4.0))
