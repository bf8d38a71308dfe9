"""Ensemble mode (issue 15): many Simulations stepped by the same launches, each keeping its own bits.

Systems of one ensemble (``chuteflow.gpu.ensemble``) share nothing but the launches: a sphere's sums run over
its own system's rows in the order they have alone.  So each system of an ensemble must end with exactly the
bits it has when the GPU engine steps it alone -- different sizes, starts, chute angles, skins (rebuilds at
different steps) and step counts side by side, stepped as one :class:`Ensemble` or through the
:class:`Coordinator` from one thread per system, with a rebuild re-uploading the system's own segments or
repacking the whole ensemble.  Run on numba's CUDA simulator in a fresh process (``NUMBA_ENABLE_CUDASIM=1``
must be set before numba is imported), ~2 min each.
"""

import json
import os
import subprocess
import sys

import pytest

from chuteflow.gpu.agreement import SYSTEMS


def _ensemble(*flags: str) -> dict:
    env = dict(os.environ, NUMBA_ENABLE_CUDASIM="1", NUMBA_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-m", "chuteflow.gpu.agreement", "ensemble", "walton", *flags], env=env,
                         capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("flags", [("threads",), pytest.param(("threads", "tight"), marks=pytest.mark.slow),
                                   pytest.param((), marks=pytest.mark.slow)])
def test_each_system_of_an_ensemble_keeps_the_bits_it_has_alone(flags):
    d = _ensemble(*flags)
    assert d["steps"] == [[s[-1], s[-1]] for s in SYSTEMS]  # each its own count
    assert all(a == b for a, b in d["rebuilds"]), d["rebuilds"]
    assert max(a for a, _ in d["rebuilds"]) >= 5  # the thin skins rebuild within the run
    assert min(d["touching_pairs"]) >= 2  # something to compare
    assert all(v == 0.0 for v in d["largest_difference"].values()), d["largest_difference"]
    if "threads" in flags:
        assert d["batches"] > 1  # the runs came in chunks
    if "tight" in flags:
        # every step with a rebuild after the first repacks the ensemble; systems that rebuild at the same step
        # share one, so the bound is the system that rebuilt most (one rebuild a step at most)
        assert d["repacks"] >= max(a - 1 for a, _ in d["rebuilds"]) >= 4


def test_simulations_of_different_laws_or_walls_are_grouped_apart():
    from chuteflow.gpu.agreement import bed
    from chuteflow.gpu.ensemble import compatible

    sims = [bed("walton", "cpu"), bed("linear-rolling-walls", "cpu"), bed("walton", "cpu", seed=3),
            bed("hertz-mindlin", "cpu")]
    assert compatible(sims) == [[0, 2], [1], [3]]


_SWEEP = r'''
import json, sys
from pathlib import Path
import h5py
import numpy as np
from chuteflow.runner import run_case
from chuteflow.sweep import SweepSpec, run_sweep

out = Path(sys.argv[1])
base = {"particles": {"per_area": 1.0}, "chute": {"length": 0.003, "width": 0.003}, "init": {"solids_fraction": 0.2},
        "run": {"engine": "gpu", "steps": 30, "steady_window": 0.001},
        "output": {"timeseries_interval": 2.5e-5, "profile_interval": 5e-5, "plots": False, "order": False,
                   "snapshot_interval": None, "checkpoint_interval": None, "vtu": False, "dump": False}}
spec = SweepSpec.from_dict({"name": "ens", "base": base, "grid": {"chute.angle": [20.0, 25.0]}})
res = run_sweep(spec, out / "sweep", ensemble=True, figures=False, show_table=False, quiet=True)
same = []
for c in spec.expand():
    run_case(c.config, out / "alone" / c.key, quiet=True)
    with h5py.File(out / "sweep" / "cases" / c.key / "checkpoint.h5") as a, \
            h5py.File(out / "alone" / c.key / "checkpoint.h5") as b:
        same.append(all(np.array_equal(a["particles"][k][()], b["particles"][k][()]) for k in b["particles"]))
print(json.dumps({"done": int((res.table["status"] == "done").sum()), "same": same,
                  "log": (out / "sweep" / "ensemble.log").read_text()}))
'''


def test_a_sweep_with_ensemble_runs_its_cases_in_one_process_with_the_bits_of_each_alone(tmp_path):
    """``run_sweep(..., ensemble=True)`` (``chuteflow sweep --ensemble``): both cases finish in one ensemble
    process, batched, and each case's final state equals that of the same case run alone on the GPU engine."""
    env = dict(os.environ, NUMBA_ENABLE_CUDASIM="1", NUMBA_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", _SWEEP, str(tmp_path)], env=env, capture_output=True, text=True,
                         timeout=900)
    assert out.returncode == 0, out.stderr[-3000:]
    d = json.loads(out.stdout.strip().splitlines()[-1])
    assert d["done"] == 2 and d["same"] == [True, True], d
    assert "ensemble: 2 cases" in d["log"] and "up to 2 simulations" in d["log"], d["log"]


def test_an_ensemble_sweep_refuses_cpu_cases_and_a_scheduler_before_writing_anything(tmp_path):
    from chuteflow import ChuteflowError
    from chuteflow.sweep import SweepSpec, run_sweep

    spec = SweepSpec.from_dict({"name": "cpu", "base": {"particles": {"per_area": 1.0}},
                                "grid": {"chute.angle": [20.0, 25.0]}})
    with pytest.raises(ChuteflowError, match=r"--ensemble: case \w+ .* has run.engine = 'cpu'.*run.engine = \"gpu\""):
        run_sweep(spec, tmp_path / "a", ensemble=True, quiet=True)
    with pytest.raises(ChuteflowError, match="--ensemble with --scheduler"):
        run_sweep(spec, tmp_path / "b", ensemble=True, scheduler="tcp://127.0.0.1:1", quiet=True)
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


@pytest.mark.skipif(os.environ.get("NUMBA_ENABLE_CUDASIM") == "1", reason="the simulator stands in for a GPU")
def test_reproduce_with_ensemble_is_refused_without_a_gpu_before_writing_anything(tmp_path):
    from numba import cuda

    if cuda.is_available():
        pytest.skip("a CUDA GPU is here")
    out = subprocess.run([sys.executable, "-m", "chuteflow.cli", "reproduce", "walton1993", "--quick", "--ensemble",
                          "--out", str(tmp_path / "study")], capture_output=True, text=True, timeout=300)
    assert out.returncode != 0
    assert "--ensemble: no CUDA GPU" in out.stderr and "Traceback" not in out.stderr, out.stderr
    assert not (tmp_path / "study").exists()
