"""Every registered law, and every (normal, tangential) pair of them, through the real engine.

Parametrised over ``contact.registry`` (the one list of laws): a law added there gets these tests without a
line written here.  A head-on-and-oblique collision of two spheres in free space (no gravity, no base)
must conserve linear momentum to round-off and angular momentum (orbital + spin, torques r k x T) to
round-off, book its losses so that the energy balance closes, and never pull the spheres together
(F_N >= 0 at every step) where the law declares itself repulsive; head on, it rebounds at the e it was
configured with.
"""

import numpy as np
import pytest

from chuteflow import Config, Simulation
from chuteflow.contact import registry
from chuteflow.errors import ChuteflowError

from ..conftest import box_config

#: every pair of laws that works together (a law that names a partner is tested with it only)
PAIRS = registry.PAIRS
#: the settings a law needs beyond its name, for these collisions (Hertz: a soft material, overlaps ~1 % of
#: d at 0.4 m/s, and the contact time taken at the collisions' relative speed)
NEEDS = {"hertz": {"youngs_modulus": 1e7, "impact_speed": 0.4}}
#: every rolling law, with its parameters for these collisions (mu_r, and a dashpot well below critical)
ROLLING = {name: ({} if name == "none" else {"rolling": name, "rolling_friction": 0.2, "damping_rolling": 2e-3})
           for name in registry.ROLLING}
D = 1e-3


@pytest.mark.parametrize("table", [registry.NORMAL, registry.TANGENTIAL, registry.ROLLING],
                         ids=["normal", "tangential", "rolling"])
def test_each_law_declares_its_name_dispatch_id_history_and_parameters(table):
    ids = [law.id for law in table.values()]
    assert len(set(ids)) == len(ids)
    species = Config.from_dict({"contact": ROLLING["sds"]}).resolved().pair
    for name, law in table.items():
        assert law.name == name and law.history >= 0
        assert all(0 <= c < law.history for c in law.vector_columns)
        p = np.asarray(law.parameters(species), dtype=float)
        assert p.shape == (4,) and np.isfinite(p).all()


@pytest.mark.parametrize("field, table", [("normal", registry.NORMAL), ("tangential", registry.TANGENTIAL),
                                          ("rolling", registry.ROLLING)])
def test_config_accepts_exactly_the_registered_names(field, table):
    for name in table:
        extra = ROLLING[name] if field == "rolling" else {}
        law = table[name]
        if law.partner is not None:  # a law that works with one partner only: named with it
            other = "tangential" if field == "normal" else "normal"
            extra = {other: law.partner, **NEEDS.get(name, {}), **NEEDS.get(law.partner, {})}
        assert getattr(Config.from_dict({"contact": {field: name, **extra}}).contact, field) == name
    with pytest.raises(ChuteflowError) as err:
        Config.from_dict({"contact": {field: "no-such-law"}})
    assert f"contact.{field}" in str(err.value) and all(repr(n) in str(err.value) for n in table)


#: the two spheres' radii (m): equal, and unequal (a polydisperse pair: masses 1 : 0.216, as (r_j / r_i)^3)
RADII = {"equal": (0.5 * D, 0.5 * D), "unequal": (0.5 * D, 0.3 * D)}


def _collide(normal, tangential, friction=0.5, e=0.85, speed=0.2, offset=0.35, radii=RADII["equal"],
             rolling="none"):
    extra = dict(NEEDS.get(normal, {}))
    if rolling != "none" and normal == "hertz":
        extra["k_rolling"] = 1e2  # N/m (the default k_tangential is a modulus with hertz)
    cfg = box_config(contact={"normal": normal, "tangential": tangential, "friction": friction, "restitution": e,
                              **ROLLING[rolling], **extra})
    reach = radii[0] + radii[1]
    pos = np.array([[0.004, 0.005, 0.005], [0.004 + reach + 0.05 * D, 0.005 + offset * reach, 0.005]])
    vel = np.array([[speed, 0.0, 0.01], [-speed, 0.0, -0.01]])
    omg = np.array([[0.0, 0.0, 30.0], [0.0, -20.0, 0.0]])
    return cfg, Simulation.from_arrays(cfg, pos, vel, omg, radii=radii)


