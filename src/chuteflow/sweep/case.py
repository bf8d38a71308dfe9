"""One case of a sweep, in its own process: the Dask task that starts it, and the process's body."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..config import Config
from ..errors import ChuteflowError
from ..io.atomic import write_text
from .names import CASE, CHECKPOINT, ERROR, LOG, RUN, SUMMARY, read_error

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
        result.update(status="failed", error=read_error(d) or f"the case process exited with status {rc} "
                      f"(see {d / LOG})")
        if not (d / ERROR).is_file():
            write_text(d / ERROR, result["error"] + "\n")
    write_text(d / RUN, json.dumps({**result, "exit_status": rc, "numba_threads": n, "host": worker_facts()["host"]},
                                    indent=2))
    return result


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
    _die_with_parent()
    return _run_one(Path(case_dir))


def ensemble_main(case_dirs: list[str]) -> int:
    """Body of an ensemble process (``python -m chuteflow.sweep --ensemble DIR...``, issue 15): every case of
    ``case_dirs`` in a thread of its own, each as :func:`case_main` runs it (resuming its checkpoint, writing
    its files), their GPU steps batched by one :class:`chuteflow.gpu.ensemble.Coordinator`, so the device
    steps all running cases in the same launches.  SIGINT/SIGTERM stop every case at its next chunk's end
    (each writes its checkpoint).  Exit status: 0 when every case finished, else the largest case status."""
    from ..gpu.ensemble import Coordinator, member_of
    from ..runner import request_stop

    _die_with_parent()
    status: dict[str, int] = {}
    coordinator = Coordinator()

    def body(d: str) -> None:
        member_of(coordinator)
        try:
            status[d] = _run_one(Path(d))
        except BaseException:  # pragma: no cover - _run_one catches what a case can raise
            status[d] = 1
            raise
        finally:
            coordinator.leave()

    old = {sig: signal.signal(sig, lambda signum, frame: request_stop(signum)) for sig in
           (signal.SIGINT, signal.SIGTERM)}
    try:
        threads = []
        for d in case_dirs:
            coordinator.join()
            threads.append(threading.Thread(target=body, args=(str(d),), name=f"case {Path(d).name}"))
        for t in threads:
            t.start()
        for t in threads:
            while t.is_alive():  # a timed join, so that the main thread still takes signals
                t.join(0.5)
    finally:
        coordinator.close()
        for sig, h in old.items():
            signal.signal(sig, h)
    print(f"ensemble: {len(case_dirs)} cases, {coordinator.batches} batches of up to {coordinator.largest} "
          f"simulations on {coordinator.device or 'the device'}", flush=True)
    return max(status.values(), default=0)


def _run_one(d: Path) -> int:
    from ..rundir import write_manifest
    from ..runner import Interrupted, resume_case, run_case

    with _locked(d):  # a case process left over from a killed sweep finishes its checkpoint first
        if (d / SUMMARY).is_file():
            return 0
        (d / ERROR).unlink(missing_ok=True)
        try:
            cfg = Config.from_dict(json.loads((d / CASE).read_text())["config"])
            summary = None
            if (d / CHECKPOINT).is_file():
                # the case's own run.duration: a checkpoint of a shorter run of the same case (a study's
                # continued realisation, reproduce.common.continuations) goes on to it
                longer = [f"run.duration={cfg.run.duration!r}"] if cfg.run.steps is None and \
                    cfg.run.duration is not None else None
                try:
                    summary = resume_case(d, longer, quiet=True)
                except Interrupted:
                    raise
                except Exception as exc:
                    print(f"cannot resume ({exc}); starting again", flush=True)
            if summary is None:
                write_manifest(d)  # the sweep owns its case directories: what a run wrote there is a run's
                run_case(cfg, d, quiet=True, overwrite=True)
        except Interrupted as exc:
            print(exc, flush=True)
            return 128 + exc.signum
        except ChuteflowError as exc:
            write_text(d / ERROR, f"{exc}\n")
            return 1
        except Exception as exc:
            import traceback

            traceback.print_exc()
            write_text(d / ERROR, f"{type(exc).__name__}: {exc}".splitlines()[0] + "\n")
            return 1
    return 0
