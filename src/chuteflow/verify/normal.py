"""Normal-force checks: head-on impacts through the full engine (``Simulation.from_arrays`` + ``run``).

Two equal spheres (sphere-sphere, m* = m/2), two unequal ones (diameters d and 0.6 d, m* = m m_s/(m + m_s)
with m_s = 0.216 m: a polydisperse pair, in a bed whose auto dt is set by its smallest spheres) or one
sphere and the base plane (m* = m) approach at a relative speed v with gravity off.  Every step the overlap
alpha^n, the engine's contact force F_N^n (from ``sim.force``) and its history alpha_max are recorded;
velocities are read from ``sim.state`` well before and after the contact.  Measured quantities (Walton 1993,
section 2.1):

* restitution e = (separation speed after) / v;
* contact duration: from the time the (piecewise-linear, leap-frog) overlap crosses 0 to the time it
  crosses the zero-force overlap alpha_0 (walton-braun) or 0 again (linear);
* peak overlap: the engine's own alpha_max history;
* zero-force overlap: the unloading line through the last two force samples extrapolated to F_N = 0;
* energy: kinetic energy lost, the area of the sampled force-overlap loop (trapezoids), and the engine's
  booked normal dissipation ``sim.energy[:, 1]``.

Impact speeds span three decades (1e-3 to 1 m/s); the first contact falls at a different fraction of a step
for each speed, so the results do not rest on a lucky phase.  The approach takes ~200 steps, so the faster
impacts start outside the Verlet list and exercise its rebuilds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import Config
from ..simulation import Simulation
from . import closed_forms as cf
from .core import Check, worst_case

SPEEDS = (1e-3, 1e-2, 1e-1, 1.0)  # m/s: three decades
PHASES = (0.13, 0.37, 0.61, 0.89)  # fraction of a step at which the first contact falls, one per speed
APPROACH_STEPS = 200
#: the linear dashpot's force jumps at the start and end of a contact, an O(dt) error of the explicit
#: integrator (up to ~0.6 % in e at dt = t_c/50, ~0.3 % at t_c/100, depending on where in a step the
#: contact starts and ends): its closed forms are checked at dt <= t_c / LINEAR_DT_DIVISOR
LINEAR_DT_DIVISOR = 200
ENERGY_SPEED = 1e-1

# tolerances of issue 3; it names none for the energy rows, which use the overlaps' 0.5 %
TOL_RESTITUTION = 0.002
TOL_DURATION = 0.01
TOL_OVERLAP = 0.005
TOL_ENERGY = 0.005

#: diameter of the smaller sphere of the unequal pair, in units of d
UNEQUAL = 0.6

REF_WB = "Walton 1993 sec. 2.1"
REF_LIN = "Chung & Ooi 2011 test 1; damped linear oscillator"


@dataclass
class Impact:
    """One recorded head-on impact."""

    t: np.ndarray  # s
    overlap: np.ndarray  # m
    force: np.ndarray  # N, normal contact force (repulsive > 0)
    alpha_max: np.ndarray  # m, engine history (nan where not kept)
    speed_in: float  # m/s
    speed_out: float  # m/s
    ke_in: float  # J
    ke_out: float  # J
    booked_normal: float  # J, sum of sim.energy[:, 1]
    m_eff: float  # kg
    dt: float  # s
    rebuilds: int

    # ---- measurements ----
    def entry_time(self) -> float:
        i = int(np.argmax(self.overlap > 0.0))
        a0, a1 = self.overlap[i - 1], self.overlap[i]
        return self.t[i - 1] + (0.0 - a0) / (a1 - a0) * (self.t[i] - self.t[i - 1])

    def last_loaded(self) -> int:
        return int(np.nonzero(self.force > 0.0)[0][-1])

    def zero_force_overlap(self) -> float:
        """alpha where the unloading line through the last two force samples reaches F_N = 0 (m)."""
        j = self.last_loaded()
        a0, a1 = self.overlap[j - 1], self.overlap[j]
        f0, f1 = self.force[j - 1], self.force[j]
        return a1 - f1 * (a1 - a0) / (f1 - f0)

    def exit_time(self, end_overlap: float) -> float:
        """Time at which the overlap (linear between steps) falls through ``end_overlap`` after the peak."""
        peak = int(np.argmax(self.overlap))
        after = np.nonzero(self.overlap[peak:] <= end_overlap)[0]
        k = peak + int(after[0])
        a0, a1 = self.overlap[k - 1], self.overlap[k]
        return self.t[k - 1] + (a0 - end_overlap) / (a0 - a1) * (self.t[k] - self.t[k - 1])

    def loop_area(self) -> float:
        """Area (J) of the sampled force-overlap loop, by trapezoids over the whole record."""
        f, a = self.force, self.overlap
        return float(np.sum(0.5 * (f[1:] + f[:-1]) * (a[1:] - a[:-1])))

    @property
    def restitution(self) -> float:
        return self.speed_out / self.speed_in


def impact_config(normal: str, tangential: str = "walton", dt: float | str = "auto",
                  unequal: bool = False, **contact) -> Config:
    """Gravity off; ``unequal``: a mixture of diameters d and UNEQUAL d (the auto dt follows the smaller)."""
    sizes = {"distribution": "mixture", "sizes": [1e-3, UNEQUAL * 1e-3], "fractions": [0.5, 0.5]} \
        if unequal else {}
    return Config(
        chute={"angle": 0.0, "gravity": 0.0},
        contact={"normal": normal, "tangential": tangential, **contact},
        run={"dt": dt, "threads": 1},
        particles=sizes,
    )


def run_impact(cfg: Config, geometry: str, speed: float, phase: float, max_steps: int = 20000) -> Impact:
    """Drive one head-on impact at relative approach speed ``speed`` (m/s) through the engine.

    ``geometry`` is "pair" (two equal spheres along x, high above the base), "unequal" (spheres of
    diameters d and UNEQUAL d) or "plane" (one sphere falling on the base plane).  ``phase`` sets the
    fraction of a step at which the overlap first becomes positive.
    """
    p = cfg.resolved()
    r, d = p.radius, p.diameter
    gap = (APPROACH_STEPS + phase) * speed * p.dt
    xm, ym = 0.5 * p.length, 0.5 * p.width
    radii = None
    if geometry in ("pair", "unequal"):
        r2 = r if geometry == "pair" else UNEQUAL * r
        radii = [r, r2]
        pos = [[xm - r - 0.5 * gap, ym, 5 * d], [xm + r2 + 0.5 * gap, ym, 5 * d]]
        vel = [[0.5 * speed, 0.0, 0.0], [-0.5 * speed, 0.0, 0.0]]
        m2 = p.mass * (r2 / r) ** 3
        m_eff = 0.5 * p.mass if geometry == "pair" else p.mass * m2 / (p.mass + m2)
    elif geometry == "plane":
        pos = [[xm, ym, r + gap]]
        vel = [[0.0, 0.0, -speed]]
        m_eff = p.mass
    else:
        raise ValueError(geometry)
    sim = Simulation.from_arrays(cfg, pos, vel, radii=radii)
    keeps_peak = cfg.contact.normal == "walton-braun"  # history column 0 is alpha_max
    ke_in = sum(sim.kinetic_energy())
    t, ov, fn, amax = [], [], [], []
    loaded = False
    quiet = 0
    for _ in range(max_steps):
        sim.run(steps=1)
        if geometry != "plane":
            dx = sim.pos[1, 0] - sim.pos[0, 0]
            dx -= p.length * round(dx / p.length)
            alpha = sim.radius[0] + sim.radius[1] - math.sqrt(
                dx * dx + (sim.pos[1, 1] - sim.pos[0, 1]) ** 2 + (sim.pos[1, 2] - sim.pos[0, 2]) ** 2
            )
            f = -sim.force[0, 0] * math.copysign(1.0, dx)  # F on i = -F_N k
            pl = sim.pairs
            rows = np.nonzero((pl.pair_i == 0) & (pl.pair_j == 1))[0]
            am = float(pl.history[rows[0], 0]) if rows.size and keeps_peak else math.nan
        else:
            alpha = r - sim.pos[0, 2]
            f = sim.force[0, 2]  # F on the sphere = -F_N k with k = -z
            am = float(sim.base_hist[0, 0]) if keeps_peak else math.nan
        t.append(sim.time)
        ov.append(alpha)
        fn.append(f)
        amax.append(am)
        if f != 0.0:
            loaded = True
            quiet = 0
        elif loaded:
            quiet += 1
            if quiet >= 3 and alpha <= 0.0:
                break
    else:
        raise RuntimeError(f"{geometry} impact at {speed} m/s did not end within {max_steps} steps")
    st = sim.state
    if geometry != "plane":
        out = st.velocities[1, 0] - st.velocities[0, 0]
    else:
        out = st.velocities[0, 2]
    return Impact(
        np.array(t),
        np.array(ov),
        np.array(fn),
        np.array(amax),
        speed,
        float(out),
        ke_in,
        sum(sim.kinetic_energy()),
        float(sim.energy[:, 1].sum()),
        m_eff,
        p.dt,
        sim.rebuilds,
    )


def _label(geometry: str) -> str:
    return {"pair": "sphere-sphere", "unequal": f"unequal spheres (d, {UNEQUAL:g} d)"}.get(geometry, "sphere-plane")


def walton_braun_checks() -> list[Check]:
    """Restitution, duration, peak and zero-force overlaps, energy of walton-braun head-on impacts."""
    checks: list[Check] = []
    for geometry in ("pair", "plane", "unequal"):
        cfg = impact_config("walton-braun", unequal=geometry == "unequal")
        p = cfg.resolved()
        sp = p.base if geometry == "plane" else p.pair
        rows: dict[str, list[dict]] = {"e": [], "tc": [], "peak": [], "zero": []}
        energy: dict[str, dict] = {}
        for speed, phase in zip(SPEEDS, PHASES, strict=True):
            imp = run_impact(cfg, geometry, speed, phase)
            pred = cf.walton_braun_impact(sp.k_load, sp.k_unload, imp.m_eff, speed)
            a0 = imp.zero_force_overlap()
            tc = imp.exit_time(a0) - imp.entry_time()
            base = {"speed": speed, "dt": imp.dt, "rebuilds": imp.rebuilds}
            rows["e"].append(base | {"expected": pred.restitution, "measured": imp.restitution})
            rows["tc"].append(base | {"expected": pred.duration, "measured": tc})
            rows["peak"].append(base | {"expected": pred.peak_overlap, "measured": float(np.nanmax(imp.alpha_max))})
            rows["zero"].append(base | {"expected": pred.zero_force_overlap, "measured": a0})
            if speed == ENERGY_SPEED:
                loop = imp.loop_area()
                lost = imp.ke_in - imp.ke_out
                energy["lost"] = base | {"expected": loop, "measured": lost}
                energy["booked"] = base | {"expected": loop, "measured": imp.booked_normal}
        g = f"normal: walton-braun {_label(geometry)}"
        span = "v = 1e-3..1 m/s"
        checks += [
            worst_case(g, f"restitution sqrt(K1/K2), {span}", rows["e"], TOL_RESTITUTION, "", REF_WB),
            worst_case(
                g,
                f"contact duration (pi/2)(sqrt(m*/K1)+sqrt(m*/K2)), {span}",
                rows["tc"],
                TOL_DURATION,
                "s",
                REF_WB,
            ),
            worst_case(g, f"peak overlap v sqrt(m*/K1), {span}", rows["peak"], TOL_OVERLAP, "m", REF_WB),
            worst_case(g, f"zero-force overlap alpha_max (1-K1/K2), {span}", rows["zero"], TOL_OVERLAP, "m", REF_WB),
            worst_case(
                g,
                f"energy lost = area of F-alpha loop, v = {ENERGY_SPEED:g} m/s",
                [energy["lost"]],
                TOL_ENERGY,
                "J",
                REF_WB,
            ),
            worst_case(
                g,
                "booked normal dissipation sim.energy[:,1] = loop area",
                [energy["booked"]],
                TOL_ENERGY,
                "J",
                REF_WB,
            ),
        ]
    return checks


def linear_checks() -> list[Check]:
    """Closed-form restitution and duration of the linear spring-dashpot (head-on impacts)."""
    checks: list[Check] = []
    for geometry in ("pair", "plane", "unequal"):
        auto = impact_config("linear", "linear-history", unequal=geometry == "unequal")
        p_auto = auto.resolved()
        dt = min(p_auto.dt, p_auto.contact_time / LINEAR_DT_DIVISOR)
        cfg = impact_config("linear", "linear-history", dt=dt, unequal=geometry == "unequal")
        fine = f"t_c/{p_auto.contact_time / dt:.0f}"
        coarse = f"t_c/{p_auto.contact_time / p_auto.dt:.0f}"
        p = cfg.resolved()
        sp = p.base if geometry == "plane" else p.pair
        rows: dict[str, list[dict]] = {"e": [], "tc": [], "e_auto": []}
        for speed, phase in zip(SPEEDS, PHASES, strict=True):
            imp = run_impact(cfg, geometry, speed, phase)
            pred = cf.linear_impact(sp.k_load, sp.damping_normal, imp.m_eff, speed)
            tc = imp.exit_time(0.0) - imp.entry_time()
            base = {"speed": speed, "dt": imp.dt, "rebuilds": imp.rebuilds}
            rows["e"].append(base | {"expected": pred.restitution, "measured": imp.restitution})
            rows["tc"].append(base | {"expected": pred.duration, "measured": tc})
            imp = run_impact(auto, geometry, speed, phase)
            rows["e_auto"].append(
                {"speed": speed, "dt": imp.dt, "expected": pred.restitution, "measured": imp.restitution}
            )
        g = f"normal: linear {_label(geometry)}"
        span = f"v = 1e-3..1 m/s, dt = {fine}"
        checks += [
            worst_case(g, f"restitution exp(-gamma_n t_c/2), {span}", rows["e"], TOL_RESTITUTION, "", REF_LIN),
            worst_case(
                g,
                f"contact duration pi/sqrt(k/m* - gamma_n^2/4), {span}",
                rows["tc"],
                TOL_DURATION,
                "s",
                REF_LIN,
            ),
        ]
        info = worst_case(
            g,
            f"restitution at the auto dt = {coarse} (O(dt) dashpot-jump error)",
            rows["e_auto"],
            math.nan,
            "",
            REF_LIN,
            note="first-order in dt: the dashpot force jumps at contact",
        )
        info.info = True
        checks.append(info)
    return checks


#: Hertz's material here: soda-lime glass (E = 63 GPa, nu = 0.22): peak overlaps 2e-6 ... 4e-4 of d
HERTZ_MATERIAL = {"youngs_modulus": 63e9, "poisson": 0.22}
REF_HERTZ = "Johnson 1985 sec. 11.1; Antypov & Elliott 2011"


def hertz_checks() -> list[Check]:
    """Hertz's elastic impact (peak overlap, duration, e = 1) and the tsuji dashpot's e at every speed."""
    from ..contact.hertz import elastic_impact

    checks: list[Check] = []
    for geometry in ("pair", "plane", "unequal"):
        rows: dict[str, list[dict]] = {"peak": [], "tc": [], "e1": [], "e": [], "energy": []}
        for speed, phase in zip(SPEEDS, PHASES, strict=True):
            # the auto dt = t_c / 100 of an impact at this speed (t_c ~ v^(-1/5))
            common = dict(unequal=geometry == "unequal", impact_speed=speed, **HERTZ_MATERIAL)
            cfg = impact_config("hertz", "mindlin", restitution=1.0, **common)
            p = cfg.resolved()
            sp = p.base if geometry == "plane" else p.pair
            imp = run_impact(cfg, geometry, speed, phase)
            r_eff = {"pair": 0.25 * p.diameter, "plane": p.radius,
                     "unequal": UNEQUAL * p.radius / (1 + UNEQUAL)}[geometry]
            peak, tc = elastic_impact(sp.k_load, r_eff, imp.m_eff, speed)
            base = {"speed": speed, "dt": imp.dt, "rebuilds": imp.rebuilds}
            rows["peak"].append(base | {"expected": peak, "measured": float(imp.overlap.max())})
            rows["tc"].append(base | {"expected": tc, "measured": imp.exit_time(0.0) - imp.entry_time()})
            rows["e1"].append(base | {"expected": 1.0, "measured": imp.restitution})
            damped = impact_config("hertz", "mindlin", restitution=0.85, **common)
            imp = run_impact(damped, geometry, speed, phase)
            rows["e"].append(base | {"expected": 0.85, "measured": imp.restitution})
            rows["energy"].append(base | {"expected": imp.ke_in - imp.ke_out, "measured": imp.booked_normal})
        g = f"normal: hertz {_label(geometry)}"
        span = "v = 1e-3..1 m/s, dt = t_c(v)/100"
        checks += [
            worst_case(g, f"elastic peak overlap (5 m* v^2 / (4 k_h sqrt(R*)))^(2/5), {span}", rows["peak"],
                       TOL_OVERLAP, "m", REF_HERTZ),
            worst_case(g, f"elastic contact duration 2.9432 delta_max / v, {span}", rows["tc"], TOL_DURATION, "s",
                       REF_HERTZ),
            worst_case(g, f"elastic restitution 1, {span}", rows["e1"], TOL_RESTITUTION, "", REF_HERTZ),
            worst_case(g, f"tsuji dashpot: restitution 0.85 at every speed, {span}", rows["e"], TOL_RESTITUTION, "",
                       REF_HERTZ),
            worst_case(g, f"booked normal dissipation = kinetic energy lost (e = 0.85), {span}", rows["energy"],
                       TOL_ENERGY, "J", REF_HERTZ),
        ]
    return checks


def checks() -> list[Check]:
    return walton_braun_checks() + linear_checks() + hertz_checks()