def _restitution(normal, sim):
    """The head-on e of this pair: walton-braun sqrt(K1/K2) and hertz (its tsuji dashpot: exact at every speed
    and size, :mod:`chuteflow.contact.hertz`) whatever the masses; linear (LAMMPS hooke, a
    dashpot m* gamma_n v_n with gamma_n set for e at m* = m/2): e = exp(-pi gamma_n / (2 w)),
    w = sqrt(k/m* - gamma_n^2/4), with this pair's m* = m_i m_j / (m_i + m_j)."""
    sp = sim.params.pair
    if normal != "linear":
        return sp.restitution
    m_eff = sim.mass[0] * sim.mass[1] / (sim.mass[0] + sim.mass[1])
    w = np.sqrt(sp.k_load / m_eff - 0.25 * sp.damping_normal**2)
    return float(np.exp(-np.pi * sp.damping_normal / (2 * w)))


def _momenta(sim):
    v, w = sim.synchronous_velocities()
    p = (sim.mass[:, None] * v).sum(axis=0)
    spin = (sim.inertia[:, None] * w).sum(axis=0)
    orbital = np.cross(sim.pos, sim.mass[:, None] * v).sum(axis=0)
    return p, orbital + spin


@pytest.mark.parametrize("rolling", sorted(registry.ROLLING))
@pytest.mark.parametrize("sizes", sorted(RADII))
@pytest.mark.parametrize("normal, tangential", PAIRS)
def test_binary_collision_conserves_momenta_books_its_losses_and_rebounds_at_e(normal, tangential, sizes, rolling):
    """... and a rolling law's torques (M on i, -M on j) leave the angular momentum as it is."""
    cfg, sim = _collide(normal, tangential, radii=RADII[sizes], rolling=rolling)
    p0, l0 = _momenta(sim)
    k0 = sum(sim.kinetic_energy())
    touched, pulled = 0, 0
    unbalanced = np.zeros(3)  # dt sum of alpha k x T: the total torque the r k x T convention leaves (see below)
    for _ in range(3000):
        sim.run(steps=1)
        f = sim.force[0]  # F^(n+1) at x^(n+1), applied by the next kick
        if np.any(f):
            touched += 1
            d = sim.pos[1] - sim.pos[0]
            dist = np.linalg.norm(d)
            k = d / dist
            pulled += bool(f @ k > 1e-12 * np.abs(f).max())  # F_N < 0 would pull i towards j
            t = f - (f @ k) * k
            unbalanced += sim.dt * (sim.radius[0] + sim.radius[1] - dist) * np.cross(k, t)
    assert touched > 20 and (pulled == 0 or not registry.NORMAL[normal].repulsive)
    assert sim.contact_count() == 0, "still in contact at the end"
    p1, l1 = _momenta(sim)
    scale_p = (sim.mass[0] + sim.mass[1]) * 0.2
    np.testing.assert_allclose(p1, p0, rtol=0, atol=1e-12 * scale_p)
    # orbital + spin: x_i x F - x_j x F + r_i k x T + r_j k x T = (r_i + r_j - |x_j - x_i|) k x T = alpha k x T,
    # the torque that the convention r k x T (r the radius, not the distance to the contact point, as LAMMPS)
    # leaves; leap-frog changes L = sum x^(n+1) x m v^(n+1/2) + I w^(n+1/2) by exactly dt times it per step.
    # A torque of the wrong sign or size would change L by O(mu) of m v d
    np.testing.assert_allclose(l1 - l0, unbalanced, rtol=0, atol=1e-6 * np.abs(unbalanced).max() + 1e-14 *
                               scale_p * D)
    assert np.abs(unbalanced).max() < 1e-2 * scale_p * D
    # the energy balance: kinetic energy lost = normal + tangential dissipation booked (no stored energy left)
    lost = k0 - sum(sim.kinetic_energy())
    booked = sim.energy[:, 1].sum() + sim.energy[:, 2].sum()
    # to the leap-frog's O(dt/t_c) at the contact's ends (tests/contact/test_energy_balance.py: <= 0.47 dt/t_c)
    assert lost > 0 and booked == pytest.approx(lost, rel=0.5 * sim.dt / sim.params.contact_time)
    assert sim.energy[:, 2].sum() > 0  # an oblique contact with friction rubs


