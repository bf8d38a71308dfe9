"""The report (report.md, report.html) and ``reproduce``: run the study, evaluate the claims, write."""

from __future__ import annotations

import html
import math
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd
from rich.console import Console

from ... import __version__
from ...errors import ChuteflowError
from ...io.atomic import write_text
from ..common import html_figure, html_page, html_table, md_figures, md_table, run_study
from ..evidence import FAILS, HOLDS, INCONCLUSIVE, UNTESTED
from ..walton1993.claims import Outcome, _g, _iv
from .claims import JOP, Claim, evaluate_claims
from .figures import figures
from .study import FULL, MODEL, MODEL_SOURCES, PAPER, PAPER_HSTOP, QUICK, Settings, study_spec
from .table import study_table

CLAIM_HEADER = ("#", "claim", "source", "test", "published", "measured", "verdict")
CASE_HEADER = ("case", "kind", "N/d^2", "theta (deg)", "seed", "regime", "h (d)", "u / sqrt(gd) [95 %]", "final u",
               "v_surface [95 %]", "alpha [95 %]", "chi2 Bagnold / linear", "phi bulk [95 %]",
               "phi change across bulk [95 %]", "basal slip / sqrt(gd)", "basal phi", "theta_stop (deg)",
               "h_stop (d)", "steady from", "t end", "wall (s)")
RHEOLOGY_HEADER = ("parameter", "measured [95 %]", "Jop et al. 2006 (glass beads)")
HOLD_HEADER = ("theta (deg)", "layers (N/d^2: outcome of each seed)", "h_stop bracket (d)", "stopped", "flowed",
               "undecided", "deposit height per N/d^2 (d)")


MODEL_HEADER = ("parameter", "this study", "Silbert et al. 2001", "LAMMPS bench/in.chute", "MercuryDPM SilbertPeriodic")
PUBLISHED_HEADER = ("quantity", "published", "source", "checked in the source", "ours [95 %]", "verdict")
#: published numbers: (quantity, value, source, how far it was checked); none was read in the paper itself, so
#: none decides a verdict (they are set beside ours)
PUBLISHED = (
    ("angle of repose theta_r (mu = 0.5)", "19.4 deg (from phi(theta) extrapolated)", "Silbert et al. 2001, "
     "sec. III", "no: a digest of the paper"),
    ("bulk phi against theta", "0.591 at 20 deg to 0.555 at 26 deg", "Silbert et al. 2001, Fig. 3",
     "no: a digest of the paper"),
    ("velocity-height exponent", "1.52 +- 0.05 (H >= 20)", "Silbert et al. 2001, sec. III.B",
     "no: a digest of the paper"),
    ("h_stop fit theta_1, theta_2, A", "17.56 deg, 32.26 deg, 3.84 d", "Weinhart et al. 2012 (Granular Matter 14, "
     "531)", "no: recalled"),
    ("flow rule beta", "0.136 (glass beads)", "Pouliquen 1999, eq. 3", "no: the commonly quoted value"),
)


def published_rows(t: pd.DataFrame) -> list[list[str]]:
    """Each published number with its source, how far it was checked, and ours beside it."""
    from .claims import angle_series, height_series, hstop_fit, hstop_fixed_fit, power_fit, theta_r_bagnold

    def fit_of(get):
        try:
            return get(t)
        except (ChuteflowError, RuntimeError, ValueError, KeyError):  # too few stops or brackets yet
            return None

    def text(f, k: slice = slice(None)) -> str:
        if f is None:
            return "no fit yet"
        return ", ".join(f"{_g(v)} [{_g(lo)}, {_g(hi)}]" for v, lo, hi in zip(f.values[k], f.low[k], f.high[k],
                                                                              strict=True))

    a = angle_series(t)
    phi = "; ".join(f"{_g(r.angle)} deg: {_iv(r, 'phi_bulk')}" for r in a.itertuples()) if len(a) else "n/a"
    h = height_series(t)
    try:
        p = power_fit(h["h"], h["u"], h["u_lo"], h["u_hi"]) if len(h) >= 3 else None
        expo = f"{_g(p.values[1])} [{_g(p.low[1])}, {_g(p.high[1])}]" if p is not None else "n/a"
    except (ChuteflowError, RuntimeError, ValueError, KeyError):  # too few flows or a failed fit
        expo = "n/a"
    fixed = fit_of(hstop_fixed_fit)
    ours = [f"theta_1 of the fixed-angle h_stop fit (the angle at which a thick flowing layer stops): "
            f"{text(fixed, slice(0, 1))}; where the Bagnold coefficient of the steady flows extrapolates to 0: "
            f"{text(fit_of(theta_r_bagnold), slice(0, 1))}", phi, expo,
            f"fixed angles: {text(fixed)}; tilt ramp: {text(fit_of(hstop_fit))}", "see the flow-rule claim"]
    return [[q, v, src, checked, o, "no verdict: not checked in the source"]
            for (q, v, src, checked), o in zip(PUBLISHED, ours, strict=True)]


