"""Parameter sweeps (``chuteflow sweep``): many cases of one base config, run on dask.distributed.

A sweep file (TOML)::

    name = "depth-series"                 # optional; default: the file's stem
    seeds = [0, 1, 2]                     # optional replicas: each case once per init.seed
    base = "base.toml"                    # a run config file (relative to this file), or inline tables:
    # [base]
    # particles = { per_area = 5.0 }
    # run = { duration = 2.0 }

    [grid]                                # the product of every combination
    "particles.per_area" = [1.24, 2.5, 5, 10]
    "contact.restitution" = [0.75, 0.85, 0.95]

    [[cases]]                             # a list of override sets (with a grid: each one x every grid point)
    label = "walton"                      # optional name shown in the tables
    "contact.friction" = 0.4

Keys are ``section.key`` of the run config (``chuteflow run --set``), quoted or as TOML dotted keys.

Each case runs in ``OUT/cases/<hash>/``, ``<hash>`` a short hash of its effective config (the whole
validated config, so equal configs are one case).  A case with a ``summary.json`` is finished and skipped,
one with a checkpoint but no summary is resumed; a sweep killed half-way and started again redoes nothing
that finished.  A case whose overrides are invalid, or whose run fails, gets ``error.txt`` (one line) and is
reported; the others go on.  Each case runs in its own Python process (``python -m chuteflow.sweep DIR``,
output in ``process.log``, where and how in ``run.json``) started by a Dask task, with ``NUMBA_NUM_THREADS`` set
so that workers x threads = cores (a small case, under 250 spheres per thread, gets fewer).

Results: ``sweep.csv`` and ``sweep.nc`` (every summary metric, each case's status and regime; over the swept
parameters as dimensions when they form a full product, else over a ``case`` dimension with the parameters
as coordinates) and figures in ``OUT/figures/``.
"""

from __future__ import annotations

import contextlib
import copy
import hashlib
import itertools
import json
import logging
import math
import os
import re
import signal
import subprocess
import sys
import threading
import time
import tomllib
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import xarray as xr
from matplotlib.figure import Figure
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

from .config import Config
from .errors import ChuteflowError

SUMMARY = "summary.json"
ERROR = "error.txt"
CASE = "case.json"
LOG = "process.log"
RUN = "run.json"
CHECKPOINT = "checkpoint.h5"
#: summary entries that are not metrics (kept out of the table)
NOT_METRICS = ("config", "provenance", "evidence")
#: regimes and their colours in the figures
REGIME_COLORS = {"steady": "tab:green", "accelerating": "tab:red", "arrested": "tab:blue",
                 "undecided": "tab:orange", "failed": "0.5", "pending": "0.8"}
#: a case gets at most one numba thread per this many spheres: the parallel loops of a small cell cost more
#: in synchronisation than they gain (50 spheres: 1.2e6 particle-steps/s on 1 thread, 4e4 on 2 of a busy
#: 2-core machine)
SPHERES_PER_THREAD = 250
#: particle-steps per second of one core, for the run-time estimate before any case has run (measured on this
#: project's 2-core machine, walton-braun/walton, 1 thread: the 500-sphere base case 1.03e7 on an idle core,
#: 2026-12-16; study cases of 124-4,000 spheres 4e6-1.7e7 with the other core busy, issue 11); a study
#: replaces it by the rate its finished cases measured (``measured_rate``)
RATE_PER_CORE = 7e6


# ---- the sweep file ------------------------------------------------------------------------------------
def flatten(data: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": 1}, "c.d": 2}`` -> ``{"a.b": 1, "c.d": 2}``."""
    out: dict[str, Any] = {}
    for k, v in data.items():
        key = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, dict):
            out.update(flatten(v, key))
        else:
            out[key] = v
    return out


#: config fields added after case keys were first issued: left out of the hash while at their defaults, so that
#: a sweep begun before they existed keeps its keys (and resumes) under a newer chuteflow
LATER_FIELDS = {"output": {"dump_columns": [], "contact_dump": False}}


def case_hash(cfg: Config) -> str:
    """Short hash (12 hex digits) of the effective config (fields of :data:`LATER_FIELDS` that hold their
    defaults left out)."""
    dump = cfg.model_dump(mode="json")
    for section, fields in LATER_FIELDS.items():
        for name, default in fields.items():
            if dump[section].get(name) == default:
                del dump[section][name]
    text = json.dumps(dump, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:12]


@dataclass
class Case:
    """One case: its overrides of the base, the validated config (None if invalid) and its error."""

    overrides: dict[str, Any]
    label: str = ""
    config: Config | None = None
    error: str | None = None
    key: str = ""

    @property
    def ok(self) -> bool:
        return self.config is not None


def make_case(base: dict[str, Any], overrides: dict[str, Any], label: str = "") -> Case:
    """Apply ``section.key`` overrides to a nested base dict and validate; an error is kept, not raised."""
    data = copy.deepcopy(base)
    case = Case(dict(overrides), label)
    try:
        for key, value in overrides.items():
            parts = key.split(".")
            if len(parts) != 2 or not all(parts):
                raise ChuteflowError(f"{key!r}: expected section.key, e.g. contact.friction")
            section = data.setdefault(parts[0], {})
            if not isinstance(section, dict):
                raise ChuteflowError(f"{key!r}: {parts[0]!r} is not a section")
            section[parts[1]] = value
        cfg = Config.from_dict(data)
        cfg.resolved()
        case.config = cfg
        case.key = case_hash(cfg)
    except ChuteflowError as exc:
        case.error = str(exc)
        text = json.dumps({"invalid": data}, sort_keys=True, default=str)
        case.key = "invalid-" + hashlib.sha256(text.encode()).hexdigest()[:8]
    return case


