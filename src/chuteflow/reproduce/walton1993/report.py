"""The report (report.md, report.html) and ``reproduce``: run the study, evaluate the claims, write."""

from __future__ import annotations

import functools
import html
import math
import shutil
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from rich.console import Console

from ... import __version__
from ...io.atomic import write_text
from ..common import html_figure, html_page, html_table, md_figures, md_table, run_study
from ..evidence import FAILS, HOLDS, INCONCLUSIVE, UNTESTED
from .claims import DEPENDS, Claim, Outcome, _g, _iv, evaluate_by_state
from .deep import deep_sweep, early_note, merge, split_control, with_control
from .figures import figures
from .realisations import by_case
from .study import FULL, PAPER, QUICK, Settings, study_spec
from .table import _num, study_table


def claims_rows(results: Sequence[tuple[Claim, Outcome]]) -> list[list[str]]:
    return [[str(i + 1), c.paper, c.test, o.measured, o.verdict, o.note] for i, (c, o) in enumerate(results)]


CLAIM_HEADER = ("#", "claim (Walton 1993, section 3)", "test", "measured", "verdict", "note")
CASE_HEADER = ("case", "N/d^2", "e", "mu", "theta", "K1 x", "cell (d)", "v0 (m/s)", "seed", "regime",
               "v (m/s) [95 %]", "final v (m/s)", "base traction / tan(theta) - 1", "steady from (s)", "t end (s)",
               "tau_v (s)", "n_eff", "delta (d) [95 %]", "delta/top", "v profile", "density", "wall (s)")


def case_rows(t: pd.DataFrame) -> list[list[str]]:
    rows = []
    for r in t.sort_values(["angle", "k_factor", "mu", "e", "N"]).itertuples():
        mono = getattr(r, "velocity_monotonic", None)
        rows.append([r.case, _g(r.N), _g(r.e), _g(r.mu), _g(r.angle), _g(r.k_factor),
                     _g(getattr(r, "cell", math.nan)), _g(getattr(r, "v0", math.nan)),
                     _g(getattr(r, "seed", math.nan)),
                     r.regime if r.status == "done" else f"{r.status}: {r.error}", _iv(r, "v"), _g(r.v_final),
                     _g(getattr(r, "traction_deviation", math.nan)), _g(r.steady_from),
                     _g(r.simulated_time), _g(getattr(r, "tau_v", math.nan)), _g(getattr(r, "n_eff", math.nan)),
                     _iv(r, "shear_thickness_d") if hasattr(r, "shear_thickness_d") else "n/a",
                     _g(getattr(r, "shear_fraction", math.nan)),
                     "" if mono is None or (isinstance(mono, float) and math.isnan(mono)) else
                     ("monotonic" if mono else "not monotonic"),
                     str(getattr(r, "density_shape", "") or "") if isinstance(getattr(r, "density_shape", ""), str)
                     else "", _g(r.wall_time)])
    return rows


def realisation_rows(t: pd.DataFrame) -> list[list[str]]:
    """The cases with more than one realisation: their mean over the realisations with its interval, the
    spread, Cochran's p and each realisation's own value, for v, delta and the collisional share."""
    rows = []
    if "realisations" not in t.columns:
        return rows
    for r in t[t["realisations"].fillna(1) > 1].sort_values(["angle", "k_factor", "mu", "e", "N"]).itertuples():
        cells = [_g(r.N), _g(r.e), _g(r.mu), _g(r.angle), _g(r.k_factor), str(r.seeds), r.regime]
        for name in ("v", "shear_thickness_d", "normal_fraction"):
            p = _num(getattr(r, f"{name}_homogeneity_p", math.nan))
            cells += [_iv(r, name), _g(_num(getattr(r, f"{name}_spread", math.nan))),
                      (f"{p:.2g}" + (" (differ beyond their noise)" if p < 0.01 else "")) if math.isfinite(p)
                      else "n/a", str(getattr(r, f"{name}_each", "") or "")
                      if isinstance(getattr(r, f"{name}_each", ""), str) else ""]
        rows.append(cells)
    return rows


