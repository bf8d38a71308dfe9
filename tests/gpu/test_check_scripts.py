"""The GPU check's own scripts (benchmarks/gpu_check.sh and its parts), without a GPU: what travels covers what
chuteflow imports, and the verdict fails what it should.  The whole check runs on numba's CUDA simulator in
``bash benchmarks/gpu_offline_dryrun.sh`` (minutes, and a network to build its venv: not a test)."""

from __future__ import annotations

import importlib.util
import json
import re
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "benchmarks"


def _module(name: str):
    spec = importlib.util.spec_from_file_location(name, BENCH / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _pins(path: Path) -> dict[str, str]:
    pins = {}
    for line in path.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, version = line.split("==")
            assert name.lower() not in pins, f"{path.name}: {name} twice"
            pins[name.lower()] = version
    return pins


def test_the_image_and_the_carried_wheels_hold_every_dependency_once():
    image, wheels = _pins(BENCH / "gpu_image.txt"), _pins(BENCH / "gpu_wheels.txt")
    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    names = {re.match(r"[A-Za-z0-9_.-]+", d).group(0).lower() for d in deps}
    assert names <= set(image) | set(wheels), names - set(image) - set(wheels)
    # a wheel carried for what the image has would shadow the image's (typing-extensions alone, on purpose)
    assert set(image) & set(wheels) == {"typing-extensions"}
    assert {"pydantic", "pydantic-core", "h5netcdf", "meshio", "dask", "distributed"} <= set(wheels)
    assert {"numba", "numba-cuda", "numpy"} <= set(image)


def test_the_preflight_reads_every_dependency_and_its_lower_bound():
    pre = _module("gpu_preflight")
    reqs = dict(pre.requirements())
    assert reqs["numba"] == "0.60" and reqs["dask"] == "2024.1" and reqs["pydantic"] == "2.6"
    assert set(pre.MODULES) <= set(reqs)
    problems: list[str] = []
    found = pre.packages(problems)
    assert not problems, problems  # this environment has every dependency
    assert found["numpy"]


def _agreement(ratio: float) -> dict:
    from chuteflow.gpu.agreement import ARRAYS

    arrays = {a: {"diff": ratio, "scale": 1.0} for a in ARRAYS}
    return {**arrays, "most_touching_pairs": 9, "rebuilds": [1, 1], "steps": 300, "device": "a GPU"}


def _write(out: Path, ratio: float, ensemble_diff: float = 0.0) -> None:
    for case in ("walton", "linear-rolling-walls"):
        (out / f"agreement-{case}.json").write_text(json.dumps(_agreement(ratio)))
    (out / "rebuild.json").write_text(json.dumps(
        {"largest_difference": {"pos": 0.0}, "same_table": True, "same_rows": True, "wrap_same": True,
         "same_image": True, "rebuilds": [8, 8], "device_rebuilds": [7, 0]}))
    (out / "ensemble.json").write_text("numba warns on a line of its own\n" + json.dumps(
        {"largest_difference": {"pos": ensemble_diff}, "steps": [[50, 50], [40, 40]], "batches": 8}))
    (out / "gpu.json").write_text(json.dumps(
        {"sizes": [{"spheres": 10**6, "rate": 5e8, "steps": 200, "rebuilds": 3, "wall_s": 0.4}],
         "cpu": {"spheres": 10**6, "threads": 16, "rate": 5e7}, "ensemble": None}, indent=1))


@pytest.mark.parametrize("ratio, ensemble_diff, failed", [
    (5e-13, 0.0, []),
    (2e-11, 0.0, ["agreement walton", "agreement linear-rolling-walls"]),
    (1e-14, 1e-16, ["ensemble"]),  # an ensemble must keep the bits of its systems alone: 1e-16 is a failure
])
def test_the_verdict_passes_round_off_and_fails_beyond_it(tmp_path, ratio, ensemble_diff, failed):
    _write(tmp_path, ratio, ensemble_diff)
    rc = _module("gpu_verdict").main([str(tmp_path)])
    verdict = json.loads((tmp_path / "verdict.json").read_text())
    assert verdict["failed"] == failed and rc == (1 if failed else 0)
    rows = {r["check"]: r for r in verdict["rows"]}
    assert rows["speed CPU engine"]["ok"] is None and "10x" in rows["speed CPU engine"]["text"]


def test_a_step_that_left_no_file_is_a_failure_named_as_such(tmp_path):
    _write(tmp_path, 1e-14)
    (tmp_path / "rebuild.json").unlink()
    (tmp_path / "gpu.json").write_text("")  # cut off by its time limit before its first part
    assert _module("gpu_verdict").main([str(tmp_path)]) == 1
    verdict = json.loads((tmp_path / "verdict.json").read_text())
    assert verdict["failed"] == ["device rebuild", "speed"]
