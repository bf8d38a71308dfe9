"""Writes the full Silbert study's fixed-angle h_stop cases as run configs, one file each (issue 39):
``docs/silbert2001/hold/<angle>deg-N<N>-seed<seed>.toml``.

    python docs/silbert2001/hold/make_configs.py

Each file is the case exactly as ``chuteflow reproduce silbert2001`` runs it (``study.hold_case`` over the
study's base: Silbert et al.'s model in reduced units, the 10 d x 10 d cell, a frozen rough base), so that
one fixed-angle point can be checked on its own:

    chuteflow run docs/silbert2001/hold/24deg-N4.5-seed0.toml --out /tmp/hold-24-4.5

and its outcome (arrested: stopped; steady, accelerating, or still moving at t_max = 500 sqrt(d/g): flowed;
``reproduce.silbert2001.table.hold_outcome``) compared with the study's row of the same label in its
``cases.csv``.  The case's sweep key (its config's hash) is printed beside each file.
"""

from __future__ import annotations

from pathlib import Path

from chuteflow.reproduce.silbert2001.study import FULL, study_spec

HERE = Path(__file__).resolve().parent


def main() -> int:
    n = 0
    for case in study_spec(FULL).expand():
        if not case.label.startswith("hold ") or case.config is None:
            continue
        cfg = case.config
        name = f"{cfg.chute.angle:g}deg-N{cfg.particles.per_area:g}-seed{cfg.init.seed}.toml"
        (HERE / name).write_text(f"# {case.label} (sweep key {case.key}); written by make_configs.py\n"
                                 + cfg.to_toml())
        print(f"{name:28s} {case.key}  {cfg.run.duration:g} sqrt(d/g)")
        n += 1
    print(f"{n} fixed-angle cases")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