REALISATION_HEADER = ("N/d^2", "e", "mu", "theta", "K1 x", "seeds", "regime",
                      "v (m/s) [95 %] over the realisations", "v spread (sd)", "v: Cochran p", "v each",
                      "delta (d) [95 %]", "delta spread", "delta: Cochran p", "delta each",
                      "collisional share [95 %]", "share spread", "share: Cochran p", "share each")


def write_report(out: Path, settings: Settings, t: pd.DataFrame, results: Sequence[tuple[Claim, Outcome]],
                 figs: Sequence[tuple[str, Path]], wall: float | None = None,
                 runs: pd.DataFrame | None = None, notes: Sequence[str] = ()) -> tuple[Path, Path]:
    """``report.md`` and ``report.html`` (figures embedded) in ``out``: ``t`` the cases (one row per case,
    means over its realisations), ``runs`` the runs (one row per realisation; default ``t``)."""
    runs = t if runs is None else runs
    counts = {v: sum(o.verdict == v for _, o in results) for v in (HOLDS, FAILS, DEPENDS, INCONCLUSIVE, UNTESTED)}
    done = runs[runs["status"] == "done"]
    intro = [
        f"Reproduction of {PAPER}, section 3, with chuteflow {__version__} "
        f"({time.strftime('%Y-%m-%d %H:%M')}), study '{settings.name}'.",
        f"{len(runs)} runs of {len(t)} cases ({len(done)} runs finished; regimes: " +
        ", ".join(f"{k} {v}" for k, v in done["regime"].value_counts().items()) + "); "
        f"case run time {_g(float(np.nansum(done['wall_time'])))} s in total" +
        (f", this invocation {wall:.0f} s wall" if wall is not None else "") + ".",
        f"Claims: {counts[HOLDS]} hold, {counts[FAILS]} do not hold, " +
        (f"{counts[DEPENDS]} depend on the state the deep beds settle in, " if counts[DEPENDS] else "") +
        f"{counts[INCONCLUSIVE]} inconclusive, {counts[UNTESTED]} not tested.",
        "A verdict rests on 95 % intervals (block means over each case's averaging window; Wilson's interval "
        "for fractions of realisations): a comparison holds or fails only when the intervals are disjoint, "
        "else it is inconclusive, as it could flip between two realisations (chuteflow.reproduce.evidence). "
        "A case run with several seeds is the mean over its realisations, its interval the "
        "Hartung-Knapp-Sidik-Jonkman random-effects interval, which includes their spread, never narrower than "
        "the DerSimonian-Laird one (Jackson et al. 2017; chuteflow.reproduce.evidence.realisation_mean); "
        "the table 'Realisations' gives the spread, "
        "Cochran's homogeneity p (below 0.01: the seeds differ beyond their own noise, e.g. settle in different "
        "states) and every realisation's own value.",
        "Spheres of d = 1 mm, m = 1.492e-6 kg, Walton-Braun normal force, Walton's tangential force, "
        "a flat frictional plane with the spheres' friction, g = 9.8 m/s^2; " + (
            "each case starts at 1.25 x its expected speed (a power law through the measured 5 and 20 per d^2 "
            "speeds), at least 1 m/s, as Walton's section 1 does; the start-pair and arrest cases at 1 m/s. "
            if settings.name == "full" else "initial mean velocity 1 m/s. ") +
        "Every verdict below is computed from the measured summaries and time-averaged profiles "
        "(chuteflow.reproduce.walton1993); thresholds are given with each test.",
        *settings.notes,
        *notes,
    ]
    claims = claims_rows(results)
    cases = case_rows(runs)
    reals = realisation_rows(t)
    md = ["# Walton (1993), section 3, reproduced", "", *[p + "\n" for p in intro], "## Claims", "",
          md_table(CLAIM_HEADER, claims), "", "## Figures", ""]
    md += md_figures(out, figs)
    md += ["## Realisations", "", md_table(REALISATION_HEADER, reals) if reals else "No case has more than one "
           "realisation.", "", "## Runs", "", md_table(CASE_HEADER, cases), "",
           "Per-run data: `cases/<case>/` (summary.json, profiles.nc, timeseries.nc); all runs: sweep.csv, "
           "sweep.nc, cases.csv; the cases (means over their realisations): realisations.csv.", ""]
    md_path = out / "report.md"
    write_text(md_path, "\n".join(md))
    body = ["<h1>Walton (1993), section 3, reproduced</h1>", *[f"<p>{html.escape(p)}</p>" for p in intro],
            "<h2>Claims</h2>", html_table(CLAIM_HEADER, claims, verdict_col=4), "<h2>Figures</h2>"]
    body += [html_figure(cap, p) for cap, p in figs]
    body += ["<h2>Realisations</h2>", html_table(REALISATION_HEADER, reals) if reals else
             "<p>No case has more than one realisation.</p>", "<h2>Runs</h2>", html_table(CASE_HEADER, cases)]
    html_path = html_page(out / "report.html", "Walton 1993 reproduced", body)
    return md_path, html_path


