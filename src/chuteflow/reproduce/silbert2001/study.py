"""The study: Silbert et al.'s chute in reduced units, its steady flows and its tilt (h_stop) runs, as a sweep.

Units: d = m = g = 1 (lengths in d, times in sqrt(d/g), velocities in sqrt(g d)).  The model is LAMMPS's
``bench/in.chute`` and Silbert et al. (2001), section II: linear spring-dashpot with history
(``gran/hooke/history``), k_n = 2e5 m g / d, k_t = 2/7 k_n, gamma_n = 50 sqrt(g/d) (normal restitution
0.88), gamma_t = 0, mu = 0.5, dt = 1e-4 sqrt(d/g), on a base of frozen spheres of the flow's diameter (a
random close monolayer; chuteflow ``base.kind = "frozen"``), each parameter with its source in
:data:`MODEL_SOURCES`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ...sweep import SweepSpec

PAPER = ("L. E. Silbert, D. Ertas, G. S. Grest, T. C. Halsey, D. Levine and S. J. Plimpton, Granular flow down "
         "an inclined plane: Bagnold scaling and rheology, Phys. Rev. E 64, 051302 (2001)")
PAPER_HSTOP = ("L. E. Silbert, J. W. Landry and G. S. Grest, Granular flow down a rough inclined plane: transition "
               "between thin and thick piles, Phys. Fluids 15, 1 (2003)")

#: the model of Silbert et al. (2001) sec. II and LAMMPS bench/in.chute, reduced units (d = m = g = 1)
MODEL: dict[str, dict[str, Any]] = {
    "particles": {"diameter": 1.0, "mass": 1.0},
    "contact": {"normal": "linear", "tangential": "linear-history", "k_load": 2e5, "k_tangential": 2e5 * 2 / 7,
                "damping_normal": 50.0, "damping_tangential": 0.0, "friction": 0.5},
    "base": {"kind": "frozen", "friction": 0.5},
    "chute": {"gravity": 1.0},
    "init": {"mean_velocity": 0.0, "velocity_spread": 0.1},
    "neighbors": {"skin": 0.1},
}


#: each parameter of MODEL and of the study: (value here, Silbert et al. 2001, LAMMPS bench/in.chute, MercuryDPM's
#: SilbertPeriodic driver); "[secondary]": read in a digest of the paper, not in the paper itself
MODEL_SOURCES: tuple[tuple[str, str, str, str, str], ...] = (
    ("normal force", "linear spring-dashpot, F_n = k_n delta - gamma_n m_eff v_n",
     "eq. 6, model L (f = 1) [secondary]", "pair_style gran/hooke/history", "linear spring-dashpot"),
    ("k_n", "2e5 m g / d", "2e5 m g / d, Table I [secondary]", "200000.0 (1st argument)", "stiffness 2e5"),
    ("k_t", "2/7 k_n", "k_t / k_n = 2/7, Table I [secondary]", "NULL: 2/7 k_n", "sliding stiffness 2/7 x 2e5"),
    ("gamma_n", "50 sqrt(g/d)", "50 sqrt(g/d), Table I [secondary]", "50.0 (3rd argument)",
     "dissipation 25 without m_eff: 50 with m_eff = m/2"),
    ("gamma_t", "0", "gamma_t / gamma_n = 0, Table I [secondary]",
     "NULL (gamma_n / 2) but dampflag 0: tangential damping off", "sliding dissipation 25: gamma_t = gamma_n"),
    ("friction mu", "0.5 (spheres and base)", "0.50, Table I [secondary]", "0.5 (5th argument)", "0.5"),
    ("restitution", "0.88 (sphere-sphere), 0.84 on a frozen sphere (m_eff = m)", "0.88, Table I [secondary]",
     "frozen partner: m_eff = m", "0.88; 0.92 on the base"),
    ("dt", "1e-4 sqrt(d/g) (t_c / 50)", "1e-4 sqrt(d/g) [secondary]", "timestep 0.0001", "1e-4"),
    ("base", "frozen spheres of diameter d, a random close monolayer", "a frozen slice ~1.2 d thick of a random "
     "packing [secondary]", "frozen type-2 atoms of data.chute", "a fixed band 1.2 d thick of a poured packing"),
    ("cell", "10 d x 10 d (flows also at 20 d x 10 d: the cell check)", "20 d x 10 d at N = 8000, H = 40 "
     "[secondary]", "bench/data.chute (not read)", "20 d x 10 d"),
)


@dataclass(frozen=True)
class Settings:
    """Size of the study (lengths in d, times in sqrt(d/g)).

    ``cell``: the periodic cell's length and width.  ``angle`` and ``heights``: the height series at one
    angle (spheres per d^2, N/d^2 = 1.09 h/d at a solids fraction of 0.57); ``angles`` at ``angle_height``:
    the angle series.  ``tilt_heights`` x ``tilt_seeds``: the h_stop runs, each lowered from ``tilt_from``
    at ``tilt_rate`` (deg per sqrt(d/g)) until it stops (:mod:`chuteflow.tilt`).  ``duration``: the longest
    steady-flow run (it ends once steady and averaged over ``averaging``); ``steady_window`` the
    detector's shortest window; ``tilt_margin``: how long a tilt run may go on at ``tilt_to`` (it ends
    when it stops)."""

    name: str
    cell: float
    angle: float
    heights: tuple[float, ...]
    angles: tuple[float, ...]
    angle_height: float
    tilt_heights: tuple[float, ...]
    tilt_seeds: tuple[int, ...]
    tilt_from: float
    tilt_to: float
    tilt_rate: float
    duration: float
    steady_window: float
    averaging: float
    dt: float = 1e-4
    tilt_margin: float = 60.0
    #: sqrt(d/g) between checkpoints (None: the default 0.5, thousands of checkpoints in a 2000 sqrt(d/g) run)
    checkpoint_interval: float | None = None
    timeseries_interval: float = 0.25
    profile_interval: float = 0.5
    #: h_stop at fixed angles: layers of ``hold_heights`` (spheres per d^2) x ``hold_seeds`` held at each of
    #: ``hold_angles`` (deg), each started flowing and run until it flows steadily or stops, at most
    #: ``hold_duration`` (sqrt(d/g); MercuryDPM's SilbertHstop driver: 500)
    hold_angles: tuple[float, ...] = ()
    hold_heights: tuple[float, ...] = ()
    hold_seeds: tuple[int, ...] = ()
    hold_duration: float = 500.0
    #: the cell check: the flows of ``check_heights`` at ``angle`` also in a cell of ``check_cell`` (length,
    #: width in d), so that the bulk phi, the profile's exponent and u / h^(3/2) are compared between the sizes
    check_cell: tuple[float, float] | None = None
    check_heights: tuple[float, ...] = ()
    #: a steady-flow run that ran out of time (undecided at ``duration``, or its averaging cut short there)
    #: continues, from its checkpoint, to ``extend`` x it, and so on up to ``passes`` times
    #: (``reproduce.common.continuations``); the tilt and hold runs end where their protocols do
    extend: float | None = None
    passes: int = 1
    notes: tuple[str, ...] = field(default=())

    @staticmethod
    def extendable(case) -> bool:
        """Whether a case of the study may be continued: the steady flows only."""
        return case.label.startswith("flow ")


FULL = Settings(
    name="full", cell=10.0, angle=24.0, heights=(11.0, 16.5, 22.0), angles=(22.0, 23.0, 24.0, 25.0),
    angle_height=16.5, tilt_heights=(2.0, 3.0, 4.5, 6.5, 9.0, 13.0), tilt_seeds=(0, 1), tilt_from=27.0,
    tilt_to=16.0, tilt_rate=-0.02, duration=2000.0, steady_window=50.0, averaging=100.0, checkpoint_interval=10.0,
    hold_angles=(22.0, 23.0, 24.0, 26.0, 28.0), hold_heights=(2.0, 3.0, 4.5, 6.5, 9.0, 13.0), hold_seeds=(0, 1),
    check_cell=(20.0, 10.0), check_heights=(11.0, 16.5), extend=2.0,
    notes=("full: cell 10 d x 10 d (Silbert et al. used 20 d x 10 d); heights N/d^2 = 11, 16.5, 22 (h = 10-20 "
           "d) at 24 deg, angles 22-25 deg at N/d^2 = 16.5 (h = 15 d), h_stop from 6 heights x 2 seeds lowered "
           "from 27 deg at 0.02 deg per sqrt(d/g); steady runs of at most 2000 sqrt(d/g) (2e7 steps), each "
           "averaged over at least 100 and until its window holds 10 effective samples of its slowest series, and "
           "one still undecided at 2000 (or averaging) continued once from its checkpoint to 4000: "
           "the mean velocity of such a cell decorrelates over ~20-60 sqrt(d/g) (>= 43, a bound, for 16.5 per d^2 "
           "in the 20 d x 10 d cell over 1900 sqrt(d/g); ~77 in a 6 d cell), and the steady test needs every "
           "tested series to measure its correlation, a window of 30 inefficiencies (60 correlation times: "
           "1200-3600 sqrt(d/g)); h_stop also at fixed angles 22, 23, 24, 26, 28 deg: layers of N/d^2 = 2-13 "
           "(h = 1.7-11 d) x 2 seeds each started flowing "
           "and held until steady or arrested, at most 500 sqrt(d/g) (MercuryDPM's SilbertHstop); the flows of "
           "N/d^2 = 11 and 16.5 at 24 deg also in the paper's 20 d x 10 d cell (the cell check); gamma_t = 0 as in "
           "Silbert et al.'s Table I and LAMMPS's bench/in.chute (dampflag 0)",))

QUICK = Settings(
    name="quick", cell=6.0, angle=23.0, heights=(9.0, 13.0, 17.5), angles=(22.0, 23.0, 24.0),
    angle_height=13.0, tilt_heights=(2.0, 3.0, 4.5, 6.5, 9.0), tilt_seeds=(0,), tilt_from=26.0, tilt_to=16.0,
    tilt_rate=-0.05, duration=200.0, steady_window=20.0, averaging=20.0, tilt_margin=30.0, dt=2e-4,
    hold_angles=(24.0,), hold_heights=(2.0, 4.5), hold_seeds=(0,), hold_duration=100.0,
    notes=("quick: cell 6 d x 6 d, heights N/d^2 = 9, 13, 17.5 (h = 8-16 d) at 23 deg, angles 22-24 deg at "
           "N/d^2 = 13, h_stop from 5 heights lowered from 26 deg at 0.05 deg per sqrt(d/g) (one seed each), "
           "dt = 2e-4 (t_c/25; the paper's 1e-4 is t_c/50); steady runs of at most 200 sqrt(d/g) with a 20 "
           "sqrt(d/g) window and 20 of averaging: a smoke test. Its flows' mean velocity decorrelates over ~80 "
           "sqrt(d/g) (a 6 d cell) and the steady test needs 10 effective samples, so its flows end undecided "
           "and their claims inconclusive; its tilt runs give h_stop, and two layers held at 24 deg for at most 100 "
           "sqrt(d/g) try the fixed-angle protocol. The full study decides the flows",))


#: the start of a steady-flow case: u0 = U (h / H)^(3/2) sqrt(g d) with (U, H) = (3.8, 20 d), the mean speed a
#: 20 d layer reached at 24 deg from rest in 250 sqrt(d/g) with this code (still gaining ~0.5 % per sqrt(d/g)),
#: Bagnold's scaling for other heights; h = (N/d^2) / 1.09 (solids fraction 0.57)
START_SPEED = (3.8, 20.0, 1.5)


def start_velocity(n: float) -> float:
    """Initial mean velocity (sqrt(g d)) of a steady-flow case of ``n`` spheres per d^2: the flow starts on
    the flowing branch, as Walton (1993, section 1) starts his, near its expected speed.  A column released at
    rest jams below theta_start: in a first quick study 13 per d^2 at 22 deg and 9 per d^2 at 23 deg arrested
    from rest while the tilt runs' 4-8 d layers kept flowing down to 20-21 deg."""
    u, h0, p = START_SPEED
    return round(u * (n / 1.09 / h0) ** p, 3)