@pytest.mark.parametrize("sizes", sorted(RADII))
@pytest.mark.parametrize("normal, tangential", PAIRS)
@pytest.mark.parametrize("e", [0.5, 0.85, 1.0])
def test_head_on_rebound_is_the_configured_restitution(normal, tangential, e, sizes):
    """Head on, no spin: v_n' = -e v_n (walton-braun: e = sqrt(K1/K2); linear: its dashpot for e), to the
    O(dt/t_c) of resolving the contact's end in whole steps (1 % at the default dt = t_c/100; e = 0.5 with
    walton-braun, whose unloading lasts a third of t_c, is 0.7 % off)."""
    cfg, sim = _collide(normal, tangential, friction=0.5, e=e, offset=0.0, radii=RADII[sizes])
    sim.omg[:] = 0.0
    sim.vel[:, 2] = 0.0
    v0, _ = sim.synchronous_velocities()
    k0 = sum(sim.kinetic_energy())
    for _ in range(3000):
        sim.run(steps=1)
    # no rubbing head on (round-off leaves ~1e-40 J of tangential motion)
    assert sim.contact_count() == 0 and sim.energy[:, 2].sum() < 1e-12 * k0
    v1, _ = sim.synchronous_velocities()
    rel = sim.dt / sim.params.contact_time
    e_pair = _restitution(normal, sim)
    assert sizes == "unequal" or e_pair == pytest.approx(e, rel=1e-12)
    assert (v1[1, 0] - v1[0, 0]) / (v0[1, 0] - v0[0, 0]) == pytest.approx(-e_pair, rel=rel, abs=1e-12)
    # momentum of unequal masses: m_i v_i + m_j v_j unchanged
    p0, p1 = sim.mass @ v0[:, 0], sim.mass @ v1[:, 0]
    assert p1 == pytest.approx(p0, abs=1e-12 * sim.mass.sum() * 0.2)


@pytest.mark.parametrize("name", sorted(registry.NORMAL))
def test_every_normal_law_declares_its_contact_time(name):
    """The contact duration lives with the law (the automatic dt reads it through the registry): each normal
    law's t_c against its closed form at m* = 7.46e-7 kg, R* = 0.25 mm, 1 m/s."""
    import math
    from types import SimpleNamespace

    from chuteflow.config import contact_duration
    from chuteflow.contact.hertz import elastic_impact

    law = registry.NORMAL[name]
    assert law.contact_time is not None
    m, r, v = 7.46e-7, 2.5e-4, 1.0
    sp = SimpleNamespace(k_load=100.0 if name != "hertz" else 2e8, k_unload=138.4, damping_normal=50.0)
    want = {"walton-braun": 0.5 * math.pi * (math.sqrt(m / 100.0) + math.sqrt(m / 138.4)),
            "linear": math.pi / math.sqrt(100.0 / m - 0.25 * 50.0**2),
            "hertz": elastic_impact(2e8, r, m, v)[1]}[name]
    assert law.contact_time(sp, m, r, v) == pytest.approx(want, rel=1e-12)
    assert contact_duration(name, sp, m, r, v) == law.contact_time(sp, m, r, v)