#: the report's account of the deep beds when the deep study's runs stand in for the study's own
DEEP_NOTE = ("The beds of 10 or more spheres per d^2 are the deep study's runs (docs/walton1993/deep/, copied to "
             "deep/): each ran to its cap and is decided afterwards on its record as the runner would have "
             "decided it (chuteflow.reproduce.walton1993.deep), with its averages over the averaging window after "
             "its verdict and the profiles of that window's snapshots (one every 0.25 s). Both starts of a bed "
             "(1.25 x the expected speed, and 1 m/s) are cases; a claim involving them is decided for each start, "
             "and one decided one way for one start and the other way for the other 'depends on the state'.")


def control_note(results: Sequence[tuple[Claim, Outcome]], runs: pd.DataFrame) -> str:
    """What the polydisperse control changes: the claims re-decided with its beds in place of the equal
    spheres of their depth and start (``runs``: ``deep.with_control``).  A claim decided the same way with both
    does not depend on the equal spheres' crystallisation; one decided differently does; one inconclusive
    with either tells nothing of it, and is named so (an inconclusive claim that stays inconclusive is no
    evidence that it does not depend)."""
    again = evaluate_by_state(by_case(runs), runs=runs)
    changed, keeps, silent = [], [], []
    for i, ((c, o), (_, o2)) in enumerate(zip(results, again, strict=True)):
        name = f"claim {i + 1} ({c.id})"
        if o.verdict == INCONCLUSIVE or o2.verdict == INCONCLUSIVE or UNTESTED in (o.verdict, o2.verdict):
            if o.verdict != o2.verdict:
                changed.append(f"{name}: {o.verdict} with equal spheres, {o2.verdict} with the polydisperse beds")
            else:
                silent.append(str(i + 1))
        elif o.verdict != o2.verdict:
            changed.append(f"{name}: {o.verdict} with equal spheres, {o2.verdict} with the polydisperse beds "
                           "(it depends on the crystallisation)")
        else:
            keeps.append(str(i + 1))
    parts = changed[:]
    if keeps:
        parts.append(f"claims {', '.join(keeps)} keep their verdicts (they do not depend on the equal spheres' "
                     "crystallisation)")
    if silent:
        parts.append(f"claims {', '.join(silent)} are inconclusive (or not tested) with both, so the control "
                     "tells nothing of them")
    return ("The polydisperse control (diameters uniform in [0.9 d, 1.1 d]; docs/walton1993/deep/), its beds in "
            "place of the equal spheres of their depth and start, every claim decided again: " + "; ".join(parts)
            + ".")


