"""Sweeps: the sweep file, the table, a killed sweep started again, failing cases, a real Dask cluster."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr
from matplotlib.figure import Figure

from chuteflow import ChuteflowError, Config
from chuteflow.sweep import (
    SweepSpec,
    case_hash,
    make_case,
    plot_depth_profiles,
    plot_regime_map,
    plot_velocity_vs_depth,
    run_case_task,
    run_sweep,
    to_dataset,
)

#: a case of ~50 spheres that runs in a fraction of a second (most of a case is the process start)
TINY = {"particles": {"per_area": 2.0}, "chute": {"length": 0.005, "width": 0.005},
        "run": {"duration": 0.02, "steady_window": 0.02},
        "output": {"timeseries_interval": 0.0005, "plots": False, "order": False, "snapshot_interval": 1.0,
                   "checkpoint_interval": 1.0, "vtu": False}}

TOML = """
name = "tiny"
[base]
particles = { per_area = 2.0 }
chute = { length = 0.005, width = 0.005 }
run = { duration = DURATION, steady_window = 0.02 }
output = { timeseries_interval = 0.0005, plots = false, order = false, snapshot_interval = 1.0, vtu = false }
"""


def _processes_mentioning(text: str) -> list[int]:
    pids = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit() and int(p.name) != os.getpid():
            try:
                if text in (p / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace"):
                    pids.append(int(p.name))
            except OSError:
                pass
    return pids


# ---- the sweep file -------------------------------------------------------------------------------
def test_grid_times_cases_times_seeds_with_equal_configs_once():
    spec = SweepSpec.from_dict({"base": TINY, "grid": {"contact": {"restitution": [0.75, 0.95]}},
                                "cases": [{"contact.friction": 0.4, "label": "a"}, {"contact": {"friction": 0.5}}],
                                "seeds": [0, 1]})
    cases = spec.expand()
    assert len(cases) == 8 and all(c.ok for c in cases)
    assert len({c.key for c in cases}) == 8 and all(len(c.key) == 12 for c in cases)
    assert spec.parameters == ["contact.restitution", "contact.friction", "init.seed"]
    assert {c.config.init.seed for c in cases} == {0, 1} and cases[0].label == "a"
    # equal effective configs are one case (0.4 is the default friction)
    dup = SweepSpec.from_dict({"base": TINY, "cases": [{"contact.friction": 0.4}, {}]}).expand()
    assert len(dup) == 1
    assert make_case(TINY, {"contact.friction": 0.4}).key == case_hash(dup[0].config)


def test_sweep_file_base_path_and_structure_errors(tmp_path):
    (tmp_path / "base.toml").write_text("[particles]\nper_area = 2.0\n")
    (tmp_path / "s.toml").write_text('base = "base.toml"\nseeds = [3]\n[grid]\n"chute.angle" = [15, 20]\n')
    spec = SweepSpec.from_toml(tmp_path / "s.toml")
    assert spec.name == "s" and spec.base == {"particles": {"per_area": 2.0}}
    assert [c.config.chute.angle for c in spec.expand()] == [15, 20]
    for data, match in (({"grid": {"chute.angle": 15}}, "non-empty list"),
                        ({"seeds": [-1]}, "seeds"),
                        ({"bogus": 1}, "unknown key"),
                        ({"base": {"contact": {"friction": -1}}}, "sweep base: contact.friction"),
                        ({"grid": {"chute.angle": [15]}, "cases": [{"chute.angle": 20}]}, "both in"),
                        ({"name": "../../x"}, "plain folder name"),
                        ({"name": "/tmp/x"}, "plain folder name"),
                        ({"name": ".hidden"}, "plain folder name")):
        with pytest.raises(ChuteflowError, match=match):
            SweepSpec.from_dict(data)
    with pytest.raises(ChuteflowError, match="does not exist"):
        SweepSpec.from_toml(tmp_path / "missing.toml")
    (tmp_path / "latin1.toml").write_bytes('name = "caf\xe9"\n'.encode("latin-1"))
    (tmp_path / "broken.toml").write_text("[grid\n")
    (tmp_path / "base_missing.toml").write_text('base = "nope.toml"\n')
    for name, match in (("latin1.toml", "not UTF-8"), ("broken.toml", "not valid TOML"),
                        ("base_missing.toml", "sweep base = 'nope.toml': config file .* does not exist")):
        with pytest.raises(ChuteflowError, match=match):
            SweepSpec.from_toml(tmp_path / name)


def test_cli_reports_a_missing_sweep_file_in_one_line(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "chuteflow.cli", "sweep", str(tmp_path / "nope.toml")],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "does not exist" in proc.stderr and "Traceback" not in proc.stderr


# ---- the table ------------------------------------------------------------------------------------
def _table(rows):
    return pd.DataFrame(rows)


def test_dataset_is_a_grid_when_the_cases_form_a_product_else_a_case_dimension():
    full = _table([{"case": f"c{i}{j}", "status": "done", "regime": "steady", "contact.friction": mu,
                    "particles.per_area": n, "mean_velocity": mu * n} for i, mu in enumerate((0.4, 0.5))
                   for j, n in enumerate((2.5, 5.0, 10.0))])
    ds = to_dataset(full, ["contact.friction", "particles.per_area"])
    assert dict(ds.sizes) == {"contact.friction": 2, "particles.per_area": 3}
    assert float(ds["mean_velocity"].sel({"contact.friction": 0.5, "particles.per_area": 10.0})) == 5.0
    ragged = full.iloc[:5]
    ds = to_dataset(ragged, ["contact.friction", "particles.per_area"])
    assert dict(ds.sizes) == {"case": 5} and "contact.friction" in ds.coords
    assert list(ds["regime"].values) == ["steady"] * 5


def test_sweep_figures_are_figure_objects():
    t = _table([{"particles.per_area": n, "contact.restitution": e, "contact.friction": 0.4, "chute.angle": a,
                 "mean_velocity": 0.3 * n ** 0.5 + e, "regime": r, "status": "done"}
                for n in (1.24, 2.5, 5.0) for e in (0.75, 0.95) for a, r in ((17.0, "steady"), (25.0, "accelerating"))])
    for fig in (plot_velocity_vs_depth(t), plot_regime_map(t, "chute.angle", "contact.friction"),
                plot_regime_map(t, "particles.per_area", "contact.friction"),
                plot_depth_profiles(["/nonexistent/a", "/nonexistent/b"], ["a", "b"])):
        assert isinstance(fig, Figure) and fig.axes



@pytest.mark.parametrize("x,kw", [("chute.angle", {}), ("particles.per_area", {"tan_angle": 17.0})])
def test_regime_map_legend_lies_outside_the_axes(x, kw):
    """The legend's markers are no cases: the legend sits beside the axes, not over the data, and inside the
    figure (the constrained layout makes room for it)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    t = _table([{"particles.per_area": n, "contact.friction": mu, "chute.angle": a, "regime": r, "status": "done"}
                for n in (1.24, 5.0) for a in (15.0, 25.0)
                for mu, r in ((0.2, "accelerating"), (0.5, "steady"), (0.9, "arrested"))])
    fig = plot_regime_map(t, x, "contact.friction", title="regimes", **kw)
    FigureCanvasAgg(fig).draw()
    renderer = fig.canvas.get_renderer()
    (ax,) = fig.axes
    legend = ax.get_legend()
    assert legend is not None and len(legend.get_texts()) >= 5  # three regimes and the two tan lines
    box, axes = legend.get_window_extent(renderer), ax.get_window_extent(renderer)
    assert not box.overlaps(axes), (box, axes)
    assert box.x0 >= axes.x1  # to the right of the axes
    assert fig.bbox.x0 <= box.x0 and box.x1 <= fig.bbox.x1 and fig.bbox.y0 <= box.y0 and box.y1 <= fig.bbox.y1


