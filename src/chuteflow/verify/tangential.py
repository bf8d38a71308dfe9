"""Tangential-force checks: one contact held at constant normal force and driven in tangential displacement.

The driver calls the compiled per-contact kernel ``engine(model).contact`` -- the function the pair
kernel calls for every contact at every step -- with a fixed overlap alpha (so F_N = K1 alpha, constant,
on the walton-braun loading line), k = +z and a relative surface velocity v_t whose product with the
displacement time step, v_t dt, is the prescribed displacement increment ds of sphere j's surface relative
to sphere i's.  The returned force on sphere i is F = -F_N k + T, so T = (F_x, F_y) points along the
accumulated displacement.  Displacements are given in units of L/K0 (L = mu F_N): y = K0 s / L, and forces
in units of L; the increments are 5e-4 L/K0, so the explicit update T += K_T ds of the engine is well within
the 0.5 % tolerance of the closed forms (its error is ~ gamma/2 x 5e-4).

Checks (Walton 1993, section 2.2, Eq. (1); closed forms in :mod:`.closed_forms`):

* first loading from T = 0 for gamma = 1/3, 1, 2 against the integral of Eq. (1), up to full sliding;
* an unload-reload path (partial unload, reload, unload through T = 0, reload to sliding): every branch
  follows Eq. (1) from its turning point, and the engine's remembered T* equals the force there;
* a displacement that turns by 90 degrees: the new perpendicular part starts with stiffness K0;
* a change of F_N: T* becomes T* |F_N'/F_N| and the path continues on the rescaled branch;
* gamma = 0: the linear spring with a Coulomb cap, exactly (closed form in 1-D, and the engine's own
  linear-history law along a 2-D path);
* full sliding dissipates mu F_N per unit slip (the kernel's tangential dissipation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..config import Config
from ..contact.registry import get_model
from ..engine import engine
from . import closed_forms as cf
from .core import Check, worst_case

GAMMAS = (1.0 / 3.0, 1.0, 2.0)
STEP = 5e-4  # displacement increment, in L / K0
OVERLAP_FRACTION = 1e-3  # held overlap, in diameters
TOL_PATH = 0.005  # issue 3: first loading within 0.5 %; used for every Eq. (1) path comparison
TOL_EXACT = 1e-12  # "exactly": agreement to rounding, relative to mu F_N
REF = "Walton 1993 sec. 2.2, Eq. (1)"
GROUP_GAMMA0 = "tangential: walton gamma = 0"

#: unload-reload path, waypoints in L/K0: partial unload, reload, unload through T = 0, reload to sliding
CYCLE = [0.0, 0.6, 0.2, 1.0, -1.2, 3.0]
#: 2-D path for gamma = 0 (L/K0 units): turns, reversal and sliding
PATH_2D = [(0.0, 0.0), (0.7, 0.0), (0.7, 0.9), (-0.5, 0.9), (-0.5, -1.5), (1.5, 0.3), (0.2, 0.4)]


def _gamma_label(gamma: float) -> str:
    return {1.0 / 3.0: "1/3"}.get(gamma, f"{gamma:g}")


class DrivenContact:
    """One sphere-sphere contact (species row 0) evaluated by the engine's per-contact kernel."""

    def __init__(self, gamma: float | None, tangential: str = "walton", damping_tangential: float | None = None,
                 **extra):
        contact = {"tangential": tangential} | ({} if gamma is None else {"gamma": gamma})
        if damping_tangential is not None:
            contact["damping_tangential"] = damping_tangential
        contact.update(extra)
        cfg = Config(chute={"angle": 0.0, "gravity": 0.0}, contact=contact)
        p = cfg.resolved()
        model = get_model(cfg.contact.normal, cfg.contact.tangential, cfg.contact.rolling)
        self.kernel = engine(model).contact
        self.pn = model.normal.parameters(p.pair)
        self.pt = model.tangential.parameters(p.pair)
        self.hist = np.zeros((1, model.history))
        self.tcol = model.normal.history
        self.m_eff = 0.5 * p.mass
        self.dt = p.dt
        self.k0 = p.pair.k_tangential
        self.mu = p.pair.friction
        self.k1 = p.pair.k_load
        self.k2 = p.pair.k_unload
        self.radius = p.radius
        self.overlap = OVERLAP_FRACTION * p.diameter
        # the contact radius a = sqrt(R* alpha) (R* = r/2) of a law whose stiffnesses follow from the moduli
        # (the registry's Law.moduli: Hertz-Mindlin's k_h, k_t, in Pa, act as k a)
        self.a = math.sqrt(0.5 * p.radius * self.overlap) if model.normal.moduli is not None else 1.0
        self.limit = self.mu * self.k1 * self.a * self.overlap  # L = mu F_N (N)
        self.unit = self.limit / (self.k0 * self.a)  # L / K0 (m)
        self.fn = math.nan
        self.dissipated = 0.0

    def step(self, dx: float, dy: float, overlap: float | None = None) -> tuple[float, float]:
        """Advance by the surface displacement (dx, dy) (m); returns T (N) on sphere i."""
        a = self.overlap if overlap is None else overlap
        out = self.kernel(
            self.pn,
            self.pt,
            a,
            0.0,
            0.0,
            1.0,
            dx / self.dt,
            dy / self.dt,
            0.0,
            self.m_eff,
            self.radius,
            self.radius,
            self.dt,
            self.dt,
            self.hist,
            0,
        )
        self.fn = -out[2]
        self.dissipated += out[7]
        return out[0], out[1]

    @property
    def t_star(self) -> float:
        """The remembered turning point T* (N) of the walton law (history column 3 of the law)."""
        return float(self.hist[0, self.tcol + 3])