def report(out: Path, settings: Settings, sweep_table: pd.DataFrame, wall: float | None = None,
           console: Console | None = None, deep: Path | None = None) -> Path:
    """Evaluate the claims on a finished sweep in ``out`` and write the report (``report.md``, ``report.html``,
    ``figures/``, and the case table ``cases.csv``: one row per case, every measure with its interval);
    returns report.md.  ``deep``: a folder of the deep beds' runs exported as cases (``deep.export``; e.g.
    ``docs/walton1993/deep/runs``), copied to ``out/deep`` and standing in for the study's own beds of >=
    ``settings.deep_duration_from`` spheres per d^2; the claims are then decided for each start of those beds
    (``claims.evaluate_by_state``)."""
    runs = study_table(sweep_table, out, settings)
    if deep is not None:
        from ...errors import ChuteflowError

        deep = Path(deep)
        if settings.name != "full":
            raise ChuteflowError(f"--deep {str(deep)!r}: the deep runs are beds of the full study (its cells, "
                                 f"starts and time step), not of the {settings.name} study; leave out --quick")
        if not deep.is_dir() or not len(deep_sweep(deep)):
            raise ChuteflowError(f"--deep {str(deep)!r}: no exported deep runs there (folders with case.json and "
                                 "summary.json, as chuteflow.reproduce.walton1993.deep.export writes)")
        copy = out / "deep"
        if copy.resolve() != deep.resolve():
            shutil.rmtree(copy, ignore_errors=True)
            shutil.copytree(deep, copy)
        mono, control = split_control(study_table(deep_sweep(copy), copy, settings))
        runs = merge(runs, mono, settings.deep_duration_from)
    t = by_case(runs)
    results = evaluate_by_state(t, runs=runs)
    notes = [DEEP_NOTE] if deep is not None else []
    if deep is not None and (early := early_note(out / "deep")):
        notes.append(early)
    if deep is None and settings.deep_elsewhere:
        notes.append("This study leaves the beds of 10 or more spheres per d^2 to the deep study "
                     "(docs/walton1993/deep/), and this report was built without its runs: the claims on those "
                     "beds are not tested here. With them: chuteflow reproduce walton1993 --report-only --out "
                     "THIS_FOLDER --deep docs/walton1993/deep/runs.")
    if deep is not None and len(control):
        notes.append(control_note(results, with_control(runs, control)))
    if settings.name != "full":
        results = [(c, o if o.verdict != FAILS else Outcome(o.verdict, o.measured, "; ".join(
            x for x in (o.note, f"{settings.name} study: small cell and short runs, see above") if x)))
            for c, o in results]
    figs = figures(t, out)
    md, _ = write_report(out, settings, t, results, figs, wall, runs, notes=notes)
    write_text(out / "cases.csv", runs.drop(columns=[c for c in ("dir",) if c in runs.columns]).to_csv(index=False))
    write_text(out / "realisations.csv", t.drop(columns=[c for c in ("dir",) if c in t.columns]).to_csv(index=False))
    if console is not None:
        from rich.table import Table

        table = Table(title="Walton (1993) section 3: claims", show_lines=True)
        for col, kw in (("#", {}), ("claim", {"max_width": 50}), ("measured", {"max_width": 60}), ("verdict", {})):
            table.add_column(col, overflow="fold", **kw)
        for i, (c, o) in enumerate(results):
            color = {HOLDS: "green", FAILS: "red", INCONCLUSIVE: "yellow"}.get(o.verdict, "white")
            table.add_row(str(i + 1), c.paper, o.measured, f"[{color}]{o.verdict}[/]")
        console.print(table)
        console.print(f"report: {md} and {md.with_suffix('.html')}", highlight=False)
    return md


def reproduce(out: str | Path, *, quick: bool = False, scheduler: str | None = None, workers: int | None = None,
              console: Console | None = None, quiet: bool = False, report_only: bool = False,
              ensemble: bool = False, deep: str | Path | None = None) -> Path:
    """Run the study (resuming what is there) into ``out``, then write report.md and report.html.

    ``report_only``: run nothing; report on the cases finished so far (the others are listed as pending and
    their claims are inconclusive or not tested), e.g. while the study runs elsewhere.  ``deep``: the deep beds'
    exported runs (:func:`report`)."""
    console = console or Console(stderr=True, quiet=quiet)
    settings = QUICK if quick else FULL
    out = Path(out)
    rep = report if deep is None else functools.partial(report, deep=Path(deep))
    return run_study("Walton (1993)", settings, study_spec(settings), out, rep, scheduler=scheduler,
                     workers=workers, console=console, quiet=quiet, report_only=report_only,
                     ensemble=ensemble)