@dataclass
class SweepSpec:
    """A base config (nested dict), a grid (``section.key`` -> values), a list of cases and seeds."""

    base: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, list] = field(default_factory=dict)
    cases: list[dict[str, Any]] = field(default_factory=list)
    seeds: list[int] | None = None
    name: str = "sweep"

    @classmethod
    def from_toml(cls, path: str | os.PathLike) -> SweepSpec:
        """Read a sweep file (see the module docstring)."""
        p = Path(path)
        if not p.is_file():
            raise ChuteflowError(f"sweep file {str(p)!r} does not exist")
        try:
            data = tomllib.loads(p.read_text())
        except tomllib.TOMLDecodeError as exc:
            raise ChuteflowError(f"sweep file {str(p)!r} is not valid TOML: {exc}") from None
        data.setdefault("name", p.stem)
        return cls.from_dict(data, root=p.parent)

    @classmethod
    def from_dict(cls, data: dict[str, Any], root: Path | None = None) -> SweepSpec:
        """Validate the structure of a parsed sweep file (``base`` may be a path relative to ``root``)."""
        unknown = set(data) - {"name", "base", "grid", "cases", "seeds"}
        if unknown:
            raise ChuteflowError(f"sweep: unknown key(s) {', '.join(sorted(unknown))} "
                                 "(allowed: name, base, grid, cases, seeds)")
        base = data.get("base", {})
        if isinstance(base, str):
            bp = Path(base) if root is None or Path(base).is_absolute() else Path(root) / base
            if not bp.is_file():
                raise ChuteflowError(f"sweep base = {base!r}: config file {str(bp)!r} does not exist")
            try:
                base = tomllib.loads(bp.read_text())
            except tomllib.TOMLDecodeError as exc:
                raise ChuteflowError(f"sweep base {str(bp)!r} is not valid TOML: {exc}") from None
        if not isinstance(base, dict):
            raise ChuteflowError("sweep base: give a config file name or tables of config sections")
        try:
            Config.from_dict(base).resolved()
        except ChuteflowError as exc:
            raise ChuteflowError(f"sweep base: {exc}") from None
        grid = data.get("grid", {})
        if not isinstance(grid, dict):
            raise ChuteflowError("sweep [grid]: expected a table of section.key = [values]")
        grid = flatten(grid)
        for k, v in grid.items():
            if not isinstance(v, list) or not v:
                raise ChuteflowError(f"sweep grid {k!r}: expected a non-empty list of values")
        cases = data.get("cases", [])
        if not isinstance(cases, list) or not all(isinstance(c, dict) for c in cases):
            raise ChuteflowError("sweep [[cases]]: expected an array of tables of section.key = value")
        cases = [flatten(c) for c in cases]
        for c in cases:
            clash = set(c) & set(grid)
            if clash:
                raise ChuteflowError(f"sweep: {', '.join(sorted(clash))} is set both in [grid] and in [[cases]]")
        seeds = data.get("seeds")
        if seeds is not None and (not isinstance(seeds, list) or not seeds
                                  or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0
                                             for s in seeds)):
            raise ChuteflowError(f"sweep seeds = {seeds!r}: expected a list of integers >= 0")
        name = str(data.get("name", "sweep"))
        if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}", name) or ".." in name:
            raise ChuteflowError(f"sweep name = {name!r}: must be a plain folder name (letters, digits, '.', "
                                 "'_', '-'; no '/', '..' or leading '.'), since the default output is out/<name>")
        return cls(base=base, grid=grid, cases=cases, seeds=seeds, name=name)

    @property
    def parameters(self) -> list[str]:
        """The swept ``section.key`` names, in order (``init.seed`` last when there are seeds)."""
        keys = list(self.grid)
        for c in self.cases:
            keys += [k for k in c if k != "label" and k not in keys]
        if self.seeds is not None and "init.seed" not in keys:
            keys.append("init.seed")
        return keys

    def expand(self) -> list[Case]:
        """Every case: each [[cases]] entry x each grid point x each seed; equal configs only once."""
        names = list(self.grid)
        points = [dict(zip(names, combo, strict=True)) for combo in itertools.product(*self.grid.values())]
        out: list[Case] = []
        seen: set[str] = set()
        for entry in self.cases or [{}]:
            label = str(entry.get("label", ""))
            over = {k: v for k, v in entry.items() if k != "label"}
            for point in points:
                for seed in self.seeds if self.seeds is not None else [None]:
                    o = {**point, **over}
                    if seed is not None:
                        o["init.seed"] = seed
                    case = make_case(self.base, o, label)
                    if case.key not in seen:
                        seen.add(case.key)
                        out.append(case)
        return out


# ---- one case, in a worker ----------------------------------------------------------------------------
_RUNNING: dict[int, tuple[subprocess.Popen, str]] = {}
_RUNNING_LOCK = threading.Lock()


def _worker_address() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except Exception:
        return ""


def worker_facts() -> dict[str, Any]:
    """Host, usable cores, Dask threads and NUMBA_NUM_THREADS of the worker it runs on."""
    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:
        cpus = os.cpu_count() or 1
    nthreads = 1
    try:
        from distributed import get_worker

        w = get_worker()
        nthreads, host = w.state.nthreads, w.ip
    except Exception:
        import socket

        host = socket.gethostname()
    return {"host": host, "cpus": cpus, "nthreads": nthreads, "numba": os.environ.get("NUMBA_NUM_THREADS")}


def terminate_running(under: str = "") -> int:
    """SIGTERM the case processes this worker started for case directories under ``under`` (they write a
    checkpoint and stop); returns how many."""
    with _RUNNING_LOCK:
        procs = [p for p, d in _RUNNING.values() if d.startswith(under)]
    for p in procs:
        with contextlib.suppress(OSError):
            p.send_signal(signal.SIGTERM)
    return len(procs)


