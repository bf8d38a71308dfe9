"""``chuteflow verify``: every contact law checked against closed-form results through the real engine.

Each check drives the same compiled kernels, neighbour list and leap-frog integrator a chute run uses
(``Simulation.from_arrays`` + ``run``, or the per-contact kernel ``engine(model).contact`` for a contact
driven in tangential displacement) and compares one measured quantity with its closed form
(:mod:`.closed_forms`): Walton (1993) sections 2.1-2.2 and the single-contact benchmarks of Chung & Ooi
(2011, Granular Matter 13:643).  Groups:

* ``normal`` (:mod:`.normal`): head-on walton-braun and linear impacts, sphere-sphere and sphere-plane;
* ``tangential`` (:mod:`.tangential`): the walton law, Eq. (1), at constant normal force;
* ``rigid`` (:mod:`.rigid`): a sphere rolling or sliding on the incline, oblique impacts on the plane.

``run_all()`` returns a :class:`Report`; :mod:`.report` prints it, writes JSON and figures.  A new contact law
comes with its rows here.
"""

from __future__ import annotations

from collections.abc import Callable

from . import normal, rigid, tangential
from .core import Check, Report, single_thread

GROUPS = ("normal", "tangential", "rigid")

__all__ = ["GROUPS", "Check", "Report", "run_all"]


def run_all(groups: tuple[str, ...] | list[str] | None = None, progress: Callable[[str], None] | None = None) -> Report:
    """Run the checks of ``groups`` (all by default) and return the report."""
    groups = tuple(GROUPS if groups is None else groups)
    unknown = [g for g in groups if g not in GROUPS]
    if unknown:
        raise ValueError(f"unknown verify group(s) {unknown}; choose from {GROUPS}")
    report = Report()
    with single_thread():
        for g in groups:
            if progress is not None:
                progress(g)
            if g == "normal":
                rows = normal.checks()
            elif g == "tangential":
                rows = tangential.checks(report.curves)
            else:
                rows = rigid.checks(report.curves)
            for c in rows:
                c.suite = g
            report.extend(rows)
    return report
