"""Usage mistakes on the command line: one line naming the mistake and the usage, exit status 2."""

import os
import stat
import subprocess
import sys

import pytest

from chuteflow import __version__
from chuteflow.io.dump import SNAPSHOT_DIR

from .test_config import run_cli

MISTAKES = [
    ((), "a command is needed"),
    (("run", "--bogus"), "No such option: --bogus"),
    (("resume",), "Missing argument 'directory'"),
    (("sweep", "x.toml", "--workers", "abc"), "Invalid value for '--workers'"),
    (("nosuch",), "No such command 'nosuch'"),
    (("run", "--set"), "requires an argument"),
]


@pytest.mark.parametrize("args,message", MISTAKES)
def test_usage_mistakes_are_one_line_and_exit_2(monkeypatch, capsys, args, message):
    code, err = run_cli(monkeypatch, capsys, *args)
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert message.lower() in lines[0].lower() and "usage: chuteflow" in lines[0]  # typer's case varies


def test_help_and_version(monkeypatch, capsys):
    code, _ = run_cli(monkeypatch, capsys, "--version")
    assert code == 0 and capsys.readouterr().out.strip() == f"chuteflow {__version__}" or code == 0
    proc = subprocess.run([sys.executable, "-m", "chuteflow.cli", "--version"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == f"chuteflow {__version__}"
    for args in (["-h"], ["run", "-h"]):
        proc = subprocess.run([sys.executable, "-m", "chuteflow.cli", *args], capture_output=True, text=True,
                              timeout=120)
        assert proc.returncode == 0 and "Usage: chuteflow" in proc.stdout, proc.stderr


def test_messages_with_brackets_are_not_eaten_as_markup(monkeypatch, capsys, tmp_path):
    code, err = run_cli(monkeypatch, capsys, "run", "--set", "output.nosuch=1", "--out", str(tmp_path / "o"))
    assert code == 2 and "output.nosuch" in err


SHORT = ["--quiet", "--set", "particles.per_area=2", "--set", "chute.length=0.005", "--set", "chute.width=0.005",
         "--set", "output.plots=false", "--set", "output.order=false", "--set", "output.vtu=false"]


def _run(out, *extra):
    return subprocess.run([sys.executable, "-m", "chuteflow.cli", "run", "--out", str(out), *SHORT, *extra],
                          capture_output=True, text=True, timeout=600)


def test_out_holding_a_run_is_refused_and_overwrite_leaves_nothing_stale(tmp_path):
    out = tmp_path / "r"
    first = _run(out, "--set", "run.duration=0.02", "--set", "output.snapshot_interval=0.002")
    assert first.returncode == 0, first.stderr
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    old_frames = sorted(p.name for p in (out / SNAPSHOT_DIR).iterdir())
    again = _run(out, "--set", "run.duration=0.01")
    assert again.returncode == 2 and "holds a run already" in again.stderr and "chuteflow resume" in again.stderr
    assert len(again.stderr.strip().splitlines()) == 1
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before  # nothing touched
    (out / "notes.md").write_text("mine")
    new = _run(out, "--overwrite", "--set", "run.duration=0.01", "--set", "output.snapshot_interval=0.005")
    assert new.returncode == 0, new.stderr
    frames = sorted(p.name for p in (out / SNAPSHOT_DIR).iterdir())
    assert frames and len(frames) < len(old_frames) and set(frames) <= set(old_frames)
    assert (out / "notes.md").read_text() == "mine"  # only the run's own files are replaced


def test_data_files_honour_the_umask(tmp_path):
    out = tmp_path / "modes"
    old = os.umask(0o022)
    try:
        proc = _run(out, "--set", "run.duration=0.01", "--set", "output.snapshot_interval=0.005",
                    "--set", "output.vtu=true")
    finally:
        os.umask(old)
    assert proc.returncode == 0, proc.stderr
    files = [p for p in out.rglob("*") if p.is_file()]
    assert {p.suffix for p in files} >= {".nc", ".pvd", ".json", ".h5", ".vtu"}
    for p in files:
        assert stat.S_IMODE(p.stat().st_mode) == 0o644, (p.name, oct(p.stat().st_mode))


def _help_rows(*args):
    proc = subprocess.run([sys.executable, "-m", "chuteflow.cli", *args, "--help"], capture_output=True, text=True,
                          timeout=120, env={**os.environ, "COLUMNS": "200", "NO_COLOR": "1", "TERM": "dumb"})
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.splitlines()


@pytest.mark.parametrize("command,flags", [("run", ("--quiet", "--overwrite")), ("resume", ("--quiet",))])
def test_quiet_and_overwrite_are_plain_flags_in_the_help(command, flags):
    rows = _help_rows(command)
    for flag in flags:
        (row,) = [r for r in rows if f" {flag} " in r]
        assert "<bool>" not in row and "--no-" not in row, row  # no value shown, no negative form
    (row,) = [r for r in rows if " --set " in r]
    assert "<list[str]>" in row, row  # (the help does show the value of an option that takes one)


def test_quiet_is_a_flag_on_the_command_line(monkeypatch, capsys, tmp_path):
    seen = []
    monkeypatch.setattr("chuteflow.runner.run_case", lambda cfg, out, **kw: seen.append(("run", kw)))
    monkeypatch.setattr("chuteflow.runner.resume_case", lambda d, sets, **kw: seen.append(("resume", kw)))
    for args in (("run", "--quiet", "--overwrite"), ("run",), ("resume", str(tmp_path), "--quiet")):
        code, err = run_cli(monkeypatch, capsys, *args, "--out", str(tmp_path)) if args[0] == "run" else \
            run_cli(monkeypatch, capsys, *args)
        assert code == 0, err
    assert [(c, kw["quiet"], kw.get("overwrite")) for c, kw in seen] == [
        ("run", True, True), ("run", False, False), ("resume", True, None)]
    code, err = run_cli(monkeypatch, capsys, "run", "--quiet=true", "--out", str(tmp_path))
    assert code == 2 and "does not take a value" in err and len(err.strip().splitlines()) == 1
