"""The run directory (chuteflow.rundir): a manifest makes a folder a run, --overwrite removes only chuteflow's
files, one writer at a time, bad --out refused in one line."""

import json
import os
import subprocess
import sys
import time

import pytest

from chuteflow import ChuteflowError, rundir


def _fake_run(d):
    """A run directory as a run leaves it: manifest, its files, snapshots, a temporary file cut short."""
    d.mkdir(parents=True, exist_ok=True)
    rundir.write_manifest(d)
    for name in ("config.toml", "summary.json", "checkpoint.h5", "log.txt", ".checkpoint.h5.abc123.tmp"):
        (d / name).write_text("x")
    (d / "snapshots").mkdir()
    for name in ("dump.0000000000.lammpstrj", "particles.0000000100.vtu", "contacts.0000000100.lammpstrj"):
        (d / "snapshots" / name).write_text("x")


def test_overwrite_removes_only_chuteflows_files(tmp_path):
    d = tmp_path / "run"
    _fake_run(d)
    (d / "notes.txt").write_text("mine")
    (d / "snapshots" / "my_render.png").write_text("mine")
    with pytest.raises(ChuteflowError, match="holds a run already.*--overwrite"):
        rundir.prepare(d)
    rundir.prepare(d, overwrite=True)
    left = sorted(str(p.relative_to(d)) for p in d.rglob("*") if p.is_file())
    assert left == ["manifest.json", "notes.txt", "snapshots/my_render.png"]
    assert (d / "notes.txt").read_text() == "mine" and rundir.is_run(d)


def test_overwrite_removes_an_emptied_snapshots_folder(tmp_path):
    d = tmp_path / "run"
    _fake_run(d)
    rundir.prepare(d, overwrite=True)
    assert not (d / "snapshots").exists() and not list(d.glob("*.tmp"))


@pytest.mark.parametrize("names", [["log.txt"], ["snapshots/"], ["checkpoint.h5", "config.toml"]])
def test_a_folder_is_a_run_only_by_its_manifest(tmp_path, names):
    """Files of a run's names without a manifest are not chuteflow's: refused with or without --overwrite,
    and left as they were."""
    d = tmp_path / "x"
    d.mkdir()
    for n in names:
        (d / n).mkdir() if n.endswith("/") else (d / n).write_text("user")
    for overwrite in (False, True):
        with pytest.raises(ChuteflowError, match="no manifest.json.*not replaced"):
            rundir.prepare(d, overwrite=overwrite)
    assert not rundir.is_run(d) and all((d / n).exists() for n in names)


def test_a_folder_of_other_files_takes_a_run(tmp_path):
    d = tmp_path / "x"
    d.mkdir()
    (d / "data.csv").write_text("1,2")
    rundir.prepare(d)
    assert rundir.is_run(d) and (d / "data.csv").read_text() == "1,2"


def test_empty_out_and_a_file_are_refused(tmp_path):
    for bad in ("", "  "):
        with pytest.raises(ChuteflowError, match="--out '': an empty path"):
            rundir.check_out(bad)
    (tmp_path / "f").write_text("")
    with pytest.raises(ChuteflowError, match="is a file, not a directory"):
        rundir.prepare(tmp_path / "f")


def test_an_unwritable_out_is_refused_in_one_line(tmp_path, monkeypatch):
    def denied(*a, **k):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(rundir.tempfile, "mkstemp", denied)
    with pytest.raises(ChuteflowError, match=r"cannot write there \(Permission denied\)"):
        rundir.prepare(tmp_path / "ro")


def test_a_read_only_filesystem_is_refused_in_one_line(tmp_path):
    """A real read-only mount (root runs these tests; skipped where mounting is not allowed)."""
    d = tmp_path / "ro"
    d.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(d)], capture_output=True).returncode:
        pytest.skip("cannot mount a tmpfs here")
    try:
        for check in (rundir.check_out, rundir.prepare):  # early (before the set-up), and at the writing
            with pytest.raises(ChuteflowError, match=r"cannot write there \(Read-only file system\)"):
                check(d / "run")
    finally:
        subprocess.run(["umount", str(d)], check=False)


def test_one_writer_at_a_time(tmp_path):
    d = tmp_path / "run"
    d.mkdir()
    holder = subprocess.Popen([sys.executable, "-c", "import sys, time; from chuteflow import rundir\n"
                               f"with rundir.lock({str(d)!r}):\n    print('held', flush=True); time.sleep(60)"],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(ChuteflowError, match=f"is in use by process {holder.pid} .*one process at a time"):
            with rundir.lock(d):
                pass
    finally:
        holder.kill()
        holder.wait()
    notes = []
    with rundir.lock(d, notice=notes.append):  # the killed holder's lock is taken over, with a notice
        assert f"process {os.getpid()}" in (d / rundir.LOCK).read_text()
    assert len(notes) == 1 and f"left by process {holder.pid} (no longer running)" in notes[0]
    with rundir.lock(d, notice=notes.append):  # a lock released cleanly leaves nothing to take over
        pass
    assert len(notes) == 1


def test_the_cli_refuses_a_second_writer_in_one_line(tmp_path):
    """``chuteflow resume`` on a run that another process is writing: one line, exit 2, log.txt untouched."""
    d = tmp_path / "run"
    _fake_run(d)
    log = (d / "log.txt").read_text()
    holder = subprocess.Popen([sys.executable, "-c", "import time; from chuteflow import rundir\n"
                               f"with rundir.lock({str(d)!r}):\n    print('held', flush=True); time.sleep(60)"],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "chuteflow", "resume", str(d)], capture_output=True, text=True)
    finally:
        holder.kill()
        holder.wait()
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert "is in use by process" in r.stderr and time.perf_counter() - t0 < 60
    assert (d / "log.txt").read_text() == log


def test_a_real_run_writes_its_manifest_first(tmp_path):
    from chuteflow import Config
    from chuteflow.runner import run_case

    cfg = Config.from_dict({"particles": {"per_area": 1.0}, "chute": {"length": 0.005, "width": 0.005},
                            "run": {"duration": 0.002},
                            "output": {"plots": False, "order": False, "snapshot_interval": 0.001}})
    d = tmp_path / "r"
    run_case(cfg, d, quiet=True)
    m = json.loads((d / "manifest.json").read_text())
    assert m["format"] == "chuteflow-run" and "checkpoint.h5" in m["files"]
    own = {p.name for p in rundir.own_files(d)}
    written = {p.name for p in d.rglob("*") if p.is_file() and p.name != rundir.LOCK}
    assert own == written  # everything the run wrote is chuteflow's to remove, and nothing else