# ---- running ---------------------------------------------------------------------------------------
def test_killed_sweep_started_again_redoes_nothing_finished(tmp_path):
    """SIGKILL the sweep after its first case finished; the rerun skips the finished ones and completes."""
    sweep = tmp_path / "kill.toml"
    sweep.write_text(TOML.replace("DURATION", "0.05") + '[grid]\n"contact.friction" = [0.4, 0.45, 0.5]\n')
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "chuteflow.cli", "sweep", str(sweep), "--workers", "1",
                             "--out", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    t0 = time.time()
    finished: list[Path] = []
    while not finished and time.time() - t0 < 600 and proc.poll() is None:
        finished = list(out.glob("cases/*/summary.json"))
        time.sleep(0.05)
    # 600 s: a hang guard (the first case compiles the kernels after an edit), not a speed target
    assert finished, proc.stderr.read().decode() if proc.poll() is not None else "no case finished in 600 s"
    proc.kill()
    proc.wait(timeout=30)
    # the worker and its case process notice and stop (the case writes its checkpoint)
    t0 = time.time()
    while _processes_mentioning(str(out)) and time.time() - t0 < 30:
        time.sleep(0.2)
    assert not _processes_mentioning(str(out))
    before = {p.parent.name: p.stat().st_mtime_ns for p in out.glob("cases/*/summary.json")}
    assert 1 <= len(before) < 3
    result = run_sweep(SweepSpec.from_toml(sweep), out, workers=1, quiet=True)
    assert list(result.table["status"]) == ["done"] * 3
    assert result.skipped == len(before) and result.ran == 3 - len(before)
    for key, mtime in before.items():
        assert (out / "cases" / key / "summary.json").stat().st_mtime_ns == mtime, key
    csv = pd.read_csv(out / "sweep.csv")
    assert len(csv) == 3 and {"regime", "mean_velocity", "energy.normal_fraction", "contact.friction"} <= set(csv)
    ds = xr.load_dataset(out / "sweep.nc")
    assert dict(ds.sizes) == {"contact.friction": 3}
    # runs of 0.02 s reach no verdict: no steady average (NaN), but their final speeds are recorded
    assert (csv["regime"] == "undecided").all() and np.isnan(ds["mean_velocity"].values).all()
    assert np.isfinite(ds["final_mean_velocity"].values).all()