def steady_case(s: Settings, n: float, angle: float, cell: tuple[float, float] | None = None) -> dict[str, Any]:
    """A steady-flow case: ``n`` spheres per d^2 at ``angle`` deg, started as a plug at
    :func:`start_velocity` (the base shears it into its steady profile); ``cell`` (length, width in d): another
    cell than the study's."""
    case = {"label": f"flow N={n:g} theta={angle:g}", "particles.per_area": n, "chute.angle": angle,
            "init.mean_velocity": start_velocity(n)}
    if cell is not None:
        case.update({"label": case["label"] + f" cell={cell[0]:g}x{cell[1]:g}", "chute.length": cell[0],
                     "chute.width": cell[1]})
    return case


def tilt_case(s: Settings, n: float, seed: int) -> dict[str, Any]:
    """An h_stop case: ``n`` spheres per d^2 flowing at ``tilt_from``, lowered at ``tilt_rate`` until it
    stops; the angle at the stop is theta_stop of the deposit's height."""
    return {"label": f"stop N={n:g} seed={seed}", "particles.per_area": n, "chute.angle": s.tilt_from,
            "chute.tilt_rate": s.tilt_rate, "chute.tilt_to": s.tilt_to, "init.seed": seed,
            "run.duration": (s.tilt_from - s.tilt_to) / abs(s.tilt_rate) + s.tilt_margin}


