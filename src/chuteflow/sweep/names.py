"""The files of a sweep's case directory, and what the summary holds besides metrics."""

from __future__ import annotations

from pathlib import Path

SUMMARY = "summary.json"
ERROR = "error.txt"
CASE = "case.json"
LOG = "process.log"
RUN = "run.json"
CHECKPOINT = "checkpoint.h5"
#: summary entries that are not metrics (kept out of the table)
NOT_METRICS = ("config", "provenance", "evidence")


def read_error(d: Path) -> str | None:
    """The first line of a case directory's error.txt, or None."""
    try:
        text = (d / ERROR).read_text().strip()
    except OSError:
        return None
    return text.splitlines()[0] if text else None
