"""Long physics runs, excluded from CI (``python -m pytest -m slow``); reduced versions run in CI."""

import json
import subprocess
import sys

import pytest

from chuteflow import Config
from chuteflow.runner import run_case

pytestmark = pytest.mark.slow


def test_quick_reproduction_of_walton1993(tmp_path):
    """The whole quick study (~3-10 min on 2 cores): the robust claims of section 3 hold.

    Claim 10 (more elastic spheres flow slower) is checked for having been evaluated, not for its verdict:
    at the quick study's depths and durations the e = 0.85 and 0.95 speeds differ by less than the scatter
    between realisations (N = 1.24: 0.47 and 0.55 sqrt(g d) for e = 0.95 in two runs whose codes differ only
    in round-off), and the verdict flipped between them.  The full study resolves it."""
    out = tmp_path / "quick"
    proc = subprocess.run([sys.executable, "-m", "chuteflow.cli", "reproduce", "walton1993", "--quick", "--out",
                           str(out)], capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, proc.stderr[-2000:]
    report = (out / "report.md").read_text()
    rows = {line.split("|")[1].strip(): line for line in report.splitlines() if line.startswith("| ")}
    for claim in ("1", "2", "4", "5"):
        assert "| holds |" in rows[claim], rows[claim]
    assert "neighbouring pairs" in rows["10"] and ("| holds |" in rows["10"] or "| does not hold |" in rows["10"])


def test_flat_base_high_friction_keeps_rolling(tmp_path):
    """mu = 1 at 17 deg on the flat plane, full 10 d cell: no arrest within 2 s (README, 'What we found')."""
    cfg = Config.from_dict({"contact": {"friction": 1.0}, "base": {"friction": 1.0},
                            "init": {"mean_velocity": 0.3}, "run": {"duration": 2.0},
                            "output": {"plots": False}})
    s = run_case(cfg, tmp_path / "mu1", quiet=True)
    assert s["regime"] != "arrested"
    assert s["final_mean_velocity"] > 0.05
    json.dumps(s)