def hold_rows(t: pd.DataFrame) -> list[list[str]]:
    """h_stop at fixed angles: each angle's layers, their outcomes and the bracket."""
    from .claims import brackets

    return [[_g(r.angle), r.heights, f"({_g(r.h_low)}, {_g(r.h_high)}]", str(r.stopped), str(r.flowed),
             str(r.undecided), _g(r.height_per_n)] for r in brackets(t).itertuples()]


def case_rows(t: pd.DataFrame) -> list[list[str]]:
    rows = []
    for r in t.sort_values(["kind", "angle", "N"], na_position="last").itertuples():
        ratio = getattr(r, "chi2_ratio", math.nan)
        rows.append([r.case, str(r.kind), _g(r.N), _g(r.angle), _g(r.seed),
                     str(r.regime) if r.status == "done" else f"{r.status}: {r.error}", _g(getattr(r, "h", math.nan)),
                     _iv(r, "u"), _g(getattr(r, "u_final", math.nan)), _iv(r, "v_surface"), _iv(r, "alpha"),
                     _g(ratio), _iv(r, "phi_bulk"),
                     _iv(r, "phi_drift"), _g(r.slip), _g(r.basal_phi), _g(r.theta_stop), _g(r.h_stop),
                     _g(r.steady_from), _g(r.simulated_time), _g(r.wall_time)])
    return rows


def rheology_rows(ds) -> list[list[str]]:
    if ds is None or "mu_fit_mu_s" not in ds.attrs:
        return []
    a = ds.attrs
    rows = [[n, f"{_g(a['mu_fit_' + n])} [{_g(a['mu_fit_' + n + '_low'])}, {_g(a['mu_fit_' + n + '_high'])}]",
             _g(JOP[n])] for n in ("mu_s", "mu_2", "I_0")]
    if "phi_fit_phi_max" in a:
        rows += [[n, f"{_g(a['phi_fit_' + n])} [{_g(a['phi_fit_' + n + '_low'])}, {_g(a['phi_fit_' + n + '_high'])}]",
                  "n/a"] for n in ("phi_max", "b")]
    rows.append(["points (bulk slabs)", _g(float(a.get("mu_fit_points", math.nan))), ""])
    return rows


def _rheology(t: pd.DataFrame, out: Path):
    """mu(I) and phi(I) over the steady flows' bulk slabs (chuteflow rheology), None when none gives points."""
    from ...measure.rheology import gather as rheology_gather

    dirs = [out / d for d in t[(t["kind"] == "flow") & (t["regime"] == "steady")]["dir"]] \
        if "kind" in t.columns else []
    if not dirs:
        return None
    try:
        ds, _ = rheology_gather(dirs)
    except ChuteflowError:
        return None
    from ...io.netcdf import write_dataset

    write_dataset(ds, out / "rheology.nc")
    return ds


