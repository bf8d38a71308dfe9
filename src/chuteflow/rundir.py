"""The run directory: what makes a folder a run, what ``--overwrite`` may remove, one writer at a time.

A run directory holds ``manifest.json`` (written before anything else of the run): the folder is a run only
when its manifest says so.  ``--overwrite`` removes only what chuteflow writes there: the files of
:data:`RUN_FILES` and, in ``snapshots/``, the files named as chuteflow names its snapshots
(:data:`SNAPSHOT_NAMES`); anything else (a user's notes, a file in ``snapshots/``) is left alone.  A folder
that holds files of a run's names but no manifest is refused, with or without ``--overwrite``: chuteflow did
not write them, so they are not its to replace.

One process at a time writes a run directory: :func:`lock` holds an exclusive ``flock`` on
``.chuteflow.lock`` for the whole run, with the writer's PID inside so that a second one is told who holds it.
The kernel releases the lock of a process that dies, so a lock left by a killed run is taken over (with a
notice naming the dead process).
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from pathlib import Path

from .errors import ChuteflowError
from .io.atomic import existing_folder, write_error, write_text

MANIFEST = "manifest.json"
LOCK = ".chuteflow.lock"
LOG = "log.txt"
CHECKPOINT = "checkpoint.h5"
SNAPSHOT_DIR = "snapshots"
#: what a run writes into its directory besides its snapshots (``--overwrite`` removes exactly these)
RUN_FILES = (MANIFEST, "config.toml", "summary.json", CHECKPOINT, "timeseries.nc", "profiles.nc",
             "profile_blocks.nc", "particles.pvd", "fig1.png", "timeseries.png", LOG)
#: the names of chuteflow's snapshot files in ``snapshots/`` (:mod:`chuteflow.io.snapshots`)
SNAPSHOT_NAMES = re.compile(r"(dump|contacts)\.\d{10}\.lammpstrj|particles\.\d{10}\.vtu")
#: a temporary file left by a write that was cut short (:mod:`chuteflow.io.atomic`: ``.<name>.<random>.tmp``)
TEMPORARY = re.compile(r"\..+\.tmp")


def check_out(out: str | os.PathLike) -> Path:
    """``--out`` as a path, refused in one line when empty (it would write into the current folder) or when it
    names a file."""
    if str(out).strip() == "":
        raise ChuteflowError("--out '': an empty path would write the run into the current folder; name a "
                             "directory (e.g. --out out/run1, or --out . to mean this folder)")
    p = Path(out)
    if p.exists() and not p.is_dir():
        raise ChuteflowError(f"--out {str(p)!r} is a file, not a directory")
    check_writable(p)
    return p


def check_writable(out: Path) -> None:
    """Refuse early (before a slow set-up) an ``out`` whose nearest existing folder cannot be written; the
    real test is :func:`prepare`'s."""
    p = existing_folder(out)
    if not os.access(p, os.W_OK | os.X_OK):
        import errno

        reason = os.strerror(errno.EROFS if _read_only(p) else errno.EACCES)
        raise ChuteflowError(f"--out {str(out)!r}: cannot write there ({reason})")


def _read_only(p: Path) -> bool:
    try:
        return bool(os.statvfs(p).f_flag & os.ST_RDONLY)
    except (OSError, AttributeError):
        return False


