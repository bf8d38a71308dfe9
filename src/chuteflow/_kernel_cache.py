"""Where numba keeps chuteflow's compiled kernels.

numba's disk cache keys a kernel on its own source file only: a force kernel that inlines a contact law from
another file would be loaded stale after that law is edited, and silently run the old physics.  chuteflow
therefore keeps its kernels in a folder named by a hash of all of its source files
(``$XDG_CACHE_HOME/chuteflow/numba-<hash>``, default ``~/.cache``), so any edit recompiles everything once.
A ``NUMBA_CACHE_DIR`` set by the user is left alone (and is then the user's to clear after edits).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba


def source_hash() -> str:
    """A short hash of every ``.py`` file of the package (names and contents)."""
    root = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def configure() -> None:
    """Point numba's cache at the folder of this version of the sources (before any kernel is defined)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "chuteflow"
    numba.config.CACHE_DIR = str(base / f"numba-{source_hash()}")