@dataclass
class Path1D:
    y: np.ndarray  # displacement, L/K0
    t: np.ndarray  # T_x, in L
    segment: np.ndarray  # index of the path segment of each sample
    t_star_after_turn: list[float]  # engine's |T*| (in L) right after each reversal
    dissipated: np.ndarray  # cumulative tangential dissipation (J)


def drive_1d(c: DrivenContact, waypoints: list[float], step: float = STEP) -> Path1D:
    """Drive along x through ``waypoints`` (L/K0 units) in increments of about ``step``."""
    ys, ts, segs, diss, turns = [0.0], [0.0], [0], [0.0], []
    y = 0.0
    for k, (a, b) in enumerate(zip(waypoints[:-1], waypoints[1:], strict=True)):
        n = max(1, int(round(abs(b - a) / step)))
        inc = (b - a) / n
        for i in range(n):
            tx, _ = c.step(inc * c.unit, 0.0)
            if i == 0 and k > 0:
                turns.append(abs(c.t_star) / c.limit)
            y = a + (i + 1) * inc
            ys.append(y)
            ts.append(tx / c.limit)
            segs.append(k)
            diss.append(c.dissipated)
    return Path1D(np.array(ys), np.array(ts), np.array(segs), turns, np.array(diss))


def _closed_path(waypoints: list[float], path: Path1D, gamma: float) -> tuple[np.ndarray, list[float]]:
    samples = np.column_stack([path.segment, path.y])
    return cf.piecewise_path(waypoints, samples, 1.0, 1.0, gamma)


def first_loading_checks(curves: dict) -> list[Check]:
    checks = []
    group = "tangential: walton first loading"
    curve = {}
    for gamma in GAMMAS:
        c = DrivenContact(gamma)
        end = 3.0 if gamma < 1.0 else 8.0
        path = drive_1d(c, [0.0, end])
        expected = cf.first_loading(path.y, 1.0, 1.0, gamma)
        rel = np.abs(path.t[1:] - expected[1:]) / expected[1:]
        k = int(np.argmax(rel)) + 1
        lab = _gamma_label(gamma)
        checks.append(
            Check(
                group,
                f"T(s) = integral of Eq.(1), gamma = {lab}, worst point on 0 < K0 s/L <= {end:g}",
                float(expected[k]) * c.limit,
                float(path.t[k]) * c.limit,
                TOL_PATH,
                "N",
                reference=REF,
                note=f"at K0 s/L = {path.y[k]:.4g}",
            )
        )
        curve[lab] = {"y": path.y, "t": path.t, "closed": expected}
        if gamma < 1.0:
            onset = cf.sliding_onset(1.0, 1.0, gamma)
            i = int(np.argmax(path.t >= 1.0 - 1e-12))
            checks.append(
                Check(
                    group,
                    f"full sliding T = mu F_N reached at s = L/((1-gamma) K0), gamma = {lab}",
                    onset * c.unit,
                    float(path.y[i]) * c.unit,
                    TOL_PATH,
                    "m",
                    reference=REF,
                )
            )
            slide = path.y >= onset + 2 * STEP
            w = path.dissipated[-1] - path.dissipated[slide][0]
            slip = (path.y[-1] - path.y[slide][0]) * c.unit
            checks.append(
                Check(
                    group,
                    f"sliding: dissipated energy = mu F_N x slip, gamma = {lab}",
                    c.limit * slip,
                    w,
                    TOL_PATH,
                    "J",
                    reference="Walton 1993 sec. 2.2",
                )
            )
    curves["first_loading"] = curve
    return checks