def is_run(out: Path) -> bool:
    """Whether ``out`` holds a run by its manifest."""
    try:
        data = json.loads((Path(out) / MANIFEST).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(data, dict) and data.get("format") == "chuteflow-run"


def own_files(out: Path) -> list[Path]:
    """The files of the run in ``out`` that chuteflow wrote: :data:`RUN_FILES`, its snapshots, and
    temporary files left by an interrupted write."""
    out = Path(out)
    found = [out / n for n in RUN_FILES if (out / n).is_file()]
    snaps = out / SNAPSHOT_DIR
    for folder, pattern in ((snaps, SNAPSHOT_NAMES), (out, TEMPORARY), (snaps, TEMPORARY)):
        if folder.is_dir():
            found += sorted(p for p in folder.iterdir() if p.is_file() and pattern.fullmatch(p.name))
    return found


def existing_run(out: str | os.PathLike, overwrite: bool = False) -> list[Path]:
    """The files of a run already in ``out`` (its :func:`own_files`), refused unless ``overwrite``; a folder
    holding files of a run's names without a manifest is refused either way."""
    out = check_out(out)
    if not out.is_dir():
        return []
    if not is_run(out):
        foreign = [n for n in (*RUN_FILES, SNAPSHOT_DIR) if (out / n).exists()]
        if foreign:
            raise ChuteflowError(
                f"--out {str(out)!r} holds {', '.join(foreign[:4])}{', ...' if len(foreign) > 4 else ''} but no "
                f"{MANIFEST}: no chuteflow run recorded these files as its own, so they are not replaced; choose "
                "another --out or move them (a run of an older chuteflow with a checkpoint.h5 continues with "
                f"`chuteflow resume {out}`)")
        return []
    files = own_files(out)
    if files and not overwrite:
        names = [str(p.relative_to(out)) for p in files if p.name != MANIFEST]
        raise ChuteflowError(f"--out {str(out)!r} holds a run already ({', '.join(names[:4])}"
                             f"{', ...' if len(names) > 4 else ''}): continue it with `chuteflow resume {out}`, "
                             "choose another --out, or give --overwrite to replace it")
    return files


def _probe(out: Path) -> None:
    """Refuse, in one line, a directory this process cannot create or write into."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=".chuteflow-probe.", dir=out)
        os.close(fd)
        os.unlink(name)
    except OSError as exc:
        raise ChuteflowError(f"--out {str(out)!r}: cannot write there ({exc.strerror or exc})") from None


def prepare(out: str | os.PathLike, overwrite: bool = False) -> Path:
    """The run directory ``out``, created and writable, with its manifest; a run already there is refused
    (:func:`existing_run`) unless ``overwrite``, which first removes that run's own files (and
    ``snapshots/`` if nothing else is left in it)."""
    old = existing_run(out, overwrite)  # which checks ``out`` (check_out)
    out = Path(out)
    _probe(out)
    try:
        for p in old:
            p.unlink(missing_ok=True)
        snaps = out / SNAPSHOT_DIR
        if old and snaps.is_dir() and not any(snaps.iterdir()):
            snaps.rmdir()
    except OSError as exc:
        raise ChuteflowError(f"--out {str(out)!r}: cannot remove the old run's files ({exc.strerror})") from None
    write_manifest(out)
    return out


def write_manifest(out: Path) -> None:
    """Mark ``out`` as a run directory (kept if there is one)."""
    if is_run(out):
        return
    data = {"format": "chuteflow-run", "version": 1, "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "files": list(RUN_FILES), "snapshots": f"{SNAPSHOT_DIR}/{SNAPSHOT_NAMES.pattern}",
            "note": "chuteflow --overwrite removes only these files of this directory"}
    write_text(out / MANIFEST, json.dumps(data, indent=2) + "\n")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@contextlib.contextmanager
def lock(out: Path, notice: Callable[[str], None] | None = None) -> Iterator[None]:
    """Hold the run directory ``out`` for this process (see the module docstring); a second writer gets a
    one-line error naming the holder's PID."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no lock
        yield
        return
    out = Path(out)
    path = out / LOCK
    try:
        out.mkdir(parents=True, exist_ok=True)
        fh = open(path, "a+", encoding="utf-8")
    except OSError as exc:
        raise ChuteflowError(f"--out {str(out)!r}: cannot write there ({exc.strerror or exc})") from None
    with fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            fh.seek(0)
            holder = fh.read().strip() or "another process"
            raise ChuteflowError(f"run directory {str(out)!r} is in use by {holder}: one process at a time "
                                 "writes a run; wait for it to end, or stop it (SIGTERM or Ctrl-C writes a "
                                 "checkpoint)") from None
        fh.seek(0)
        old = fh.read().strip()
        m = re.match(r"process (\d+)", old)
        if m and int(m.group(1)) != os.getpid() and notice is not None:
            state = "no longer running" if not _alive(int(m.group(1))) else "running but not holding it"
            notice(f"took over the lock of {str(out)!r} left by process {m.group(1)} ({state})")
        try:
            fh.seek(0)
            fh.truncate()
            fh.write(f"process {os.getpid()} ({' '.join(Path(sys.argv[0]).name.split()[:1] + sys.argv[1:2])}, "
                     f"since {time.strftime('%Y-%m-%d %H:%M:%S')})\n")
            fh.flush()
        except OSError as exc:
            fcntl.flock(fh, fcntl.LOCK_UN)
            raise write_error(path, exc) from None
        try:
            yield
        finally:
            # emptied, not removed: a process that opened the file just before an unlink could lock the old
            # inode while a third locks a new one
            with contextlib.suppress(OSError):
                fh.seek(0)
                fh.truncate()
                fh.flush()
            fcntl.flock(fh, fcntl.LOCK_UN)
