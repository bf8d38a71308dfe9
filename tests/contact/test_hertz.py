"""Hertz-Mindlin (contact.normal = "hertz", contact.tangential = "mindlin") against closed forms.

The law's functions against Hertz's and Mindlin's formulas; the restitution of its tsuji dashpot against an
independent integration of the impact; binary impacts through the engine against Hertz's peak overlap and
duration (Johnson 1985, section 11.1) and the configured restitution at several speeds; the mixing of two
materials; the settings it refuses.  The energy balance of a bed with it: tests/contact/test_energy_balance.py;
momenta and rebounds of every law: tests/contact/test_registry.py; LAMMPS: benchmarks/vs_lammps_hertz.py.
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from chuteflow import Config, Simulation
from chuteflow.contact import hertz
from chuteflow.errors import ChuteflowError

from ..conftest import box_config

D = 1e-3
E, NU = 1e7, 0.3


def test_mixing_is_lammps_mix_stiffness_e_and_g():
    # one material: E* = E / (2 (1 - nu^2)), G* = E / (4 (2 - nu)(1 + nu)) (LAMMPS's wall forms)
    assert hertz.effective_modulus(E, NU, E, NU) == pytest.approx(E / (2 * (1 - NU**2)), rel=1e-15)
    assert hertz.effective_shear_modulus(E, NU, E, NU) == pytest.approx(E / (4 * (2 - NU) * (1 + NU)), rel=1e-15)
    # a rigid partner leaves the sphere's own compliance
    assert hertz.effective_modulus(E, NU, 1e30, 0.2) == pytest.approx(E / (1 - NU**2), rel=1e-12)


def test_resolved_parameters_mix_the_spheres_and_the_base():
    cfg = Config.from_dict({"contact": {"normal": "hertz", "tangential": "mindlin", "youngs_modulus": E,
                                        "poisson": NU, "restitution": 0.7, "damping_tangential": 0.5},
                            "base": {"youngs_modulus": 4 * E, "poisson": 0.1, "restitution": 0.5}})
    p = cfg.resolved()
    assert p.pair.k_load == pytest.approx(4 / 3 * E / (2 * (1 - NU**2)), rel=1e-15)
    assert p.pair.k_tangential == pytest.approx(8 * E / (4 * (2 - NU) * (1 + NU)), rel=1e-15)
    assert p.base.k_load == pytest.approx(4 / 3 / ((1 - NU**2) / E + (1 - 0.01) / (4 * E)), rel=1e-15)
    assert p.base.k_tangential == pytest.approx(8 / (2 * 1.7 * 1.3 / E + 2 * 1.9 * 1.1 / (4 * E)), rel=1e-15)
    assert p.pair.damping_normal == pytest.approx(hertz.restitution_damping(0.7), rel=1e-15)
    assert p.base.damping_normal == pytest.approx(hertz.restitution_damping(0.5), rel=1e-15)
    assert p.pair.damping_tangential == 0.5 and p.pair.damping_kind == "tsuji"
    # dt: the two smallest spheres' elastic impact at 10 sqrt(g d), as a fraction
    m = cfg.particles.reference_mass
    _, tc = hertz.elastic_impact(p.pair.k_load, D / 4, m / 2, 10 * math.sqrt(9.81 * D))
    assert p.contact_time == pytest.approx(min(tc, p.contact_time), rel=1e-15) and p.dt == pytest.approx(
        p.contact_time / 100, rel=1e-15)


def test_normal_force_and_energy_are_hertz():
    k_h, r_eff, m_eff, c = 4 / 3 * 5e6, 2.5e-4, 6e-7, 0.3
    for overlap in (1e-7, 3e-6, 2e-5):
        for v in (0.0, 0.2, -0.1):
            fn, loss, a, eta = hertz.normal_force(k_h, c, hertz.TSUJI, overlap, v, 1e-6, m_eff, r_eff)
            assert a == pytest.approx(math.sqrt(r_eff * overlap), rel=1e-15)
            # F = (4/3) E* sqrt(R*) delta^(3/2) + c sqrt(m* (4/3) E* sqrt(R* delta)) v
            spring = k_h * math.sqrt(r_eff) * overlap**1.5
            assert eta == pytest.approx(c * math.sqrt(m_eff * k_h * a), rel=1e-14)
            assert fn == pytest.approx(spring + eta * v, rel=1e-14, abs=1e-14 * spring)
            assert loss == pytest.approx(eta * v * v * 1e-6, rel=1e-14, abs=1e-30)
            fv, _, _, eta_v = hertz.normal_force(k_h, 40.0, hertz.VISCOELASTIC, overlap, v, 1e-6, m_eff, r_eff)
            assert eta_v == pytest.approx(40.0 * m_eff * a, rel=1e-14)
        work, _ = quad(lambda x: k_h * math.sqrt(r_eff) * x**1.5, 0.0, overlap, epsabs=0, epsrel=1e-12)
        assert hertz.normal_energy(k_h, overlap, r_eff) == pytest.approx(work, rel=1e-10)


def _dimensionless_restitution(c):
    """e of x'' = -x^(3/2) - c x^(1/4) x', x(0) = 0, x'(0) = 1 (the impact in units of its scales)."""
    def rhs(_s, y):
        x = max(y[0], 0.0)
        return [y[1], -(x**1.5) - c * x**0.25 * y[1]]

    def parted(_s, y):
        return y[0]

    parted.terminal, parted.direction = True, -1
    sol = solve_ivp(rhs, (0.0, 100.0), [0.0, 1.0], events=parted, rtol=1e-11, atol=1e-13, first_step=1e-7,
                    max_step=0.01)
    return -sol.y_events[0][0][1]


@pytest.mark.parametrize("e", [0.1, 0.3, 0.5, 0.7, 0.85, 0.95, 0.99])
def test_tsuji_damping_for_restitution_is_exact(e):
    """The closed form c(e) (LAMMPS coeff_restitution; Antypov & Elliott 2011) against the impact's ODE."""
    assert _dimensionless_restitution(hertz.restitution_damping(e)) == pytest.approx(e, rel=1e-8)
    ln = math.log(e)  # LAMMPS gran_sub_mod_damping.cpp, coeff_restitution for a non-hooke law
    assert hertz.restitution_damping(e) == pytest.approx(-math.sqrt(1.5) * 2 * math.sqrt(5 / 6) * ln /
                                                         math.sqrt(math.pi**2 + ln**2), rel=1e-14)
    assert hertz.restitution_damping(1.0) == 0.0


