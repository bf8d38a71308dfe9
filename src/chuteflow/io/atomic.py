"""One way to write a file so that a reader never sees half of it and a crash or a full disk leaves the old one
intact.

The data goes to a temporary file in the same folder, which is renamed over the target once complete.  The
temporary file is made by :func:`tempfile.mkstemp` (mode 0600); it gets the mode an ordinary ``open`` would
give (0666 less the umask) before the rename, so collaborators read data files as they read figures.

Every writer of chuteflow ends here: libraries (h5py, h5netcdf, matplotlib) build their file in memory and
hand the bytes to :func:`write_bytes`, so no C library ever meets a full disk (HDF5 crashes on one) and every
failure to write, whatever its cause, reaches the user as one :class:`~chuteflow.errors.ChuteflowError` that
names the file and the reason: :class:`~chuteflow.errors.DiskFull`, with the free space left, where the disk
or the quota is full.  The temporary file is always removed.
"""

from __future__ import annotations

import errno
import io
import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from ..errors import ChuteflowError, DiskFull

#: the errors that mean "no room": the filesystem is full, or the user's quota on it is
_FULL = {errno.ENOSPC: "disk full", errno.EDQUOT: "disk full (quota exceeded)"}


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def human_bytes(n: float) -> str:
    """``n`` bytes in SI units with one decimal (``'12.0 kB'``, ``'3.4 GB'``); plain bytes below 1 kB."""
    if n < 1000:
        return f"{int(n)} B"
    for unit in ("kB", "MB", "GB", "TB", "PB"):
        n /= 1000.0
        if n < 1000 or unit == "PB":
            break
    return f"{n:.1f} {unit}"


def existing_folder(folder: str | os.PathLike) -> Path:
    """``folder``, or the nearest folder above it that exists (absolute): where a folder still to be made would
    be written."""
    folder = Path(folder).absolute()
    while not folder.is_dir() and folder != folder.parent:
        folder = folder.parent
    return folder


def _mount_point(folder: Path) -> Path:
    """The mount point of the filesystem holding ``folder``: where the user looks for the space."""
    folder = folder.resolve()
    while not os.path.ismount(folder) and folder != folder.parent:
        folder = folder.parent
    return folder


def _free_space(path: Path) -> tuple[int | None, str]:
    """(free bytes or None, ``'12.0 kB free on /mnt/x'``) for the filesystem ``path`` is written to."""
    folder = existing_folder(path.absolute().parent)  # its own folder may be what failed to be made
    try:
        free = shutil.disk_usage(folder).free
    except OSError:
        return None, f"free space on {folder} unknown"
    return free, f"{human_bytes(free)} free on {_mount_point(folder)}"


def write_error(path: str | os.PathLike, exc: OSError, tmp: Path | None = None) -> ChuteflowError:
    """The one-line error for an ``exc`` raised while writing ``path`` (through the temporary file ``tmp``):
    :class:`DiskFull` (with the free space) for a full disk or quota, else a :class:`ChuteflowError` with the
    system's reason.

    Called after the temporary file is gone, so what it says of the previous version is what is on disk.
    """
    path = Path(path)
    previous = f"the previous {path.name} is intact" if path.is_file() else f"no {path.name} was written"
    if exc.errno in _FULL:
        free, where = _free_space(path)
        return DiskFull(f"{_FULL[exc.errno]} writing {str(path)!r} ({where}); {previous}", path=path, free=free)
    reason = exc.strerror or str(exc) or type(exc).__name__
    if exc.filename not in (None, ""):
        # a library may fail on another file than the one being written (a font, a folder): name that one
        other = Path(os.fsdecode(exc.filename))
        if other.absolute() not in {path.absolute(), tmp.absolute() if tmp else None}:
            reason += f" ({str(other)!r})"
    return ChuteflowError(f"cannot write {str(path)!r}: {reason}; {previous}")


def _remove(tmp: Path) -> None:
    """Remove the temporary file; a failure here must not hide the error that brought us here."""
    try:
        tmp.unlink(missing_ok=True)
    except OSError:
        pass


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path``, on error it is removed.

    An :class:`OSError` on the way (making the folder or the temporary file, the caller's writing of it,
    the rename) becomes the one-line :func:`write_error`; the previous ``path`` is left as it was.
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix="." + path.name + ".", suffix=".tmp", dir=path.parent)
        os.close(fd)
    except OSError as exc:
        raise write_error(path, exc) from exc
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except OSError as exc:
        _remove(tmp)
        raise write_error(path, exc, tmp) from exc
    except BaseException:
        _remove(tmp)
        raise


def _write(fh: io.RawIOBase, data: memoryview) -> None:
    """Write all of ``data`` to the unbuffered ``fh`` (a raw write may take only part of it)."""
    while data:
        n = fh.write(data)
        data = data[n:]


def write_bytes(path: str | os.PathLike, data: bytes | bytearray | memoryview, fsync: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically; ``fsync`` forces it to the device before the rename, so that
    even a power cut leaves the old file or the whole new one (for the files a run resumes from).

    Raises :class:`~chuteflow.errors.DiskFull` or :class:`~chuteflow.errors.ChuteflowError` (see
    :func:`write_error`) if it cannot; the previous ``path`` is then intact and no temporary file is left.
    """
    with memoryview(data) as view, view.cast("B") as octets, atomic_path(path) as tmp, \
            open(tmp, "wb", buffering=0) as fh:
        _write(fh, octets)
        if fsync:
            os.fsync(fh.fileno())
    return Path(path)


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return write_bytes(path, text.encode("utf-8"))


def write_buffer(path: str | os.PathLike, buffer: io.BytesIO, fsync: bool = False) -> Path:
    """Write what a library built in the in-memory ``buffer`` to ``path`` (:func:`write_bytes`, no copy)."""
    with buffer.getbuffer() as view:
        return write_bytes(path, view, fsync=fsync)


def write_figure(fig: Any, path: str | os.PathLike, **savefig: Any) -> Path:
    """Save the matplotlib figure ``fig`` to ``path`` atomically: rendered in memory by ``fig.savefig`` (the
    format from ``path``'s suffix unless ``format`` is given; ``dpi``, ``bbox_inches``, ... passed on), then
    :func:`write_bytes`."""
    path = Path(path)
    fmt = savefig.pop("format", None) or path.suffix.lstrip(".").lower() or None
    buffer = io.BytesIO()
    fig.savefig(buffer, format=fmt, **savefig)
    return write_buffer(path, buffer)


def append_text(path: str | os.PathLike, text: str) -> None:
    """Append ``text`` (UTF-8) to ``path`` (a log): a failed write (a full disk) is the one-line error of
    :func:`write_error`, which then speaks of the earlier lines as the previous file."""
    try:
        with open(path, "a", encoding="utf-8") as fh:
            fh.write(text)
    except OSError as exc:
        raise write_error(path, exc) from None
