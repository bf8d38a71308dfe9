"""The study: its settings (FULL, QUICK), each case's start above its expected speed, the sweep."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from ...config import DEFAULT_K_LOAD, Config
from ...sweep import SweepSpec

PAPER = ("O. R. Walton, Numerical simulation of inclined chute flows of monodisperse, inelastic, frictional "
         "spheres, Mech. Mater. 16 (1993) 239-247")




@dataclass(frozen=True)
class Settings:
    """Size of the study: cell (diameters), cases, run lengths (s) and time step.

    ``duration`` is the longest run (s; runs end earlier once steady and averaged, accelerating or
    arrested); ``shallow_duration`` that of the beds of <= 2.5 spheres per d^2, whose mean velocity is
    noisier (fewer spheres) so that the equivalence test needs a longer window; ``stiff_duration`` that of
    the K1 x 10 and x 100 cases (3x and 10x the steps per second); ``deep_duration`` that of the beds of
    >= ``deep_duration_from`` spheres per d^2, whose relaxation (~h^2 / (d sqrt(g d)): 3-40 s) outlasts any
    run the study can afford, so that they are run long out of the study (``docs/walton1993/deep/``);
    ``deep_elsewhere``: leave those beds out of the study's sweep altogether (the report takes the deep study's
    runs in their place: ``chuteflow reproduce walton1993 --deep``).
    ``seeds``: further seeds of every case shallower than ``deep_duration_from`` (not the arrest realisations, nor
    the beds with mu < tan(theta), which accelerate whatever their start), run after the study's first realisation
    of every case. ``arrest_friction`` and ``arrest_seeds``: the flat-plane arrest cases (N/d^2 = ``regime_depth``,
    started at 1 m/s as the LAMMPS comparison), each run to ``arrest_duration`` or until arrested. ``start_pair``: a
    depth also started at 1 m/s (the others start above their expected speed, :func:`start_velocity`).
    ``deep_cell``: the cell (diameters) of the beds of >= ``deep_from`` spheres per d^2 (Walton: "the calculational
    space is quite small, being only 5 or 10 particles across", and Figs. 1.5-1.6, the 20 and 40 per d^2 flows, show
    "the entire calculational cell"). ``skin``: the Verlet skin (diameters) of every case, None for the default.
    """

    name: str
    cell: float
    depths: tuple[float, ...]
    fig2_materials: tuple[tuple[float, float], ...]
    fig2_depths: tuple[float, ...]
    low_friction: tuple[float, ...]
    high_friction: tuple[float, ...]
    extra_depths: tuple[float, ...]
    regime_depth: float
    angles: tuple[float, ...]
    stiffness: dict[float, tuple[float, ...]]
    duration: float
    steady_window: float
    averaging: float
    timeseries_interval: float
    profile_interval: float
    dt_fraction: float | None
    order: bool
    shallow_duration: float | None = None
    stiff_duration: float | None = None
    arrest_friction: tuple[float, ...] = ()
    arrest_seeds: tuple[int, ...] = ()
    arrest_duration: float | None = None
    start_pair: tuple[float, ...] = ()
    deep_cell: float | None = None
    deep_from: float = 20.0
    deep_duration: float | None = None
    deep_duration_from: float = 10.0
    deep_elsewhere: bool = False
    skin: float | None = None
    #: further seeds of every case below ``deep_duration_from`` spheres per d^2 (the arrest realisations have
    #: their own): with the case's own (``init.seed`` = 0), its realisations, which the table averages
    seeds: tuple[int, ...] = ()
    #: a realisation that ran out of time (undecided at its run.duration, or its averaging cut short there)
    #: continues, from its checkpoint, to ``extend`` x it, and so on up to ``passes`` times
    #: (``reproduce.common.continuations``: the study of the longer durations, run where it is needed)
    extend: float | None = None
    passes: int = 1
    notes: tuple[str, ...] = field(default=())


TAN17 = math.tan(math.radians(17.0))

FULL = Settings(
    name="full", cell=10.0, depths=(1.24, 2.5, 5.0, 10.0, 20.0, 40.0),
    fig2_materials=((0.75, 0.4), (0.95, 0.4), (0.75, 0.5), (0.85, 0.5), (0.95, 0.5)),
    fig2_depths=(2.5, 5.0), low_friction=(0.2, 0.3), high_friction=(),
    extra_depths=(0.5, 2.0), regime_depth=5.0, angles=(10.0, 12.5, 15.0, 20.0, 22.5, 25.0),
    stiffness={20.0: (10.0,), 2.5: (10.0,)}, duration=40.0, steady_window=0.5, averaging=2.0,
    timeseries_interval=0.01, profile_interval=0.02, dt_fraction=None, order=True,
    shallow_duration=48.0, stiff_duration=10.0, deep_duration=14.0, arrest_friction=(0.7, 1.0),
    arrest_seeds=tuple(range(8)), arrest_duration=30.0, start_pair=(20.0,), deep_cell=5.0, skin=0.2,
    seeds=(1, 2), deep_elsewhere=True, extend=2.0,
    notes=("cell 10 d x 10 d up to 10 per d^2, 5 d x 5 d at 20 and 40 per d^2 (the paper's cells were 5 or 10 "
           "spheres across, and its Figs. 1.5-1.6 of the 20 and 40 per d^2 flows show the entire cell); "
           "dt = t_c/100 (the default); Verlet skin 0.2 d (speed only: the forces are those of the default "
           "0.1 d); runs of at most 40 s (48 s at <= 2.5 per d^2, 10 s for the stiffer "
           "spheres, 30 s for the arrest realisations), and a realisation still undecided there (or averaging) "
           "continued once from its checkpoint to twice that (the same run as one of the longer duration), "
           "three realisations (seeds 0, 1, 2) of every case below 10 per "
           "d^2 (the arrest cases: 8 seeds; the beds with mu < tan(theta), which accelerate whatever their "
           "start: one), each ending once steady and averaged over 10 effective "
           "samples (2 x 10 correlation times of its slowest series: ~8 s at 5 per d^2), accelerating or arrested; the "
           "beds of 10 per d^2 and more relax over 3-40 s (~h^2 / (d sqrt(g d))): they are not in this sweep but "
           "run long in the deep study (docs/walton1993/deep/: 10, 20 and 40 per d^2 from two starts, K1 x 10 and "
           "x 100 at 20 per d^2, a polydisperse control), whose runs the report takes in their place (--deep)",
           "cut to fit a 2-core machine within a day (20 core-hours at most at 7e6 particle-steps/s per core, "
           "the study cases' rate; they end once averaged, accelerating or arrested): "
           "the Fig. 2 variations of e and mu at 2.5 and 5 per d^2 (not 1.24, 10 and 20); stiffness x 10 at 20 "
           "per d^2 (the paper's 'deeper than 10', in the 5 d cell) and at 2.5 per d^2; no x 100 (10x the steps "
           "of x 1: 2e10 particle-steps at 20 per d^2); arrest realisations: 8 seeds at mu = 0.7 and 1.0 "
           "(not 2 tan(theta)), 30 s each or to arrest (run.min_duration = 30 s: a flow averaged earlier goes on "
           "being confirmed to 30 s; claim 14 as a hazard: the one arrest seen in 21 earlier "
           "runs came at 3.7 s, and 30 s is ~8 times that: a bed still flowing then has outlasted the arrests "
           "seen by far; the report gives the Kaplan-Meier curve's arrest times)",))

QUICK = Settings(
    name="quick", cell=5.0, depths=(1.24, 2.5, 5.0, 10.0),
    fig2_materials=((0.75, 0.4), (0.95, 0.4), (0.85, 0.5)), fig2_depths=(1.24, 2.5, 5.0),
    low_friction=(0.2,), high_friction=(1.0,), extra_depths=(0.5,), regime_depth=2.5,
    angles=(12.0, 15.0, 20.0, 23.0), stiffness={10.0: (10.0,), 2.5: (10.0, 100.0)}, duration=1.2,
    steady_window=0.2, averaging=0.2, timeseries_interval=0.005, profile_interval=0.01, dt_fraction=1 / 25,
    order=False,
    notes=("quick: cell 5 d x 5 d, depths up to 10 per d^2 (no 20 and 40), Fig. 2 variations at 1.24-5 per d^2 "
           "only, stiffness x 10 at 10 per d^2 and x 10, x 100 at 2.5 per d^2, runs of at most 1.2 s with a "
           "0.2 s steady-state window and 0.2 s of averaging, dt = t_c/25 (the default is t_c/100); a smoke "
           "test: most runs end undecided, as 1.2 s holds too few correlation times for a verdict",))

#: the expected steady speed: a power law through the base case (5 per d^2: 0.81 m/s) and the 20 per d^2
#: bed (2.2-2.4 m/s from above and below), both measured with this code at 17 deg, e = 0.85, mu = 0.4
SPEED_MODEL = (0.81, 5.0, 0.75)  # U = 0.81 m/s (N / 5)^0.75
START_MARGIN = 1.25


def start_velocity(n: float) -> float:
    """Initial mean velocity (m/s) of a case with ``n`` spheres per d^2: Walton's section 1, "an initial mean
    group velocity down the incline (usually at a speed slightly faster than the expected steady-state
    speed)": 1.25 x the :data:`SPEED_MODEL` speed, and at least the paper's 1 m/s."""
    u0, n0, power = SPEED_MODEL
    return round(max(1.0, START_MARGIN * u0 * (n / n0) ** power), 3)


