"""Command line: ``chuteflow run | resume | plot | contacts | rheology | verify | sweep | reproduce``."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from .errors import ChuteflowError

app = typer.Typer(add_completion=False, no_args_is_help=False, invoke_without_command=True,
                  context_settings={"help_option_names": ["-h", "--help"]},
                  help="Discrete-element simulation of granular flow down inclined chutes.")
#: soft_wrap: a line is never broken by rich (a pipe, nohup or CI log has no width: it would be cut at 80)
console = Console(stderr=True, soft_wrap=True)
USAGE = ("chuteflow [--version] [-h] COMMAND [ARGS]...  (commands: run, resume, plot, contacts, rheology, verify, "
         "sweep, reproduce)")


def _version(value: bool) -> None:
    if value:
        from . import __version__

        print(f"chuteflow {__version__}")
        raise typer.Exit(0)


def _flag(name: str, help: str):
    """A plain on/off option (``--quiet``: no value, no ``--no-quiet``; a bool with one name is a flag to typer).
    typer 0.29 shows ``<bool>`` beside a flag in the help, as if it took a value, unless its metavar is empty
    (its ``is_flag`` is deprecated and changes nothing here)."""
    return typer.Option(name, metavar="", help=help)


@app.callback()
def _group(ctx: typer.Context,
           version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                                 help="print the version and exit")] = False) -> None:
    """Discrete-element simulation of granular flow down inclined chutes."""
    if ctx.invoked_subcommand is None:
        console.print(f"error: a command is needed; usage: {USAGE}", highlight=False, markup=False,
                      soft_wrap=True)
        sys.exit(2)


@app.command()
def run(
    config: Annotated[Path | None, typer.Argument(help="TOML config; the paper's base case if omitted")] = None,
    set_: Annotated[list[str] | None, typer.Option("--set", help="override: section.key=value")] = None,
    # a str, not a Path: Path("") is ".", and --out '' must be refused, not turned into this folder
    out: Annotated[str, typer.Option(help="output directory")] = "out",
    quiet: Annotated[bool, _flag("--quiet", "no progress bar")] = False,
    overwrite: Annotated[bool, _flag("--overwrite", "replace a run already in OUT (its files are removed "
                                                    "first)")] = False,
) -> None:
    """Run a chute-flow simulation and write its results to OUT."""
    from .config import Config
    from .runner import run_case

    cfg = Config.from_toml(config, set_ or [])
    run_case(cfg, out, quiet=quiet, console=console, overwrite=overwrite)


@app.command()
def verify(
    json_file: Annotated[Path | None, typer.Option("--json", help="also write the results to this file")] = None,
    plots: Annotated[Path | None, typer.Option("--plots", help="write the force-displacement PNGs here")] = None,
) -> None:
    """Check every contact law against closed-form results through the real engine.

    Prints a table (check, expected, measured, relative error, tolerance, result); exit status 1 if any fails.
    """
    from rich.console import Console as _Console

    from .verify import run_all
    from .verify.report import print_report, write_json, write_plots

    console.print("chuteflow verify: compiling the kernels and running the checks", highlight=False)
    report = run_all(progress=lambda group: console.print(f"  {group} ...", highlight=False))
    print_report(report, _Console())
    try:
        if json_file is not None:
            write_json(report, json_file)
            console.print(f"wrote {json_file}", highlight=False)
        if plots is not None:
            for path in write_plots(report, plots):
                console.print(f"wrote {path}", highlight=False, soft_wrap=True)
    except OSError as exc:
        raise ChuteflowError(f"cannot write {exc.filename!r}: {exc.strerror}") from None
    if not report.passed:
        raise SystemExit(1)  # not typer.Exit: main() runs the app with standalone_mode=False


@app.command()
def resume(
    directory: Annotated[Path, typer.Argument(help="run directory with a checkpoint.h5")],
    set_: Annotated[list[str] | None, typer.Option("--set", help="e.g. run.duration=5")] = None,
    quiet: Annotated[bool, _flag("--quiet", "no progress bar")] = False,
) -> None:
    """Continue a run from its latest checkpoint (bit-identical to a run that never stopped)."""
    from .runner import resume_case

    resume_case(directory, set_ or [], quiet=quiet, console=console)


@app.command()
def contacts(
    directory: Annotated[Path, typer.Argument(help="run directory with a checkpoint.h5")],
    out: Annotated[Path | None, typer.Option(help="file to write (default: DIR/contacts.<step>.lammpstrj)")] = None,
) -> None:
    """Write the contacts of a run's latest checkpoint (pairs, overlap, normal and tangential force) as a
    LAMMPS-style local dump: force chains in OVITO."""
    from .io.contacts_dump import write_contacts
    from .simulation import load_checkpoint

    sim, _, _ = load_checkpoint(Path(directory) / "checkpoint.h5")
    p, st = sim.params, sim.state
    table = sim.contact_table()
    path = out or Path(directory) / f"contacts.{sim.step:010d}.lammpstrj"
    write_contacts(path, table, sim.step, p.length, p.width, float((st.positions[:, 2] + st.radii).max()))
    console.print(f"wrote {path}: {len(table)} contacts at t = {sim.time:.4g} s", highlight=False, soft_wrap=True)


@app.command()
def plot(directory: Annotated[Path, typer.Argument(help="run directory")]) -> None:
    """Redraw a run's figures from its files."""
    from .plots import plot_run

    for path in plot_run(directory):
        console.print(f"wrote {path}", highlight=False, soft_wrap=True)


