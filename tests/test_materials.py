"""Materials (``[materials.NAME]``, ``particles.materials``, ``[[mixed]]``): a species per sphere and the mixed table.

The rules (``config.Material``, after LAMMPS ``pair granular``): a pair of materials takes the geometric mean of
each coefficient, Hertz's moduli mix as the contact of two elastic bodies, a ``[[mixed]]`` table sets a pair's
own values, and the base and the walls meet each material with the values [base] / [walls] give and the
material's for the rest.  Through the engine: a head-on impact of spheres of two walton-braun materials
rebounds at the mixed e = sqrt(e_a e_b); an oblique sliding impact's impulse ratio is the mixed friction; a
sphere of each material rebounds from the plane at its own e, or at [base]'s when given; the densities give the
masses and the stiffest pair the time step; a mixed bed's species follow its spheres through the spatial
re-ordering, and a run of it resumes bit for bit.
"""

import math

import numpy as np
import pytest

from chuteflow import Config, Simulation
from chuteflow.config import contact_duration
from chuteflow.errors import ChuteflowError
from chuteflow.simulation import load_checkpoint

from .conftest import box_config

D = 1e-3
SMALL = 0.8 * D


def _sections(a=None, b=None, mixed=None, **extra):
    """Two materials, one per size of a mixture (d and 0.8 d), with these fields."""
    data = {"particles": {"distribution": "mixture", "sizes": [D, SMALL], "fractions": [0.5, 0.5],
                          "materials": ["a", "b"]},
            "materials": {"a": a or {}, "b": b or {}}}
    if mixed is not None:
        data["mixed"] = mixed
    for k, v in extra.items():
        data.setdefault(k, {}).update(v)
    return data


def _box(a=None, b=None, mixed=None, **extra):
    data = _sections(a, b, mixed, **extra)
    return box_config(**data)


def test_one_material_keeps_the_default_layout():
    p = Config().resolved()
    assert p.material_names == ("contact",) and p.rows == (p.pair, p.base)
    assert p.mix == ((0, 1, 1), (1, 1, 1), (1, 1, 1)) and p.base_species == 1
    walls = Config.from_dict({"walls": {"kind": "flat"}}).resolved()
    assert walls.rows == (walls.pair, walls.base, walls.walls) and walls.mix[0] == (0, 1, 2)


def test_mixing_is_the_geometric_mean_and_the_base_takes_each_material():
    p = Config.from_dict(_sections(a={"friction": 0.2, "restitution": 0.9},
                                   b={"friction": 0.8, "restitution": 0.5, "k_load": 400.0},
                                   base={"friction": 0.6})).resolved()
    assert p.material_names == ("a", "b")
    aa, ab, bb = (p.rows[p.mix[i][j]] for i, j in ((0, 0), (0, 1), (1, 1)))
    assert (aa.friction, bb.friction) == (0.2, 0.8) and ab.friction == pytest.approx(0.4, rel=1e-15)
    assert ab.k_load == pytest.approx(math.sqrt(100.0 * 400.0), rel=1e-15)
    assert ab.k_unload == pytest.approx(math.sqrt(aa.k_unload * bb.k_unload), rel=1e-15)
    # walton-braun: e_ab = sqrt(K1 / K2) of the mixed stiffnesses = sqrt(e_a e_b)
    assert ab.restitution == pytest.approx(math.sqrt(0.9 * 0.5), rel=1e-12)
    base = p.base_species
    for a, e in ((0, 0.9), (1, 0.5)):
        row = p.rows[p.mix[a][base]]
        assert row.friction == 0.6 and row.restitution == pytest.approx(e, rel=1e-12)
        assert p.mix[base][a] == p.mix[a][base]


def test_a_mixed_table_sets_the_pair_and_hertz_mixes_the_moduli():
    p = Config.from_dict(_sections(mixed=[{"materials": ["b", "a"], "friction": 0.1, "restitution": 0.3}])).resolved()
    ab = p.rows[p.mix[0][1]]
    assert ab.friction == 0.1 and ab.k_unload == pytest.approx(ab.k_load / 0.09, rel=1e-15)
    assert ab.restitution == pytest.approx(0.3, rel=1e-12)
    hertz = {"normal": "hertz", "tangential": "mindlin", "youngs_modulus": 1e7}
    q = Config.from_dict(_sections(a={"youngs_modulus": 1e7, "poisson": 0.3},
                                   b={"youngs_modulus": 4e7, "poisson": 0.2}, contact=hertz)).resolved()
    ab = q.rows[q.mix[0][1]]
    e_star = 1.0 / ((1 - 0.3**2) / 1e7 + (1 - 0.2**2) / 4e7)  # Johnson (1985) eq. 4.22
    g_star = 1.0 / (2 * (2 - 0.3) * 1.3 / 1e7 + 2 * (2 - 0.2) * 1.2 / 4e7)
    assert ab.k_load == pytest.approx(4 / 3 * e_star, rel=1e-12)
    assert ab.k_tangential == pytest.approx(8 * g_star, rel=1e-12)