def study_case(s: Settings, n: float, e: float = 0.85, mu: float = 0.4, angle: float = 17.0,
          k: float = 1.0, start: float | None = None, seed: int | None = None,
          duration: float | None = None, min_duration: float | None = None) -> tuple[str, dict[str, Any]]:
    full = s.name == "full"
    v0 = (start_velocity(n) if full else 1.0) if start is None else start
    label = f"N={n:g} e={e:g} mu={mu:g} theta={angle:g} K1x{k:g}"
    if full and (start is not None or v0 != 1.0):
        label += f" v0={v0:g}"
    if seed is not None:
        label += f" seed={seed}"
    o: dict[str, Any] = {"particles.per_area": n, "contact.restitution": e, "contact.friction": mu,
                         "base.friction": mu, "chute.angle": angle, "contact.k_load": DEFAULT_K_LOAD * k,
                         "init.mean_velocity": v0}
    if seed is not None:
        o["init.seed"] = seed
    if duration is None:
        if k > 1.0 and s.stiff_duration is not None:
            duration = s.stiff_duration
        elif n >= s.deep_duration_from - 1e-9 and s.deep_duration is not None:
            duration = s.deep_duration
        elif n <= 2.5 and s.shallow_duration is not None:
            duration = s.shallow_duration
    if duration is not None:
        o["run.duration"] = duration
    if min_duration is not None:
        o["run.min_duration"] = min_duration
    if full and s.deep_cell is not None and n >= s.deep_from - 1e-9:
        o["chute.length"] = o["chute.width"] = s.deep_cell * 1e-3
        label += f" cell={s.deep_cell:g}d"
    return label, o