@app.command()
def rheology(
    directories: Annotated[list[Path], typer.Argument(help="steady run directories (e.g. a sweep's cases/*)")],
    out: Annotated[Path, typer.Option(help="netCDF file of the bulk points and the fits")] = Path("rheology.nc"),
    figure: Annotated[Path | None, typer.Option(help="figure of mu(I) and phi(I) (default: OUT with .png)")] = None,
    base_margin: Annotated[float, typer.Option(help="bulk starts this many diameters above the base")] = 2.0,
    top_margin: Annotated[float, typer.Option(help="bulk ends this many diameters below the flow top")] = 2.0,
) -> None:
    """mu(I) and phi(I) in the bulk of steady runs: local friction -sigma_xz/sigma_zz, inertial number
    gamma_dot d / sqrt(P/rho_p) and solids fraction with 95 % block intervals, fitted to Jop et al. (2006)."""
    from .io.atomic import atomic_path
    from .io.netcdf import write_dataset
    from .measure.rheology import gather
    from .plots import plot_rheology

    ds, skipped = gather(directories, base_margin=base_margin, top_margin=top_margin)
    for line in skipped:
        console.print(f"left out: {line}", highlight=False, markup=False, soft_wrap=True)
    write_dataset(ds, out)
    png = figure or out.with_suffix(".png")
    with atomic_path(png) as tmp:
        plot_rheology(ds).savefig(tmp, dpi=150, format="png")
    runs = len(set(ds["run"].values.tolist()))
    a = ds.attrs
    console.print(f"{ds.sizes['point']} bulk points from {runs} runs", highlight=False)
    for prefix, names in (("mu_fit_", ("mu_s", "mu_2", "I_0")), ("phi_fit_", ("phi_max", "b"))):
        if prefix + "error" in a:
            console.print(f"{prefix[:-5]}(I) not fitted: {a[prefix + 'error']}", highlight=False, markup=False)
            continue
        text = ", ".join(f"{n} = {a[prefix + n]:.4g} [{a[prefix + n + '_low']:.4g}, {a[prefix + n + '_high']:.4g}]"
                         for n in names)
        bound = f"; at a bound of the fit: {a[prefix + 'at_bound']}" if a.get(prefix + "at_bound") else ""
        console.print(f"{prefix[:-5]}(I): {text} (chi2/dof {a[prefix + 'chi2_reduced']:.3g}{bound})",
                      highlight=False, markup=False, soft_wrap=True)
    console.print(f"wrote {out} and {png}", highlight=False, soft_wrap=True)


@app.command()
def sweep(
    spec: Annotated[Path, typer.Argument(help="sweep file (TOML): a base config, a grid, a list of cases, seeds")],
    scheduler: Annotated[str | None, typer.Option(help="a running Dask scheduler, e.g. tcp://host:8786")] = None,
    workers: Annotated[int | None, typer.Option(help="local worker processes (default: one per core)")] = None,
    out: Annotated[Path | None, typer.Option(help="output directory (default: out/<sweep name>)")] = None,
    ensemble: Annotated[bool, _flag("--ensemble", "run the cases together on one GPU (run.engine = "
                                                              "\"gpu\"), not one process per case")] = False,
) -> None:
    """Run a parameter sweep on Dask, one directory per case; gather sweep.nc, sweep.csv and figures.

    Finished cases are skipped, so running it again after a stop continues; exit status 1 if a case failed.
    """
    from .sweep import SweepSpec, run_sweep

    s = SweepSpec.from_toml(spec)
    result = run_sweep(s, out if out is not None else Path("out") / s.name, scheduler=scheduler, workers=workers,
                       console=console, ensemble=ensemble)
    if len(result.failed):
        raise SystemExit(1)