def running_count(under: str = "") -> int:
    """Case processes this worker is running for case directories under ``under``."""
    with _RUNNING_LOCK:
        return sum(p.poll() is None for p, d in _RUNNING.values() if d.startswith(under))


@contextlib.contextmanager
def _locked(directory: Path) -> Iterator[None]:
    """An exclusive lock on the case directory: two processes never run one case at once."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield
        return
    with open(directory / ".lock", "a") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def run_case_task(case_dir: str, threads: dict[str, int] | None = None, max_threads: int | None = None
                  ) -> dict[str, Any]:
    """Run (or resume, or skip) the case in ``case_dir`` in a child process; the Dask task of a sweep.

    ``threads`` maps worker addresses (or ``"*"``) to the numba threads of the case, at most ``max_threads``.
    Returns ``{"key", "status": done | failed | interrupted, "error", "skipped", "worker", "wall"}``.
    """
    d = Path(case_dir)
    worker = _worker_address()
    result: dict[str, Any] = {"key": d.name, "worker": worker, "skipped": False, "error": None}
    t0 = time.time()
    if (d / SUMMARY).is_file():
        return {**result, "status": "done", "skipped": True, "wall": 0.0}
    env = os.environ.copy()
    n = None if threads is None else threads.get(worker, threads.get("*"))
    if n and max_threads:
        n = min(n, max_threads)
    if n:
        env["NUMBA_NUM_THREADS"] = str(int(n))
    env["CHUTEFLOW_PARENT_PID"] = str(os.getpid())
    with open(d / LOG, "a") as log:
        proc = subprocess.Popen([sys.executable, "-m", "chuteflow.sweep", str(d)], stdout=log,
                                stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, env=env)
        with _RUNNING_LOCK:
            _RUNNING[proc.pid] = (proc, str(d))
        try:
            rc = proc.wait()
        finally:
            with _RUNNING_LOCK:
                _RUNNING.pop(proc.pid, None)
    result["wall"] = time.time() - t0
    if rc == 0 and (d / SUMMARY).is_file():
        result["status"] = "done"
    elif rc in (128 + signal.SIGTERM, 128 + signal.SIGINT, -signal.SIGTERM, -signal.SIGINT):
        result.update(status="interrupted", error="interrupted (checkpoint kept; resumed next time)")
    else:
        result.update(status="failed", error=_read_error(d) or f"the case process exited with status {rc} "
                      f"(see {d / LOG})")
        if not (d / ERROR).is_file():
            (d / ERROR).write_text(result["error"] + "\n")
    (d / RUN).write_text(json.dumps({**result, "exit_status": rc, "numba_threads": n, "host": worker_facts()["host"]},
                                    indent=2))
    return result


def _read_error(d: Path) -> str | None:
    try:
        text = (d / ERROR).read_text().strip()
    except OSError:
        return None
    return text.splitlines()[0] if text else None


def _die_with_parent() -> None:
    """Linux: get SIGTERM when the worker that started this process dies (it then checkpoints and stops)."""
    parent = os.environ.get("CHUTEFLOW_PARENT_PID")
    if not parent or not sys.platform.startswith("linux"):
        return
    with contextlib.suppress(Exception):
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM))  # PR_SET_PDEATHSIG
        if os.getppid() != int(parent):  # the parent died before prctl
            os.kill(os.getpid(), signal.SIGTERM)


def case_main(case_dir: str | os.PathLike) -> int:
    """Body of the case process: run the config of ``case.json``, resuming a checkpoint; exit status."""
    from .runner import Interrupted, resume_case, run_case

    _die_with_parent()
    d = Path(case_dir)
    with _locked(d):  # a case process left over from a killed sweep finishes its checkpoint first
        if (d / SUMMARY).is_file():
            return 0
        (d / ERROR).unlink(missing_ok=True)
        try:
            cfg = Config.from_dict(json.loads((d / CASE).read_text())["config"])
            summary = None
            if (d / CHECKPOINT).is_file():
                try:
                    summary = resume_case(d, quiet=True)
                except Interrupted:
                    raise
                except Exception as exc:
                    print(f"cannot resume ({exc}); starting again", flush=True)
            if summary is None:
                run_case(cfg, d, quiet=True, overwrite=True)  # the sweep owns its case directories
        except Interrupted as exc:
            print(exc, flush=True)
            return 128 + exc.signum
        except ChuteflowError as exc:
            (d / ERROR).write_text(f"{exc}\n")
            return 1
        except Exception as exc:
            import traceback

            traceback.print_exc()
            (d / ERROR).write_text(f"{type(exc).__name__}: {exc}".splitlines()[0] + "\n")
            return 1
    return 0


# ---- running a sweep -----------------------------------------------------------------------------------
@dataclass
class SweepResult:
    """What a sweep produced: the table (one row per case), the dataset, figures, counts."""

    out: Path
    cases: list[Case]
    table: pd.DataFrame
    dataset: xr.Dataset
    figures: list[Path]
    ran: int
    skipped: int

    @property
    def failed(self) -> pd.DataFrame:
        return self.table[self.table["status"] == "failed"]


def available_cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover
        return os.cpu_count() or 1


def estimate_seconds(cfg: Config, rate: float = RATE_PER_CORE) -> float:
    """Upper bound of a case's run time on one core (s): spheres x steps at ``rate`` particle-steps/s."""
    p = cfg.resolved()
    steps = cfg.run.steps if cfg.run.steps is not None else (cfg.run.duration or 0.0) / p.dt
    return p.count * steps / rate + 5.0