def test_invalid_override_is_reported_and_the_rest_complete(tmp_path):
    spec = SweepSpec.from_dict({"name": "bad", "base": TINY, "cases": [
        {"contact.friction": 0.45}, {"contact.frcition": 0.5}, {"contact.friction": -1.0}]})
    result = run_sweep(spec, tmp_path / "out", workers=1, quiet=True)
    t = result.table.set_index("contact.friction", drop=False)
    assert list(result.table["status"]) == ["done", "failed", "failed"]
    errors = list(result.table["error"])
    assert "contact.frcition: unknown key" in errors[1]
    assert errors[2].startswith("contact.friction = -1.0")
    for _, row in result.table.iloc[1:].iterrows():
        assert (tmp_path / "out" / row["dir"] / "error.txt").read_text().strip() == row["error"]
    # the table carries each case's own verdict: the finished one's from its summary, the failed ones "failed"
    done = json.loads((tmp_path / "out" / result.table["dir"].iloc[0] / "summary.json").read_text())
    assert t["regime"].iloc[0] == done["regime"] and done["stop_reason"]
    assert list(result.table["regime"].iloc[1:]) == ["failed", "failed"]
    assert len(pd.read_csv(tmp_path / "out" / "sweep.csv")) == 3


def test_a_case_that_fails_in_its_process_gets_error_txt(tmp_path):
    d = tmp_path / "cases" / "broken"
    d.mkdir(parents=True)
    (d / "case.json").write_text(json.dumps({"config": {"contact": {"friction": -2}}}))
    r = run_case_task(str(d), {"*": 1})
    assert r["status"] == "failed" and r["error"].startswith("contact.friction = -2")
    assert (d / "error.txt").is_file() and json.loads((d / "run.json").read_text())["exit_status"] == 1


@pytest.fixture
def dask_cluster(tmp_path):
    """A Dask scheduler and two worker processes on 127.0.0.1; all killed afterwards."""
    sf = tmp_path / "scheduler.json"
    procs = []
    kw = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "start_new_session": True, "cwd": tmp_path}
    try:
        dask = [sys.executable, "-m", "dask"]
        procs.append(subprocess.Popen([*dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                                       "--scheduler-file", str(sf)], **kw))
        t0 = time.time()
        while not sf.is_file() and time.time() - t0 < 60:
            time.sleep(0.1)
        time.sleep(0.2)
        address = json.loads(sf.read_text())["address"]
        for i in range(2):
            procs.append(subprocess.Popen([*dask, "worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                                           "--host", "127.0.0.1", "--name", f"w{i}", "--memory-limit", "0"], **kw))
        from distributed import Client

        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
            workers = set(client.scheduler_info(n_workers=-1)["workers"])
        yield address, workers
    finally:  # workers first, then the scheduler; whatever is left after 10 s is killed
        for group in (procs[1:], procs[:1]):
            for p in group:
                if p.poll() is None:
                    os.killpg(p.pid, signal.SIGTERM)
            t0 = time.time()
            while any(p.poll() is None for p in group) and time.time() - t0 < 10:
                time.sleep(0.1)
            for p in group:
                if p.poll() is None:
                    os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=10)


def test_sweep_on_a_dask_scheduler_with_two_worker_processes(tmp_path, dask_cluster):
    address, workers = dask_cluster
    assert len(workers) == 2
    spec = SweepSpec.from_dict({"name": "remote", "base": TINY, "grid": {"contact.friction": [0.4, 0.5]}})
    result = run_sweep(spec, tmp_path / "out", scheduler=address, quiet=True)
    assert list(result.table["status"]) == ["done", "done"]
    assert set(result.table["worker"]) == workers  # both worker processes ran a case
    for d in result.table["dir"]:
        summary = json.loads((tmp_path / "out" / d / "summary.json").read_text())
        assert summary["provenance"]["threads"] == 1  # 2 cores / 2 Dask threads on this host


def test_local_cluster_has_no_worker_time_to_live():
    """A suspended sweep (laptop sleep, SIGSTOP) must not come back with its workers declared dead: the local
    cluster's scheduler runs no check for silent workers (distributed.scheduler.worker-ttl)."""
    from rich.console import Console

    from chuteflow.sweep.run import dask_client

    with dask_client(None, 1, 1, Console(quiet=True)) as (client, threads):
        assert client.cluster.scheduler.worker_ttl is None
        assert "worker-ttl" not in client.cluster.scheduler.periodic_callbacks
        assert set(threads) == {"*"}


def test_case_keys_issued_before_base_friction_followed_the_contacts_are_kept():
    """Keys of the code where base.friction defaulted to 0.4 on its own (8146c65): the default case, a case that
    set both, and one that set the base's alone; a case whose base now follows contact.friction = 0.5 is a
    different case, with a key of its own."""
    assert case_hash(Config()) == "4fc3a5949a5e"
    assert case_hash(Config.from_dict({"contact": {"friction": 0.5}, "base": {"friction": 0.4}})) == "53359047b732"
    assert case_hash(Config.from_dict({"base": {"friction": 0.4}})) == "4fc3a5949a5e"
    assert case_hash(Config.from_dict({"contact": {"friction": 0.5}})) != "53359047b732"
