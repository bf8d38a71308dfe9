"""Runs this machine cannot hold or finish are refused before anything is allocated or written."""

import pytest

from chuteflow import ChuteflowError, Config, Simulation, resources

from .test_config import run_cli

REFUSED = [
    (["--set", "particles.per_area=1e6"], "need about .* GiB .* free on this machine"),
    (["--set", "run.dt=1e-12"], r"run.dt = 1e-12 s is 4e\+13 steps .* days"),
    (["--set", "run.steps=100000000000000"], "run.steps = 100000000000000 is .* days"),
    (["--set", "output.bin_width=1e-9"], "output.bin_width = 1e-09 m cuts the bed .* slabs"),
]


@pytest.mark.parametrize("args,message", REFUSED)
def test_refused_in_one_line_with_the_numbers_and_nothing_written(monkeypatch, capsys, tmp_path, args, message):
    out = tmp_path / "o"
    code, err = run_cli(monkeypatch, capsys, "run", *args, "--out", str(out), "--quiet")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert __import__("re").search(message, err), err
    assert not out.exists()


def test_memory_refusal_follows_the_free_memory(monkeypatch):
    cfg = Config.from_dict({"particles": {"per_area": 5.0}})  # 500 spheres: ~1.3 MB
    resources.check_simulation(cfg)
    monkeypatch.setattr(resources, "available_memory", lambda: 1_000_000)
    with pytest.raises(ChuteflowError, match="500 spheres .* need about"):
        Simulation(cfg)