def write_report(out: Path, settings: Settings, t: pd.DataFrame, results: Sequence[tuple[Claim, Outcome]],
                 figs: Sequence[tuple[str, Path]], rheology=None, wall: float | None = None) -> Path:
    """``report.md`` and ``report.html`` (figures embedded) in ``out``; returns report.md."""
    counts = {v: sum(o.verdict == v for _, o in results) for v in (HOLDS, FAILS, INCONCLUSIVE, UNTESTED)}
    done = t[t["status"] == "done"]
    c = MODEL["contact"]
    intro = [
        f"Reproduction of {PAPER}, and of the h_stop and flow-rule findings of {PAPER_HSTOP}, with chuteflow "
        f"{__version__} ({time.strftime('%Y-%m-%d %H:%M')}), study '{settings.name}'.",
        f"{len(t)} cases ({len(done)} finished); case run time {_g(float(np.nansum(done['wall_time'])))} s in "
        "total" + (f", this invocation {wall:.0f} s wall" if wall is not None else "") + ".",
        f"Claims: {counts[HOLDS]} hold, {counts[FAILS]} do not hold, {counts[INCONCLUSIVE]} inconclusive, "
        f"{counts[UNTESTED]} not tested.",
        f"Model (Silbert et al. 2001 sec. II; LAMMPS bench/in.chute), reduced units d = m = g = 1: linear "
        f"spring-dashpot with history, k_n = {c['k_load']:g}, k_t = 2/7 k_n, gamma_n = {c['damping_normal']:g}, "
        f"gamma_t = {c['damping_tangential']:g}, mu = {c['friction']:g} (spheres and base), dt = {settings.dt:g}; "
        f"a base of frozen spheres of diameter d (a random close monolayer); periodic cell {settings.cell:g} d x "
        f"{settings.cell:g} d. Steady flows start as a plug near their expected speed, u0 = 3.8 (h / 20 d)^(3/2) "
        "sqrt(g d) (so that they start flowing: a column released at rest jams below theta_start); a tilt run "
        f"starts flowing at {settings.tilt_from:g} deg "
        f"and is lowered at {abs(settings.tilt_rate):g} deg per sqrt(d/g) until it stops (kinetic energy per "
        "sphere below 1e-3 m g d for 20 sqrt(d/g); the stop angle is the angle when that rest began)."
        + (f" At fixed angles ({', '.join(f'{a:g}' for a in settings.hold_angles)} deg) layers of "
           f"{', '.join(f'{n:g}' for n in settings.hold_heights)} spheres per d^2 ({len(settings.hold_seeds)} "
           "seed(s) each) start as such a plug and are held until steady (flowed) or arrested (stopped), at most "
           f"{settings.hold_duration:g} sqrt(d/g); h_stop lies between the highest layer that stopped and the "
           "lowest from which every layer flowed." if settings.hold_angles else ""),
        "A verdict rests on 95 % intervals (block values over each steady flow's averaging window; fit "
        "covariances): it holds or fails only when the intervals decide it, else it is inconclusive "
        "(chuteflow.reproduce.evidence). Heights are from the base's top; the bulk is 2 d from the base and "
        "from the flow top (99 % of the solids).",
        "Published values are quoted from the papers named in each row (Silbert et al. 2001, 2003; Pouliquen "
        "1999; Jop et al. 2006).",
        *settings.notes,
    ]
    claims = [[str(i + 1), cl.paper, cl.source, cl.test, cl.published, o.measured, o.verdict]
              for i, (cl, o) in enumerate(results)]
    cases = case_rows(t)
    rheo = rheology_rows(rheology)
    holds = hold_rows(t)
    model = [list(r) for r in MODEL_SOURCES]
    published = published_rows(t)
    md = ["# Silbert et al. (2001): granular flow down a rough incline, reproduced", "",
          *[p + "\n" for p in intro], "## The model, parameter by parameter", "",
          "[secondary]: read in a digest of the paper, not in the paper itself.", "", md_table(MODEL_HEADER, model), "",
          "## Claims", "", md_table(CLAIM_HEADER, claims), "", "## Published against ours", "",
          md_table(PUBLISHED_HEADER, published), ""]
    if rheo:
        md += ["## Rheology: mu(I) and phi(I) in the bulk", "",
               "Beyond the paper: `chuteflow rheology` over the steady flows (bulk slabs, 95 % fit intervals; "
               "rheology.nc). Jop et al.'s constants are for glass beads in experiments, beside ours for scale.",
               "", md_table(RHEOLOGY_HEADER, rheo), ""]
    if holds:
        md += ["## h_stop at fixed angles", "", md_table(HOLD_HEADER, holds), ""]
    md += ["## Figures", ""]
    md += md_figures(out, figs)
    md += ["## Cases", "", md_table(CASE_HEADER, cases), "",
           "Per-case data: `cases/<case>/` (summary.json, profiles.nc, profile_blocks.nc, timeseries.nc); all "
           "cases: sweep.csv, sweep.nc, cases.csv.", ""]
    md_path = out / "report.md"
    write_text(md_path, "\n".join(md))
    body = ["<h1>Silbert et al. (2001) reproduced</h1>", *[f"<p>{html.escape(p)}</p>" for p in intro],
            "<h2>The model, parameter by parameter</h2>", html_table(MODEL_HEADER, model),
            "<h2>Claims</h2>", html_table(CLAIM_HEADER, claims, verdict_col=6),
            "<h2>Published against ours</h2>", html_table(PUBLISHED_HEADER, published)]
    if rheo:
        body += ["<h2>Rheology: mu(I) and phi(I) in the bulk</h2>", html_table(RHEOLOGY_HEADER, rheo)]
    if holds:
        body += ["<h2>h_stop at fixed angles</h2>", html_table(HOLD_HEADER, holds)]
    body += ["<h2>Figures</h2>", *[html_figure(cap, p) for cap, p in figs], "<h2>Cases</h2>",
             html_table(CASE_HEADER, cases)]
    html_page(out / "report.html", "Silbert et al. 2001 reproduced", body)
    return md_path