def cycle_checks(curves: dict) -> list[Check]:
    checks = []
    group = "tangential: walton unload-reload"
    curve = {}
    for gamma in GAMMAS + (0.0,):
        c = DrivenContact(gamma)
        path = drive_1d(c, CYCLE)
        expected, turning = _closed_path(CYCLE, path, gamma)
        lab = _gamma_label(gamma)
        err = np.abs(path.t - expected)
        k = int(np.argmax(err))
        curve[lab] = {"y": path.y, "t": path.t, "closed": expected, "waypoints": CYCLE, "turning": turning}
        if gamma == 0.0:
            checks.append(
                Check(
                    GROUP_GAMMA0,
                    "1-D cycle = linear spring + Coulomb cap (closed form), worst |dT|/(mu F_N)",
                    float(expected[k]) * c.limit,
                    float(path.t[k]) * c.limit,
                    TOL_EXACT,
                    "N",
                    scale=c.limit,
                    reference=REF,
                    note=f"at K0 s/L = {path.y[k]:.4g}",
                )
            )
            continue
        checks.append(
            Check(
                group,
                f"path follows the T* branches of Eq.(1), gamma = {lab}, worst |dT|/(mu F_N)",
                float(expected[k]) * c.limit,
                float(path.t[k]) * c.limit,
                TOL_PATH,
                "N",
                scale=c.limit,
                reference=REF,
                note=f"at K0 s/L = {path.y[k]:.4g}",
            )
        )
        cases = [
            {
                "turn": n + 1,
                "at": CYCLE[n + 1],
                "expected": abs(turning[n + 1]) * c.limit,
                "measured": tp * c.limit,
            }
            for n, tp in enumerate(path.t_star_after_turn)
        ]
        checks.append(
            worst_case(
                group,
                f"engine's T* at the {len(cases)} turning points = force there, gamma = {lab}",
                cases,
                TOL_PATH,
                "N",
                REF,
            )
        )
        # Eq. (1) is not a Masing model: the reload does not pass back through the first turning point
        on_reload = (path.segment == 2) & (np.abs(path.y - CYCLE[1]) < 0.5 * STEP)
        t_back = float(path.t[on_reload][0])
        info = Check(
            group,
            f"reload at the first turning displacement: T / T_1, gamma = {lab}",
            1.0,
            t_back / turning[1],
            math.nan,
            reference=REF,
            info=True,
            note="Eq.(1) branches restart at each turning point; they are not Masing curves",
        )
        checks.append(info)
    curves["cycle"] = curve
    return checks


def turn_checks(curves: dict) -> list[Check]:
    checks = []
    group = "tangential: walton 90-degree turn"
    curve = {}
    for gamma in (1.0 / 3.0, 2.0):
        c = DrivenContact(gamma)
        lab = _gamma_label(gamma)
        load = drive_1d(c, [0.0, 0.5])
        t_par = load.t[-1] * c.limit
        ds = STEP * c.unit
        tx, ty = c.step(0.0, ds)
        checks.append(
            Check(
                group,
                f"first perpendicular step: dT_perp/ds = K0, gamma = {lab}",
                c.k0,
                ty / ds,
                TOL_PATH,
                "N/m",
                reference=REF,
            )
        )
        checks.append(
            Check(
                group,
                f"first perpendicular step leaves T_par unchanged, gamma = {lab}",
                t_par,
                tx,
                TOL_PATH,
                "N",
                reference=REF,
            )
        )
        xs, ys = [tx], [ty]
        n = int(round(6.0 / STEP))
        for _ in range(n):
            tx, ty = c.step(0.0, ds)
            xs.append(tx)
            ys.append(ty)
        mag = math.hypot(tx, ty)
        expect_final = c.limit if gamma < 1.0 else math.nan
        if gamma < 1.0:
            checks.append(
                Check(
                    group,
                    f"|T| reaches mu F_N after the turn, gamma = {lab}",
                    expect_final,
                    mag,
                    TOL_PATH,
                    "N",
                    reference=REF,
                )
            )
        curve[lab] = {
            "y_perp": STEP * np.arange(1, n + 2),
            "tx": np.array(xs) / c.limit,
            "ty": np.array(ys) / c.limit,
            "load_y": load.y,
            "load_t": load.t,
        }
    curves["turn90"] = curve
    return checks