def _impact(speed, e=0.85, **contact):
    """Two equal spheres head on at relative speed ``speed`` (m/s); returns (sim, e, peak overlap, duration)."""
    cfg = box_config(contact={"normal": "hertz", "tangential": "mindlin", "youngs_modulus": E, "poisson": NU,
                              "restitution": e, "impact_speed": speed, **contact})
    pos = np.array([[0.004, 0.005, 0.005], [0.004 + D + 1e-6, 0.005, 0.005]])
    vel = np.array([[0.5 * speed, 0.0, 0.0], [-0.5 * speed, 0.0, 0.0]])
    sim = Simulation.from_arrays(cfg, pos, vel, np.zeros((2, 3)))
    peak, steps = 0.0, 0
    for _ in range(20000):
        sim.run(steps=1)
        overlap = D - (sim.pos[1, 0] - sim.pos[0, 0])
        if overlap > 0:
            steps += 1
            peak = max(peak, overlap)
        elif steps:
            break
    v, _ = sim.synchronous_velocities()
    return sim, (v[1, 0] - v[0, 0]) / speed, peak, steps * sim.dt


@pytest.mark.parametrize("speed", [0.05, 0.5, 5.0])
def test_elastic_impact_has_hertz_peak_overlap_and_duration(speed):
    """e = 1: delta_max = (5 m* v^2 / (4 k_h sqrt(R*)))^(2/5), t_c = 2.9432 delta_max / v, rebound at v."""
    sim, e, peak, duration = _impact(speed, e=1.0)
    p = sim.params.pair
    want_peak, want_tc = hertz.elastic_impact(p.k_load, D / 4, 0.5 * sim.mass[0], speed)
    rel = sim.dt / want_tc  # dt = t_c / 100: the peak and the ends are resolved in whole steps
    assert peak == pytest.approx(want_peak, rel=rel**2 * 10)
    assert duration == pytest.approx(want_tc, abs=1.01 * sim.dt)
    assert e == pytest.approx(1.0, abs=1e-4)
    # no dissipation booked by an elastic contact; the energy returns to the spheres
    assert sim.energy[:, 1].sum() == 0.0


def test_tsuji_restitution_is_the_same_at_every_speed_and_viscoelastic_falls_with_speed():
    es = [_impact(v, e=0.7)[1] for v in (0.05, 0.5, 5.0)]
    # to the O(dt/t_c) of the contact's ends in whole steps (dt = t_c/100 at each speed; measured 4-6e-4)
    np.testing.assert_allclose(es, 0.7, rtol=1e-3)
    # eta = eta_0 m* a: measured 0.83, 0.74, 0.63 at 0.05, 0.5, 5 m/s
    visco = [_impact(v, e=0.7, damping_model="viscoelastic", damping_normal=1e8)[1] for v in (0.05, 0.5, 5.0)]
    assert visco[0] > visco[1] + 0.05 > visco[2] + 0.1


def _mindlin(k_t, mu, x_t, s, ds, vt, fn, a, eta, a_old, k=(0.0, 0.0, 1.0)):
    return hertz.tangential_force(k_t, mu, x_t, *k, *ds, *vt, fn, a, eta, *s, a_old)


