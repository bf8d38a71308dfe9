"""``docs/studies/state.sh``: a study's resumable state carried through the repository and back."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "docs" / "studies" / "state.sh"

#: what a resume reads (kept), and what is output or a stale lock (left behind)
KEPT = ["sweep.json", "cases/a/case.json", "cases/a/config.toml", "cases/a/summary.json", "cases/a/checkpoint.h5",
        "cases/a/timeseries.nc", "cases/a/profiles.nc", "cases/a/profile_blocks.nc", "cases/a/log.txt",
        "cases/b/case.json", "cases/b/checkpoint.h5"]
LEFT = ["cases/a/.chuteflow.lock", "cases/a/.lock", "cases/a/snapshots/dump.0000000000.lammpstrj",
        "cases/a/snapshots/summary.json", "cases/a/process.log", "cases/b/checkpoint.h5.tmp",
        "cases/c/checkpoint.h5", "cases/c/timeseries.nc", "cases/h/checkpoint.h5", "cases/h/timeseries.nc"]
#: a run that ran out of time (a) may continue: its checkpoint goes along; one that ended at its verdict (c)
#: goes on no further: its summary and profiles go along, its checkpoint and time series stay behind
#: nor one held to a run.min_duration (h: an arrest realisation's horizon), which is never continued
SUMMARIES = {"cases/a/summary.json": '{"stop_reason": "duration"}',
             "cases/c/summary.json": '{"stop_reason": "averaged"}',
             "cases/h/summary.json": '{"stop_reason": "duration", "config": {"run": {"min_duration": 30.0}}}'}
KEPT += ["cases/c/summary.json", "cases/c/profiles.nc", "cases/c/case.json", "cases/h/summary.json"]


def _run(tmp: Path, what: str, studies: Path) -> str:
    script = tmp / "docs" / "studies" / "state.sh"
    if not script.exists():
        script.parent.mkdir(parents=True)
        shutil.copy(SCRIPT, script)
    env = {**os.environ, "STUDIES": str(studies), "STUDY_NAMES": "demo"}
    r = subprocess.run(["bash", str(script), what], env=env, capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    return r.stdout


@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")
def test_save_keeps_what_a_resume_reads_and_restore_fills_only_missing_studies(tmp_path):
    studies = tmp_path / "studies"
    for rel in KEPT + LEFT:
        (studies / "demo" / rel).parent.mkdir(parents=True, exist_ok=True)
        (studies / "demo" / rel).write_text(SUMMARIES.get(rel, rel))
    out = _run(tmp_path, "save", studies)
    state = tmp_path / "docs" / "studies" / "state" / "demo"
    assert "demo: 3 finished records, 2 checkpoints" in out
    assert sorted(str(p.relative_to(state)) for p in state.rglob("*") if p.is_file()) == sorted(KEPT)
    assert all((state / rel).read_text() == SUMMARIES.get(rel, rel) for rel in KEPT)

    # a second save replaces the state: a file gone from the study is gone from the state
    (studies / "demo" / "cases" / "b" / "checkpoint.h5").unlink()
    _run(tmp_path, "save", studies)
    assert not (state / "cases" / "b" / "checkpoint.h5").exists() and (state / "cases" / "a" / "checkpoint.h5").exists()

    # restore leaves an existing study folder as it is, and fills a missing one
    assert "left as it is" in _run(tmp_path, "restore", studies)
    assert (studies / "demo" / "cases" / "a" / ".chuteflow.lock").exists()
    shutil.rmtree(studies)
    assert "restored" in _run(tmp_path, "restore", studies)
    restored = sorted(str(p.relative_to(studies / "demo")) for p in (studies / "demo").rglob("*") if p.is_file())
    assert restored == sorted(set(KEPT) - {"cases/b/checkpoint.h5"})
