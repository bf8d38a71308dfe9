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


def test_editing_a_source_changes_the_hash(tmp_path, monkeypatch):
    pkg = tmp_path / "pkg"
    (pkg / "contact").mkdir(parents=True)
    (pkg / "_kernel_cache.py").write_text("")
    law = pkg / "contact" / "law.py"
    law.write_text("K = 1\n")
    monkeypatch.setattr(_kernel_cache, "__file__", str(pkg / "_kernel_cache.py"))
    before = _kernel_cache.source_hash()
    law.write_text("K = 2\n")
    assert _kernel_cache.source_hash() != before