@pytest.mark.parametrize("name", sorted(registry.NORMAL) + sorted(registry.TANGENTIAL))
def test_every_law_declares_its_default_damping_and_restitution(name):
    """Each law's defaults live with it: the linear dashpot from the restitution (and gamma_t = gamma_n / 2,
    as LAMMPS's NULL), Hertz's tsuji c from it, none for Walton's laws and Mindlin's, and Walton-Braun's
    restitution sqrt(K1/K2) whatever e asked; the config reads them through the registry."""
    import math

    from chuteflow.contact.hertz import restitution_damping
    from chuteflow.contact.linear import damping_for_restitution

    law = registry.NORMAL.get(name) or registry.TANGENTIAL[name]
    kind = "normal" if name in registry.NORMAL else "tangential"
    if kind == "normal":
        got = law.default_damping(0.7, 100.0, 1e-6)
        want = {"linear": damping_for_restitution(0.7, 100.0, 1e-6), "hertz": restitution_damping(0.7)}.get(name, 0.0)
        assert got == want
        e = law.restitution(0.7, 100.0, 400.0) if law.restitution is not None else 0.7
        assert e == (0.5 if name == "walton-braun" else 0.7)
    else:
        assert law.default_damping(40.0) == (20.0 if name == "linear-history" else 0.0)
    # and a run's species carries them: linear's dashpot gives its restitution in a binary impact
    gamma = damping_for_restitution(0.7, 100.0, 1e-6)
    w0 = math.sqrt(100.0 / 1e-6)
    wd = math.sqrt(w0**2 - 0.25 * gamma**2)
    assert math.exp(-0.5 * gamma * math.pi / wd) == pytest.approx(0.7, rel=1e-12)


@pytest.mark.parametrize("name", sorted(registry.NORMAL))
def test_config_reads_what_a_law_declares_of_its_fields(name):
    """The config knows a law by its registry entry, never by its name: the fields only some laws read
    (``config_fields``) refused with the others, which the message names; a law whose stiffnesses follow
    from the materials (``moduli``) needs a Young's modulus, refuses the fields it does not read (``unused``)
    in [contact] and in [base], and takes its stiffnesses from ``moduli``; an impact speed only where the
    contact time depends on it (``speed_dependent``)."""
    law = registry.NORMAL[name]
    contact = {"normal": name, **({"tangential": law.partner} if law.partner else {}), **NEEDS.get(name, {})}
    others = {f for other in registry.NORMAL.values() for f in other.config_fields} - set(law.config_fields)
    for field in sorted(others):
        value = {"damping_model": "tsuji"}.get(field, 0.3)
        with pytest.raises(ChuteflowError) as err:
            Config.from_dict({"contact": {**contact, field: value}})
        readers = [n for n, other in registry.NORMAL.items() if field in other.config_fields]
        assert f"contact.{field}" in str(err.value) and all(repr(n) in str(err.value) for n in readers)
    cfg = Config.from_dict({"contact": contact, "chute": {"gravity": 9.81}})
    assert (cfg.resolved().impact_speed > 0) == law.speed_dependent
    if law.moduli is None:
        with pytest.raises(ChuteflowError, match="base.youngs_modulus"):
            Config.from_dict({"contact": contact, "base": {"youngs_modulus": 1e7}})
        return
    with pytest.raises(ChuteflowError, match="contact.youngs_modulus"):
        Config.from_dict({"contact": {k: v for k, v in contact.items() if k != "youngs_modulus"}})
    for field in law.unused:
        with pytest.raises(ChuteflowError, match=f"contact.{field}.*not used"):
            Config.from_dict({"contact": {**contact, field: 0.5}})
        with pytest.raises(ChuteflowError, match=f"base.{field}.*not used"):
            Config.from_dict({"contact": contact, "base": {field: 0.5}})
    sp = Config.from_dict({"contact": {**contact, "poisson": 0.25}, "base": {"youngs_modulus": 3e7}}).resolved()
    e = contact["youngs_modulus"]
    assert (sp.pair.k_load, sp.pair.k_tangential) == law.moduli(e, 0.25, e, 0.25)
    assert (sp.base.k_load, sp.base.k_tangential) == law.moduli(e, 0.25, 3e7, 0.25)
    assert sp.pair.damping_normal == law.default_damping(sp.pair.restitution, sp.pair.k_load, 0.5 * sp.mass)
