"""Conservation laws, symmetry of contact forces, seams, history and determinism."""

import numba
import numpy as np
import pytest

from chuteflow import Config, Simulation

from .conftest import box_config


def _gas(n, rng, cfg, z_lo=0.003, z_hi=0.009, speed=0.5):
    """n spheres on a jittered lattice (no overlaps) in the 10 d cell, random velocities."""
    p = cfg.resolved()
    d = p.diameter
    sites = np.array([(ix, iy, iz) for iz in range(3) for iy in range(5) for ix in range(5)], float)
    pick = rng.choice(len(sites), n, replace=False)
    pos = (sites[pick] + 0.5) * np.array([2 * d, 2 * d, 2 * d]) + rng.uniform(-0.4, 0.4, (n, 3)) * d
    pos[:, 2] += z_lo
    vel = rng.normal(0, speed, (n, 3))
    omg = rng.normal(0, speed / d, (n, 3))
    return pos, vel, omg


def test_pair_forces_equal_and_opposite_and_torques_at_contact_point():
    cfg = box_config()
    d = 1e-3
    pos = [[0.004, 0.005, 0.005], [0.004 + 1.02 * d, 0.0052, 0.0051]]
    vel = [[0.2, 0.01, -0.03], [-0.2, 0.05, 0.0]]
    omg = [[10.0, -50.0, 30.0], [-20.0, 5.0, 80.0]]
    sim = Simulation.from_arrays(cfg, pos, vel, omg)
    seen = 0
    for _ in range(400):
        sim.run(steps=1)
        f = sim.force
        if not np.any(f[0]):
            continue
        seen += 1
        np.testing.assert_array_equal(f[0], -f[1])
        k = sim.pos[1] - sim.pos[0]
        k /= np.linalg.norm(k)
        r = sim.radius
        # N_i = r_i k x T and N_j = r_j k x T: both perpendicular to k, equal for equal spheres
        np.testing.assert_allclose(sim.torque[0], sim.torque[1], rtol=1e-12, atol=1e-20)
        np.testing.assert_allclose(np.cross(r[0] * k, f[0]), sim.torque[0], rtol=1e-9, atol=1e-18)
    assert seen > 10, "the spheres never touched"


def test_momentum_conserved_in_isolated_periodic_box(rng):
    cfg = box_config(contact={"restitution": 0.7, "friction": 0.5})
    pos, vel, omg = _gas(60, rng, cfg, speed=0.3)
    vel[:, 2] *= 0.1
    sim = Simulation.from_arrays(cfg, pos, vel, omg)
    p0 = (sim.mass[:, None] * sim.vel).sum(axis=0)
    k0 = sim.kinetic_energy()[0]
    sim.run(steps=4000)
    # the spheres collided (momentum is conserved trivially without forces): inelastic contacts dissipated
    assert sim.energy[:, 1].sum() > 0.01 * k0 and sim.kinetic_energy()[0] < k0
    p1 = (sim.mass[:, None] * sim.vel).sum(axis=0)
    assert np.max(np.abs(sim.pos[:, 2] - sim.radius)) > 0 and sim.pos[:, 2].min() > sim.radius[0]
    scale = np.sum(sim.mass * np.linalg.norm(sim.vel, axis=1))
    np.testing.assert_allclose(p1, p0, rtol=0, atol=1e-13 * scale)


def _total_energy(sim):
    kt, kr = sim.kinetic_energy()
    en, et = sim.stored_energy()
    g = np.array(sim.params.gravity)
    pe = -np.sum(sim.mass * (sim.pos @ g))
    return kt + kr + en + et + pe


def _in_contact(sim):
    return sim.contact_count() > 0 or bool(np.any(sim.pos[:, 2] < sim.radius))


