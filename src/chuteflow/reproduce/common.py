"""What every reproduced study shares: markdown and HTML tables, the HTML page, the cost estimate."""

from __future__ import annotations

import base64
import dataclasses
import html
import json
import os
import shutil
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from rich.console import Console

from ..errors import ChuteflowError
from ..io.atomic import write_text
from ..sweep import (
    CASE,
    CHECKPOINT,
    ERROR,
    LOG,
    RATE_PER_CORE,
    RUN,
    SUMMARY,
    SweepSpec,
    available_cores,
    estimate_seconds,
    gather,
    make_case,
    measured_rate,
    run_sweep,
)
from .evidence import FAILS, HOLDS, INCONCLUSIVE

#: the report pages' style sheet (verdict cells coloured)
CSS = ("body{font-family:sans-serif;max-width:1200px;margin:2em auto;font-size:14px}"
       "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 6px;"
       "vertical-align:top}th{background:#eee}td.holds{background:#d4f4d4}td.fails{background:#f8d0d0}"
       "td.inconclusive{background:#fbeec8}td.untested{background:#eee}img{max-width:100%}figure{margin:1.5em 0}")


def md_table(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A markdown table (pipes in cells escaped, newlines folded)."""
    def cell(x: str) -> str:
        return str(x).replace("|", "\\|").replace("\n", " ")

    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(cell(x) for x in r) + " |" for r in rows]
    return "\n".join(lines)


def html_table(header: Sequence[str], rows: Sequence[Sequence[str]], verdict_col: int | None = None) -> str:
    """An HTML table; the cells of column ``verdict_col`` are coloured by verdict."""
    h = "<tr>" + "".join(f"<th>{html.escape(x)}</th>" for x in header) + "</tr>"
    body = []
    for r in rows:
        cells = []
        for i, x in enumerate(r):
            cls = ""
            if i == verdict_col:
                cls = {HOLDS: "holds", FAILS: "fails", INCONCLUSIVE: "inconclusive"}.get(x, "untested")
            cells.append(f'<td class="{cls}">{html.escape(str(x))}</td>' if cls else f"<td>{html.escape(str(x))}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return "<table>" + h + "".join(body) + "</table>"


def md_figures(out: Path, figs: Sequence[tuple[str, Path]]) -> list[str]:
    """Markdown lines for the figures (paths relative to ``out``), each with its caption below."""
    lines: list[str] = []
    for cap, p in figs:
        lines += [f"![{cap}]({p.relative_to(out).as_posix()})", "", f"*{cap}*", ""]
    return lines


def with_columns(t, columns: Sequence[str]):
    """The table ``t`` with every one of ``columns`` present (NaN where a case has no value)."""
    for c in columns:
        if c not in t.columns:
            t[c] = float("nan")
    return t


def html_figure(caption: str, path: Path) -> str:
    """A figure embedded in the page (the PNG as a data URI), so report.html travels alone."""
    data = base64.b64encode(path.read_bytes()).decode()
    return (f'<figure><img src="data:image/png;base64,{data}" alt="{html.escape(caption)}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>")


def html_page(path: Path, title: str, body: Sequence[str]) -> Path:
    """Write a self-contained HTML page (atomically)."""
    write_text(path, f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
                     f"</title><style>{CSS}</style></head><body>{''.join(body)}</body></html>")
    return path


def estimate(spec: SweepSpec, out: Path | None = None) -> tuple[int, float, float, str]:
    """(cases left to run, their run time on one core in s -- an upper bound: every case to its run.duration
    --, the particle-steps/s used, and where that rate comes from)."""
    rate = measured_rate(out) if out is not None and Path(out).is_dir() else None
    source = "measured by this study's finished cases" if rate else "measured on this machine (sweep.RATE_PER_CORE)"
    rate = rate or RATE_PER_CORE
    left, total = 0, 0.0
    for c in spec.expand():
        if not c.ok or (out is not None and (out / "cases" / c.key / "summary.json").is_file()):
            continue
        left += 1
        total += estimate_seconds(c.config, rate)
    return left, total, rate, source


def hours(s: float) -> str:
    """A duration in s as minutes, or hours from one hour up."""
    return f"{s / 3600:.1f} h" if s >= 3600 else f"{s / 60:.0f} min"


def may_continue(case, keep: Callable[[Any], bool] | None = None) -> bool:
    """Whether a case may be continued past its run.duration (:func:`continuations`): a valid one that runs
    to a run.duration, stops early at its verdict, is held to no run.min_duration, and ``keep`` accepts."""
    run = case.config.run if case.ok else None
    return run is not None and run.min_duration is None and run.steps is None and run.duration is not None \
        and run.stop_early and (keep is None or keep(case))


def continuations(spec: SweepSpec, out: Path, factor: float | None,
                  keep: Callable[[Any], bool] | None = None, passes: int = 1) -> tuple[list[dict], dict[str, str]]:
    """The realisations of ``spec`` that ran out of time (stopped at their ``run.duration``: undecided, or
    steady with an averaging window cut short), each to be continued from its checkpoint to ``factor`` x
    that duration, and, up to ``passes`` times, a continued run that ran out of time again to ``factor`` x
    its own: their sweep entries and a map from each continued case's key to the key of the run it
    continues (a chain a -> a2 -> a4 is two links).  A pass is listed only where the run it continues has
    finished, so the entries grow as the passes run.

    A continued run is the run of the longer duration, bit for bit (a resumed run is an uninterrupted one),
    and a run that ended with its verdict before the first duration (``run.stop_early``) would have ended
    there with either: so the study is that of the longest durations, run in passes, each only where it is
    needed.  A run held to a ``run.min_duration`` (a horizon of its own, e.g. an arrest hazard's), one that
    runs to its end whatever its verdict, or a case ``keep`` refuses (e.g. a protocol whose duration is its
    own, a layer held to t_max), is not continued."""
    if not factor or factor <= 1.0:
        return [], {}
    entries, continues = [], {}
    current = [(c, c.label) for c in spec.expand() if may_continue(c, keep)]
    for _ in range(passes):
        ran_out = []
        for c, label in current:
            try:
                s = json.loads((out / "cases" / c.key / SUMMARY).read_text())
            except (OSError, ValueError):
                continue
            if s.get("stop_reason") != "duration":
                continue
            longer = float(c.config.run.duration) * factor
            over = {**c.overrides, "run.duration": longer}
            entries.append({"label": f"{label} to {longer:g} s", **over})
            new = make_case(spec.base, over)
            continues[new.key] = c.key
            ran_out.append((new, label))
        current = ran_out
    return entries, continues


#: what a continued case directory does not take from the run it continues (its own sweep files, the
#: finished run's summary)
_NOT_CONTINUED = (CASE, SUMMARY, RUN, ERROR, LOG, CHECKPOINT)


def seed_continuations(out: Path, continues: dict[str, str]) -> None:
    """Give each continued case directory the run it continues (files, snapshots, and last its checkpoint,
    copied under another name and renamed, so that a copy cut short leaves no checkpoint), unless it has a
    checkpoint or a summary of its own."""
    for new, old in continues.items():
        dst, src = out / "cases" / new, out / "cases" / old
        if (dst / SUMMARY).is_file() or (dst / CHECKPOINT).is_file() or not (src / CHECKPOINT).is_file():
            continue
        dst.mkdir(parents=True, exist_ok=True)
        for item in src.iterdir():
            if item.name in _NOT_CONTINUED or item.name.endswith(".tmp"):
                continue
            if item.is_dir():
                shutil.copytree(item, dst / item.name, dirs_exist_ok=True)
            else:
                shutil.copy2(item, dst / item.name)
        part = dst / (CHECKPOINT + ".tmp")
        shutil.copy2(src / CHECKPOINT, part)
        os.replace(part, dst / CHECKPOINT)


def with_continuations(spec: SweepSpec, entries: list[dict]) -> SweepSpec:
    """``spec``'s cases (expanded) and the continued ones, as one sweep."""
    every = [{"label": c.label, **c.overrides} for c in spec.expand()] + entries
    return dataclasses.replace(spec, grid={}, cases=every, seeds=None)


def superseded(table, continues: dict[str, str]):
    """The study table with one row per realisation: a continued run in place of the run it continues once
    it has finished (or failed); while it is pending, the run it continues."""
    status = dict(zip(table["case"], table["status"], strict=True))
    drop = {old for new, old in continues.items() if status.get(new) in ("done", "failed")}
    drop |= {new for new in continues if status.get(new) not in ("done", "failed")}
    return table[~table["case"].isin(drop)].reset_index(drop=True)


def run_study(title: str, settings, spec: SweepSpec, out: Path, report: Callable[..., Path], *,
              scheduler: str | None = None, workers: int | None = None, console: Console,
              quiet: bool = False, report_only: bool = False, ensemble: bool = False) -> Path:
    """Run a study's sweep ``spec`` into ``out`` (resuming what is there; its cost stated first), then
    ``report(out, settings, table, wall, console)``; ``report_only``: run nothing, report on the cases
    finished so far (the others are listed as pending and their claims inconclusive or not tested);
    ``ensemble``: every case on the GPU engine, all in one ensemble process (``run_sweep(ensemble=True)``;
    other case keys than the CPU study's, so keep the two apart with ``out``).  With ``settings.extend``, the
    realisations that ran out of time then continue to ``extend`` x their run.duration, and those that run out
    again so on, up to ``settings.passes`` times (default 1) (:func:`continuations`;
    ``settings.extendable(case)``, where given, says which may)."""
    factor, keep = getattr(settings, "extend", None), getattr(settings, "extendable", None)
    passes = int(getattr(settings, "passes", 1) or 1)
    if ensemble:
        base = {sec: dict(v) for sec, v in spec.base.items()}
        base.setdefault("run", {})["engine"] = "gpu"
        spec = dataclasses.replace(spec, base=base)
    if report_only:
        if not (out / "cases").is_dir():
            raise ChuteflowError(f"--report-only: {str(out)!r} holds no study (no cases/ directory)")
        entries, continues = continuations(spec, out, factor, keep, passes)
        every = with_continuations(spec, entries)
        table = gather(every.expand(), out, spec.parameters)
        went_on = int(table["case"].isin(list(continues)).mul(table["status"] == "done").sum())
        table = superseded(table, continues)
        done = int((table["status"] == "done").sum())
        console.print(f"{title} {settings.name} study in {out}: reporting on {done} of {len(table)} cases "
                      "finished" + (f" ({len(continues)} continuations of runs that ran out of time, each to "
                                    f"{factor:g} x its run.duration: {went_on} finished, "
                                    f"{len(continues) - went_on} still to run)" if continues else ""),
                      highlight=False)
        return report(out, settings, table, None, console)
    left, seconds, rate, source = estimate(spec, out)
    if ensemble:
        console.print(f"{title} {settings.name} study: {len(spec.expand())} cases, {left} to run, all in one "
                      f"GPU ensemble (on one core of this machine they would take at most {hours(seconds)})",
                      highlight=False)
        t0 = time.time()
        result = run_sweep(spec, out, console=console, quiet=quiet, figures=False, show_table=False,
                           ensemble=True)
        return report(out, settings, result.table, time.time() - t0, console)
    cores = available_cores()
    where = (f"; about {hours(seconds / cores)} on this machine's {cores} core{'s' if cores > 1 else ''}"
             if scheduler is None else "")
    console.print(f"{title} {settings.name} study: {len(spec.expand())} cases, {left} to run, expected at most "
                  f"{hours(seconds)} of one core{where} (upper bound: every case to run.duration at "
                  f"{rate:.2g} particle-steps/s per core, {source}; cases that reach their verdict stop "
                  "earlier)", highlight=False)
    if factor:
        may = [c for c in spec.expand() if may_continue(c, keep)]
        bound = sum(estimate_seconds(c.config, rate) for c in may) * (factor ** passes - 1.0)
        times = "once" if passes == 1 else f"up to {passes} times"
        console.print(f"then each realisation that ran out of time (undecided, or its averaging cut short) "
                      f"continues {times}, from its checkpoint, to {factor:g} x its run.duration each time "
                      f"(runs held to a run.min_duration excepted): at most {hours(bound)} of one core more if "
                      f"all {len(may)} that may did", highlight=False)
    t0 = time.time()
    result = run_sweep(spec, out, scheduler=scheduler, workers=workers, console=console, quiet=quiet,
                       figures=False, show_table=False)
    continues: dict[str, str] = {}
    for k in range(1, passes + 1):
        entries, links = continuations(spec, out, factor, keep, k)
        if len(links) == len(continues):  # no run of the last pass ran out of time: nothing more to continue
            break
        continues = links
        seed_continuations(out, continues)
        every = with_continuations(spec, entries)
        left = [c for c in every.expand() if c.key in continues and not (out / "cases" / c.key / SUMMARY).is_file()]
        rate = measured_rate(out) or RATE_PER_CORE
        more = sum(estimate_seconds(c.config, rate) * (1.0 - 1.0 / factor) for c in left)
        console.print(f"pass {k} of {passes}: {len(continues)} continuations of realisations that ran out of time, "
                      f"each to {factor:g} x its run.duration, {len(left)} to run: at most {hours(more)} of one "
                      "core more", highlight=False)
        result = run_sweep(every, out, scheduler=scheduler, workers=workers, console=console, quiet=quiet,
                           figures=False, show_table=False)
    return report(out, settings, superseded(result.table, continues), time.time() - t0, console)
