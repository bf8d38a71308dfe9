"""What ``benchmarks/gpu_check.sh`` checks before it spends device time: every package chuteflow imports is there
at a version ``pyproject.toml`` allows, chuteflow's GPU engine imports from the working tree, and numba's CUDA
target compiles and runs a kernel (float64 ``sqrt`` and ``atomic.add``, so NVVM and libdevice are exercised).

    python benchmarks/gpu_preflight.py [--json versions.json]        # exit 0: ready; 1: what is missing

Prints, and writes as JSON, the versions the check ran on: Python, each package, which ``numba.cuda`` was
imported (the ``numba-cuda`` package's or numba's own, deprecated since numba 0.61), and on a GPU its name,
compute capability, the driver's and the CUDA runtime's versions, NVVM's version and the toolkit's paths that
numba found (NVVM, libdevice, cudart).  Under ``NUMBA_ENABLE_CUDASIM=1`` the kernel runs on numba's simulator and
the device fields say so.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.metadata as md
import json
import platform
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: the modules chuteflow imports from its dependencies (distribution name -> module)
MODULES = {"numpy": "numpy", "numba": "numba", "pydantic": "pydantic", "typer": "typer", "rich": "rich",
           "xarray": "xarray", "h5netcdf": "h5netcdf", "h5py": "h5py", "matplotlib": "matplotlib",
           "dask": "dask.distributed", "meshio": "meshio", "scipy": "scipy"}
#: chuteflow's own modules the check runs
OWN = ("chuteflow", "chuteflow.cli", "chuteflow.gpu.engine", "chuteflow.gpu.ensemble", "chuteflow.gpu.agreement",
       "chuteflow.gpu.rebuild")


def requirements() -> list[tuple[str, str]]:
    """(distribution, lower bound) of every dependency in pyproject.toml (``name[extra]>=X``; '' without one)."""
    from packaging.requirements import Requirement

    deps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["dependencies"]
    out = []
    for text in deps:
        req = Requirement(text)
        lows = [s.version for s in req.specifier if s.operator in (">=", "==", "~=")]
        out.append((req.name, lows[0] if lows else ""))
    return out


def packages(problems: list[str]) -> dict:
    from packaging.version import Version

    found = {}
    for name, low in requirements():
        try:
            version = md.version(name)
        except md.PackageNotFoundError:
            problems.append(f"{name}: not installed (pyproject.toml needs {name}>={low or 'any'}; carry its wheel: "
                            "benchmarks/gpu_wheels.txt)")
            continue
        found[name] = version
        if low and Version(version) < Version(low):
            problems.append(f"{name} {version}: older than the {low} pyproject.toml allows")
        module = MODULES.get(name)
        if module:
            try:
                importlib.import_module(module)
            except Exception as exc:  # a broken or half-carried package: say which, keep checking the rest
                problems.append(f"{name}: 'import {module}' fails ({type(exc).__name__}: {exc})")
    for name in ("numba-cuda", "cuda-bindings", "cuda-core", "llvmlite", "typing-extensions", "packaging"):
        try:
            found[name] = md.version(name)
        except md.PackageNotFoundError:
            found[name] = None
    return found


def cuda_target(problems: list[str]) -> dict:
    """Which numba.cuda, the device and toolkit it found, and one kernel compiled and run."""
    # module globals, as in chuteflow's kernels: the simulator swaps a kernel's global ``cuda`` for its own,
    # never a closure's (a closure's ``cuda.grid`` fails there)
    global cuda, np
    import numpy as np
    from numba import config as nconfig
    from numba import cuda

    info: dict = {"numba.cuda": str(Path(cuda.__file__).parent),
                  "numba.cuda from": "numba-cuda" if "numba_cuda" in cuda.__file__ else "numba (built-in, deprecated)",
                  "simulator": bool(nconfig.ENABLE_CUDASIM)}
    from chuteflow.gpu.device import available

    ok, why = available()
    info["device"] = why
    if not ok:
        problems.append(f"no CUDA device: {why}")
        return info
    if not nconfig.ENABLE_CUDASIM:
        from numba.cuda.cudadrv import libs, nvvm

        dev = cuda.get_current_device()
        info["compute_capability"] = ".".join(map(str, dev.compute_capability))
        info["driver (CUDA API)"] = ".".join(map(str, cuda.cudadrv.driver.driver.get_version()))
        info["runtime"] = ".".join(map(str, cuda.runtime.get_version()))
        try:
            info["nvvm"] = ".".join(map(str, nvvm.NVVM().get_version()))
        except Exception as exc:  # NVVM missing: every kernel compile fails, so say so before the runs
            problems.append(f"NVVM cannot be loaded ({type(exc).__name__}: {exc})")
        try:
            info["toolkit paths"] = {k: str(v) for k, v in libs.get_cuda_paths().items()}
        except Exception as exc:  # informative only
            info["toolkit paths"] = f"{type(exc).__name__}: {exc}"

    @cuda.jit
    def probe(x, total):
        i = cuda.grid(1)
        if i < x.shape[0]:
            x[i] = np.sqrt(x[i])
            cuda.atomic.add(total, 0, x[i])

    x = np.arange(256, dtype=np.float64) ** 2
    total = np.zeros(1)
    try:
        dx, dt = cuda.to_device(x), cuda.to_device(total)
        probe[2, 128](dx, dt)
        got, s = dx.copy_to_host(), dt.copy_to_host()[0]
        info["kernel"] = "compiled and ran"
        if not (np.array_equal(got, np.arange(256.0)) and s == 256 * 255 / 2):
            problems.append(f"the probe kernel computed wrong values (sum {s}, expected {256 * 255 / 2})")
    except Exception as exc:
        problems.append(f"the probe kernel fails ({type(exc).__name__}: {exc})")
        info["kernel"] = f"fails: {type(exc).__name__}: {exc}"
    return info


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", type=Path, default=None)
    args = ap.parse_args(argv)
    problems: list[str] = []
    report: dict = {"python": platform.python_version(), "executable": sys.executable,
                    "packages": packages(problems)}
    for module in OWN:
        try:
            mod = importlib.import_module(module)
            report.setdefault("chuteflow from", str(Path(mod.__file__).parent))
        except Exception as exc:
            problems.append(f"'import {module}' fails ({type(exc).__name__}: {exc})")
    if not any(p.startswith("'import chuteflow") for p in problems):
        report["cuda"] = cuda_target(problems)
    smi = shutil.which("nvidia-smi")
    if smi:
        q = subprocess.run([smi, "--query-gpu=name,driver_version,memory.total,clocks.max.sm",
                            "--format=csv,noheader"], capture_output=True, text=True, timeout=30)
        report["nvidia-smi"] = q.stdout.strip() or q.stderr.strip()
    report["problems"] = problems
    if args.json:
        args.json.write_text(json.dumps(report, indent=1))
    else:
        print(json.dumps(report, indent=1))
    pk, cu = report["packages"], report.get("cuda", {})
    print(f"gpu_preflight: Python {report['python']}, numpy {pk.get('numpy')}, numba {pk.get('numba')}, "
          f"numba-cuda {pk.get('numba-cuda')}, cuda-bindings {pk.get('cuda-bindings')}; numba.cuda from "
          f"{cu.get('numba.cuda from')}; chuteflow from {report.get('chuteflow from')}")
    print(f"gpu_preflight: device {cu.get('device')}" + "".join(
        f", {k} {cu[k]}" for k in ("compute_capability", "driver (CUDA API)", "runtime", "nvvm") if k in cu)
        + (f"; nvidia-smi: {report['nvidia-smi']}" if "nvidia-smi" in report else "")
        + f"; probe kernel {cu.get('kernel')}")
    sys.stdout.flush()
    for p in problems:
        print(f"gpu_preflight: {p}", file=sys.stderr, flush=True)
    print(f"gpu_preflight: {'ready' if not problems else f'{len(problems)} problem(s): the check stops here'}",
          flush=True)
    return 1 if problems else 0


if __name__ == "__main__":
    raise SystemExit(main())