def normal_change_checks(curves: dict) -> list[Check]:
    """F_N changed in mid-unloading: T* -> T* |F_N'/F_N| (section 2.2) and the branch rescales.

    For the decrease the contact is first unloaded below the rescaled T*', so that the force stays on the
    part of the branch Eq. (1) defines (above T*' a decreasing branch is undefined; the engine then uses K0).
    """
    checks = []
    group = "tangential: walton F_N change"
    curve = {}
    gamma = 1.0 / 3.0
    for ratio, n_back in ((1.5, 20), (0.7, 400)):
        c = DrivenContact(gamma)
        y_load = 0.5
        first = drive_1d(c, [0.0, y_load])
        ds = -STEP * c.unit
        ys, ts = list(first.y), list(first.t)
        for i in range(n_back):
            tx, _ = c.step(ds, 0.0)
            ys.append(y_load - (i + 1) * STEP)
            ts.append(tx / c.limit)
        # closed form up to the change (units of the old L)
        t_turn = float(cf.first_loading(y_load, 1.0, 1.0, gamma))
        t_now = float(cf.eq1_branch(n_back * STEP, t_turn, -1, 1.0, 1.0, gamma))
        # new overlap: walton-braun loading line (ratio > 1) or unloading line (ratio < 1)
        if ratio > 1.0:
            a_new = ratio * c.overlap
        else:
            a0 = c.overlap * (1.0 - c.k1 / c.k2)
            a_new = a0 + ratio * c.k1 * c.overlap / c.k2
        tx, _ = c.step(ds, 0.0, overlap=a_new)
        fn_ratio = c.fn / (c.k1 * c.overlap)
        lab = f"F_N x {ratio:g}"
        checks.append(
            Check(
                group,
                f"{lab}: T*' = T* |F_N'/F_N| (engine history)",
                ratio * t_turn * c.limit,
                c.t_star,
                TOL_PATH,
                "N",
                reference="Walton 1993 sec. 2.2",
                note=f"F_N'/F_N = {fn_ratio:.6g}",
            )
        )
        # the rest of the path: on the branch from T*' towards -mu F_N', entered at the current force
        lim = ratio
        ts_new = ratio * t_turn
        x0 = cf.eq1_branch_distance(t_now, ts_new, -1, lim, 1.0, gamma)
        xs = [STEP]
        meas = [tx / c.limit]
        y_end = -2.5
        n = int(round((y_load - n_back * STEP - y_end) / STEP)) - 1
        for _ in range(n):
            tx, _ = c.step(ds, 0.0, overlap=a_new)
            xs.append(xs[-1] + STEP)
            meas.append(tx / c.limit)
        xs_a = np.array(xs)
        expected = cf.eq1_branch(x0 + xs_a, ts_new, -1, lim, 1.0, gamma)
        meas_a = np.array(meas)
        err = np.abs(meas_a - expected)
        k = int(np.argmax(err))
        checks.append(
            Check(
                group,
                f"{lab}: path continues on the rescaled Eq.(1) branch, worst |dT|/(mu F_N')",
                float(expected[k]) * c.limit,
                float(meas_a[k]) * c.limit,
                TOL_PATH,
                "N",
                scale=lim * c.limit,
                reference=REF,
            )
        )
        y_after = y_load - n_back * STEP - xs_a
        curve[lab] = {
            "y": np.concatenate([ys, y_after]),
            "t": np.concatenate([ts, meas_a]),
            "closed_after": expected,
            "y_after": y_after,
            "ratio": ratio,
        }
    curves["normal_change"] = curve
    return checks