def measured_rate(out: str | os.PathLike) -> float | None:
    """Median particle-steps per second of one case process over the finished cases in ``out``, None when
    none has finished (each case runs on one core unless it has more than SPHERES_PER_THREAD spheres)."""
    rates = []
    for path in Path(out).glob("cases/*/" + SUMMARY):
        with contextlib.suppress(OSError, ValueError, TypeError):
            r = float(json.loads(path.read_text()).get("particle_steps_per_second") or math.nan)
            if math.isfinite(r) and r > 0:
                rates.append(r)
    return float(np.median(rates)) if rates else None


def prepare(cases: Sequence[Case], out: Path) -> None:
    """Create each case directory with its ``case.json``; invalid cases get their ``error.txt``."""
    for c in cases:
        d = out / "cases" / c.key
        d.mkdir(parents=True, exist_ok=True)
        info: dict[str, Any] = {"key": c.key, "label": c.label, "overrides": c.overrides}
        if c.ok:
            info["config"] = c.config.model_dump(mode="json")
        else:
            info["error"] = c.error
            (d / ERROR).write_text(f"{c.error}\n")
        text = json.dumps(info, indent=2, default=str)
        if not (d / CASE).is_file() or (d / CASE).read_text() != text:
            (d / CASE).write_text(text)


class _Stop(BaseException):
    def __init__(self, signum: int):
        self.signum = signum


