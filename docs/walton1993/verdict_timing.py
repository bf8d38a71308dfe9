"""What the statistics of issues 37 and 42 change for each case of the Walton study (issue 42 item 4): the
verdict, when it was reached, and the average with its interval, before and after, case by case.

    python docs/walton1993/verdict_timing.py BEFORE AFTER [> table.md]
    python docs/walton1993/verdict_timing.py docs/walton1993 ~/chuteflow-studies/walton1993-full

BEFORE and AFTER are study folders holding ``cases/<case>/summary.json`` (the committed ``docs/walton1993``
keeps every case's summary).  Cases are matched by what makes them (N, e, mu, mu of the plane, angle,
stiffness, start velocity, seed): each case of BEFORE with its match in AFTER, where that has finished.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

KEYS = (("particles", "per_area"), ("contact", "restitution"), ("contact", "friction"), ("base", "friction"),
        ("chute", "angle"), ("contact", "k_load"), ("init", "mean_velocity"), ("init", "seed"))


def _key(cfg: dict) -> tuple:
    out = []
    for sec, name in KEYS:
        v = (cfg.get(sec) or {}).get(name)
        if sec == "base" and v is None:
            v = cfg["contact"]["friction"]  # the plane's friction defaults to the spheres'
        out.append(round(float(v), 9) if isinstance(v, int | float) else v)
    return tuple(out)


def summaries(folder: Path) -> dict[tuple, dict]:
    """Each case's summary by what makes it; a realisation continued to a longer run.duration (the study's
    second pass, ``reproduce.common.continuations``) by its continued run."""
    out = {}
    for f in sorted((folder / "cases").glob("*/summary.json")):
        s = json.loads(f.read_text())
        k = _key(s["config"])
        if k not in out or (s["config"]["run"].get("duration") or 0) > (out[k]["config"]["run"].get("duration") or 0):
            out[k] = s
    return out


def _g(x, fmt: str = ".4g") -> str:
    return format(x, fmt) if isinstance(x, int | float) and math.isfinite(x) else "-"


def _v(s: dict) -> str:
    iv = (s.get("intervals") or {}).get("mean_velocity")
    if not iv:
        return "-"
    n = (s.get("averaging") or {}).get("n_eff_velocity")
    return f"{_g(iv['mean'])} [{_g(iv['low'])}, {_g(iv['high'])}] (n_eff {_g(n, '.3g')})"


def main(argv: list[str]) -> int:
    if len(argv) != 2:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    before, after = (summaries(Path(a).expanduser()) for a in argv)
    rows = ["| case | before: verdict, shown at (s) of run (s) | before: U (m/s) [95 %] | after: verdict, shown at "
            "(s) of run (s) | after: U (m/s) [95 %] |", "|---|---|---|---|---|"]
    matched = 0
    for k, b in before.items():
        a = after.get(k)
        if a is None:
            continue
        matched += 1
        n, e, mu, mub, angle, kl, v0, seed = k
        label = f"N={n:g} e={e:g} mu={mu:g}" + (f" mu_b={mub:g}" if mub != mu else "") + f" {angle:g} deg" + \
            (f" K1={kl}" if kl not in (100.0, "100.0") else "") + f" v0={v0:g}" + (f" seed {seed}" if seed else "")
        rows.append(f"| {label} | {b['regime']}, {_g(b.get('steady_detected_at'))} of {_g(b['simulated_time'])} | "
                    f"{_v(b)} | {a['regime']}, {_g(a.get('steady_detected_at'))} of {_g(a['simulated_time'])} | "
                    f"{_v(a)} |")
    print("\n".join(rows))
    print(f"\n{matched} of the {len(before)} cases before have finished after.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
