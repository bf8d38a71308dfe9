"""Output of ``chuteflow verify``: the rich table, the JSON file and the force-displacement figures."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.table import Table

from ..io.atomic import write_figure, write_text
from .core import Check, Report


def _fmt(x: float) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.6g}"


def _fmt_err(c: Check) -> str:
    e = c.error
    if not math.isfinite(e):
        return "-" if c.info else "inf"
    return f"{e:.2e}"


def _fmt_tol(c: Check) -> str:
    return "-" if c.info or not math.isfinite(c.tolerance) else f"{c.tolerance:.3g}"


def table(report: Report) -> Table:
    """One row per check, a section per group."""
    t = Table(title="chuteflow verify: contact laws against closed-form results", header_style="bold")
    t.add_column("check", overflow="fold", ratio=1, min_width=40)
    t.add_column("expected", justify="right", no_wrap=True)
    t.add_column("measured", justify="right", no_wrap=True)
    t.add_column("unit", no_wrap=True)
    t.add_column("rel. error", justify="right", no_wrap=True)
    t.add_column("tolerance", justify="right", no_wrap=True)
    t.add_column("result", justify="center", no_wrap=True)
    group = None
    for c in report.checks:
        if c.group != group:
            if group is not None:
                t.add_section()
            t.add_row(f"[bold]{c.group}[/]")
            group = c.group
        style = {"pass": "green", "FAIL": "bold red", "info": "cyan"}[c.status]
        name = c.name if not c.note else f"{c.name} [dim]({c.note})[/]"
        t.add_row(
            "  " + name,
            _fmt(c.expected),
            _fmt(c.measured),
            c.unit,
            _fmt_err(c),
            _fmt_tol(c),
            f"[{style}]{c.status}[/]",
        )
    return t


def print_report(report: Report, console: Console) -> None:
    """The table and a one-line verdict (a console that is not a terminal gets 150 columns, for logs)."""
    if not console.is_terminal and console.width < 150:
        console.width = 150
    console.print(table(report))
    n = sum(1 for c in report.checks if not c.info)
    failed = report.failed
    if failed:
        console.print(
            f"[bold red]{len(failed)} of {n} checks failed[/]: " + "; ".join(f"{c.group}: {c.name}" for c in failed),
            highlight=False,
        )
    else:
        console.print(f"[bold green]all {n} checks passed[/]", highlight=False)


def to_json(report: Report) -> dict[str, Any]:
    from .. import __version__

    n = sum(1 for c in report.checks if not c.info)
    return {
        "chuteflow": __version__,
        "passed": report.passed,
        "checks_run": n,
        "checks_failed": len(report.failed),
        "checks": [c.to_dict() for c in report.checks],
    }


def write_json(report: Report, path: Path) -> None:
    write_text(path, json.dumps(to_json(report), indent=2, allow_nan=False))


# ---- figures ---------------------------------------------------------------------------------------

PLOTS = (
    "tangential_first_loading.png",
    "tangential_cycle.png",
    "tangential_turn90.png",
    "tangential_normal_change.png",
    "tangential_gamma0.png",
    "oblique_impacts.png",
)


def write_plots(report: Report, out: Path) -> list[Path]:
    """Force-displacement curves of the tangential checks (and the oblique-impact sweep) as PNG files."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    cv = report.curves

    def save(fig, name):
        path = out / name
        write_figure(fig, path, dpi=120, bbox_inches="tight")  # in memory, then atomically
        plt.close(fig)
        written.append(path)

    xl = "tangential displacement $K_0 s / \\mu F_N$"
    yl = "tangential force $T / \\mu F_N$"
    if "first_loading" in cv:
        fig, ax = plt.subplots(figsize=(6, 4.2))
        for k, (lab, d) in enumerate(cv["first_loading"].items()):
            col = f"C{k}"
            ax.plot(d["y"], d["closed"], color=col, lw=1.5, label=f"Eq. (1) closed form, $\\gamma$ = {lab}")
            sub = slice(None, None, max(1, len(d["y"]) // 40))
            ax.plot(
                d["y"][sub],
                d["t"][sub],
                "o",
                color=col,
                ms=3.5,
                mfc="none",
                label=f"engine, $\\gamma$ = {lab}",
            )
        ax.axhline(1.0, color="0.5", lw=0.8, ls=":")
        ax.set(xlabel=xl, ylabel=yl, title="First loading at constant $F_N$ (Walton 1993, Eq. 1)")
        ax.legend(fontsize=7)
        save(fig, PLOTS[0])
    if "cycle" in cv:
        fig, axes = plt.subplots(1, len(cv["cycle"]), figsize=(4 * len(cv["cycle"]), 3.8), sharey=True)
        for ax, (lab, d) in zip(axes, cv["cycle"].items(), strict=True):
            ax.plot(d["y"], d["closed"], color="C0", lw=1.5, label="Eq. (1) branches")
            sub = slice(None, None, max(1, len(d["y"]) // 60))
            ax.plot(d["y"][sub], d["t"][sub], "o", color="C1", ms=3, mfc="none", label="engine")
            ax.plot(d["waypoints"], d["turning"], "ks", ms=4, label="turning points")
            ax.axhline(1.0, color="0.5", lw=0.8, ls=":")
            ax.axhline(-1.0, color="0.5", lw=0.8, ls=":")
            ax.set(xlabel=xl, title=f"$\\gamma$ = {lab}")
        axes[0].set_ylabel(yl)
        axes[0].legend(fontsize=7)
        fig.suptitle("Unload-reload loop at constant $F_N$", y=1.02)
        save(fig, PLOTS[1])
    if "turn90" in cv:
        fig, axes = plt.subplots(1, len(cv["turn90"]), figsize=(5 * len(cv["turn90"]), 3.8), sharey=True)
        for ax, (lab, d) in zip(axes, cv["turn90"].items(), strict=True):
            ax.plot(d["y_perp"], d["tx"], label="$T_x$ (old direction)")
            ax.plot(d["y_perp"], d["ty"], label="$T_y$ (new direction)")
            ax.plot(d["y_perp"], (d["tx"] ** 2 + d["ty"] ** 2) ** 0.5, "k--", lw=1, label="$|T|$")
            n = min(len(d["y_perp"]), 800)
            k0_line = d["ty"][0] / d["y_perp"][0] * d["y_perp"][:n]
            ax.plot(d["y_perp"][:n], k0_line, "k:", lw=1.2, label="initial slope $K_0$")
            ax.set(xlabel="displacement after the turn $K_0 s_\\perp / \\mu F_N$", title=f"$\\gamma$ = {lab}")
        axes[0].set_ylabel(yl)
        axes[0].legend(fontsize=7)
        fig.suptitle("Displacement turned by 90 degrees in mid-load", y=1.02)
        save(fig, PLOTS[2])
    if "normal_change" in cv:
        fig, axes = plt.subplots(1, len(cv["normal_change"]), figsize=(5 * len(cv["normal_change"]), 4))
        for ax, (lab, d) in zip(axes, cv["normal_change"].items(), strict=True):
            n_before = len(d["y"]) - len(d["y_after"])
            ax.plot(d["y"][:n_before], d["t"][:n_before], color="0.6", lw=1.2, label="engine, before")
            sub = slice(None, None, max(1, len(d["y_after"]) // 50))
            ax.plot(
                d["y_after"][sub],
                d["t"][n_before:][sub],
                "o",
                color="C1",
                ms=3,
                mfc="none",
                label="engine, after",
            )
            ax.plot(d["y_after"], d["closed_after"], "-", color="C0", lw=1.2, label="rescaled Eq. (1) branch")
            ax.plot(d["y"][n_before - 1], d["t"][n_before - 1], "ks", ms=5, label="$F_N$ changed here")
            ax.axhline(-d["ratio"], color="0.5", lw=0.8, ls=":")
            ax.set(xlabel=xl, ylabel="$T / \\mu F_N$ (initial $F_N$)", title=lab.replace("F_N", "$F_N$"))
            ax.legend(fontsize=7)
        fig.suptitle("Normal force changed in mid-unloading: $T^* \\to T^* F_N'/F_N$", y=1.02)
        save(fig, PLOTS[3])
    if "cycle" in cv and "0" in cv["cycle"] or "gamma0_2d" in cv:
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        if "0" in cv.get("cycle", {}):
            d = cv["cycle"]["0"]
            axes[0].plot(d["y"], d["closed"], color="C0", lw=1.5, label="linear spring + Coulomb cap")
            sub = slice(None, None, max(1, len(d["y"]) // 60))
            axes[0].plot(d["y"][sub], d["t"][sub], "o", color="C1", ms=3, mfc="none", label="walton, $\\gamma$ = 0")
            axes[0].set(xlabel=xl, ylabel=yl, title="1-D cycle")
            axes[0].legend(fontsize=7)
        if "gamma0_2d" in cv:
            d = cv["gamma0_2d"]
            axes[1].plot(
                d["linear"][:, 0],
                d["linear"][:, 1],
                color="C0",
                lw=2.5,
                alpha=0.5,
                label="linear-history law",
            )
            axes[1].plot(d["walton"][:, 0], d["walton"][:, 1], color="C1", lw=1, label="walton, $\\gamma$ = 0")
            th = [2 * math.pi * i / 200 for i in range(201)]
            axes[1].plot([math.cos(a) for a in th], [math.sin(a) for a in th], ":", color="0.5", lw=0.8)
            axes[1].set(xlabel="$T_x / \\mu F_N$", ylabel="$T_y / \\mu F_N$", title="2-D path", aspect="equal")
            axes[1].legend(fontsize=7)
        fig.suptitle("$\\gamma$ = 0 is the linear spring with a Coulomb cap", y=1.02)
        save(fig, PLOTS[4])
    if "oblique" in cv:
        fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
        for k, (lab, d) in enumerate(cv["oblique"].items()):
            from .closed_forms import oblique_sliding

            psi = [ob.incidence for ob in d["runs"]]
            pred = [oblique_sliding(d["speed"], a, d["e"], d["mu"], d["mass"], d["radius"]) for a in psi]
            vt0 = [d["speed"] * math.sin(math.radians(a)) for a in psi]
            col = f"C{k}"
            axes[0].plot(
                psi,
                [ob.vt / v for ob, v in zip(d["runs"], vt0, strict=True)],
                "o",
                color=col,
                mfc="none",
                label=f"engine, $\\gamma$ = {lab}",
            )
            axes[1].plot(
                psi,
                [ob.spin * d["radius"] / v for ob, v in zip(d["runs"], vt0, strict=True)],
                "o",
                color=col,
                mfc="none",
            )
            axes[2].plot(psi, [ob.rebound_angle for ob in d["runs"]], "o", color=col, mfc="none")
            if k == 0:
                axes[0].plot(
                    psi,
                    [p.tangential_velocity / v for p, v in zip(pred, vt0, strict=True)],
                    "k-",
                    lw=1,
                    label="rigid-body sliding",
                )
                axes[1].plot(psi, [p.spin * d["radius"] / v for p, v in zip(pred, vt0, strict=True)], "k-", lw=1)
                axes[2].plot(psi, [p.rebound_angle for p in pred], "k-", lw=1)
        axes[0].set(xlabel="incidence angle (deg)", ylabel="$v_t' / v_t$", ylim=(-1, 1.1))
        axes[1].set(xlabel="incidence angle (deg)", ylabel="$\\omega' r / v_t$", ylim=(0, 3))
        axes[2].set(xlabel="incidence angle (deg)", ylabel="rebound angle (deg)", ylim=(-90, 90))
        axes[0].legend(fontsize=7)
        fig.suptitle("Oblique sphere-plane impacts (Chung & Ooi 2011, test 6)")
        save(fig, PLOTS[5])
    return written
