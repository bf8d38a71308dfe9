"""Where numba keeps chuteflow's compiled kernels.

numba's disk cache keys a kernel on its own source file only: a force kernel that inlines a contact law from
another file would be loaded stale after that law is edited, and silently run the old physics.  chuteflow
therefore keeps its kernels in a folder named by a hash of the sources they are built from
(``$XDG_CACHE_HOME/chuteflow/numba-<hash>``, default ``~/.cache``): every module that defines a kernel (a
``@njit``, ``@numba.jit``, ``@cuda.jit``, ``@vectorize`` ... decorator) and every package module those import,
transitively (a kernel can only inline code or freeze a global from a module its own imports).  Editing a plot
label, the CLI or a report keeps the compiled kernels; editing a law, a kernel or anything they import
recompiles.  A ``NUMBA_CACHE_DIR`` set by the user is left alone (and is then the user's to clear after edits).
"""

from __future__ import annotations

import ast
import contextlib
import hashlib
import os
import re
import time
from collections.abc import Iterator
from pathlib import Path

import numba

#: a decorator that compiles a kernel: njit, jit, vectorize, guvectorize, stencil, cfunc, cuda.jit
KERNEL = re.compile(r"^\s*@\s*(?:numba\.|cuda\.|nb\.)*(?:njit|jit|vectorize|guvectorize|stencil|cfunc)\b", re.M)


def _module_path(root: Path, name: str) -> Path | None:
    """The file of the package module ``name`` (dotted, relative to the package), if any."""
    base = root.joinpath(*name.split(".")) if name else root
    for p in (base.with_suffix(".py"), base / "__init__.py"):
        if p.is_file():
            return p
    return None


def _imports(root: Path, path: Path) -> set[Path]:
    """The package's own modules that ``path`` imports (relative or ``chuteflow.`` imports, anywhere in it)."""
    here = path.parent.relative_to(root).parts
    out: set[Path] = set()
    try:
        tree = ast.parse(path.read_text(encoding="utf-8"))
    except (SyntaxError, UnicodeDecodeError):
        return out
    for node in ast.walk(tree):
        names: list[str] = []
        if isinstance(node, ast.ImportFrom):
            if node.level:
                parts = list(here)[:len(here) - (node.level - 1)] if node.level > 1 else list(here)
                mod = ".".join(parts + ([node.module] if node.module else []))
            elif node.module and node.module.split(".")[0] == root.name:
                mod = ".".join(node.module.split(".")[1:])
            else:
                continue
            names = [mod] + [f"{mod}.{a.name}" if mod else a.name for a in node.names]
        elif isinstance(node, ast.Import):
            names = [".".join(a.name.split(".")[1:]) for a in node.names if a.name.split(".")[0] == root.name]
        # the modules named (a package named itself is its __init__); not the __init__ of every package on the
        # way, which runs on import but holds nothing a kernel reads unless imported by name (then it is named
        # here): following them made the statistics of measure/ part of every kernel's key
        for name in names:
            p = _module_path(root, name)
            if p is not None:
                out.add(p)
    return out


def kernel_sources(root: Path | None = None) -> list[Path]:
    """The files the kernels are built from: the modules that define one, and the package modules they import
    (transitively), sorted."""
    root = Path(__file__).resolve().parent if root is None else Path(root)
    todo = [p for p in sorted(root.rglob("*.py")) if KERNEL.search(p.read_text(encoding="utf-8", errors="replace"))]
    seen: set[Path] = set()
    while todo:
        p = todo.pop()
        if p in seen:
            continue
        seen.add(p)
        todo.extend(_imports(root, p) - seen)
    return sorted(seen)


def source_hash(root: Path | None = None) -> str:
    """A short hash of the kernels' sources (:func:`kernel_sources`: names and contents)."""
    root = Path(__file__).resolve().parent if root is None else Path(root)
    h = hashlib.sha256()
    for path in kernel_sources(root):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def configure() -> None:
    """Point numba's cache at the folder of this version of the sources (before any kernel is defined)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "chuteflow"
    numba.config.CACHE_DIR = str(base / f"numba-{source_hash()}")


class _CompileLog:
    """A numba event listener that reports each top-level kernel compile (numba fires the event only on a
    cache miss: a warm start says nothing)."""

    def __init__(self, say):
        from numba.core import event

        class Listener(event.Listener):
            def on_start(inner, ev) -> None:
                self.depth += 1
                if self.depth == 1:
                    self.t0 = time.perf_counter()
                    self.count += 1
                    self.say(f"compiling kernel {self.count}: {_name(ev)} (once per install or kernel edit; "
                             f"{self.t0 - self.start:.0f} s since the start)")

            def on_end(inner, ev) -> None:
                if self.depth == 1:
                    self.say(f"  {_name(ev)} compiled in {time.perf_counter() - self.t0:.1f} s")
                self.depth -= 1

        self.say, self.depth, self.count, self.t0 = say, 0, 0, 0.0
        self.start = time.perf_counter()
        self.listener = Listener()


def _name(ev) -> str:
    d = ev.data.get("dispatcher") if isinstance(ev.data, dict) else None
    f = getattr(d, "py_func", None)
    return f"{f.__module__.removeprefix('chuteflow.')}.{f.__qualname__}" if f is not None else "a kernel"


@contextlib.contextmanager
def compile_log(say) -> Iterator[None]:
    """Within the block, ``say(line)`` at the start and the end of every top-level kernel compile."""
    from numba.core import event

    log = _CompileLog(say)
    with event.install_listener("numba:compile", log.listener):
        yield