def test_densities_give_the_masses_and_the_stiffest_pair_the_time_step():
    cfg = Config.from_dict(_sections(b={"density": 7800.0, "k_load": 1000.0}, particles={"per_area": 2.0}))
    sim = Simulation(cfg)
    p = sim.params
    free = ~sim.frozen
    is_b = free & (sim.species == 1)
    assert 0 < is_b.sum() < free.sum() and np.all(np.isclose(2 * sim.radius[is_b], SMALL, rtol=1e-15))
    np.testing.assert_allclose(sim.mass[is_b], 7800.0 * math.pi / 6 * SMALL**3, rtol=1e-15)
    is_a = free & (sim.species == 0)
    np.testing.assert_allclose(sim.mass[is_a], cfg.particles.mass, rtol=1e-15)
    # the shortest contact: two b spheres (K1 = 1000 N/m, m* = m_b / 2); a-a, a-b and either on the base last longer
    m_b, m_a = 7800.0 * math.pi / 6 * SMALL**3, cfg.particles.mass
    tc = {(i, j): contact_duration("walton-braun", p.rows[p.mix[i][j]], m) for (i, j), m in
          {(1, 1): 0.5 * m_b, (0, 0): 0.5 * m_a, (0, 1): m_a * m_b / (m_a + m_b), (0, 2): m_a, (1, 2): m_b}.items()}
    assert p.dt == pytest.approx(tc[1, 1] / 100, rel=1e-15) and min(tc, key=tc.get) == (1, 1)


def _pair_impact(vel, omg=(0.0, 0.0, 0.0), a=None, b=None, mixed=None):
    """A sphere of a (d) at rest and one of b (0.8 d) 0.02 d away along x, moving at ``vel`` and spinning at
    ``omg``."""
    cfg = _box(a, b, mixed)
    x0 = 0.003
    pos = [[x0, 0.005, 0.005], [x0 + 0.5 * D + 0.5 * SMALL + 0.02 * D, 0.005, 0.005]]
    sim = Simulation.from_arrays(cfg, pos, [[0.0, 0.0, 0.0], vel], [[0.0, 0.0, 0.0], omg],
                                 radii=[0.5 * D, 0.5 * SMALL])
    assert list(sim.species) == [0, 1]
    sim.run(steps=4000)
    return sim


def test_a_head_on_impact_of_two_materials_rebounds_at_the_mixed_restitution():
    sim = _pair_impact([-0.2, 0.0, 0.0], a={"restitution": 0.9}, b={"restitution": 0.5})
    v, _ = sim.synchronous_velocities()
    e = (v[1, 0] - v[0, 0]) / 0.2
    assert e == pytest.approx(math.sqrt(0.45), rel=2 * sim.dt / sim.params.contact_time)
    # momentum is kept between the unequal spheres
    assert sim.mass @ v[:, 0] == pytest.approx(sim.mass[1] * -0.2, rel=1e-12)


def test_a_sliding_impact_has_the_mixed_friction():
    """b comes in head-on spinning about z, its surface sliding past a's at r_b omega = 1 m/s (k = +x from a to
    b: b's surface moves at -r_b omega x k, along -y), too fast to stop within the contact: the impulse on b is
    J_n along +x and J_t = mu_ab J_n along +y, against its slip, with mu_ab = sqrt(0.2 * 0.8) = 0.4 (the line
    of centres turns by < 0.5 deg)."""
    w = 1.0 / (0.5 * SMALL)
    sim = _pair_impact([-0.1, 0.0, 0.0], (0.0, 0.0, w), a={"friction": 0.2}, b={"friction": 0.8})
    v, _ = sim.synchronous_velocities()
    jn, jt = sim.mass[1] * (v[1, 0] + 0.1), sim.mass[1] * v[1, 1]
    assert jn > 0 and jt > 0
    assert jt / jn == pytest.approx(0.4, rel=0.02)


@pytest.mark.parametrize("base, expect", [({}, (0.9, 0.5)), ({"restitution": 0.7}, (0.7, 0.7))])
def test_each_material_rebounds_from_the_plane_at_its_own_restitution(base, expect):
    cfg = _box(a={"restitution": 0.9}, b={"restitution": 0.5}, base=base)
    pos = [[0.002, 0.005, 0.52 * D], [0.006, 0.005, 0.42 * D]]
    sim = Simulation.from_arrays(cfg, pos, [[0.0, 0.0, -0.2], [0.0, 0.0, -0.2]], radii=[0.5 * D, 0.5 * SMALL])
    sim.run(steps=4000)
    v, _ = sim.synchronous_velocities()
    rel = 2 * sim.dt / sim.params.contact_time
    assert v[0, 2] / 0.2 == pytest.approx(expect[0], rel=rel)
    assert v[1, 2] / 0.2 == pytest.approx(expect[1], rel=rel)