@contextlib.contextmanager
def _signals_stop() -> Iterator[None]:
    """SIGINT/SIGTERM raise :class:`_Stop` in the main thread while the cases run."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise _Stop(signum)

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


@contextlib.contextmanager
def dask_client(scheduler: str | None, workers: int | None, n_cases: int,
                console: Console) -> Iterator[tuple[Any, dict[str, int]]]:
    """A Dask client and the numba threads per case by worker address (``"*"`` for all).

    With ``scheduler`` it connects to that cluster (threads: the worker's NUMBA_NUM_THREADS, else its
    host's cores / Dask threads on that host); else it starts a LocalCluster of ``workers`` processes
    (default: one per core, at most one per case) with cores // workers threads each.
    """
    from distributed import Client, LocalCluster

    if scheduler:
        if workers is not None:
            console.print(f"--workers {workers} ignored: the cases run on the workers of {scheduler}", highlight=False)
        try:
            client = Client(scheduler, timeout="30s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise ChuteflowError(f"--scheduler {scheduler!r}: cannot connect ({exc})") from None
        try:
            facts = client.run(worker_facts)
            if not facts:
                raise ChuteflowError(f"--scheduler {scheduler!r}: the cluster has no workers")
            per_host: dict[str, int] = {}
            for f in facts.values():
                per_host[f["host"]] = per_host.get(f["host"], 0) + f["nthreads"]
            threads = {a: int(f["numba"]) if f["numba"] else max(1, f["cpus"] // per_host[f["host"]])
                       for a, f in facts.items()}
            console.print(f"Dask cluster {scheduler}: {len(facts)} workers, "
                          f"{sum(f['nthreads'] for f in facts.values())} threads, numba threads per case "
                          f"{sorted(set(threads.values()))}", highlight=False)
            yield client, threads
        finally:
            client.close()
        return
    cores = available_cores()
    n = workers or max(1, min(cores, n_cases))
    per = max(1, cores // n)
    console.print(f"local Dask cluster: {n} worker{'s' if n > 1 else ''} x {per} numba thread"
                  f"{'s' if per > 1 else ''} ({cores} cores)", highlight=False)
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=logging.ERROR)
    try:
        client = Client(cluster)
        try:
            yield client, {"*": per}
        finally:
            client.close()
    finally:
        cluster.close()


def run_sweep(spec: SweepSpec, out: str | os.PathLike, *, scheduler: str | None = None,
              workers: int | None = None, console: Console | None = None, quiet: bool = False,
              figures: bool = True, show_table: bool = True) -> SweepResult:
    """Run every unfinished case of ``spec`` into ``out``; gather the table, dataset and figures
    (``figures``), print the table of cases (``show_table``; else the counts).

    SIGINT/SIGTERM stop the running cases (they keep a checkpoint) and raise
    :class:`chuteflow.runner.Interrupted`; running the sweep again continues.
    """
    from .runner import Interrupted

    console = console or Console(stderr=True, quiet=quiet)
    out = Path(out).resolve()
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ChuteflowError(f"--out {str(out)!r}: cannot create the directory ({exc.strerror})") from None
    if workers is not None and workers < 1:
        raise ChuteflowError(f"--workers {workers}: must be >= 1")
    cases = spec.expand()
    prepare(cases, out)
    (out / "sweep.json").write_text(json.dumps(
        {"name": spec.name, "base": spec.base, "grid": spec.grid, "cases": spec.cases, "seeds": spec.seeds},
        indent=2, default=str))
    valid = [c for c in cases if c.ok]
    todo = [c for c in valid if not (out / "cases" / c.key / SUMMARY).is_file()]
    skipped = len(valid) - len(todo)
    invalid = len(cases) - len(valid)
    console.print(f"sweep {spec.name!r}: {len(cases)} cases ({skipped} already finished, {invalid} invalid, "
                  f"{len(todo)} to run) -> {out}", highlight=False)
    for c in cases:
        if not c.ok:
            console.print(f"  [red]invalid[/] {c.key} {_describe(c)}: {c.error}", highlight=False, soft_wrap=True)
    if todo:
        # the longest cases first, so that the last ones to finish are short
        todo.sort(key=lambda c: -estimate_seconds(c.config))
        with _signals_stop():
            try:
                _run_all(todo, out, scheduler, workers, console, quiet, len(cases), skipped + invalid)
            except _Stop as stop:
                name = signal.Signals(stop.signum).name
                raise Interrupted(f"sweep stopped by {name}; running cases were checkpointed: run the same "
                                  "command again to continue", stop.signum) from None
    table = gather(cases, out, spec.parameters)
    ds = to_dataset(table, spec.parameters)
    ds.attrs.update(name=spec.name, parameters=json.dumps(spec.parameters))
    from .io.netcdf import write_dataset

    table.to_csv(out / "sweep.csv", index=False)
    write_dataset(ds, out / "sweep.nc")
    figs = write_figures(table, out, spec.parameters) if figures else []
    result = SweepResult(out, cases, table, ds, figs, len(todo), skipped)
    print_table(result, console, limit=60 if show_table else 0)
    return result


def _run_all(todo: list[Case], out: Path, scheduler: str | None, workers: int | None, console: Console,
             quiet: bool, total: int, done_before: int) -> None:
    from distributed import as_completed

    with dask_client(scheduler, workers, len(todo), console) as (client, threads):
        futures = {}
        for c in todo:
            cap = max(1, c.config.resolved().count // SPHERES_PER_THREAD)
            f = client.submit(run_case_task, str(out / "cases" / c.key), threads, cap, pure=False,
                              key=f"chuteflow-case-{c.key}-{hashlib.sha1(str(out).encode()).hexdigest()[:6]}",
                              priority=int(estimate_seconds(c.config)))
            futures[f] = c
        counts = {"done": 0, "failed": 0, "interrupted": 0}
        progress = Progress(TextColumn("cases"), BarColumn(), MofNCompleteColumn(), TextColumn("{task.fields[s]}"),
                            TimeElapsedColumn(), console=console, disable=quiet, transient=False)
        try:
            with progress:
                task = progress.add_task("cases", total=total, completed=done_before, s="")
                for fut in as_completed(list(futures)):
                    c = futures[fut]
                    try:
                        r = fut.result()
                    except Exception as exc:  # the task itself failed (worker lost, ...)
                        r = {"status": "failed", "error": f"{type(exc).__name__}: {exc}".splitlines()[0]}
                        d = out / "cases" / c.key
                        if not (d / SUMMARY).is_file():
                            (d / ERROR).write_text(r["error"] + "\n")
                    counts[r["status"]] = counts.get(r["status"], 0) + 1
                    if r["status"] == "failed":
                        progress.console.print(f"  [red]failed[/] {c.key} {_describe(c)}: {r['error']}",
                                               highlight=False, soft_wrap=True)
                    progress.update(task, advance=1,
                                    s=f"{counts['done']} done, {counts['failed']} failed")
        except BaseException:
            client.cancel(list(futures))
            under = str(out / "cases") + os.sep  # only this sweep's cases: the cluster may be shared
            with contextlib.suppress(Exception):
                client.run(terminate_running, under)
                # give the case processes time to write their checkpoints
                deadline = time.time() + 60
                while time.time() < deadline and sum(client.run(running_count, under).values()):
                    time.sleep(0.2)
            raise


def _describe(c: Case) -> str:
    parts = [c.label] if c.label else []
    parts += [f"{k}={v}" for k, v in c.overrides.items()]
    return " ".join(parts)


# ---- gathering -----------------------------------------------------------------------------------------
def _effective(c: Case, key: str) -> Any:
    if c.config is not None:
        section, name = key.split(".", 1)
        return c.config.model_dump(mode="json").get(section, {}).get(name)
    return c.overrides.get(key)


def case_row(c: Case, out: Path, parameters: Sequence[str]) -> dict[str, Any]:
    """One row of the table: key, label, status, error, the swept parameters, the flattened summary."""
    d = out / "cases" / c.key
    row: dict[str, Any] = {"case": c.key, "label": c.label}
    for p in parameters:
        row[p] = _effective(c, p)
    summary = None
    if (d / SUMMARY).is_file():
        with contextlib.suppress(OSError, ValueError):
            summary = json.loads((d / SUMMARY).read_text())
    if summary is not None:
        row["status"], row["error"] = "done", ""
        row.update(flatten({k: v for k, v in summary.items() if k not in NOT_METRICS}))
    else:
        err = _read_error(d) if c.ok else c.error
        row["status"] = "failed" if err else "pending"
        row["error"] = err or ""
        row["regime"] = "failed" if err else "pending"
    with contextlib.suppress(OSError, ValueError):
        row["worker"] = json.loads((d / RUN).read_text()).get("worker", "")
    row["dir"] = str(Path("cases") / c.key)
    return row


def gather(cases: Sequence[Case], out: str | os.PathLike, parameters: Sequence[str]) -> pd.DataFrame:
    """The table of a sweep, one row per case, read from the case directories."""
    out = Path(out)
    rows = [case_row(c, out, parameters) for c in cases]
    df = pd.DataFrame(rows)
    for col in df.columns:
        df[col] = _tidy(df[col])
    return df


def _tidy(s: pd.Series) -> pd.Series:
    """A column netCDF can store: numbers as float/int/bool, anything else (or mixed) as strings."""
    vals = [v for v in s if v is not None and not (isinstance(v, float) and math.isnan(v))]
    if all(isinstance(v, bool | np.bool_) for v in vals) and vals and len(vals) == len(s):
        return s.astype(bool)
    if all(isinstance(v, int | float | np.integer | np.floating) and not isinstance(v, bool) for v in vals):
        return pd.to_numeric(s, errors="coerce")
    return s.map(lambda v: "" if v is None or (isinstance(v, float) and math.isnan(v)) else str(v)).astype(object)


def to_dataset(table: pd.DataFrame, parameters: Sequence[str]) -> xr.Dataset:
    """The table as xarray: dimensions = the swept parameters when they form a full product, else a
    ``case`` dimension with the parameters as coordinates."""
    params = [p for p in parameters if p in table.columns]
    df = table.copy()
    regular = bool(params) and len(df) > 0 and not df.duplicated(params).any() and \
        math.prod(df[p].nunique() for p in params) == len(df) and not df[params].isna().any().any()
    if regular:
        ds = xr.Dataset.from_dataframe(df.set_index(params))
    else:
        df.index = pd.RangeIndex(len(df), name="case")
        ds = xr.Dataset.from_dataframe(df).set_coords(params)
    for name in list(ds.data_vars) + list(ds.coords):
        if ds[name].dtype == object:
            ds[name] = ds[name].fillna("").astype(str)
    return ds


def print_table(result: SweepResult, console: Console, limit: int = 60) -> None:
    """Cases with their regime and mean velocity (all when few, else the failed ones), then counts."""
    t = result.table
    params = [c for c in json.loads(result.dataset.attrs.get("parameters", "[]"))
              if c in t.columns and t[c].nunique(dropna=False) > 1]
    rows = t if len(t) <= limit else t[t["status"] != "done"]
    if len(rows):
        table = Table(title=f"sweep {result.dataset.attrs.get('name', '')}", header_style="bold")
        labels = bool((rows["label"] != "").any())
        cols = ["case", *(["label"] if labels else []), *params, "status", "regime", "v (m/s)", "error"]
        for col in cols:
            table.add_column(col, no_wrap=col != "error", overflow="ellipsis", max_width=60 if col == "error" else None)
        for _, r in rows.iterrows():
            v = r.get("mean_velocity")
            table.add_row(r["case"], *([str(r["label"])] if labels else []), *(_fmt(r[p]) for p in params),
                          r["status"], str(r.get("regime", "")), "" if v is None or pd.isna(v) else f"{v:.4g}",
                          str(r["error"]))
        console.print(table)
    n = t["status"].value_counts().to_dict()
    console.print(f"{len(t)} cases: {n.get('done', 0)} done ({result.skipped} already finished), "
                  f"{n.get('failed', 0)} failed, {n.get('pending', 0)} not finished -> "
                  f"{result.out / 'sweep.nc'}, {result.out / 'sweep.csv'}", highlight=False)


def _fmt(v: Any) -> str:
    return f"{v:.4g}" if isinstance(v, float) else str(v)


# ---- figures -------------------------------------------------------------------------------------------
STYLE = {"font.size": 9, "axes.labelsize": 9, "legend.fontsize": 7.5, "xtick.direction": "in",
         "ytick.direction": "in", "legend.frameon": False, "figure.dpi": 100}


def plot_velocity_vs_depth(table: pd.DataFrame, series: Sequence[str] = ("contact.restitution", "contact.friction"),
                           *, depth: str = "particles.per_area", velocity: str = "mean_velocity",
                           title: str | None = None, final: str | None = None, low: str | None = None,
                           high: str | None = None) -> Figure:
    """Mean velocity against N/d^2, one line per value of ``series`` (Walton 1993 Fig. 2).

    Rows need ``depth``, ``velocity``, ``regime`` and the ``series`` columns present in the table.
    Steady cases are filled circles joined by lines, with error bars: the 95 % interval of each case
    (columns ``low`` and ``high``) or, for replicas, the spread of their means; accelerating cases are
    up-triangles at their final speed (column ``final``, default ``velocity``), arrested ones down-triangles,
    undecided ones open circles.
    """
    import matplotlib
    from matplotlib.lines import Line2D

    series = [s for s in series if s in table.columns]
    final = final if final is not None and final in table.columns else velocity
    t = table[table[velocity].notna() | table[final].notna()] if velocity in table.columns else table.iloc[0:0]
    with matplotlib.rc_context(STYLE):
        fig = Figure(figsize=(5.2, 3.8), layout="constrained")
        ax = fig.add_subplot()
        groups = t.groupby(series, sort=True) if series else [((), t)]
        for i, (key, g) in enumerate(groups):
            key = key if isinstance(key, tuple) else (key,)
            color = f"C{i % 10}"
            label = ", ".join(f"{_short(s)} = {_fmt(v)}" for s, v in zip(series, key, strict=True)) or "cases"
            st = g[g["regime"] == "steady"]
            steady = st.groupby(depth)[velocity].agg(["mean", "std", "count"])
            if len(steady):
                if low in st.columns and high in st.columns:
                    lo = st.groupby(depth)[low].min()
                    hi = st.groupby(depth)[high].max()
                    yerr = [np.maximum(steady["mean"] - lo, 0.0).fillna(0.0).values,
                            np.maximum(hi - steady["mean"], 0.0).fillna(0.0).values]
                else:
                    yerr = steady["std"].fillna(0.0)
                ax.errorbar(steady.index, steady["mean"], yerr=yerr, fmt="o-", color=color,
                            ms=4, lw=1.2, capsize=2, label=label)
            else:
                ax.plot([], [], "o-", color=color, label=label)
            for regime, marker, fill in (("accelerating", "^", color), ("arrested", "v", color),
                                         ("undecided", "o", "none")):
                r = g[g["regime"] == regime]
                if len(r):
                    ax.plot(r[depth], r[final], marker, ls="none", color=color, mfc=fill, ms=5)
        handles = [Line2D([], [], marker=m, color="0.3", mfc=f, ls="none")
                   for m, f in (("^", "0.3"), ("v", "0.3"), ("o", "none"))]
        leg = ax.legend(loc="best")
        ax.add_artist(leg)
        ax.legend(handles, ["accelerating (final speed)", "arrested", "undecided (final speed)"],
                  loc="lower right")
        ax.set_xlabel(r"spheres per unit area $N/d^2$")
        ax.set_ylabel(r"mean velocity (m s$^{-1}$)")
        ax.set_xscale("log")
        ax.set_xticks(sorted(t[depth].unique()) if len(t) else [])
        ax.set_xticklabels([_fmt(v) for v in (sorted(t[depth].unique()) if len(t) else [])])
        ax.minorticks_off()
        if title:
            ax.set_title(title)
    return fig


def _short(key: str) -> str:
    return {"contact.restitution": "e", "contact.friction": r"$\mu$", "chute.angle": r"$\theta$",
            "particles.per_area": r"$N/d^2$", "contact.k_load": "$K_1$", "init.seed": "seed", "mu": r"$\mu$",
            "angle": r"$\theta$", "N": r"$N/d^2$"}.get(key, key)


def plot_regime_map(table: pd.DataFrame, x: str, y: str, *, title: str | None = None,
                    tan_lines: bool | None = None, tan_angle: float | None = None, logx: bool | None = None) -> Figure:
    """Each case at (x, y) coloured by its regime (several cases at one point: side by side).

    ``tan_lines`` (default: when x is chute.angle and y a friction) draws mu = tan(theta) and 2 tan(theta)
    against x in degrees; ``tan_angle`` (deg; default: the single chute.angle of the table when y is a
    friction) draws the horizontal lines tan and 2 tan of that angle.  ``logx`` defaults to x = N/d^2.
    """
    import matplotlib

    t = table[table[x].notna() & table[y].notna()]
    with matplotlib.rc_context(STYLE):
        fig = Figure(figsize=(4.8, 3.6), layout="constrained")
        ax = fig.add_subplot()
        xs = np.sort(t[x].unique()) if len(t) else np.zeros(0)
        dx = 0.12 * (np.min(np.diff(xs)) if len(xs) > 1 else 1.0)
        for (_, _), g in t.groupby([x, y]):
            n = len(g)
            for k, (_, r) in enumerate(g.iterrows()):
                reg = r["regime"] if r["regime"] in REGIME_COLORS else "undecided"
                ax.scatter(r[x] + (k - (n - 1) / 2) * dx, r[y], color=REGIME_COLORS[reg], s=46,
                           edgecolor="k", linewidth=0.4, zorder=3)
        for reg, c in REGIME_COLORS.items():
            if len(t) and (t["regime"] == reg).any():
                ax.scatter([], [], color=c, edgecolor="k", linewidth=0.4, label=reg)
        if tan_lines is None:
            tan_lines = x == "chute.angle" and "friction" in y
        if tan_angle is None and "friction" in y and "chute.angle" in t.columns and t["chute.angle"].nunique() == 1:
            tan_angle = float(t["chute.angle"].iloc[0])
        if tan_lines and len(xs):
            th = np.linspace(xs.min() - 1, xs.max() + 1, 100)
            ax.plot(th, np.tan(np.radians(th)), "k--", lw=0.8, label=r"$\mu = \tan\theta$")
            ax.plot(th, 2 * np.tan(np.radians(th)), "k:", lw=0.8, label=r"$\mu = 2\tan\theta$")
        elif tan_angle is not None:
            tan = math.tan(math.radians(tan_angle))
            ax.axhline(tan, color="k", ls="--", lw=0.8, label=rf"$\tan {tan_angle:g}°$")
            ax.axhline(2 * tan, color="k", ls=":", lw=0.8, label=rf"$2\tan {tan_angle:g}°$")
        ax.set_xlabel(_label(x))
        ax.set_ylabel(_label(y))
        if logx if logx is not None else x == "particles.per_area":
            ax.set_xscale("log")
        ax.legend(loc="best")
        if title:
            ax.set_title(title)
    return fig


def _label(key: str) -> str:
    names = {"chute.angle": r"inclination $\theta$ (deg)", "contact.friction": r"friction coefficient $\mu$",
             "particles.per_area": r"spheres per unit area $N/d^2$", "contact.restitution": "restitution $e$",
             "contact.k_load": r"$K_1$ (N m$^{-1}$)"}
    short = {"angle": "chute.angle", "mu": "contact.friction", "N": "particles.per_area", "e": "contact.restitution"}
    return names.get(short.get(key, key), key)


@dataclass(frozen=True)
class Profile:
    """A run's profile: heights (m), down-slope velocity (m/s) and solids fraction; averaged or final."""

    z: np.ndarray
    vx: np.ndarray
    phi: np.ndarray
    diameter: float
    averaged: bool
    crystalline: np.ndarray | None = None


def read_profile(case_dir: str | os.PathLike) -> Profile | None:
    """The cumulative (steady-state average; the final instant if the run never became steady) profile
    from a case's ``profiles.nc``; None when absent."""
    from .io.netcdf import read_dataset

    path = Path(case_dir) / "profiles.nc"
    if not path.is_file():
        return None
    ds = read_dataset(path)
    if "velocity" not in ds or "solids_fraction" not in ds:
        return None
    kind = "cumulative" if "kind" in ds.dims and "cumulative" in ds["kind"].values else None

    def pick(da):
        if kind is not None and "kind" in da.dims:
            da = da.sel(kind=kind)
        if "time" in da.dims:
            da = da.isel(time=-1)
        return np.asarray(da.values, dtype=float)

    vx = pick(ds["velocity"].sel(axis="x") if "axis" in ds["velocity"].dims else ds["velocity"])
    cryst = pick(ds["crystalline_fraction"]) if "crystalline_fraction" in ds else None
    steady = ds.attrs.get("steady_from")
    averaged = steady is not None and np.isfinite(float(steady))
    d = float(ds.attrs.get("diameter", 1e-3))
    return Profile(np.asarray(ds["z"].values, dtype=float), vx, pick(ds["solids_fraction"]), d, averaged, cryst)


def read_profile_blocks(case_dir: str | os.PathLike) -> list[Profile]:
    """The profiles of the consecutive blocks of a case's averaging window (``profile_blocks.nc``; empty
    when absent)."""
    from .io.netcdf import read_dataset

    path = Path(case_dir) / "profile_blocks.nc"
    if not path.is_file():
        return []
    ds = read_dataset(path)
    if "velocity" not in ds or "solids_fraction" not in ds or "block" not in ds.dims:
        return []
    d = float(ds.attrs.get("diameter", 1e-3))
    z = np.asarray(ds["z"].values, dtype=float)
    vel = ds["velocity"].sel(axis="x") if "axis" in ds["velocity"].dims else ds["velocity"]
    out = []
    for b in range(ds.sizes["block"]):
        cryst = np.asarray(ds["crystalline_fraction"].isel(block=b).values, dtype=float) \
            if "crystalline_fraction" in ds else None
        out.append(Profile(z, np.asarray(vel.isel(block=b).values, dtype=float),
                           np.asarray(ds["solids_fraction"].isel(block=b).values, dtype=float), d, True, cryst))
    return out


def plot_depth_profiles(case_dirs: Sequence[str | os.PathLike], labels: Sequence[str] | None = None,
                        *, title: str | None = None) -> Figure:
    """Velocity and solids-fraction profiles of a depth series, one row per case (Walton 1993 Fig. 1.1-1.6,
    views a and b); heights in diameters.  Dashed: the final instant of a run that never became steady."""
    import matplotlib

    n = max(1, len(case_dirs))
    labels = list(labels) if labels is not None else [Path(p).name for p in case_dirs]
    with matplotlib.rc_context(STYLE):
        fig = Figure(figsize=(5.0, 1.9 * n + 0.4), layout="constrained")
        axes = fig.subplots(n, 2, squeeze=False)
        for i, d in enumerate(case_dirs):
            ax_v, ax_p = axes[i]
            prof = read_profile(d)
            if prof is None:
                for ax in (ax_v, ax_p):
                    ax.text(0.5, 0.5, "no profile", transform=ax.transAxes, ha="center", color="0.5")
            else:
                top = _profile_top(prof)
                sel = prof.z <= top + prof.diameter
                z = prof.z[sel] / prof.diameter
                ls = "-" if prof.averaged else "--"
                ax_v.plot(prof.vx[sel], z, ls, color="k", lw=1.1)
                ax_p.plot(prof.phi[sel], z, ls, color="k", lw=1.1)
                ax_p.set_xlim(0.0, 0.75)
                for ax in (ax_v, ax_p):
                    ax.set_ylim(0.0, max(z.max(), 1.0))
            ax_v.set_ylabel(f"{labels[i]}\n$z/d$")
            if i == n - 1:
                ax_v.set_xlabel(r"$v_x$ (m s$^{-1}$)")
                ax_p.set_xlabel(r"solids fraction $\phi$")
        axes[0][0].set_title("(a) velocity")
        axes[0][1].set_title("(b) solids fraction")
        if title:
            fig.suptitle(title)
    return fig


def _profile_top(prof: Profile) -> float:
    """Height (m) below which 99.5 % of the solids lie."""
    phi = np.nan_to_num(prof.phi)
    c = np.cumsum(phi)
    if c[-1] <= 0:
        return float(prof.z[-1])
    return float(prof.z[min(len(c) - 1, int(np.searchsorted(c, 0.995 * c[-1])))])


def save(fig: Figure, path: str | os.PathLike, dpi: int = 150) -> Path:
    """Save a figure through the Agg canvas (no pyplot)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)
    return path


def write_figures(table: pd.DataFrame, out: str | os.PathLike, parameters: Sequence[str]) -> list[Path]:
    """The sweep's figures, where its parameters allow: velocity vs depth (per e, mu), a regime map, the
    profiles of a depth series.  Written to ``OUT/figures/``."""
    out = Path(out)
    figdir = out / "figures"
    params = [p for p in parameters if p in table.columns and table[p].nunique() > 1]
    done = table[table["status"] == "done"]
    written: list[Path] = []
    if not len(done) or not params:
        return written
    depth = "particles.per_area"
    others = [p for p in params if p not in (depth, "init.seed")]
    if depth in params:
        written.append(save(plot_velocity_vs_depth(done, others), figdir / "velocity_vs_depth.png"))
        # profiles: the first series with the most depths (first seed)
        t = done
        if "init.seed" in params:
            t = t[t["init.seed"] == t["init.seed"].min()]
        groups = list(t.groupby(others, sort=False)) if others else [((), t)]
        _, g = max(groups, key=lambda kg: kg[1][depth].nunique())
        g = g.sort_values(depth).drop_duplicates(depth)
        written.append(save(plot_depth_profiles([out / d for d in g["dir"]],
                                                [f"$N/d^2$ = {v:g}" for v in g[depth]]),
                            figdir / "depth_profiles.png"))
    prefer_y = [p for p in ("contact.friction", "contact.restitution") if p in params] + params
    y = prefer_y[0]
    rest = [p for p in ("chute.angle", depth) if p in params and p != y] + [p for p in params if p != y]
    x = rest[0] if rest else None
    if x is not None:
        written.append(save(plot_regime_map(done, x, y), figdir / "regime_map.png"))
    return written


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print("usage: python -m chuteflow.sweep CASE_DIR", file=sys.stderr)
        sys.exit(2)
    sys.exit(case_main(sys.argv[1]))
