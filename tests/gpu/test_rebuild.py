"""The neighbour list rebuilt on the device (``chuteflow.gpu.rebuild``) against the host's rebuild.

A bed with a thin skin (a rebuild every few steps) stepped by the GPU engine twice, its list rebuilt on the
device and on the host: the same bits in every state array and the same contact table (pairs, histories,
touch flags, recorded forces, rows), and the device's wrap into the periodic cell equal to
``neighbors.wrap_positions`` on positions beyond it.  Run on numba's CUDA simulator in a fresh process.
"""

import json
import os
import subprocess
import sys

import pytest


@pytest.mark.parametrize("case", ["walton", pytest.param("linear-rolling-walls", marks=pytest.mark.slow)])
def test_the_device_rebuild_gives_the_host_rebuilds_bits_and_table(case):
    env = dict(os.environ, NUMBA_ENABLE_CUDASIM="1", NUMBA_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-m", "chuteflow.gpu.agreement", "rebuild", case], env=env,
                         capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-3000:]
    d = json.loads(out.stdout.strip().splitlines()[-1])
    assert d["device_rebuilds"][0] >= 5 and d["device_rebuilds"][1] == 0, d  # the device did them, then the host
    assert d["rebuilds"][0] == d["rebuilds"][1]
    assert d["pairs"] >= 10
    assert all(v == 0.0 for v in d["largest_difference"].values()), d["largest_difference"]
    assert d["same_table"] and d["same_rows"] and d["same_image"], d
    assert d["wrap_same"], d
