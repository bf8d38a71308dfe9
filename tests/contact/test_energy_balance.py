"""Energy bookkeeping of the tangential laws: the dissipation they book closes the energy balance of a bed.

Every registered tangential law runs a small chute bed through ``Simulation``; over the run the work by
gravity W, the booked normal and tangential dissipation D_n, D_t, the change of kinetic energy dK and of the
stored spring energy dE_s (all J) must satisfy |W - D_n - D_t - dK - dE_s| / max(W, D_n + D_t) < TOLERANCE.

The tolerance is the leap-frog's own error.  The booked losses are the scheme's own work of the contact
forces (the trapezoid over each step's slip) less the change of the stored energy, so the balance is exact
but for the O((omega dt)^2) error of the synchronous velocities and of the contact geometry within a step:
at dt = t_c / 100, (pi / 100)^2 ~ 1e-3 of each impact's energy, of random sign from impact to impact.  Over
the thousands of impacts of the bed it averages to 1e-6 ... 3e-5 (measured, all laws, mu = 1 and 0.4,
2e4 to 2e5 steps), and falls with dt.  TOLERANCE = 1e-4 sits 4x above that; the linear-history law's
former booking, which over-counted (1/2) k_t |ds|^2 per sliding step, gave -1.7e-2 (mu = 1) and -7.7e-2
(mu = 0.4) on these beds.

The normal law paired with each tangential law is ``walton-braun``: its own booking is exact (the loop area
when alpha_max grows), and its F_N is zero before the spheres part, so hardly any energy is left in a
tangential spring when a contact opens.  ``mindlin`` works only with ``hertz`` (its k_t a needs the contact
radius); there the bed is elastic in the normal direction (restitution 1, no dashpot: D_n = 0 exactly), and
the dashpot of ``hertz`` is tested with the ``linear`` law's first-order test below.

With the ``linear`` normal law that is not so: its dashpot makes F_N attractive as the spheres part, the cap
|T| <= mu |F_N| then leaves the tangential spring loaded when the contact opens.  ``forces.pair_forces`` and
``forces.gather`` book that spring energy as tangential dissipation when they clear the history of a contact
that ended; before they did, the balance of these beds missed it independently of dt (seed 0, 0.13 s of
flow at each dt; residual at dt = t_c/100, /200, /400):

    linear-history, mu = 1:    +5.9e-4, +1.8e-3, +2.5e-3     walton, mu = 1:    +2.3e-3, +2.4e-3, +2.3e-3
    linear-history, mu = 0.4:  +1.3e-2, +1.9e-2, +1.6e-2     walton, mu = 0.4:  +4.1e-4, +4.5e-4, +4.6e-4

Now what is left falls linearly with dt (seeds 0-5; the spread over the seeds in brackets):

    linear-history, mu = 1:    -3.3e-3, -1.6e-3, -8.0e-4  [3.26 ... 3.32, 0.79 ... 0.82 e-3 at /100, /400]
    linear-history, mu = 0.4:  -4.3e-3, -2.1e-3, -1.0e-3  [3.8 ... 4.7, 0.94 ... 1.11 e-3]
    walton, mu = 1:            +3.9e-4, +2.2e-4, +1.0e-4  [3.7 ... 4.1, 0.96 ... 1.17 e-4]
    walton, mu = 0.4:          |rel| < 5e-5 at every dt (the leap-frog's noise, as with walton-braun)

The first-order part comes with the dashpots: without them (restitution 1, so gamma_n = gamma_t = 0) it goes,
and what is left falls as dt^2 (linear-history, mu = 1: -7.7e-4, -2.3e-4, -6.8e-5; walton, mu = 1: -5.0e-4,
-1.3e-4, -4.2e-5; mu = 0.4: below 3e-5 for both).  The laws book a dashpot's loss as m* gamma v^(n+1/2) .
v^(n+1/2) dt where the leap-frog's work pairs the force with the mean of the velocities on either side of
it, and no law books the last half-step of a contact's force (1/2) T . ds over the drift that parts the
spheres: both are O(dt) of a contact's energy at its ends.  ``test_linear_normal_law_closes_the_balance_to_first_order``
therefore runs each bed at t_c/100 and t_c/400 and asks for both a residual below LINEAR_TOLERANCE at
t_c/400 and a fall with dt (a dt-independent loss, as the old one, fails the second check for every law and
mu, and the first for three of the four).
"""

import numpy as np
import pytest

from chuteflow import Config, Simulation
from chuteflow.contact import linear
from chuteflow.contact.registry import PAIRS, TANGENTIAL

