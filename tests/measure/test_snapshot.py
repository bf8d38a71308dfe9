"""End to end with the engine: a Snapshot of a real Simulation feeds Profiles and TimeSeries."""

import numpy as np

from chuteflow import Config, Simulation
from chuteflow.measure import Profiles, Snapshot, TimeSeries


def test_snapshot_of_a_simulation_feeds_the_measurements():
    d = 1e-3
    cfg = Config.from_dict({"chute": {"angle": 10.0, "length": 4.4 * d, "width": 4.4 * d}})
    xy = (np.array([(i, j) for i in range(4) for j in range(4)]) + 0.5) * 1.1 * d
    pos = np.column_stack([xy, np.full(16, 0.5 * d)])
    sim = Simulation.from_arrays(cfg, pos, np.tile([0.1, 0.0, 0.0], (16, 1)))
    ts = TimeSeries((4.4 * d, 4.4 * d), base_plane=sim.base_plane)
    sim.run(steps=600, interval=100,
            callback=lambda s: ts.record(**Snapshot.from_simulation(s).series_args()))
    snap = Snapshot.from_simulation(sim)
    assert snap.base_force.shape == (16, 3) and snap.pair_force.shape == (snap.pair_i.size, 3)
    assert np.all(snap.base_force[snap.positions[:, 2] >= 0.5 * d] == 0.0)
    assert len(ts) == 6
    assert np.nanmax(np.abs(ts["interval_residual_relative"])) < 1e-2
    prof = Profiles(2 * d, diameter=d).compute(**snap.profile_args())
    # the spheres sink slightly into the base: that sliver (below z = 0) is reported as outside
    inside = prof.solids_fraction.sum() * prof.slab_volume
    outside = prof.mass_outside / sim.mass[0] * (np.pi / 6 * d**3)
    np.testing.assert_allclose(inside + outside, 16 * np.pi / 6 * d**3, rtol=1e-12)
    assert 0 < outside < 1e-4 * inside
    assert np.nanmax(prof.velocity[:, 0]) > 0