def hold_case(s: Settings, n: float, angle: float, seed: int) -> dict[str, Any]:
    """A fixed-angle h_stop case: ``n`` spheres per d^2 held at ``angle`` deg, started as a plug at
    :func:`start_velocity` (on the flowing branch: whether a flowing layer stops is what h_stop measures), run
    until it is steady (it flows) or arrested (it stopped), at most ``hold_duration``."""
    return {"label": f"hold N={n:g} theta={angle:g} seed={seed}", "particles.per_area": n, "chute.angle": angle,
            "init.seed": seed, "init.mean_velocity": start_velocity(n), "run.duration": s.hold_duration}


def study_spec(s: Settings) -> SweepSpec:
    """The study as a sweep: the tilt runs (short: the h_stop fit comes first), the fixed-angle h_stop runs,
    the height series, the angle series (shared cases once)."""
    base = {sec: dict(v) for sec, v in MODEL.items()}
    base["chute"].update(length=s.cell, width=s.cell)
    base["run"] = {"dt": s.dt, "duration": s.duration, "steady_window": s.steady_window, "averaging": s.averaging}
    base["output"] = {"timeseries_interval": s.timeseries_interval, "profile_interval": s.profile_interval,
                      "snapshot_interval": None, "vtu": False, "plots": False, "order": False}
    if s.checkpoint_interval is not None:
        base["output"]["checkpoint_interval"] = s.checkpoint_interval
    cases = [tilt_case(s, n, seed) for n in s.tilt_heights for seed in s.tilt_seeds]
    cases += [hold_case(s, n, a, seed) for a in s.hold_angles for n in s.hold_heights for seed in s.hold_seeds]
    seen = set()
    for n, a in [(n, s.angle) for n in s.heights] + [(s.angle_height, a) for a in s.angles]:
        if (n, a) not in seen:
            seen.add((n, a))
            cases.append(steady_case(s, n, a))
    if s.check_cell is not None:
        cases += [steady_case(s, n, s.angle, s.check_cell) for n in s.check_heights]
    return SweepSpec(base=base, cases=cases, name=f"silbert2001-{s.name}")