def test_elastic_frictionless_gas_keeps_its_energy(rng):
    """Energy is compared between instants with no contact in progress: inside a contact the leap-frog
    synchronous velocity carries an O((omega dt)^2) error that is not drift."""
    cfg = box_config(chute={"gravity": 9.8}, contact={"restitution": 1.0, "friction": 0.0},
                     base={"friction": 0.0})
    pos, vel, omg = _gas(40, rng, cfg, speed=0.3)
    sim = Simulation.from_arrays(cfg, pos, vel, omg)
    e0 = _total_energy(sim)
    touching = 0  # chunk ends with a contact in progress: the gas does collide
    while sim.step < 100_000:
        sim.run(steps=200)
        touching += _in_contact(sim)
    assert touching >= 5
    while _in_contact(sim):
        sim.run(steps=1)
    assert 100_000 <= sim.step < 101_000
    assert sim.energy[:, 0].any()
    drift = abs(_total_energy(sim) - e0) / e0
    assert drift < 1e-4


def _straddle_run(shift, steps=800):
    cfg = box_config(contact={"friction": 0.5})
    base = np.array([[0.0002, 0.0049, 0.005], [0.0090, 0.0051, 0.0052]])
    vel = np.array([[-0.15, 0.03, 0.0], [0.15, -0.02, 0.01]])
    omg = np.array([[0.0, 40.0, 0.0], [10.0, 0.0, -30.0]])
    pos = base + shift
    pos[:, 0] %= 0.01
    pos[:, 1] %= 0.01
    sim = Simulation.from_arrays(cfg, pos, vel, omg)
    forces, hist = [], []
    for _ in range(steps):
        sim.run(steps=1)
        forces.append(sim.force.copy())
        hist.append(sim.pairs.history.sum(axis=0) if sim.pairs.size else np.zeros(sim.model.history))
    return np.array(forces), np.array(hist), sim


@pytest.mark.parametrize("shift", [(0.0, 0.0, 0.0), (0.005, 0.0051, 0.0)], ids=["x-seam", "y-seam"])
def test_pair_across_seam_feels_the_same_forces_as_mid_cell(shift):
    f_seam, h_seam, _ = _straddle_run(np.array(shift))
    f_mid, h_mid, _ = _straddle_run(np.array([0.005, 0.0, 0.0]))
    assert np.abs(f_mid).max() > 0 and np.abs(h_mid).max() > 0
    # positions differ by whole cell lengths, so only rounding of the coordinates may differ
    np.testing.assert_allclose(f_seam, f_mid, rtol=1e-7, atol=1e-9 * np.abs(f_mid).max())
    np.testing.assert_allclose(h_seam, h_mid, rtol=1e-7, atol=1e-9 * np.abs(h_mid).max())


def test_history_survives_rebuilds_and_wraps():
    """A sliding contact across the x seam with a rebuild every few steps matches one never rebuilt."""
    def run(skin):
        cfg = box_config(contact={"friction": 0.3}, neighbors={"skin": skin})
        d = 1e-3
        pos = [[0.0096, 0.005, 0.005], [0.0096, 0.005, 0.005 + 0.999 * d + 1e-6]]
        vel = [[0.3, 0.0, 0.001], [0.31, 0.005, -0.001]]
        sim = Simulation.from_arrays(cfg, pos, vel, [[0, 0, 0], [0, 0, 0]])
        out = []
        for _ in range(1200):
            sim.run(steps=1)
            out.append(sim.force[0].copy())
        return np.array(out), sim
    f_often, s_often = run(2e-6)
    f_never, s_never = run(5e-3)
    assert s_often.rebuilds > 10 and s_never.rebuilds <= 2
    assert s_often.image[:, 0].max() >= 1  # they crossed the seam
    assert np.abs(f_never[:, 0]).max() > 0  # tangential force developed
    np.testing.assert_allclose(f_often, f_never, rtol=1e-7, atol=1e-9 * np.abs(f_never).max())


#: the laws of the thread test: the default (walton-braun + walton) and Hertz-Mindlin
LAWS = {"walton": {}, "hertz": {"normal": "hertz", "tangential": "mindlin", "youngs_modulus": 1e7,
                               "damping_tangential": 0.5}}


def _chute_run(threads, seed=3, steps=1500, law="walton"):
    cfg = Config.from_dict({"particles": {"per_area": 3.0}, "init": {"seed": seed}, "run": {"threads": threads},
                            "contact": LAWS[law]})
    sim = Simulation(cfg)
    sim.run(steps=steps)
    return sim


