"""One case from config to output directory: the job behind ``chuteflow run``."""

from __future__ import annotations

import json
import math
import os
import platform
import time
from pathlib import Path

import numba
from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

from . import __version__
from .config import Config
from .errors import ChuteflowError
from .simulation import Simulation
from .units import reduced_velocity


def write_json_atomic(path: Path, data: dict) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, default=float))
    os.replace(tmp, path)


def prepare_out(out: Path) -> Path:
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ChuteflowError(f"--out {str(out)!r}: cannot create the directory ({exc.strerror})") from None
    return out


def provenance() -> dict:
    import subprocess

    commit = None
    try:
        here = Path(__file__).resolve().parent
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True,
                                timeout=5).stdout.strip() or None
    except Exception:
        commit = None
    return {"chuteflow": __version__, "numba": numba.__version__, "git_commit": commit,
            "threads": numba.get_num_threads(), "host": platform.node(), "python": platform.python_version()}


def run_case(cfg: Config, out: Path, quiet: bool = False, console: Console | None = None) -> dict:
    """Run ``cfg`` and write ``out/summary.json``; returns the summary."""
    console = console or Console(stderr=True, quiet=quiet)
    p = cfg.resolved()
    steps = cfg.run.steps if cfg.run.steps is not None else int(round(cfg.run.duration / p.dt))
    console.print(
        f"chuteflow {__version__}: {p.count} spheres, {cfg.contact.normal}/{cfg.contact.tangential}, "
        f"dt = {p.dt:.3g} s = {p.dt / p.contact_time:.3g} t_c (t_c = {p.contact_time:.3g} s), {steps} steps",
        highlight=False)
    sim = Simulation(cfg)
    out = prepare_out(out)
    interval = max(1, min(steps, int(round(0.01 / p.dt)) if p.dt < 0.01 else 1))
    t0 = time.perf_counter()
    with Progress(TextColumn("[progress.description]{task.description}"), BarColumn(),
                  TextColumn("{task.fields[status]}"), TimeRemainingColumn(), console=console,
                  disable=quiet, transient=True) as progress:
        task = progress.add_task("simulating", total=steps, status="")

        def report(s: Simulation) -> None:
            rate = s.n_mobile * s.step / max(s.wall_time, 1e-9)
            progress.update(task, completed=s.step,
                            status=f"t = {s.time:.3f} s  <v> = {s.mean_velocity():.3f} m/s  {rate:.3g} p-steps/s")

        sim.run(steps=steps, callback=report, interval=interval)
    wall = time.perf_counter() - t0
    v = sim.mean_velocity()
    if not math.isfinite(v):
        raise ChuteflowError("the simulation became unstable (non-finite velocities); reduce run.dt")
    summary = {
        "particles": sim.n_mobile,
        "frozen_particles": int(sim.frozen.sum()),
        "steps": sim.step,
        "dt": sim.dt,
        "simulated_time": sim.time,
        "wall_time": wall,
        "particle_steps_per_second": sim.n_mobile * sim.step / max(sim.wall_time, 1e-12),
        "mean_velocity": v,
        "reduced": {"mean_velocity": reduced_velocity(v, p.diameter, cfg.chute.gravity),
                    "simulated_time": sim.time * math.sqrt(cfg.chute.gravity / p.diameter)},
        "config": cfg.model_dump(mode="json"),
        "provenance": provenance(),
    }
    write_json_atomic(out / "summary.json", summary)
    console.print(f"done: {sim.step} steps in {wall:.1f} s, mean velocity {v:.4g} m/s -> {out}/summary.json",
                  highlight=False)
    return summary
