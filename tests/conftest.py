"""Shared helpers for the tests."""

import json
import subprocess
import sys
import time

import numpy as np
import pytest

from chuteflow import Config


def box_config(**sections) -> Config:
    """A 10 d x 10 d cell with no gravity unless given; sections override as in the TOML file."""
    data = {"chute": {"angle": 0.0, "gravity": 0.0}}
    for name, values in sections.items():
        data.setdefault(name, {}).update(values)
    return Config.from_dict(data)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(scope="session")
def default_run(tmp_path_factory):
    """The main job, once per session: ``chuteflow run`` on the built-in default (the paper's base case: 500
    spheres, up to 16 s, every default output) in a fresh process; (run directory, summary.json, wall s).
    ``tests/test_cli.py`` checks what it writes and ``tests/test_runner.py`` its physics (one run for both:
    it is the suite's longest)."""
    out = tmp_path_factory.mktemp("default") / "run"
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "chuteflow.cli", "run", "--out", str(out), "--quiet"],
                          capture_output=True, text=True, timeout=1200)  # a hang guard, not a speed target
    wall = time.perf_counter() - t0
    assert proc.returncode == 0, proc.stderr
    return out, json.loads((out / "summary.json").read_text()), wall
