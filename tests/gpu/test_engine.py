"""The GPU engine (run.engine = "gpu") against the CPU engine, on numba's CUDA simulator where no GPU is.

The simulator needs NUMBA_ENABLE_CUDASIM=1 before numba is imported, so each comparison runs in a fresh process
(``python -m chuteflow.gpu.agreement``).  Stated tolerance: after 200 steps (two contact durations) from a bed in
collision (pairs, frozen spheres, the plane, the side walls and the rolling springs loading and unloading),
every state array of the two engines agrees to 1e-11 of its largest magnitude (measured: 5e-15 walton, 5e-13
linear + rolling + walls over a frozen base, 1e-14 hertz-mindlin; the engines sum each sphere's contacts in
different orders, so they agree to round-off, not bit for bit).
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from chuteflow import Config, Simulation
from chuteflow.errors import ChuteflowError
from chuteflow.gpu.agreement import ARRAYS, CASES
from chuteflow.gpu.engine import full_list


def _compare(case: str, steps: int = 200) -> dict:
    env = dict(os.environ, NUMBA_ENABLE_CUDASIM="1", NUMBA_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-m", "chuteflow.gpu.agreement", case, str(steps), "20"], env=env,
                         capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("case, walls, steps", [  # the cudasim tier: 200 steps of each case (~1 min each)
    pytest.param("walton", 1, 200, marks=pytest.mark.slow),
    pytest.param("linear-rolling-walls", 3, 200, marks=pytest.mark.cudasim),
    pytest.param("hertz-mindlin", 1, 200, marks=pytest.mark.slow),
    # the default tier: the case that loads every kind of partner, over its first 100 steps
    ("linear-rolling-walls", 3, 100)])
def test_the_gpu_engine_follows_the_cpu_engine_to_round_off(case, walls, steps):
    d = _compare(case, steps)
    assert d["device"].startswith("numba's CUDA simulator") or "simulator" not in d["device"]
    # something to compare: touching pairs, and every wall in contact at some chunk's end (the plane under a
    # frozen base is out of reach: its spheres meet frozen ones)
    assert d["most_touching_pairs"] >= 4 and len(d["most_wall_contacts"]) == walls
    frozen_base = CASES[case].get("base", {}).get("kind") == "frozen"  # its spheres meet frozen ones instead
    reached = d["most_wall_contacts"][1:] if frozen_base else d["most_wall_contacts"]
    assert all(c > 0 for c in reached), d["most_wall_contacts"]
    for name in ARRAYS:
        v = d[name]
        assert v["diff"] is not None, f"{name}: the engines' arrays differ in shape"
        assert v["diff"] <= 1e-11 * v["scale"], (name, v)
    assert d["rebuilds"][0] == d["rebuilds"][1]


def test_the_full_list_holds_each_pair_under_both_spheres_in_partner_order():
    pair_i = np.array([0, 0, 1, 2], dtype=np.int32)
    pair_j = np.array([1, 3, 2, 3], dtype=np.int32)
    start, entry = full_list(4, pair_i, pair_j)
    assert start.tolist() == [0, 2, 4, 6, 8]
    rows = [entry[start[a]:start[a + 1]].tolist() for a in range(4)]
    assert rows == [[0, 1], [0, 2], [2, 3], [1, 3]]  # sphere 3: pair 1 (partner 0) before pair 3 (partner 2)


@pytest.mark.skipif(os.environ.get("NUMBA_ENABLE_CUDASIM") == "1", reason="the simulator stands in for a GPU")
def test_without_a_gpu_the_gpu_engine_is_refused_with_the_way_out():
    from numba import cuda

    if cuda.is_available():
        pytest.skip("a CUDA GPU is here")
    cfg = Config.from_dict({"run": {"engine": "gpu"}, "particles": {"per_area": 1.0}})
    with pytest.raises(ChuteflowError, match="run.engine = 'gpu': no CUDA GPU.*run.engine = 'cpu'.*CUDASIM"):
        Simulation(cfg)  # refused before it runs or writes anything
