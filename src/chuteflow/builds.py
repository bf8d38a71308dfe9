"""Builds of a numba kernel: a copy compiled with other options or other globals.

numba's disk cache keys a kernel on its module and qualified name, so each build is a copy of the kernel's
Python function under a name of its own.  The arithmetic is the kernel's code, so a build gives the kernel's
bits (benchmarks/bits.py checks the engine's builds).  Used by :mod:`chuteflow.engine` (a build per law set,
serial or parallel, with or without side walls) and :mod:`chuteflow.neighbors` (the serial neighbour scans).
"""

from __future__ import annotations

import types

import numba
from numba import njit

#: the builds made so far, by name
_BUILT: dict[str, object] = {}


def variant(kernel, name: str, options: dict | None = None, **globals_):
    """A copy of the numba kernel ``kernel`` named ``name``, with ``globals_`` replacing module globals it reads
    (its callees, a constant such as ``forces.BLOCK``) and ``options`` replacing its compile options
    (``parallel``, ``_nrt``)."""
    f = kernel.py_func
    g = dict(f.__globals__)
    g.update(globals_)
    copy = types.FunctionType(f.__code__, g, name, f.__defaults__, f.__closure__)
    copy.__qualname__ = name
    copy.__module__ = f.__module__
    copy.__doc__ = f.__doc__
    # the kernel's own options (``cache`` is not one of them: njit turns caching on apart, so it is set here)
    opts = {k: v for k, v in kernel.targetoptions.items() if k in ("parallel", "fastmath", "error_model",
                                                                    "boundscheck")}
    opts.update(options or {})
    return njit(cache=True, **opts)(copy)


def build(kernel, name: str, options: dict | None = None, **globals_):
    """:func:`variant`, made once per name in a process (a name is one build: numba's disk cache keys it so)."""
    if name not in _BUILT:
        _BUILT[name] = variant(kernel, name, options, **globals_)
    return _BUILT[name]


def threaded(kernel):
    """A parallel kernel as a run on numba's current thread count uses it: itself on more than one thread,
    else its serial build (no parfor: compiled in a fraction of the time and memory; the same results, its
    iterations being independent)."""
    if numba.get_num_threads() > 1:
        return kernel
    return build(kernel, f"{kernel.py_func.__qualname__}__serial", {"parallel": False})