def test_mindlin_stiffness_is_k_t_a_with_coulomb_cap():
    k_t, a = 8 * 2e6, 3e-5
    ds = np.array([1e-8, -2e-8, 0.0])
    tx, ty, tz, diss, *s = _mindlin(k_t, 0.5, 0.0, np.zeros(3), ds, ds / 1e-6, 1.0, a, 0.0, 0.0)
    np.testing.assert_allclose([tx, ty, tz], k_t * a * ds, rtol=1e-14)
    np.testing.assert_allclose(s, ds, rtol=1e-15)
    # sliding: |T| = mu F_N along the trial force, history reset to the capped force's spring
    big = 1e3 * ds
    tx, ty, tz, diss, *s = _mindlin(k_t, 0.5, 0.0, np.zeros(3), big, big / 1e-6, 1e-3, a, 0.0, 0.0)
    t = np.array([tx, ty, tz])
    assert np.linalg.norm(t) == pytest.approx(0.5e-3, rel=1e-14)
    np.testing.assert_allclose(t / np.linalg.norm(t), big / np.linalg.norm(big), rtol=1e-12)
    np.testing.assert_allclose(k_t * a * np.array(s), t, rtol=1e-12)
    assert diss > 0
    # the dashpot: x_t times the normal dashpot's coefficient
    vt = np.array([0.0, 1e-3, 0.0])
    tx, ty, tz, *_ = _mindlin(k_t, 10.0, 0.4, np.zeros(3), np.zeros(3), vt, 1.0, a, 2e-3, a)
    np.testing.assert_allclose([tx, ty, tz], 0.4 * 2e-3 * vt, rtol=1e-14)


def test_mindlin_books_the_trapezoid_work_less_the_change_of_its_energy(rng):
    """A sticking contact whose radius changes: D = (T_old + T_new)/2 . ds - [E(s_new, a) - E(s_old, a_old)],
    T_old = k_t a_old s_old, E = (1/2) k_t a |s|^2 (no dashpot, k = z, s in the plane)."""
    k_t = 8 * 2e6
    for _ in range(30):
        a_old, a = rng.uniform(1e-5, 4e-5, size=2)
        s_old = np.append(rng.normal(scale=1e-7, size=2), 0.0)
        ds = np.append(rng.normal(scale=1e-8, size=2), 0.0)
        tx, ty, tz, diss, *s_new = _mindlin(k_t, 1e9, 0.0, s_old, ds, ds / 1e-6, 1.0, a, 0.0, a_old)
        s_new = np.array(s_new)
        np.testing.assert_allclose(s_new, s_old + ds, rtol=1e-14)
        work = 0.5 * (k_t * a_old * s_old + k_t * a * s_new) @ ds
        change = hertz.tangential_energy(k_t, *s_new, a) - hertz.tangential_energy(k_t, *s_old, a_old)
        assert diss == pytest.approx(work - change, rel=0, abs=1e-12 * k_t * a * (s_new @ s_new))


@pytest.mark.parametrize("contact, base, field", [
    ({"normal": "hertz", "tangential": "mindlin"}, {}, "contact.normal"),  # no modulus
    ({"normal": "hertz", "youngs_modulus": E}, {}, "contact.tangential"),  # walton's law with hertz
    ({"tangential": "mindlin"}, {}, "contact.normal"),  # mindlin without hertz
    ({"normal": "hertz", "tangential": "mindlin", "youngs_modulus": E, "k_load": 1e3}, {}, "contact.k_load"),
    ({"normal": "hertz", "tangential": "mindlin", "youngs_modulus": E, "poisson": 0.6}, {}, "contact.poisson"),
    ({"normal": "hertz", "tangential": "mindlin", "youngs_modulus": -1.0}, {}, "contact.youngs_modulus"),
    ({"normal": "hertz", "tangential": "mindlin", "youngs_modulus": E, "damping_model": "viscoelastic"}, {},
     "contact.damping_model"),
    ({"normal": "hertz", "tangential": "mindlin", "youngs_modulus": E, "rolling": "sds",
      "rolling_friction": 0.1}, {}, "contact.rolling"),
    ({"youngs_modulus": E}, {}, "contact.youngs_modulus"),  # a modulus for walton-braun
    ({}, {"youngs_modulus": E}, "base.youngs_modulus"),
    ({"normal": "hertz", "tangential": "mindlin", "youngs_modulus": E}, {"k_load": 50.0}, "base.k_load"),
])
def test_bad_hertz_settings_name_the_field(contact, base, field):
    with pytest.raises(ChuteflowError) as err:
        Config.from_dict({"contact": contact, "base": base}).resolved()
    assert field in str(err.value)


def test_hertz_rolling_stiffness_takes_the_reduced_form_like_the_other_laws():
    cfg = Config.from_dict({"contact": {"normal": "hertz", "tangential": "mindlin", "youngs_modulus": E,
                                        "rolling": "sds", "rolling_friction": 0.1, "k_rolling": "100 K*"}})
    p = cfg.resolved()
    m, d, g = cfg.particles.reference_mass, cfg.particles.diameter, cfg.chute.gravity
    assert p.pair.k_rolling == pytest.approx(100 * m * g / d, rel=1e-12) and p.base.k_rolling == p.pair.k_rolling


def test_hertz_without_gravity_needs_an_impact_speed():
    with pytest.raises(ChuteflowError) as err:
        box_config(contact={"normal": "hertz", "tangential": "mindlin", "youngs_modulus": E}).resolved()
    assert "contact.impact_speed" in str(err.value)
