"""Rolling resistance (``contact.rolling = "sds"``, LAMMPS's rolling sds): closed forms of a sphere on the
plane, the torque pair of two spheres, the configuration's errors.  The registry tests
(tests/contact/test_registry.py) and the energy balance (test_energy_balance.py) run every rolling law too."""

import numpy as np
import pytest

from chuteflow import Config, Simulation
from chuteflow.errors import ChuteflowError
from chuteflow.verify import rigid

from ..conftest import box_config

D = 1e-3


def test_sphere_on_the_plane_meets_the_closed_forms():
    """Level: -(5/7) mu_r g; 10 deg: (5/7) g (sin - mu_r cos); 2 deg (tan < mu_r): held (verify's rows)."""
    rows = rigid.rolling_resistance_checks()
    assert len(rows) == 3
    for row in rows:
        assert row.passed, f"{row.name}: expected {row.expected}, measured {row.measured} ({row.error:.2e})"


def test_without_rolling_resistance_a_rolling_sphere_keeps_rolling():
    """The same level start with contact.rolling = "none": no deceleration (the control of the row above)."""
    tr, _ = rigid.run_incline(rigid.incline_config(0.0), rigid.ROLL_DURATION, v0=0.1, w0=0.1 / 5e-4)
    w = tr.t >= rigid.ROLL_FIT_FROM
    assert abs(rigid.slope(tr.t[w], tr.v[w])) < 1e-3 * 5 / 7 * rigid.MU_ROLL * rigid.G


def _spin_pair(rolling, friction, spin_j):
    """Two spheres pressed together head on (no gravity), spinning about y at 50 and ``spin_j`` rad/s, run
    through their contact; returns the simulation and the total spin sum I w (kg m^2/s) at the start."""
    cfg = box_config(contact={"friction": friction, "restitution": 0.85, **rolling})
    pos = np.array([[0.004, 0.005, 0.005], [0.004 + 1.02 * D, 0.005, 0.005]])
    sim = Simulation.from_arrays(cfg, pos, [[0.05, 0, 0], [-0.05, 0, 0]], [[0, 50.0, 0], [0, spin_j, 0]])
    spin0 = (sim.inertia[:, None] * sim.synchronous_velocities()[1]).sum(axis=0)
    for _ in range(3000):
        sim.run(steps=1)
    return sim, spin0


def test_rolling_torques_resist_relative_rolling_and_keep_the_total_spin():
    """Equal spins about y give no rolling velocity (u = R* k x (w_i - w_j) = 0; the surfaces slip instead, a
    tangential matter), so the rolling law changes nothing.  Opposite spins roll the surfaces over each
    other: without friction and rolling resistance the spins pass through the contact unchanged; with rolling
    resistance the relative rotation is braked, the total spin sum I w is kept and the loss is booked."""
    cfg_roll = {"rolling": "sds", "rolling_friction": 0.5, "damping_rolling": 0.0}
    plain, _ = _spin_pair({}, 0.5, 50.0)
    roll, _ = _spin_pair(cfg_roll, 0.5, 50.0)
    assert np.array_equal(plain.omg, roll.omg) and np.array_equal(plain.vel, roll.vel)

    free, _ = _spin_pair({}, 0.0, -50.0)
    braked, r0 = _spin_pair(cfg_roll, 0.0, -50.0)
    w_free = free.synchronous_velocities()[1]
    w_braked = braked.synchronous_velocities()[1]
    np.testing.assert_allclose(w_free[:, 1], [50.0, -50.0], rtol=1e-12)
    assert abs(w_braked[0, 1] - w_braked[1, 1]) < 0.999 * 100.0
    np.testing.assert_allclose((braked.inertia[:, None] * w_braked).sum(axis=0), r0,
                               atol=1e-12 * braked.inertia[0] * 50.0)
    assert braked.energy[:, 2].sum() > 0 and free.energy[:, 2].sum() == 0.0


@pytest.mark.parametrize("contact, base, field", [
    ({"rolling": "sds"}, {}, "contact.rolling"),
    ({"k_rolling": 10.0}, {}, "contact.k_rolling"),
    ({"rolling_friction": 0.1}, {}, "contact.rolling_friction"),
    ({}, {"rolling_friction": 0.1}, "base.rolling_friction"),
    ({"rolling": "spring"}, {}, "contact.rolling"),
    ({"rolling": "sds", "rolling_friction": -1.0}, {}, "contact.rolling_friction"),
])
def test_bad_rolling_settings_name_the_field(contact, base, field):
    with pytest.raises(ChuteflowError) as err:
        Config.from_dict({"contact": contact, "base": base})
    assert field in str(err.value) and "\n" not in str(err.value)


def test_rolling_parameters_default_and_inherit():
    p = Config.from_dict({"contact": {"rolling": "sds", "rolling_friction": 0.1}}).resolved()
    assert p.pair.k_rolling == p.pair.k_tangential and p.pair.damping_rolling == 0.0
    assert p.pair.rolling_friction == p.base.rolling_friction == 0.1
    q = Config.from_dict({"contact": {"rolling": "sds", "rolling_friction": 0.1, "k_rolling": "50 K*"},
                          "base": {"rolling_friction": 0.3}}).resolved()
    assert q.base.rolling_friction == 0.3 and q.pair.k_rolling == pytest.approx(50 * 1.492e-6 * 9.8 / 1e-3)
    assert Config().resolved().pair.rolling_friction == 0.0
