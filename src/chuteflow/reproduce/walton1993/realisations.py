"""A case's realisations (seeds) as one row: the mean over them with an interval that includes their spread.

The study table (:func:`.table.study_table`) has one row per run; the claims compare *cases*, each the set of
its runs that differ only in ``init.seed``.  :func:`by_case` gives one row per case:

- every measure with a 95 % interval (``<name>``, ``<name>_lo``, ``<name>_hi``): the random-effects mean over
  the realisations with the Hartung-Knapp-Sidik-Jonkman interval, never narrower than the DerSimonian-Laird
  one (``evidence.realisation_mean``),
  its ``<name>_spread`` (the realisations' standard deviation) and ``<name>_homogeneity_p`` (Cochran's Q:
  small where the realisations differ beyond their own noise, e.g. settle in different states); defined only
  where every realisation has it;
- the regime: the realisations' common one; ``mixed`` where decided realisations disagree; a realisation
  without a verdict (undecided, pending, failed) leaves the case without one;
- profile properties (a plug, a monotonic profile): True or False where every realisation agrees, else None
  (unresolved), with the share of all their blocks; the density margins of every realisation and block;
- other numbers: their mean over the realisations (wall time: the sum); ``realisations`` and ``seeds``.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

from ..evidence import realisation_mean

#: the variables that make a case (all but the seed)
CASE_KEYS = ("N", "e", "mu", "mu_base", "angle", "k_factor", "v0", "cell")
#: measures whose realisations' values appear, one by one, in the report
REPORTED = ("v", "shear_thickness_d", "normal_fraction")
#: regimes with a verdict
DECIDED = ("steady", "accelerating", "arrested")


def _interval_names(t: pd.DataFrame) -> list[str]:
    return [c for c in t.columns if f"{c}_lo" in t.columns and f"{c}_hi" in t.columns]


def _regime(regimes: list[str]) -> str:
    if len(set(regimes)) == 1:
        return regimes[0]
    open_ = [r for r in regimes if r not in DECIDED]
    if open_:
        return "pending" if "pending" in open_ else open_[0]
    return "mixed"


def _flag(values: list) -> bool | None:
    got = [v for v in values if isinstance(v, bool | np.bool_)]
    if len(got) != len(values) or not got:
        return None
    return True if all(got) else False if not any(got) else None


def _number(x: Any) -> float:
    try:
        return float(x)
    except (TypeError, ValueError):
        return math.nan


def by_case(t: pd.DataFrame) -> pd.DataFrame:
    """One row per case of the per-run study table ``t`` (module docstring); a table without the case
    variables is returned as it is."""
    if not len(t) or any(k not in t.columns for k in CASE_KEYS):
        return t
    keyed = t.copy().assign(**{f"_{k}": t[k].astype(float).round(9).fillna(-1.0) for k in CASE_KEYS})  # one block
    intervals = _interval_names(t)
    bounds = {f"{n}_lo" for n in intervals} | {f"{n}_hi" for n in intervals}
    rows = []
    for _, g in keyed.groupby([f"_{k}" for k in CASE_KEYS], sort=False, dropna=False):
        g = g.drop(columns=[f"_{k}" for k in CASE_KEYS])
        first = g.iloc[0].to_dict()
        m = len(g)
        row: dict[str, Any] = {**first, "realisations": m,
                               "seeds": ", ".join(str(int(s)) for s in g["seed"] if math.isfinite(_number(s)))
                               if "seed" in g else "",
                               "case": ", ".join(str(c) for c in g["case"])}
        row["regime"] = _regime([str(r) for r in g["regime"]])
        statuses = [str(s) for s in g["status"]]
        row["status"] = "done" if all(s == "done" for s in statuses) else next(s for s in statuses if s != "done")
        row["error"] = "; ".join(str(e) for e in g["error"] if isinstance(e, str) and e) if "error" in g else ""
        if m > 1:
            steady = row["regime"] == "steady"
            for name in intervals:
                mid = [_number(x) for x in g[name]]
                lo = [_number(x) for x in g[f"{name}_lo"]]
                hi = [_number(x) for x in g[f"{name}_hi"]]
                if not steady or not all(math.isfinite(v) for v in mid + lo + hi):
                    row.update({name: math.nan, f"{name}_lo": math.nan, f"{name}_hi": math.nan})
                    continue
                # each realisation's half-width about its own mean (the intervals are symmetric but for the
                # relaxation bound added to both sides)
                rm = realisation_mean(mid, [0.5 * (b - a) for a, b in zip(lo, hi, strict=True)])
                row.update({name: rm["mean"], f"{name}_lo": rm["low"], f"{name}_hi": rm["high"],
                            f"{name}_spread": rm["spread"], f"{name}_homogeneity_p": rm["homogeneity_p"]})
                if name in REPORTED:
                    row[f"{name}_each"] = "; ".join(f"{a:.4g} [{b:.4g}, {c:.4g}]" for a, b, c in zip(mid, lo, hi,
                                                                                                       strict=True))
            for col in g.columns:
                if col in intervals or col in bounds or col in (
                        "case", "seeds", "realisations", "regime", "status", "error", *CASE_KEYS):
                    continue
                vals = list(g[col])
                if col in ("density_each", "density_blocks", "plug_each", "plug_margin_blocks"):
                    row[col] = [x for v in vals if isinstance(v, list | tuple) for x in v]
                elif col.endswith("_blocks"):
                    nums = [_number(v) for v in vals]
                    row[col] = float(np.mean(nums)) if all(math.isfinite(v) for v in nums) else math.nan
                elif any(isinstance(v, bool | np.bool_) for v in vals):
                    row[col] = _flag(vals)
                elif all(isinstance(v, str) for v in vals):
                    row[col] = vals[0] if len(set(vals)) == 1 else "mixed"
                else:
                    nums = [_number(v) for v in vals]
                    if col == "wall_time":
                        row[col] = float(np.nansum(nums))
                    elif col == "seed":
                        row[col] = math.nan
                    else:
                        row[col] = float(np.mean(nums)) if all(math.isfinite(v) for v in nums) else math.nan
        rows.append(row)
    return pd.DataFrame(rows)