def gamma0_2d_check(curves: dict) -> list[Check]:
    """gamma = 0 against the engine's linear spring with a Coulomb cap (linear-history, no dashpot)."""
    w = DrivenContact(0.0)
    lin = DrivenContact(0.0, tangential="linear-history", damping_tangential=0.0)
    tw, tl = [(0.0, 0.0)], [(0.0, 0.0)]
    for (ax, ay), (bx, by) in zip(PATH_2D[:-1], PATH_2D[1:], strict=True):
        n = max(1, int(round(math.hypot(bx - ax, by - ay) / STEP)))
        dx, dy = (bx - ax) / n * w.unit, (by - ay) / n * w.unit
        for _ in range(n):
            tw.append(w.step(dx, dy))
            tl.append(lin.step(dx, dy))
    a = np.array(tw) / w.limit
    b = np.array(tl) / w.limit
    err = np.hypot(a[:, 0] - b[:, 0], a[:, 1] - b[:, 1])
    k = int(np.argmax(err))
    curves["gamma0_2d"] = {"walton": a, "linear": b, "path": PATH_2D}
    return [
        Check(
            GROUP_GAMMA0,
            "2-D path: |T_walton(gamma=0) - T_linear-history| / (mu F_N), worst point",
            0.0,
            float(err[k]),
            TOL_EXACT,
            "",
            scale=1.0,
            reference="Walton 1993 sec. 2.2; Cundall & Strack 1979",
            note=f"{len(err) - 1} steps with turns, a reversal and sliding",
        )
    ]


GROUP_MINDLIN = "tangential: mindlin"
REF_MINDLIN = "Mindlin 1949; Johnson 1985 sec. 7.2; LAMMPS pair granular mindlin"


def mindlin_checks(curves: dict) -> list[Check]:
    """Mindlin at a held overlap: T = 8 G* a s up to mu F_N, F_N = (4/3) E* a alpha, along the 1-D cycle; and
    the loss of full sliding, mu F_N per unit slip."""
    c = DrivenContact(None, tangential="mindlin", normal="hertz", youngs_modulus=63e9, poisson=0.22,
                      impact_speed=1.0)
    path = drive_1d(c, CYCLE)
    # the closed form of a linear spring with a cap, in units of L and L/K0 (k = K0 a here): the elastic
    # displacement follows the drive until |T| = L, then slides
    expected, elastic = [], 0.0
    for k, y in enumerate(path.y):
        if k:
            elastic += y - path.y[k - 1]
            elastic = max(-1.0, min(1.0, elastic))
        expected.append(elastic)
    err = np.abs(np.array(path.t) - np.array(expected))
    curves["mindlin"] = {"y": path.y, "t": path.t}
    fn_expected = c.k1 * c.a * c.overlap
    slip = 1.0  # L/K0 of full sliding after the loop
    before = c.dissipated
    sliding_steps = int(round(slip / STEP))
    for _ in range(sliding_steps):
        c.step(STEP * c.unit, 0.0)
    loss = c.dissipated - before
    return [
        Check(GROUP_MINDLIN, "F_N = (4/3) E* sqrt(R* alpha) alpha at the held overlap", fn_expected, c.fn, TOL_EXACT,
              "N", reference=REF_MINDLIN),
        Check(GROUP_MINDLIN, "cycle: |T - min(8 G* a s, mu F_N)| / (mu F_N), worst point", 0.0, float(err.max()),
              TOL_EXACT, "", scale=1.0, reference=REF_MINDLIN, note=f"{len(err) - 1} steps, a reversal, sliding"),
        Check(GROUP_MINDLIN, "full sliding dissipates mu F_N per unit slip", c.limit * slip * c.unit, loss, TOL_EXACT,
              "J", reference=REF_MINDLIN),
    ]


def checks(curves: dict) -> list[Check]:
    rows = (
        first_loading_checks(curves)
        + cycle_checks(curves)
        + turn_checks(curves)
        + normal_change_checks(curves)
        + gamma0_2d_check(curves)
        + mindlin_checks(curves)
    )
    # list the gamma = 0 rows (from the cycle and the 2-D path) together, last
    return [c for c in rows if c.group != GROUP_GAMMA0] + [c for c in rows if c.group == GROUP_GAMMA0]