def test_species_follow_the_spheres_and_a_mixed_bed_resumes_bit_identically(tmp_path):
    from chuteflow.runner import resume_case, run_case

    data = _sections(a={"friction": 0.3}, b={"friction": 0.6, "density": 2000.0},
                     particles={"per_area": 12.0}, chute={"angle": 24.0})
    sim = Simulation(Config.from_dict(data))
    assert sim.pos.shape[0] >= Simulation.SORT_MIN  # re-ordered at its first build
    free = ~sim.frozen
    want = np.where(np.isclose(2 * sim.radius[free], D), 0, 1)
    assert np.array_equal(sim.species[free], want) and 0 < want.sum() < free.sum()
    data["particles"]["per_area"] = 3.0
    data["output"] = {"checkpoint_interval": 0.01}
    run_case(Config.from_dict({**data, "run": {"duration": 0.04}}), tmp_path / "full", quiet=True)
    run_case(Config.from_dict({**data, "run": {"duration": 0.02}}), tmp_path / "part", quiet=True)
    resume_case(tmp_path / "part", ["run.duration=0.04"], quiet=True)
    a, _, _ = load_checkpoint(tmp_path / "full" / "checkpoint.h5")
    b, _, _ = load_checkpoint(tmp_path / "part" / "checkpoint.h5")
    for name in ("pos", "vel", "omg", "mass", "species", "energy"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.step > 0


def test_an_override_reaches_a_material():
    cfg = Config.from_dict(_sections()).with_overrides(["materials.b.friction=0.25"])
    p = cfg.resolved()
    assert p.rows[p.mix[1][1]].friction == 0.25 and p.rows[p.mix[0][0]].friction == 0.4
    with pytest.raises(ChuteflowError, match="materials.NAME.key"):
        Config.from_toml(None, ["materials.friction=0.3"])


@pytest.mark.parametrize("change, field", [
    ({"particles": {"materials": ["a", "c"]}}, "particles.materials"),
    ({"particles": {"materials": ["a", "b", "a"]}}, "particles.materials"),
    ({"materials": {"a": {}, "b": {}, "c": {}}}, "materials.c"),
    ({"materials": {"a": {"youngs_modulus": 1e7}, "b": {}}}, "materials.a.youngs_modulus"),
    ({"materials": {"a": {"rolling_friction": 0.1}, "b": {}}}, "materials.a.rolling_friction"),
    ({"materials": {"a": {"friction": -1.0}, "b": {}}}, "materials.a.friction"),
    ({"mixed": [{"materials": ["a", "z"]}]}, "mixed[0].materials"),
    ({"mixed": [{"materials": ["a", "a"]}]}, "mixed[0].materials"),
    ({"mixed": [{"materials": ["a", "b"]}, {"materials": ["b", "a"]}]}, "mixed[1].materials"),
    ({"mixed": [{"materials": ["a", "b"], "k_load": 50.0, "k_unload": 10.0}]}, "mixed[0].k_unload"),
])
def test_bad_material_settings_name_the_field(change, field):
    data = _sections()
    for k, v in change.items():
        if isinstance(v, dict) and k in data:
            data[k] = {**data[k], **v} if k != "materials" else v
        else:
            data[k] = v
    with pytest.raises(ChuteflowError) as err:
        Config.from_dict(data).resolved()
    assert field in str(err.value)


def test_materials_need_particles_materials_and_the_toml_round_trips():
    with pytest.raises(ChuteflowError, match="materials.a: defined but unused") as err:
        Config.from_dict({"materials": {"a": {}}})
    # a whole-config check names its own field: no empty one, and not the whole config as its value
    assert str(err.value).startswith("materials.a: defined but unused"), str(err.value)
    cfg = Config.from_dict(_sections(a={"friction": 0.3}, mixed=[{"materials": ["a", "b"], "friction": 0.2}]))
    again = Config.from_dict(__import__("tomllib").loads(cfg.to_toml()))
    assert again == cfg


def test_snapshots_carry_each_spheres_material(tmp_path):
    """OVITO and ParaView colour by it: a ``material`` column in the dump and point data in the VTU (the base's
    index for frozen spheres); one material writes neither."""
    import meshio

    from chuteflow.io.dump import read_dump, write_dump
    from chuteflow.io.vtk import write_vtu

    sim = Simulation(Config.from_dict(_sections(particles={"per_area": 2.0}, base={"kind": "frozen"})))
    st = sim.state
    (frame,) = read_dump(write_dump(tmp_path / "d.lammpstrj", st, sim.step, 0.01, 0.01))
    order = np.argsort(sim.ids)
    np.testing.assert_array_equal(frame.columns["material"], sim.species[order])
    assert set(frame.columns["material"][frame.frozen]) == {2} and set(frame.columns["material"][~frame.frozen]) \
        == {0, 1}
    mesh = meshio.read(write_vtu(tmp_path / "p.vtu", st))
    np.testing.assert_array_equal(mesh.point_data["material"], sim.species[order])
    one = Simulation(Config.from_dict({"particles": {"per_area": 1.0}})).state
    assert one.materials is None
    assert "material" not in read_dump(write_dump(tmp_path / "e.lammpstrj", one, 0, 0.01, 0.01))[0].columns