TOLERANCE = 1e-4
#: the normal law each tangential law is paired with (see the module docstring)
PAIRED_NORMAL = "walton-braun"
#: the Hertz material of these beds: E = 1e7 Pa (peak overlaps ~1 % of d at 1 m/s)
HERTZ = {"youngs_modulus": 1e7}


def paired_normal(tangential):
    """The normal law a tangential law is tested with: its partner if it names one, else walton-braun."""
    return TANGENTIAL[tangential].partner or PAIRED_NORMAL
STEPS = 50_000  # ~0.13 s of a 125-sphere bed at t_c/100: ~500 contact durations, ~1 s on one core


#: the bed's sizes: equal spheres, and a polydisperse bed (uniform in [0.7 d, 1.3 d], masses as d^3)
SIZES = {"mono": {}, "poly": {"distribution": "uniform", "spread": 0.3}}


def _bed(normal, tangential, friction, dt="auto", sizes="mono", **contact):
    """125 spheres (5 per d^2) on a 5 d x 5 d flat base at 17 degrees, pairs and base of friction mu."""
    if normal == "hertz":
        contact = {**HERTZ, **contact}
        if contact.get("rolling", "none") != "none":
            contact.setdefault("k_rolling", 28.6)  # N/m, the other laws' default 2/7 K1
    return Config.from_dict({
        "contact": {"normal": normal, "tangential": tangential, "friction": friction, **contact},
        "base": {"friction": friction},
        "chute": {"angle": 17.0, "length": 5e-3, "width": 5e-3},
        "particles": {"per_area": 5.0, **SIZES[sizes]},
        "init": {"seed": 0},
        "run": {"dt": dt},
    })


def balance(cfg, steps=STEPS):
    """Run ``steps`` steps from the start; return (relative residual, dict of W, D_n, D_t, dK, dE_s in J)."""
    sim = Simulation(cfg)
    k0 = sum(sim.kinetic_energy())
    s0 = sum(sim.stored_energy())
    e0 = sim.energy.sum(axis=0).copy()
    sim.run(steps=steps)
    w, dn, dt = sim.energy.sum(axis=0) - e0
    dk = sum(sim.kinetic_energy()) - k0
    ds = sum(sim.stored_energy()) - s0
    parts = dict(W=w, D_n=dn, D_t=dt, dK=dk, dE_s=ds)
    return (w - dn - dt - dk - ds) / max(w, dn + dt), parts


#: rolling resistance (contact.rolling = "sds", pairs and base): its losses go to D_t, its spring to E_s.
#: Without its dashpot the balance closes as for the other laws (measured +5e-6, +9e-6 with the two
#: tangential laws at mu = 1); the dashpot's booking is first order in dt, as every dashpot's (below)
ROLLING = {"none": {}, "sds": {"rolling": "sds", "rolling_friction": 0.1, "damping_rolling": 0.0}}


@pytest.mark.parametrize("rolling", sorted(ROLLING))
@pytest.mark.parametrize("sizes", sorted(SIZES))
@pytest.mark.parametrize("friction", [1.0, 0.4])
@pytest.mark.parametrize("tangential", sorted(TANGENTIAL))
def test_booked_dissipation_closes_the_energy_balance(tangential, friction, sizes, rolling):
    normal = paired_normal(tangential)
    elastic = {"restitution": 1.0} if normal == "hertz" else {}
    rel, parts = balance(_bed(normal, tangential, friction, sizes=sizes, **ROLLING[rolling], **elastic))
    # the bed really flows, collides and rubs: gravity's work goes mostly into friction
    assert parts["W"] > 0 and parts["D_t"] > 0.3 * parts["W"]
    assert parts["D_n"] > 0 if not elastic else parts["D_n"] == 0.0
    assert abs(rel) < TOLERANCE, f"{tangential}, mu = {friction}: residual {rel:+.3e} of the throughput, {parts}"


#: dt = t_c / LINEAR_DT_FINE for the linear normal law's tolerance; its residual is first order in dt
LINEAR_DT_COARSE, LINEAR_DT_FINE = 100, 400
#: |residual| at t_c/400: the largest measured (1.1e-3, linear-history, mu = 0.4, seeds 0-5) x 1.8; at
#: t_c/400 this is 0.8 dt/t_c, against a measured slope of at most 0.47 dt/t_c (module docstring)
LINEAR_TOLERANCE = 2e-3


#: the normal laws with a dashpot, with each tangential law they work with
DASHPOT_PAIRS = [(n, t) for n, t in PAIRS if n in ("linear", "hertz")]


