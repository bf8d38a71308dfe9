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


def _main_job(out, *extra: str) -> tuple:
    """``chuteflow run`` of the built-in default in a fresh process; (run directory, summary.json, wall s)."""
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "chuteflow.cli", "run", "--out", str(out), "--quiet", *extra],
                          capture_output=True, text=True, timeout=1200)  # a hang guard, not a speed target
    wall = time.perf_counter() - t0
    assert proc.returncode == 0, proc.stderr
    return out, json.loads((out / "summary.json").read_text()), wall


@pytest.fixture(scope="session")
def default_run(tmp_path_factory):
    """The main job in full, once per session (tier ``mainjob``: ``python -m pytest -m mainjob``):
    ``chuteflow run`` on the built-in default (the paper's base case: 500 spheres, up to 40 s, every default
    output; 3-5 min).  ``tests/test_cli.py`` checks its verdict and ``tests/test_runner.py`` its physics."""
    return _main_job(tmp_path_factory.mktemp("default") / "run")


@pytest.fixture(scope="session")
def short_default_run(tmp_path_factory):
    """The main job cut to its first second (the default tier): the same command, case and outputs (plots,
    snapshots, VTU, checkpoint), ``--set run.duration=1``; the relaxation from the 1 m/s start is then still
    under way, so there is no verdict to check, but every file and the energy balance are."""
    return _main_job(tmp_path_factory.mktemp("short") / "run", "--set", "run.duration=1")