@app.command()
def reproduce(
    study: Annotated[str, typer.Argument(help="the study: walton1993 or silbert2001")],
    quick: Annotated[bool, _flag("--quick", "a reduced study (walton1993: 5-10 min, silbert2001: "
                                                        "under 15 min on 2 cores)")] = False,
    out: Annotated[Path | None, typer.Option(help="output directory (default: out/<study>[-quick])")] = None,
    scheduler: Annotated[str | None, typer.Option(help="a running Dask scheduler, e.g. tcp://host:8786")] = None,
    workers: Annotated[int | None, typer.Option(help="local worker processes (default: one per core)")] = None,
    report_only: Annotated[bool, _flag("--report-only", "run nothing: report on the cases finished so "
                                                                      "far")] = False,
    ensemble: Annotated[bool, _flag("--ensemble", "every case on one GPU, all in one ensemble "
                                                              "(run.engine = \"gpu\"; use its own --out)")] = False,
    deep: Annotated[Path | None, typer.Option(help="walton1993: the deep beds' runs exported as cases "
                                                   "(docs/walton1993/deep/runs), standing in for the study's "
                                                   "beds of >= 10 per d^2")] = None,
) -> None:
    """Reproduce a paper's study as a sweep and write report.md and report.html (claims, figures, cases)."""
    from .reproduce import reproduce as run_study

    if deep is not None and study != "walton1993":
        raise ChuteflowError(f"--deep {str(deep)!r}: only the walton1993 study has deep runs, not {study!r}")
    extra = {"deep": deep} if deep is not None else {}
    run_study(study, out, quick=quick, scheduler=scheduler, workers=workers, console=console,
              report_only=report_only, ensemble=ensemble, **extra)


def _is(exc: BaseException, *names: str) -> bool:
    """Whether ``exc`` is one of click's exceptions ``names``: click's own, or the copy that typer >= 0.20
    bundles (``typer._click``), which ``click.exceptions`` classes do not match."""
    return any(c.__name__ in names and c.__module__.split(".")[0] in ("click", "typer") for c in type(exc).__mro__)


def _usage_error(exc: BaseException) -> None:
    """One line: what was wrong and the command's usage; exit status 2."""
    ctx = getattr(exc, "ctx", None)
    usage = USAGE
    if ctx is not None and ctx.command is not None and ctx.parent is not None:
        usage = ctx.get_usage().removeprefix("Usage: ").strip() + f"  (chuteflow {ctx.info_name} -h for help)"
    if _is(exc, "NoArgsIsHelpError"):
        message = "a command is needed" if ctx is None or ctx.parent is None else "arguments are needed"
    else:
        message = (exc.format_message() if hasattr(exc, "format_message") else str(exc)).rstrip(".")
    console.print(f"error: {message}; usage: {usage}", highlight=False, markup=False, soft_wrap=True)
    sys.exit(2)


def main() -> None:
    """Entry point: user mistakes print one line and exit with status 2."""
    from .runner import Interrupted

    try:
        code = app(standalone_mode=False, prog_name="chuteflow")
    except Interrupted as exc:
        console.print(str(exc), style="bold yellow", highlight=False, markup=False, soft_wrap=True)
        sys.exit(128 + exc.signum)
    except ChuteflowError as exc:
        console.print(f"error: {exc}", highlight=False, markup=False, soft_wrap=True)
        sys.exit(2)
    except KeyboardInterrupt:
        console.print("interrupted")
        sys.exit(130)
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    except Exception as exc:  # click's usage errors, from click or from typer's bundled copy
        if _is(exc, "UsageError"):
            _usage_error(exc)
        if _is(exc, "ClickException"):
            console.print(f"error: {exc.format_message()}", highlight=False, markup=False, soft_wrap=True)
            sys.exit(exc.exit_code)
        if _is(exc, "Abort"):
            sys.exit(1)
        if _is(exc, "Exit"):
            sys.exit(getattr(exc, "exit_code", 0))
        raise
    sys.exit(code if isinstance(code, int) else 0)


if __name__ == "__main__":
    main()
