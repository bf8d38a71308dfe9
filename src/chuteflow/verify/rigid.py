"""Rigid-body checks: one sphere on the inclined base plane, and oblique impacts on it (full engine).

Incline.  ``Simulation.from_arrays`` does not accept a sphere pressed into the base, so the sphere is put
down touching the plane and then given the static overlap delta = m g cos(theta) / K1 with alpha_max =
delta in its base-contact history -- the state of a sphere that has settled on the plane (a walton-braun
contact has no damping on its unloading line, so a sphere dropped onto the plane would bounce there for
ever with F_N between 0 and 2 m g cos(theta)).  ``Simulation._start`` then computes F^0 and the leap-frog
half-step velocities for that state exactly as for any other start.  From there the engine runs unaided:

* from rest on a slope with tan(theta) <= 7 mu / 2 the sphere rolls: a = (5/7) g sin(theta);
* from rest on a steeper slope it slides: a = g (sin(theta) - mu cos(theta)), spin-up 5 mu g cos(theta)/(2r),
  and dissipates mu F_N per unit slip (``sim.energy[:, 2]``);
* launched at v0 without spin on a gentle slope it slides (same a and spin-up) until v = omega r, then rolls.

Accelerations are least-squares slopes of the synchronous velocities over windows that start after the
tangential spring's start-up transient.

Oblique impacts.  A sphere hits the plane at 0.1 m/s at incidence angles 5..85 degrees (from the normal), no
gravity, for gamma = 1/3 and 0.  A contact "slides throughout" when |T| = mu F_N at every step it carries
load (read from ``sim.force``); for those the rebound must equal the rigid-body sliding solution
(Chung & Ooi 2011, tests 6-7).  The others are reported for information.  Which angles slide throughout
depends on gamma and, for gamma > 0, on dt: Eq. (1) softens the contact as |T| nears mu F_N, so while F_N
grows the force can lag just below the cap.

Oblique sphere-sphere impact.  Sphere 0 hits sphere 1 (at rest) at 85 degrees incidence, sliding throughout:
the normal and tangential impulses and the equal spins of both spheres about k x t (pair kernel, torques on
both spheres, gather), and momentum conservation to rounding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import Config
from ..simulation import Simulation
from . import closed_forms as cf
from .core import Check, worst_case

MU = 0.4
G = 9.8
TOL_ACCEL = 0.005  # issue 3: accelerations within 0.5 %
TOL_OBLIQUE = 0.005  # the issue names none for the rebound and energy rows: 0.5 % as well
TOL_ENERGY = 0.005
OBLIQUE_SPEED = 0.1  # m/s
OBLIQUE_ANGLES = tuple(range(5, 90, 5))  # degrees from the normal
SLIDING_RTOL = 1e-9  # |T| >= mu F_N (1 - SLIDING_RTOL) counts as sliding
#: run lengths and fit windows (s); the tangential spring's start-up and stick-in transients last ~1 ms
ROLL_DURATION, ROLL_FIT_FROM = 0.02, 0.005
SLIDE_DURATION, SLIDE_FIT_FROM = 0.015, 0.0025
LAUNCH_DURATION, LAUNCH_ROLL_SETTLE = 0.03, 0.005
REF_RB = "rigid sphere, I = 2/5 m r^2"
REF_OBL = "Chung & Ooi 2011 tests 6-7 (sliding solution)"


def incline_config(theta_deg: float, gamma: float = 1.0 / 3.0, rolling_friction: float | None = None) -> Config:
    rolling = {} if rolling_friction is None else {"rolling": "sds", "rolling_friction": rolling_friction}
    return Config(
        chute={"angle": theta_deg, "gravity": G},
        contact={"gamma": gamma, "friction": MU, **rolling},
        base={"friction": MU},
        run={"threads": 1},
    )


def resting_sphere(cfg: Config, v0: float = 0.0, w0: float = 0.0) -> Simulation:
    """One sphere settled on the base plane (static overlap, walton-braun alpha_max), moving at v0 down-slope
    with spin w0 (rad/s, about +y: rolling down-slope is w0 = v0 / r)."""
    p = cfg.resolved()
    r = p.radius
    sim = Simulation.from_arrays(cfg, [[0.5 * p.length, 0.5 * p.width, r]], [[v0, 0.0, 0.0]], [[0.0, w0, 0.0]])
    delta = -p.gravity[2] * p.mass / p.base.k_load
    sim.pos[0, 2] = r - delta
    sim.base_hist[0, :] = 0.0
    sim.base_hist[0, 0] = delta  # alpha_max: loaded to the static overlap
    sim.vel[0] = (v0, 0.0, 0.0)
    sim.omg[0] = (0.0, w0, 0.0)
    sim._start()  # F^0 at the settled state and the leap-frog half-step velocities, as for any start
    sim.energy[:] = 0.0
    return sim


@dataclass
class Track:
    t: np.ndarray  # s
    v: np.ndarray  # m/s, down-slope velocity of the centre
    wr: np.ndarray  # m/s, omega_y r
    diss_t: np.ndarray  # J, cumulative tangential dissipation
    fn: np.ndarray  # N, normal force from the plane


def run_incline(cfg: Config, duration: float, v0: float = 0.0, w0: float = 0.0) -> tuple[Track, Simulation]:
    """Run the settled sphere (down-slope speed v0, spin w0 about +y) for ``duration`` (s), recording every
    step."""
    sim = resting_sphere(cfg, v0, w0)
    steps = int(round(duration / sim.dt))
    r = sim.params.radius
    t, v, wr, e2, fn = [], [], [], [], []

    def record(s: Simulation) -> None:
        vel, omg = s.synchronous_velocities()
        t.append(s.time)
        v.append(vel[0, 0])
        wr.append(omg[0, 1] * r)
        e2.append(s.energy[0, 2])
        fn.append(s.force[0, 2])

    record(sim)
    sim.run(steps=steps, callback=record, interval=1)
    return Track(*(np.array(x) for x in (t, v, wr, e2, fn))), sim


def slope(t: np.ndarray, y: np.ndarray) -> float:
    """Least-squares slope dy/dt."""
    tt = t - t.mean()
    return float(np.dot(tt, y - y.mean()) / np.dot(tt, tt))


def _crossing(t: np.ndarray, y: np.ndarray) -> tuple[int, float]:
    """First index k with y[k] <= 0 and the interpolated time of the crossing."""
    k = int(np.argmax(y <= 0.0))
    return k, float(t[k - 1] + y[k - 1] / (y[k - 1] - y[k]) * (t[k] - t[k - 1]))


def incline_checks() -> list[Check]:
    checks = []
    group = "rigid body: sphere on the incline"
    for theta_deg in (17.0, 45.0):
        th = math.radians(theta_deg)
        assert cf.rolls(th, MU)
        tr, _ = run_incline(incline_config(theta_deg), ROLL_DURATION)
        w = tr.t >= ROLL_FIT_FROM
        a = cf.rolling_acceleration(G, th)
        lab = f"theta = {theta_deg:g} deg (tan <= 3.5 mu)"
        checks.append(
            Check(
                group,
                f"rolls from rest: a = 5/7 g sin(theta), {lab}",
                a,
                slope(tr.t[w], tr.v[w]),
                TOL_ACCEL,
                "m/s^2",
                reference=REF_RB,
            )
        )
        checks.append(
            Check(
                group,
                f"rolls from rest: r d(omega)/dt = a, {lab}",
                a,
                slope(tr.t[w], tr.wr[w]),
                TOL_ACCEL,
                "m/s^2",
                reference=REF_RB,
            )
        )
    # steep: slides throughout from rest
    theta_deg = 60.0
    th = math.radians(theta_deg)
    assert not cf.rolls(th, MU)
    cfg = incline_config(theta_deg)
    tr, sim = run_incline(cfg, SLIDE_DURATION)
    w = tr.t >= SLIDE_FIT_FROM
    lab = f"theta = {theta_deg:g} deg (tan > 3.5 mu)"
    checks.append(
        Check(
            group,
            f"slides from rest: a = g(sin - mu cos), {lab}",
            cf.sliding_acceleration(G, th, MU),
            slope(tr.t[w], tr.v[w]),
            TOL_ACCEL,
            "m/s^2",
            reference=REF_RB,
        )
    )
    r = sim.params.radius
    checks.append(
        Check(
            group,
            f"slides from rest: d(omega)/dt = 5 mu g cos/(2r), {lab}",
            cf.sliding_spin_up(G, th, MU, r),
            slope(tr.t[w], tr.wr[w]) / r,
            TOL_ACCEL,
            "rad/s^2",
            reference=REF_RB,
        )
    )
    slip = tr.v[w] - tr.wr[w]
    tw = tr.t[w]
    slip_distance = float(np.sum(0.5 * (slip[1:] + slip[:-1]) * np.diff(tw)))
    fn = sim.params.mass * G * math.cos(th)
    checks.append(
        Check(
            group,
            f"sliding: tangential dissipation = mu F_N x slip distance, {lab}",
            MU * fn * slip_distance,
            float(tr.diss_t[w][-1] - tr.diss_t[w][0]),
            TOL_ENERGY,
            "J",
            reference="frictional work; sim.energy[:,2]",
        )
    )
    # launched: slides, then rolls
    theta_deg = 17.0
    th = math.radians(theta_deg)
    v0 = 0.1
    cfg = incline_config(theta_deg)
    tr, sim = run_incline(cfg, LAUNCH_DURATION, v0=v0)
    t_star, v_star = cf.rolling_onset(v0, G, th, MU)
    lab = f"theta = {theta_deg:g} deg, v0 = {v0:g} m/s, no spin"
    w1 = (tr.t > 0.1 * t_star) & (tr.t < 0.9 * t_star)
    checks.append(
        Check(
            group,
            f"launched: slides with a = g(sin - mu cos), {lab}",
            cf.sliding_acceleration(G, th, MU),
            slope(tr.t[w1], tr.v[w1]),
            TOL_ACCEL,
            "m/s^2",
            reference=REF_RB,
        )
    )
    checks.append(
        Check(
            group,
            f"launched: spin-up 5 mu g cos/(2r), {lab}",
            cf.sliding_spin_up(G, th, MU, r),
            slope(tr.t[w1], tr.wr[w1]) / r,
            TOL_ACCEL,
            "rad/s^2",
            reference=REF_RB,
        )
    )
    k, t_roll = _crossing(tr.t, tr.v - tr.wr)
    v_roll = float(np.interp(t_roll, tr.t, tr.v))
    checks.append(
        Check(
            group,
            f"launched: v = omega r reached at v* = v0 (5/2) mu cos/((7/2) mu cos - sin), {lab}",
            v_star,
            v_roll,
            TOL_ACCEL,
            "m/s",
            reference=REF_RB,
            note=f"at t = {t_roll:.5g} s, closed form {t_star:.5g} s",
        )
    )
    w2 = tr.t >= t_roll + LAUNCH_ROLL_SETTLE
    checks.append(
        Check(
            group,
            f"launched: then rolls with a = 5/7 g sin(theta), {lab}",
            cf.rolling_acceleration(G, th),
            slope(tr.t[w2], tr.v[w2]),
            TOL_ACCEL,
            "m/s^2",
            reference=REF_RB,
        )
    )
    return checks


@dataclass
class Oblique:
    incidence: float  # deg
    vt: float  # m/s, tangential velocity after
    vn: float  # m/s, normal (rebound) velocity after
    spin: float  # rad/s, omega_y after
    rebound_angle: float  # deg
    slid_throughout: bool
    sliding_steps: int
    contact_steps: int
    dissipated_t: float  # J


def run_oblique(cfg: Config, incidence_deg: float, speed: float = OBLIQUE_SPEED) -> Oblique:
    p = cfg.resolved()
    r = p.radius
    mu = p.base.friction
    psi = math.radians(incidence_deg)
    vn, vt = speed * math.cos(psi), speed * math.sin(psi)
    gap = 40.37 * p.dt * vn
    sim = Simulation.from_arrays(cfg, [[0.5 * p.length, 0.5 * p.width, r + gap]], [[vt, 0.0, -vn]])
    loaded = sliding = quiet = 0
    for _ in range(100000):
        sim.run(steps=1)
        f = sim.force[0]
        if f[2] > 0.0:
            loaded += 1
            quiet = 0
            if math.hypot(f[0], f[1]) >= mu * f[2] * (1.0 - SLIDING_RTOL):
                sliding += 1
        elif loaded:
            quiet += 1
            if quiet >= 3 and sim.pos[0, 2] >= r:
                break
    else:
        raise RuntimeError(f"oblique impact at {incidence_deg} deg did not end")
    st = sim.state
    v = st.velocities[0]
    w = st.angular_velocities[0]
    return Oblique(
        incidence_deg,
        float(v[0]),
        float(v[2]),
        float(w[1]),
        math.degrees(math.atan2(v[0], v[2])),
        sliding == loaded,
        sliding,
        loaded,
        float(sim.energy[0, 2]),
    )


def oblique_checks(curves: dict) -> list[Check]:
    checks = []
    curve = {}
    for gamma in (1.0 / 3.0, 0.0):
        cfg = Config(
            chute={"angle": 0.0, "gravity": 0.0},
            contact={"gamma": gamma, "friction": MU},
            base={"friction": MU},
            run={"threads": 1},
        )
        p = cfg.resolved()
        e = p.base.restitution
        lab = "1/3" if gamma else "0"
        group = f"rigid body: oblique impacts, gamma = {lab}"
        rows: dict[str, list[dict]] = {"vt": [], "spin": [], "angle": [], "work": []}
        runs = []
        for psi in OBLIQUE_ANGLES:
            ob = run_oblique(cfg, psi)
            runs.append(ob)
            pred = cf.oblique_sliding(OBLIQUE_SPEED, psi, e, MU, p.mass, p.radius)
            if ob.slid_throughout:
                base = {"incidence": psi}
                rows["vt"].append(base | {"expected": pred.tangential_velocity, "measured": ob.vt})
                rows["spin"].append(base | {"expected": pred.spin, "measured": ob.spin})
                rows["angle"].append(base | {"expected": pred.rebound_angle, "measured": ob.rebound_angle})
                rows["work"].append(base | {"expected": pred.frictional_work, "measured": ob.dissipated_t})
        sliding = [ob.incidence for ob in runs if ob.slid_throughout]
        rigid = [psi for psi in OBLIQUE_ANGLES if cf.oblique_gross_sliding(psi, e, MU)]
        note = (
            f"contact slides throughout at {_angles(sliding)} deg; rigid-body criterion "
            f"tan(psi) > 3.5 mu (1+e): {_angles(rigid)} deg"
        )
        span = f"v = {OBLIQUE_SPEED:g} m/s, sliding impacts {_angles(sliding)} deg"
        if sliding:
            checks += [
                worst_case(
                    group,
                    f"rebound tangential velocity v_t - mu(1+e)v_n, {span}",
                    rows["vt"],
                    TOL_OBLIQUE,
                    "m/s",
                    REF_OBL,
                ),
                worst_case(
                    group,
                    f"rebound spin 5 mu (1+e) v_n/(2r), {span}",
                    rows["spin"],
                    TOL_OBLIQUE,
                    "rad/s",
                    REF_OBL,
                ),
                worst_case(
                    group,
                    f"rebound angle atan(v_t'/(e v_n)), {span}",
                    rows["angle"],
                    TOL_OBLIQUE,
                    "deg",
                    REF_OBL,
                ),
                worst_case(
                    group,
                    f"frictional work mu J (v_t - 7/4 mu J/m) = sim.energy[:,2], {span}",
                    rows["work"],
                    TOL_ENERGY,
                    "J",
                    REF_OBL,
                ),
            ]
        info = Check(
            group,
            "number of incidence angles at which the contact slides throughout",
            math.nan,
            float(len(sliding)),
            math.nan,
            info=True,
            note=note,
            cases=[
                {
                    "incidence": ob.incidence,
                    "vt": ob.vt,
                    "vn": ob.vn,
                    "spin": ob.spin,
                    "rebound_angle": ob.rebound_angle,
                    "slid_throughout": ob.slid_throughout,
                    "sliding_steps": ob.sliding_steps,
                    "contact_steps": ob.contact_steps,
                    "dissipated_t": ob.dissipated_t,
                }
                for ob in runs
            ],
        )
        checks.append(info)
        curve[lab] = {
            "runs": runs,
            "e": e,
            "mu": MU,
            "radius": p.radius,
            "mass": p.mass,
            "speed": OBLIQUE_SPEED,
        }
    curves["oblique"] = curve
    return checks


def _angles(a: list[float]) -> str:
    if not a:
        return "none"
    return f"{a[0]:g}..{a[-1]:g}" if len(a) > 1 else f"{a[0]:g}"


#: m/s.  The rigid-body solution takes k fixed; in a real (soft) grazing contact k turns by
#: delta = v sin(psi) t_c / d, which changes v_n by ~ v delta: a relative error ~ tan(psi) delta, proportional to v
#: (1.4 % at 1e-2 m/s, 0.14 % at 1e-3, 0.013 % at 1e-4 for psi = 85 deg, measured)
PAIR_SPEED = 1e-4
PAIR_INCIDENCE = 85.0  # degrees between the relative velocity and the line of centres at contact


@dataclass
class PairImpact:
    dv1: np.ndarray  # velocity change of sphere 1 (m/s)
    dv0: np.ndarray  # velocity change of sphere 0 (m/s)
    w0: np.ndarray  # spin of sphere 0 after (rad/s)
    w1: np.ndarray  # spin of sphere 1 after (rad/s)
    slid_throughout: bool
    sliding_steps: int
    contact_steps: int


def run_oblique_pair(cfg: Config, incidence_deg: float, speed: float = PAIR_SPEED) -> PairImpact:
    """Sphere 0 moving along +x hits sphere 1 (at rest) with the line of centres at contact
    k = (cos psi, 0, sin psi); both high above the base, no gravity."""
    p = cfg.resolved()
    r, d = p.radius, p.diameter
    mu = p.pair.friction
    psi = math.radians(incidence_deg)
    k = np.array([math.cos(psi), 0.0, math.sin(psi)])
    gap = (APPROACH_STEPS_PAIR + 0.41) * speed * p.dt
    x0 = 0.5 * p.length - r
    z0 = 4 * d
    pos = [[x0, 0.5 * p.width, z0], [x0 + 2 * r * k[0] + gap, 0.5 * p.width, z0 + 2 * r * k[2]]]
    sim = Simulation.from_arrays(cfg, pos, [[speed, 0.0, 0.0], [0.0, 0.0, 0.0]])
    v_start = sim.state.velocities.copy()
    loaded = sliding = quiet = 0
    for _ in range(100000):
        sim.run(steps=1)
        f = sim.force[1]  # force on sphere 1 = F_N k' - T, k' the current line of centres
        dx = sim.pos[1] - sim.pos[0]
        kc = dx / np.linalg.norm(dx)
        fn = float(f @ kc)
        if fn > 0.0:
            loaded += 1
            quiet = 0
            if np.linalg.norm(f - fn * kc) >= mu * fn * (1.0 - SLIDING_RTOL):
                sliding += 1
        elif loaded:
            quiet += 1
            if quiet >= 3 and np.linalg.norm(dx) >= 2 * r:
                break
    else:
        raise RuntimeError("oblique pair impact did not end")
    st = sim.state
    dv = st.velocities - v_start
    return PairImpact(
        dv[1], dv[0], st.angular_velocities[0], st.angular_velocities[1], sliding == loaded, sliding, loaded
    )


APPROACH_STEPS_PAIR = 100


def oblique_pair_checks() -> list[Check]:
    """Oblique sphere-sphere impact, sliding throughout: impulses J (1+e) m* v_n along k and mu J against
    the slip, spin 5 mu J / (2 m r) of each sphere about k x t (the pair kernel, its torques and gather)."""
    checks = []
    for gamma in (1.0 / 3.0,):
        cfg = Config(chute={"angle": 0.0, "gravity": 0.0}, contact={"gamma": gamma, "friction": MU}, run={"threads": 1})
        p = cfg.resolved()
        r, e = p.radius, p.pair.restitution
        psi = math.radians(PAIR_INCIDENCE)
        k = np.array([math.cos(psi), 0.0, math.sin(psi)])
        t_hat = np.array([-math.sin(psi), 0.0, math.cos(psi)])  # slip direction of 1's surface relative to 0's
        j_m = (1.0 + e) * 0.5 * PAIR_SPEED * math.cos(psi)  # J / m (m/s)
        spin = 2.5 * MU * j_m / r  # rad/s, about k x t = -y
        ob = run_oblique_pair(cfg, PAIR_INCIDENCE, PAIR_SPEED)
        lab = "1/3" if gamma else "0"
        group = f"rigid body: oblique sphere-sphere impact, gamma = {lab}"
        tag = f"psi = {PAIR_INCIDENCE:g} deg, v = {PAIR_SPEED:g} m/s"
        note = f"slides at {ob.sliding_steps} of {ob.contact_steps} loaded steps"
        rows = [
            Check(
                group,
                f"normal impulse on sphere 1: dv.k = (1+e) v_n / 2, {tag}",
                j_m,
                float(ob.dv1 @ k),
                TOL_OBLIQUE,
                "m/s",
                reference=REF_OBL,
                note=note,
            ),
            Check(
                group,
                f"tangential impulse on sphere 1: dv.t = -mu (1+e) v_n / 2, {tag}",
                -MU * j_m,
                float(ob.dv1 @ t_hat),
                TOL_OBLIQUE,
                "m/s",
                reference=REF_OBL,
            ),
            Check(
                group,
                f"momentum: dv0 = -dv1, worst component / |dv1|, {tag}",
                0.0,
                float(np.abs(ob.dv0 + ob.dv1).max() / np.linalg.norm(ob.dv1)),
                1e-12,
                "",
                scale=1.0,
                reference="Newton's third law",
            ),
            Check(
                group,
                f"spin of sphere 0: 5 mu J/(2 m r) about k x t, {tag}",
                spin,
                float(-ob.w0[1]),
                TOL_OBLIQUE,
                "rad/s",
                reference=REF_OBL,
            ),
            Check(
                group,
                f"spin of sphere 1: 5 mu J/(2 m r) about k x t, {tag}",
                spin,
                float(-ob.w1[1]),
                TOL_OBLIQUE,
                "rad/s",
                reference=REF_OBL,
            ),
        ]
        if not ob.slid_throughout:
            for c in rows:
                c.info = True
                c.note = f"not sliding throughout ({note}): no closed form"
        checks += rows
    return checks


#: rolling friction of the rolling-resistance rows (LAMMPS rolling sds, contact.rolling = "sds")
MU_ROLL = 0.05
REF_ROLL = "rolling sds (LAMMPS pair granular); torque balance, rolling without slip"


def rolling_resistance_checks() -> list[Check]:
    """A sphere rolling without slip under a saturated rolling slider, torque mu_r F_N r (contact.rolling):
    level, it decelerates at (5/7) mu_r g; on an incline it is held while tan(theta) <= mu_r, else it rolls
    down at (5/7) g (sin theta - mu_r cos theta)."""
    group = "rigid body: rolling resistance (sds) on the plane"
    out = []
    v0 = 0.1
    for theta_deg, start in ((0.0, v0), (10.0, 0.0), (2.0, 0.0)):
        th = math.radians(theta_deg)
        cfg = incline_config(theta_deg, rolling_friction=MU_ROLL)
        tr, _ = run_incline(cfg, ROLL_DURATION, v0=start, w0=start / cfg.resolved().radius)
        w = tr.t >= ROLL_FIT_FROM
        if start > 0:
            w &= tr.v > 0.2 * v0  # while it still rolls
        measured = slope(tr.t[w], tr.v[w])
        if theta_deg == 0.0:
            a, name = -5.0 / 7.0 * MU_ROLL * G, f"level, from {v0:g} m/s: a = -(5/7) mu_r g"
        elif math.tan(th) > MU_ROLL:
            a, name = 5.0 / 7.0 * G * (math.sin(th) - MU_ROLL * math.cos(th)), \
                f"theta = {theta_deg:g} deg: a = (5/7) g (sin theta - mu_r cos theta)"
        else:
            a, name = 0.0, f"theta = {theta_deg:g} deg (tan theta < mu_r): held, a = 0 (scale: 5/7 g sin theta)"
        scale = None if a != 0.0 else 5.0 / 7.0 * G * math.sin(th)
        out.append(Check(group, f"{name}, mu_r = {MU_ROLL:g}", a, measured, TOL_ACCEL, "m/s^2", scale=scale,
                         reference=REF_ROLL))
    return out


def checks(curves: dict) -> list[Check]:
    return incline_checks() + rolling_resistance_checks() + oblique_checks(curves) + oblique_pair_checks()