def study_spec(s: Settings) -> SweepSpec:
    """The study as a sweep (one [[cases]] entry per case; shared cases appear once), most important first:
    the depth series, the start pair, the arrest realisations, then Fig. 2's materials and the rest, then the
    further realisations (``Settings.seeds``) of the depth series and of the rest; with ``deep_elsewhere``
    none of >= ``deep_duration_from`` spheres per d^2."""
    d = 1e-3
    base = {
        "chute": {"length": s.cell * d, "width": s.cell * d},
        "run": {"duration": s.duration, "steady_window": s.steady_window, "averaging": s.averaging},
        "output": {"timeseries_interval": s.timeseries_interval, "profile_interval": s.profile_interval,
                   "snapshot_interval": None, "vtu": False, "plots": False, "order": s.order},
    }
    if s.skin is not None:
        base["neighbors"] = {"skin": s.skin * d}
    args: list[dict[str, Any]] = [{"n": n} for n in s.depths]
    args += [{"n": n, "start": 1.0} for n in s.start_pair]
    # followed to arrest_duration unless arrested: a flow averaged earlier goes on (run.min_duration), so that
    # every realisation either arrests or is seen flowing at the hazard's horizon (claim 14)
    arrests = [{"n": s.regime_depth, "mu": mu, "start": 1.0, "seed": seed, "duration": s.arrest_duration,
                "min_duration": s.arrest_duration} for mu in s.arrest_friction for seed in s.arrest_seeds]
    rest = [{"n": n, "e": e, "mu": mu} for e, mu in s.fig2_materials for n in s.fig2_depths]
    rest += [{"n": s.regime_depth, "mu": mu} for mu in s.low_friction + s.high_friction]
    rest += [{"n": n} for n in s.extra_depths]
    rest += [{"n": s.regime_depth, "angle": a} for a in s.angles]
    rest += [{"n": n, "k": k} for n, ks in s.stiffness.items() for k in ks]
    # the further realisations: the depth series' first (claims 3, 4, 10-13), then the others'; not of the
    # beds with mu < tan(theta), which accelerate whatever their start (``measure.sliding_acceleration``)
    again = [{**a, "seed": seed} for a in args + rest for seed in s.seeds
             if a["n"] < s.deep_duration_from - 1e-9
             and a.get("mu", 0.4) > math.tan(math.radians(a.get("angle", 17.0)))]
    every = args + arrests + rest + again
    if s.deep_elsewhere:  # the deep study runs them, long (docs/walton1993/deep/)
        every = [a for a in every if a["n"] < s.deep_duration_from - 1e-9]
    entries = [study_case(s, **a) for a in every]
    cases = []
    for label, o in entries:
        if s.dt_fraction is not None:
            data = {sec: dict(v) for sec, v in base.items()}
            for key, value in o.items():
                sec, name = key.split(".")
                data.setdefault(sec, {})[name] = value
            o = {**o, "run.dt": s.dt_fraction * Config.from_dict(data).resolved().contact_time}
        cases.append({"label": label, **o})
    return SweepSpec(base=base, cases=cases, name=f"walton1993-{s.name}")