@pytest.mark.parametrize("law", sorted(LAWS))
def test_bit_identical_with_1_and_2_threads_and_same_seed(law):
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("needs 2 numba threads")
    a = _chute_run(1, law=law)
    b = _chute_run(2, law=law)
    c = _chute_run(2, law=law)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    # one thread runs the serial build, two the parallel one (engine.kernels): the same bits from both
    assert a._eng.run_steps.func.py_func.__name__.endswith("__serial__plane")
    assert not b._eng.run_steps.func.py_func.__name__.endswith("__serial__plane")
    assert a.contact_count() > 0
    for name in ("pos", "vel", "omg", "quat", "force", "torque"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
        assert np.array_equal(getattr(b, name), getattr(c, name)), name
    assert np.array_equal(a.pairs.history, b.pairs.history)
    d = _chute_run(2, seed=4, law=law)
    assert not np.array_equal(d.pos, c.pos)


def test_spatial_sorting_keeps_contacts_and_history(monkeypatch):
    """Re-ordering particles cell by cell changes only the summation order, not the physics."""
    cfg = Config.from_dict({"particles": {"per_area": 3.0}, "init": {"seed": 5}})

    def run(sort_min):
        monkeypatch.setattr(Simulation, "SORT_MIN", sort_min)
        monkeypatch.setattr(Simulation, "SORT_EVERY", 3)
        sim = Simulation(cfg)
        sim.run(steps=3000)
        return sim

    a = run(10**9)
    b = run(0)
    assert not np.array_equal(b.ids, np.arange(b.ids.size))  # b was re-ordered
    sa, sb = a.state, b.state
    assert np.array_equal(sa.ids, sb.ids)
    scale = np.abs(sa.velocities).max()
    np.testing.assert_allclose(sb.positions, sa.positions, rtol=0, atol=1e-9)
    np.testing.assert_allclose(sb.velocities, sa.velocities, rtol=0, atol=1e-6 * scale)
    assert a.contact_count() == b.contact_count() > 0


def test_chunking_of_a_run_does_not_change_it():
    """run(steps=600) equals run(250) + run(1) + run(349): the first kick of a call and the kick fused into
    the gather of a step, and the recording of pair forces, compute the same numbers."""
    cfg = Config.from_dict({"particles": {"per_area": 3.0}, "init": {"seed": 8}})
    a = Simulation(cfg)
    a.run(steps=600)
    b = Simulation(cfg)
    for k in (250, 1, 349):
        b.run(steps=k)
    assert a.rebuilds > 1 and a.contact_count() > 0
    for name in ("pos", "vel", "omg", "quat", "force", "torque", "energy", "base_hist"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert np.array_equal(a.pairs.history, b.pairs.history)
    assert np.array_equal(a.pairs.pair_force, b.pairs.pair_force)


def test_the_forces_pass_compiled_before_the_first_list_is_the_one_the_run_uses():
    """Simulation._compile_forces types an empty contact table: the run's real tables (built, rebuilt) must
    have the same types, or the forces pass would compile a second time."""
    # the types themselves (the dispatchers are the process's: other tests compile other signatures)
    from chuteflow import neighbors

    sim = _chute_run(1, steps=400)
    assert sim.rebuilds > 2
    empty = np.empty(0, dtype=np.int32)
    ahead = sim._kernel_state(*neighbors.from_table(sim.pos.shape[0], empty, empty, np.zeros((0, sim.model.history))))
    assert [numba.typeof(a) for a in ahead] == [numba.typeof(a) for a in sim._kernel_state()]
    sig = tuple(numba.typeof(a) for a in (*sim._eng.compute_forces.args, *ahead, sim.dt, 0.0, True, 0))
    assert sig in sim._eng.compute_forces.func.signatures


def test_a_run_without_side_walls_runs_the_build_without_their_code():
    plane = Simulation(Config.from_dict({"particles": {"per_area": 3.0}, "run": {"threads": 1}}))
    walled = Simulation(Config.from_dict({"particles": {"per_area": 3.0}, "run": {"threads": 1},
                                          "walls": {"kind": "flat"}}))
    assert plane._eng.run_steps.func.py_func.__globals__["gather"].py_func.__globals__["SIDE_WALLS"] is False
    assert walled._eng.run_steps.func.py_func.__globals__["gather"].py_func.__globals__["SIDE_WALLS"] is True
