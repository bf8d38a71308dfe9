"""Writes the deep study's configs (issue 38): ``cases/<name>/config.toml``, one per run.

Each run is the full study's case (``chuteflow.reproduce.walton1993.study``: its cell, skin, outputs and
start velocity, 1.25 x the expected speed) or the same case started at 1 m/s, with three changes:

- ``run.duration`` is the cap of its depth (below) and ``run.stop_early = false``: every run goes to its cap,
  and its verdict is computed afterwards from its whole record (time series, snapshots);
- a snapshot every 0.25 s (LAMMPS-style dump files), so that the profiles of any window chosen afterwards
  (after the relaxation has ended) can be averaged from the record;
- the polydisperse control draws its diameters uniformly from [0.9 d, 1.1 d].

Caps: a velocity change diffuses through a bed of height h in about t_D = h^2 / (d sqrt(g d)), with h the
bed's height (~N/0.6 d at solids fraction 0.6): t_D ~ 3 s at 10, ~11 s at 20, ~40 s at 40 per d^2.  A cap of
about four diffusion times plus the relaxation seen in the earlier long runs (10-18 s at 20 per d^2):
30 s at 10, 60 s at 20 (stiffer spheres too: the diffusion time does not depend on the stiffness) and the
issue's ceiling of 150 s at 40 per d^2.

Caps raised after the first runs (``verdicts.md``): at 10 per d^2 both 30 s records settled in ~3 s yet end
undecided, the velocity's integrated correlation time not resolved (>= 0.78 s: the estimator needs a window
of ~35 tau_int): 90 s.  N20-K10-fast was declared steady at 54.8 s of its 60 s, its 2 s average and the
confirmation after it beyond the record: 70 s (``EXTENDED``).  At 70 s it was still short: the window its
slowest series needs (2 x 10 tau_int, tau_int 0.86 s of the second layer's velocity) ends at 72 s: 90 s.  The
20 per d^2 pair (K1 x 1) ended undecided at 60 s: over 15-60 s their velocity wanders between states (5 s
means of 2.44-2.82 m/s from the fast start, 3.15-3.68 m/s from 1 m/s), a drift whose 95 % bound (0.52 m/s)
exceeds the test's tolerance (10 % of U, 0.26 m/s); whether that wandering is stationary only a longer record
can tell: the ceiling, 150 s.  K1 x 100, before it started: 90 s, as K1 x 10 needed 72 s; and from 1 m/s
(N20-K100-v1, first planned from the fast start): at the 150 s ceiling K1 x 1's fast start is undecided, so the
1 m/s start is the one state in which K1 x 1 and K1 x 10 are both decided and a third stiffness can be compared
with them (claims 17, 18).  The polydisperse pair ended at 60 s the one undecided (the acceleration series'
correlation time not resolved, >= 0.97 s), the other declared steady at 54.5 s with its averaging beyond the
record: 90 s.

Caps past the issue's ceiling of 150 s, after the 150 s records (``verdicts.md``), for the three runs that the
ceiling left undecided, 300 s (a further ~8 h of one core): N40-fast's acceleration series decorrelates over
>= 3 s (autocorrelation 0.51 at 3 s, 0.28 at 5 s), so that its correlation is measured, over 30 inefficiencies,
only by a window of ~180 s; N40-v1 surged at 55 s and 126 s and must show whether its later speed is
stationary; N20-fast drifts down by 0.20 m/s over 15-150 s, a drift whose 95 % bound, 0.35 m/s, exceeds the
tolerance, 0.26 m/s, and only a longer window can bound it below.  Without them claims 9 and 20 (40 per d^2) and
the fast start's claims 13, 17 and 18 stay inconclusive.  N20-poly-fast, undecided at 90 s, goes to 150 s.
A raised cap continues the run from its checkpoint (``run_study.sh``:
``chuteflow resume --set run.duration=CAP``), bit for bit the longer run.

``python docs/walton1993/deep/make_cases.py`` rewrites the configs; ``run_study.sh`` runs them.
"""

from __future__ import annotations

import sys
from pathlib import Path

from chuteflow.config import Config
from chuteflow.reproduce.walton1993.study import FULL, study_case, study_spec

HERE = Path(__file__).resolve().parent
SNAPSHOT_INTERVAL = 0.25  # s
CAP = {10.0: 90.0, 20.0: 60.0, 40.0: 150.0}  # s, by spheres per d^2
#: runs whose cap is their own (s): see the docstring
EXTENDED = {"N20-K10-fast": 90.0, "N20-fast": 300.0, "N20-v1": 150.0, "N20-K100-v1": 90.0,
            "N20-poly-fast": 150.0, "N20-poly-v1": 90.0, "N40-fast": 300.0, "N40-v1": 300.0}

#: (name, spheres per d^2, K1 multiple, start: None = the study's 1.25 x expected speed, or m/s, spread),
#: in the order they run (a run whose cap was raised continues when the loop next reaches it): 10 per d^2
#: (claims 12, 13), the stiffer spheres (17, 18), 20 per d^2 (6, 9, 13), 40 per d^2 (6, 9, 13, 20), the
#: polydisperse control, the second start at 40 per d^2, K1 x 100 last (10x the steps)
RUNS = (
    ("N10-fast", 10.0, 1.0, None, 0.0),
    ("N10-v1", 10.0, 1.0, 1.0, 0.0),
    ("N40-fast", 40.0, 1.0, None, 0.0),
    ("N20-K10-v1", 20.0, 10.0, 1.0, 0.0),
    ("N20-K10-fast", 20.0, 10.0, None, 0.0),
    ("N20-fast", 20.0, 1.0, None, 0.0),
    ("N20-v1", 20.0, 1.0, 1.0, 0.0),
    ("N20-poly-fast", 20.0, 1.0, None, 0.1),
    ("N20-poly-v1", 20.0, 1.0, 1.0, 0.1),
    ("N40-v1", 40.0, 1.0, 1.0, 0.0),
    ("N20-K100-v1", 20.0, 100.0, 1.0, 0.0),
)


def config(n: float, k: float, start: float | None, spread: float, cap: float | None = None) -> Config:
    """The full study's case of ``n`` spheres per d^2 and K1 x ``k``, run to ``cap`` (s; default its depth's)."""
    spec = study_spec(FULL)
    data = {sec: dict(v) for sec, v in spec.base.items()}
    _, over = study_case(FULL, n, k=k, start=start, duration=cap or CAP[n])
    over.update({"run.stop_early": False, "output.snapshot_interval": SNAPSHOT_INTERVAL, "output.dump": True})
    if spread:
        over.update({"particles.distribution": "uniform", "particles.spread": spread})
    for key, value in over.items():
        sec, name = key.split(".")
        data.setdefault(sec, {})[name] = value
    cfg = Config.from_dict(data)
    cfg.resolved()
    return cfg


def main() -> int:
    for name, n, k, start, spread in RUNS:
        d = HERE / "cases" / name
        d.mkdir(parents=True, exist_ok=True)
        cfg = config(n, k, start, spread, EXTENDED.get(name))
        (d / "config.toml").write_text(cfg.to_toml())
        p = cfg.resolved()
        steps = cfg.run.duration / p.dt
        print(f"{name:14s} {p.count:5d} spheres  {cfg.run.duration:5.0f} s  {steps:.3g} steps  "
              f"{p.count * steps:.3g} particle-steps  v0 = {cfg.init.mean_velocity:g} m/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