def report(out: Path, settings: Settings, sweep_table: pd.DataFrame, wall: float | None = None,
           console: Console | None = None) -> Path:
    """Evaluate the claims on the sweep in ``out`` and write the report, its figures, ``cases.csv`` and
    ``rheology.nc``; returns report.md."""
    t = study_table(sweep_table, out)
    results = evaluate_claims(t)
    rheology = _rheology(t, out)
    figs = figures(t, out, rheology)
    md = write_report(out, settings, t, results, figs, rheology, wall)
    write_text(out / "cases.csv", t.drop(columns=[c for c in ("dir",) if c in t.columns]).to_csv(index=False))
    if console is not None:
        from rich.table import Table

        table = Table(title="Silbert et al. (2001, 2003): claims", show_lines=True)
        for col, kw in (("#", {}), ("claim", {"max_width": 40}), ("published", {"max_width": 24}),
                        ("measured", {"max_width": 60}), ("verdict", {})):
            table.add_column(col, overflow="fold", **kw)
        for i, (c, o) in enumerate(results):
            color = {HOLDS: "green", FAILS: "red", INCONCLUSIVE: "yellow"}.get(o.verdict, "white")
            table.add_row(str(i + 1), c.paper, c.published, o.measured, f"[{color}]{o.verdict}[/]")
        console.print(table)
        console.print(f"report: {md} and {md.with_suffix('.html')}", highlight=False)
    return md


def reproduce(out: str | Path, *, quick: bool = False, scheduler: str | None = None, workers: int | None = None,
              console: Console | None = None, quiet: bool = False, report_only: bool = False,
              ensemble: bool = False) -> Path:
    """Run the study (resuming what is there) into ``out``, then write report.md and report.html;
    ``report_only``: run nothing, report on the cases finished so far."""
    console = console or Console(stderr=True, quiet=quiet)
    settings = QUICK if quick else FULL
    out = Path(out)
    return run_study("Silbert et al. (2001)", settings, study_spec(settings), out, report, scheduler=scheduler,
                     workers=workers, console=console, quiet=quiet, report_only=report_only,
                     ensemble=ensemble)
