"""Result records of ``chuteflow verify``: one :class:`Check` per compared quantity, a :class:`Report`."""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import numba


@dataclass
class Check:
    """One engine result compared with its closed form.

    ``error = |measured - expected| / scale`` (``scale`` defaults to ``|expected|``, i.e. a relative error);
    the check passes when ``error <= tolerance``.  An ``info`` row reports a measured value (and its error,
    where it has an expected value) without a pass/fail verdict.  ``cases`` holds every individual run
    behind a row that summarises several (the row shows the worst case); each case is a dict with at least
    ``expected``, ``measured`` and ``error``.
    """

    group: str  # heading the row is listed under, e.g. "normal: walton-braun sphere-sphere"
    name: str
    expected: float
    measured: float
    tolerance: float
    unit: str = ""
    scale: float | None = None
    reference: str = ""
    info: bool = False
    note: str = ""
    cases: list[dict[str, Any]] = field(default_factory=list)
    suite: str = ""  # the run_all group that produced it: "normal", "tangential" or "rigid"

    @property
    def error(self) -> float:
        if not (math.isfinite(self.expected) and math.isfinite(self.measured)):
            return math.nan if self.info else math.inf
        s = abs(self.expected) if self.scale is None else self.scale
        diff = abs(self.measured - self.expected)
        if s == 0.0:
            return 0.0 if diff == 0.0 else math.inf
        return diff / s

    @property
    def passed(self) -> bool:
        return self.info or self.error <= self.tolerance

    @property
    def status(self) -> str:
        return "info" if self.info else ("pass" if self.passed else "FAIL")

    def to_dict(self) -> dict[str, Any]:
        return {
            "suite": self.suite,
            "group": self.group,
            "name": self.name,
            "expected": _num(self.expected),
            "measured": _num(self.measured),
            "error": _num(self.error),
            "tolerance": _num(self.tolerance),
            "unit": self.unit,
            "status": self.status,
            "reference": self.reference,
            "note": self.note,
            "cases": [{k: _num(v) if isinstance(v, float) else v for k, v in c.items()} for c in self.cases],
        }


def _num(x: float) -> float | None:
    """JSON has no NaN/inf: write them as null."""
    return float(x) if x is not None and math.isfinite(x) else None


def worst_case(
    group: str,
    name: str,
    cases: list[dict[str, Any]],
    tolerance: float,
    unit: str = "",
    reference: str = "",
    note: str = "",
) -> Check:
    """One row for several runs of the same comparison: the case with the largest error is shown.

    Each case needs ``expected`` and ``measured``, optionally ``scale``; its ``error`` is filled in.
    """
    worst = None
    for c in cases:
        chk = Check(group, name, c["expected"], c["measured"], tolerance, scale=c.get("scale"))
        c["error"] = chk.error
        if worst is None or not (c["error"] <= worst["error"]):
            worst = c
    assert worst is not None
    return Check(
        group,
        name,
        worst["expected"],
        worst["measured"],
        tolerance,
        unit=unit,
        scale=worst.get("scale"),
        reference=reference,
        note=note,
        cases=cases,
    )


@dataclass
class Report:
    """All checks of one ``chuteflow verify`` run, and the curves behind the force-displacement plots."""

    checks: list[Check] = field(default_factory=list)
    curves: dict[str, dict[str, Any]] = field(default_factory=dict)

    @property
    def failed(self) -> list[Check]:
        return [c for c in self.checks if not c.passed]

    @property
    def passed(self) -> bool:
        return not self.failed

    def extend(self, checks: list[Check]) -> None:
        self.checks.extend(checks)


@contextmanager
def single_thread() -> Iterator[None]:
    """Run the one- and two-sphere checks on one numba thread, then restore the caller's thread count.

    A parallel kernel over one or two spheres only pays thread start-up costs; the result does not depend
    on the thread count (``Simulation`` is deterministic), only the wall time does.
    """
    before = numba.get_num_threads()
    try:
        yield
    finally:
        numba.set_num_threads(before)
