"""What every reproduced study shares: markdown and HTML tables, the HTML page, the cost estimate."""

from __future__ import annotations

import base64
import dataclasses
import html
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from rich.console import Console

from ..errors import ChuteflowError
from ..io.atomic import write_text
from ..sweep import RATE_PER_CORE, SweepSpec, available_cores, estimate_seconds, gather, measured_rate, run_sweep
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


def run_study(title: str, settings, spec: SweepSpec, out: Path, report: Callable[..., Path], *,
              scheduler: str | None = None, workers: int | None = None, console: Console,
              quiet: bool = False, report_only: bool = False, ensemble: bool = False) -> Path:
    """Run a study's sweep ``spec`` into ``out`` (resuming what is there; its cost stated first), then
    ``report(out, settings, table, wall, console)``; ``report_only``: run nothing, report on the cases
    finished so far (the others are listed as pending and their claims inconclusive or not tested);
    ``ensemble``: every case on the GPU engine, all in one ensemble process (``run_sweep(ensemble=True)``;
    other case keys than the CPU study's, so keep the two apart with ``out``)."""
    if ensemble:
        base = {sec: dict(v) for sec, v in spec.base.items()}
        base.setdefault("run", {})["engine"] = "gpu"
        spec = dataclasses.replace(spec, base=base)
    if report_only:
        if not (out / "cases").is_dir():
            raise ChuteflowError(f"--report-only: {str(out)!r} holds no study (no cases/ directory)")
        cases = spec.expand()
        table = gather(cases, out, spec.parameters)
        done = int((table["status"] == "done").sum())
        console.print(f"{title} {settings.name} study in {out}: reporting on {done} of {len(cases)} cases "
                      "finished", highlight=False)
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
    t0 = time.time()
    result = run_sweep(spec, out, scheduler=scheduler, workers=workers, console=console, quiet=quiet,
                       figures=False, show_table=False)
    return report(out, settings, result.table, time.time() - t0, console)
