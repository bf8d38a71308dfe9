"""The wall table (chuteflow.walls): the base plane and the side walls as rows of one table."""

import numpy as np

from chuteflow import Config, Simulation
from chuteflow.walls import WallTable

D = Config().particles.diameter


def _params(walls: bool):
    d = {"particles": {"per_area": 2.0}}
    if walls:
        d["walls"] = {"kind": "flat"}
        d["chute"] = {"width": 4 * D}
    return Config.from_dict(d).resolved()


def test_rows_are_the_plane_then_the_side_walls_with_their_species():
    p = _params(False)
    t = WallTable.of(p, 5, 3)
    assert t.count == 1 and t.axis.tolist() == [2] and t.side.tolist() == [-1.0] and t.at.tolist() == [0.0]
    assert t.column.tolist() == [p.base_species] and t.hist.shape == (1, 5, 3) and t.force.shape == (1, 5, 3)
    p = _params(True)
    t = WallTable.of(p, 5, 3)
    assert t.axis.tolist() == [2, 1, 1] and t.side.tolist() == [-1.0, -1.0, 1.0]
    assert t.at.tolist() == [0.0, 0.0, p.width]
    assert t.column.tolist() == [p.base_species, p.base_species + 1, p.base_species + 1]
    k = t.kernel()
    np.testing.assert_array_equal(k.normal, [[0, 0, -1], [0, -1, 0], [0, 1, 0]])  # from the sphere to the wall
    assert k.hist.shape == (15, 3) and np.shares_memory(k.hist, t.hist)


def test_overlap_is_the_radius_less_the_distance_to_each_wall():
    p = _params(True)
    t = WallTable.of(p, 4, 3)
    r = np.full(4, 0.5 * D)
    w = p.width / D
    pos = D * np.array([[1.0, 2.0, 0.4],  # into the plane by 0.1 d
                        [1.0, 0.45, 3.0],  # into y = 0 by 0.05 d
                        [1.0, w - 0.45, 3.0],  # into y = W by 0.05 d
                        [1.0, 2.0, 0.3]])  # frozen: meets no wall
    frozen = np.array([False, False, False, True])
    on = t.overlaps(pos, r, frozen)
    assert on.tolist() == [[True, False, False, False], [False, True, False, False], [False, False, True, False]]
    sd = t.side[:, None]
    alpha = (sd * pos[:, t.axis].T + r) - sd * t.at[:, None]
    np.testing.assert_allclose(alpha[[0, 1, 2], [0, 1, 2]], D * np.array([0.1, 0.05, 0.05]), rtol=0, atol=1e-15)


def test_checkpoint_arrays_round_trip_and_follow_a_reordering():
    p = _params(True)
    rng = np.random.default_rng(0)
    t = WallTable.of(p, 6, 3)
    t.hist[:] = rng.normal(size=t.hist.shape)
    t.force[:] = rng.normal(size=t.force.shape)
    saved = t.saved()
    assert sorted(saved) == ["base_force", "base_hist", "wall_force", "wall_hi", "wall_lo"]
    np.testing.assert_array_equal(saved["wall_force"][:, 3:], t.force[2])
    back = WallTable.of(p, 6, 3)
    back.load(saved)
    np.testing.assert_array_equal(back.hist, t.hist)
    np.testing.assert_array_equal(back.force, t.force)
    np.testing.assert_allclose(back.side_forces(), t.force[1:].sum(axis=1), rtol=1e-15)
    perm = rng.permutation(6)
    old = t.hist.copy()
    t.permute(perm)
    np.testing.assert_array_equal(t.hist[:, 0], old[:, perm[0]])


def test_the_simulation_records_each_wall_and_its_views_share_the_table():
    sim = Simulation(Config.from_dict({"particles": {"per_area": 6.0}, "walls": {"kind": "flat"},
                                       "chute": {"width": 3 * D, "angle": 25.0}, "init": {"seed": 2}}))
    sim.run(steps=12000)
    assert np.shares_memory(sim.base_hist, sim.walls.hist) and np.shares_memory(sim.base_force, sim.walls.force)
    on = sim.walls.overlaps(sim.pos, sim.radius, sim.frozen)
    pushed = np.any(sim.walls.force != 0.0, axis=2)
    assert pushed[0].sum() > 0 and pushed[1].sum() > 0 and pushed[2].sum() > 0
    # a force only where a sphere overlaps its wall (walton-braun's unloading leaves F_N = 0 at some overlaps)
    assert not np.any(pushed & ~on)
    np.testing.assert_allclose(sim.wall_forces(), sim.walls.force[1:].sum(axis=1), rtol=1e-15)
