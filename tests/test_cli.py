"""The main job: ``chuteflow run`` on the built-in default."""

import json
import math
import subprocess
import sys
import time


def test_default_run_finishes_with_positive_mean_velocity(tmp_path):
    out = tmp_path / "default"
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "chuteflow.cli", "run", "--out", str(out), "--quiet"],
                          capture_output=True, text=True, timeout=300)
    wall = time.perf_counter() - t0
    assert proc.returncode == 0, proc.stderr
    assert wall < 300
    summary = json.loads((out / "summary.json").read_text())
    for key in ("particles", "steps", "simulated_time", "wall_time", "particle_steps_per_second",
                "mean_velocity", "config"):
        assert key in summary
    assert summary["particles"] == 500
    assert math.isfinite(summary["mean_velocity"]) and summary["mean_velocity"] > 0
    assert summary["config"]["contact"]["normal"] == "walton-braun"