@pytest.mark.parametrize("friction", [1.0, 0.4])
@pytest.mark.parametrize("normal, tangential", DASHPOT_PAIRS)
def test_linear_normal_law_closes_the_balance_to_first_order(normal, tangential, friction):
    """The same bed with the ``linear`` normal law (or ``hertz``, whose tsuji dashpot is booked the same way),
    0.13 s of flow at t_c/100 and at t_c/400 (~4 s)."""
    tc = Simulation(_bed(normal, tangential, friction)).params.contact_time
    rel = {}
    for f in (LINEAR_DT_COARSE, LINEAR_DT_FINE):
        rel[f], parts = balance(_bed(normal, tangential, friction, dt=tc / f), steps=STEPS * f // 100)
        assert parts["W"] > 0 and parts["D_n"] > 0 and parts["D_t"] > 0.3 * parts["W"]
    coarse, fine = rel[LINEAR_DT_COARSE], rel[LINEAR_DT_FINE]
    where = f"{tangential}, mu = {friction}: residual {coarse:+.3e} at t_c/100, {fine:+.3e} at t_c/400"
    assert abs(fine) < LINEAR_TOLERANCE, where
    # first order predicts a quarter; TOLERANCE is the noise floor of a balance that closes
    assert abs(fine) < 0.5 * abs(coarse) + TOLERANCE, f"does not fall with dt: {where}"


@pytest.mark.parametrize("tangential", sorted(TANGENTIAL))
def test_rolling_dashpot_closes_the_balance_to_first_order(tangential):
    """Rolling sds with a dashpot gamma_r = 2e-3 N s/m (mu_r = 0.1, mu = 1), at t_c/100 and t_c/400: the
    dashpot's loss is booked with u^(n+1/2) paired with itself, as the tangential dashpot's, so the residual
    is first order in dt (measured -3.1e-3, -3.2e-3 at t_c/100; -4.7e-4, -7.1e-4 at t_c/400)."""
    rolling = dict(ROLLING["sds"], damping_rolling=2e-3)
    normal = paired_normal(tangential)
    tc = Simulation(_bed(normal, tangential, 1.0, **rolling)).params.contact_time
    rel = {}
    for f in (LINEAR_DT_COARSE, LINEAR_DT_FINE):
        rel[f], parts = balance(_bed(normal, tangential, 1.0, dt=tc / f, **rolling), steps=STEPS * f // 100)
        assert parts["W"] > 0 and parts["D_t"] > 0.3 * parts["W"]
    coarse, fine = rel[LINEAR_DT_COARSE], rel[LINEAR_DT_FINE]
    where = f"{tangential}: residual {coarse:+.3e} at t_c/100, {fine:+.3e} at t_c/400"
    assert abs(fine) < LINEAR_TOLERANCE, where
    assert abs(fine) < 0.5 * abs(coarse) + TOLERANCE, f"does not fall with dt: {where}"


# --- the linear-history law's booking, step by step -----------------------------------------------------
def _trapezoid_less_stored(kt, gt, m, k, ds, vt, s_old, s_new):
    """m* gamma_t v_t . ds + k_t (s_old + s_new)/2 . ds - [k_t |s_new|^2 / 2 - k_t |s_old|^2 / 2] (J)."""
    return m * gt * vt @ ds + kt * 0.5 * (s_old + s_new) @ ds - 0.5 * kt * (s_new @ s_new - s_old @ s_old)


@pytest.mark.parametrize("fn", [10.0, 1e-3, 1e-6], ids=["sticking", "sliding", "sliding-hard"])
def test_linear_history_books_the_trapezoid_work_less_the_stored_change(fn, rng):
    """For random contacts, sticking or sliding, with a history off the new tangent plane and a dashpot."""
    kt, mu, m = 1e4, 0.5, 0.5
    for _ in range(50):
        k = rng.normal(size=3)
        k /= np.linalg.norm(k)
        s_old = rng.normal(scale=1e-6, size=3)
        vt = rng.normal(scale=1e-3, size=3)
        vt -= (vt @ k) * k
        ds = vt * 1e-4
        gt = rng.uniform(0.0, 50.0)
        tx, ty, tz, diss, sx, sy, sz = linear.tangential_force(kt, mu, gt, gt / kt, *k, *ds, *vt, fn, m, *s_old)
        s_new = np.array([sx, sy, sz])
        t = np.array([tx, ty, tz])
        sliding = np.linalg.norm(kt * (s_old - (s_old @ k) * k + ds) + m * gt * vt) > mu * fn
        assert sliding == (fn < 1.0)
        np.testing.assert_allclose(t, kt * s_new + m * gt * vt, rtol=1e-9, atol=1e-12 * mu * fn)
        expected = _trapezoid_less_stored(kt, gt, m, k, ds, vt, s_old, s_new)
        scale = abs(m * gt * vt @ ds) + kt * (s_old @ s_old + s_new @ s_new)
        assert diss == pytest.approx(expected, rel=0, abs=1e-12 * scale)
