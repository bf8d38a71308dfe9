"""numba's kernel cache is keyed by the package's sources (kernels inline code from other files)."""

import os
import subprocess
import sys

import numba

from chuteflow import _kernel_cache


def test_cache_folder_is_named_by_the_hash_of_all_sources():
    h = _kernel_cache.source_hash()
    assert len(h) == 16 and h == _kernel_cache.source_hash()
    if not os.environ.get("NUMBA_CACHE_DIR"):
        assert numba.config.CACHE_DIR.endswith(f"numba-{h}")


def test_a_users_numba_cache_dir_is_respected(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    out = subprocess.run([sys.executable, "-c", "import chuteflow, numba; print(numba.config.CACHE_DIR)"],
                         capture_output=True, text=True, env=env, check=True)
    assert out.stdout.strip() == str(tmp_path)


def test_the_hash_follows_the_kernels_sources_and_nothing_else(tmp_path):
    """A kernel module, a module it imports (here through ``from .. import`` and ``from chuteflow.x import``)
    and the packages on the way change the hash; a module no kernel imports (a plot, the CLI) does not."""
    pkg = tmp_path / "chuteflow"
    (pkg / "contact").mkdir(parents=True)
    files = {"__init__.py": "from . import plots\n", "plots.py": "LABEL = 'a'\n",
             "contact/__init__.py": "", "contact/law.py": "K = 1\n", "units.py": "G = 9.8\n",
             "forces.py": "from numba import njit\nfrom .contact import law\nfrom chuteflow.units import G\n\n"
                          "@njit(cache=True)\ndef f(x):\n    return law.K * x * G\n"}
    for name, text in files.items():
        (pkg / name).write_text(text)
    names = {p.relative_to(pkg).as_posix() for p in _kernel_cache.kernel_sources(pkg)}
    assert names == {"forces.py", "contact/__init__.py", "contact/law.py", "units.py"}
    h = _kernel_cache.source_hash(pkg)
    (pkg / "plots.py").write_text("LABEL = 'b'\n")
    assert _kernel_cache.source_hash(pkg) == h
    for name, text in (("contact/law.py", "K = 2\n"), ("units.py", "G = 9.81\n"), ("forces.py", "# kernel\n")):
        (pkg / name).write_text(text)
        assert _kernel_cache.source_hash(pkg) != h
        h = _kernel_cache.source_hash(pkg)


def test_the_packages_kernels_are_all_in_the_hash():
    from pathlib import Path

    root = Path(_kernel_cache.__file__).parent
    names = {p.relative_to(root).as_posix() for p in _kernel_cache.kernel_sources()}
    assert {"forces.py", "integrate.py", "neighbors.py", "contact/walton.py", "contact/hertz.py",
            "contact/registry.py", "gpu/kernels.py", "measure/profiles.py"} <= names
    assert not names & {"cli.py", "plots.py", "runner.py", "reproduce/walton1993/report.py"}
    # the statistics are no kernel's source: editing them must not recompile the kernels
    assert not names & {"measure/__init__.py", "measure/steady.py", "measure/correlation.py",
                        "measure/averages.py"}


def test_a_compile_is_announced_at_its_start_and_end_and_a_cached_kernel_is_not():
    from numba import njit

    @njit
    def inner(x):
        return x + 1

    @njit
    def outer(x):
        return inner(x) * 2

    lines = []
    with _kernel_cache.compile_log(lines.append):
        assert outer(3) == 8
        assert outer(4) == 10  # compiled already: nothing more to say
    assert len(lines) == 2, lines  # the nested compile of ``inner`` is part of ``outer``'s
    assert lines[0].startswith("compiling kernel 1: tests.test_kernel_cache.") and "outer" in lines[0]
    assert "outer compiled in" in lines[1]


def test_a_runs_own_build_of_a_kernel_is_cached_on_disk(tmp_path):
    """builds.variant's copies are cached as the kernels themselves are: a second process loads, not compiles
    (njit's ``cache`` is not among a dispatcher's target options, so a copy must ask for it)."""
    code = ("from chuteflow import builds, integrate\n"
            "v = builds.variant(integrate.turn_mode, 'turn_mode__cache_check')\n"
            "v(True, 3)\n"
            "print(type(v._cache).__name__, sum(v.stats.cache_hits.values()), sum(v.stats.cache_misses.values()))")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    runs = [subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
            .stdout.split() for _ in range(2)]
    assert runs[0] == ["FunctionCache", "0", "1"] and runs[1] == ["FunctionCache", "1", "0"], runs
