"""The run loop: regimes, resume, signals, checkpoints and the files users open."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from chuteflow import ChuteflowError, Config, Simulation, neighbors
from chuteflow.io.dump import read_dump_frame
from chuteflow.runner import resume_case, run_case
from chuteflow.simulation import load_checkpoint

SMALL = {"particles": {"per_area": 2.0}, "chute": {"length": 0.005, "width": 0.005},
         "output": {"timeseries_interval": 0.005, "snapshot_interval": 0.05, "checkpoint_interval": 0.02,
                    "plots": False, "order": False}}


def small(**extra) -> Config:
    data = json.loads(json.dumps(SMALL))
    for section, values in extra.items():
        data.setdefault(section, {}).update(values)
    return Config.from_dict(data)


def test_low_friction_accelerates_and_stops_early(tmp_path):
    cfg = small(contact={"friction": 0.2}, base={"friction": 0.2}, init={"mean_velocity": 0.2},
                run={"duration": 2.0, "steady_window": 0.4})
    s = run_case(cfg, tmp_path / "acc", quiet=True)
    assert s["regime"] == "accelerating"
    assert s["stop_reason"] == "accelerating" and s["simulated_time"] < 2.0
    a = s["evidence"]["accelerating"]
    assert a["acceleration_low"] > a["acceleration_tolerance"] > 0
    assert a["acceleration_ratio"] > 0.5  # of g (sin - mu cos), the sliding bed's (>= 1 on average)
    assert s["mean_velocity"] is None and s["final_mean_velocity"] > 0.2  # no steady average


@pytest.mark.mainjob
def test_default_run_is_steady_only_once_settled_and_balances_its_base_traction(default_run):
    """The main job (``chuteflow run``: the paper's base case, 500 spheres, up to 40 s; ~8-15 min; run once
    for this and ``tests/test_cli.py``).

    Its mean velocity falls from the 1 m/s start to ~0.8 m/s (a relaxation U + A exp(-t/tau), tau ~ 0.2 s)
    and then wanders by ~3 %.  It is steady only after it stopped falling: what is left of the fitted
    relaxation at the window's start is inside the flow's own fluctuations (2 sd of U over the averaging
    window), and the mean over the first second of the steady window is within 3 % of that of the averaging
    window (the old detector called it steady from 0.18 s, while it still fell from 0.87 to 0.79 m/s: 3.4 sd
    left); and over the averaging window the base traction ratio -F_x/F_z of the plane is within 1.5 % of tan
    17 deg (the momentum balance of a steady bed).  The verdict is confirmed over the whole steady span, and
    the averages carry 95 % intervals."""
    out, s, _ = default_run  # the CLI's run of the built-in default (conftest.py)
    cfg = Config()
    assert s["regime"] == "steady" and s["steady_confirmed"] is True
    t0, t1 = s["steady_from"], s["steady_detected_at"]
    assert 0.0 < t0 < t1 <= cfg.run.duration - cfg.run.averaging + 0.02
    import xarray as xr
    from scipy.optimize import curve_fit

    ts = xr.open_dataset(out / "timeseries.nc")
    t, u = ts["time"].values, ts["mean_velocity"].values
    first = u[(t >= t0) & (t < t0 + 1.0)].mean()
    avg = s["intervals"]["mean_velocity"]
    early = t < 3.0
    (_, a, tau_relax), _ = curve_fit(lambda x, c, a, tau: c + a * np.exp(-x / tau), t[early], u[early],
                                     p0=(0.8, 0.2, 0.2))
    window = (t >= s["averaging"]["t_start"]) & (t <= s["averaging"]["t_end"])
    assert 0.05 < tau_relax < 1.0 and abs(a) * np.exp(-t0 / tau_relax) < 2.0 * u[window].std()
    assert abs(first / avg["mean"] - 1.0) < 0.03
    assert u[t < 0.4].mean() > avg["high"]  # it was falling before
    assert avg["low"] < avg["mean"] < avg["high"] and avg["half_width"] < 0.05 * avg["mean"]  # 2 s: ~ +-3 %
    # the averaging window holds run.averaging_samples effective samples of the slowest tested series
    av = s["averaging"]
    assert av["resolved"] and av["correlation_from"] == "steady span" and av["n_eff_velocity"] >= 10 - 0.1
    assert av["t_end"] - av["t_start"] >= max(cfg.run.averaging, av["required"]) - 0.02
    tau = s["evidence"]["final_check"]["slowest_correlation_time"]
    assert av["required"] == pytest.approx(max(cfg.run.averaging, 2 * 10 * tau)) and av["correlation_time"] == tau
    blocks = xr.open_dataset(out / "profile_blocks.nc")
    assert blocks.sizes["block"] == av["blocks"] >= 4
    trac = s["base_traction"]
    assert abs(trac["relative_deviation"]) < 0.015, trac
    assert trac["ratio"] == pytest.approx(np.tan(np.radians(17.0)), rel=0.015)
    for share in ("normal_fraction", "tangential_fraction"):
        iv = s["intervals"][share]
        assert 0.1 < iv["low"] <= iv["mean"] <= iv["high"] < 0.9


def test_high_friction_arrests(tmp_path):
    """mu = 1.0 at 17 degrees on the rough (frozen-sphere) base comes to rest.

    On the flat frictional plane the same bed keeps rolling on its bottom layer (about 0.2 m/s at 5 and 10
    spheres per d^2 over 3 s): rolling meets no resistance there, see README "What we found".
    """
    cfg = small(particles={"per_area": 5.0}, base={"kind": "frozen", "friction": 1.0},
                contact={"friction": 1.0}, init={"mean_velocity": 0.3}, run={"duration": 2.0, "steady_window": 0.4})
    s = run_case(cfg, tmp_path / "arr", quiet=True)
    assert s["regime"] == "arrested" and s["stop_reason"] == "arrested" and s["simulated_time"] < 1.0
    assert s["final_mean_velocity"] < 1e-3


#: a polydisperse bed (uniform diameters in [0.7 d, 1.3 d]): its radii and masses must survive the checkpoint
POLY = {"distribution": "uniform", "spread": 0.3}
#: a bed of 5 per d^2 started slow (0.2 m/s): landed by 0.05 s, with dozens of enduring contacts
DENSE = {"per_area": 5.0}
SLOW = {"mean_velocity": 0.2}
#: Hertz-Mindlin on unequal spheres: the Mindlin history's contact-radius column must survive it too
HERTZ = {"normal": "hertz", "tangential": "mindlin", "youngs_modulus": 1e7, "damping_tangential": 0.5}


@pytest.mark.parametrize("blocks, sizes", [(False, "mono"), (True, "mono"), (True, "poly"), (True, "hertz")])
def test_resume_is_bit_identical(tmp_path, monkeypatch, blocks, sizes):
    if blocks:  # many particle blocks, so the saved blocks and cross slots matter
        monkeypatch.setattr(neighbors, "BLOCK_MIN", 8)
        monkeypatch.setattr(neighbors, "BLOCK_LAYERS", 1)
        monkeypatch.setattr(Simulation, "SORT_MIN", 0)
    # a slow bed of 5 per d^2 that has landed by 0.05 s: 70-90 of its pairs touch at 0.05 and 0.1 s (Hertz),
    # so the contact history checked below exists whatever round-off a CPU's vector paths give the start (a
    # 2 per d^2 bed at 1 m/s had 2-4 touching pairs at 0.06 s, and none on some CPUs)
    part = {**DENSE, **(POLY if sizes in ("poly", "hertz") else {})}
    law = HERTZ if sizes == "hertz" else {}
    cfg = small(run={"duration": 0.1}, particles=part, contact=law, init=SLOW)
    run_case(cfg, tmp_path / "full", quiet=True)
    # the same run stopped at 0.05 s, then resumed to 0.1 s
    run_case(small(run={"duration": 0.05}, particles=part, contact=law, init=SLOW), tmp_path / "part", quiet=True)
    resume_case(tmp_path / "part", ["run.duration=0.1"], quiet=True)
    a, _, _ = load_checkpoint(tmp_path / "full" / "checkpoint.h5")
    b, _, _ = load_checkpoint(tmp_path / "part" / "checkpoint.h5")
    assert a.step == b.step > 0
    for name in ("pos", "vel", "omg", "quat", "force", "torque", "energy", "base_hist", "radius", "mass"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert (np.ptp(a.radius) > 0.1 * a.params.radius) == (sizes != "mono")
    assert (a.pairs.history.shape[1] == 4) == (sizes == "hertz")
    assert np.count_nonzero(np.any(a.pairs.history != 0, axis=1)) >= 20  # contacts with a history to keep
    assert np.array_equal(a.pairs.history, b.pairs.history)
    assert np.array_equal(a.plan.block_start, b.plan.block_start)
    assert (a.plan.block_start.size > 3) == blocks
    fa = json.loads((tmp_path / "full" / "summary.json").read_text())
    fb = json.loads((tmp_path / "part" / "summary.json").read_text())
    assert fa["mean_velocity"] == fb["mean_velocity"] and fa["energy"] == fb["energy"]


def test_missing_and_corrupt_checkpoints_get_clear_errors(tmp_path):
    with pytest.raises(ChuteflowError, match="does not exist"):
        resume_case(tmp_path / "nothing")
    (tmp_path / "bad").mkdir()
    with pytest.raises(ChuteflowError, match="does not exist"):
        resume_case(tmp_path / "bad")
    (tmp_path / "bad" / "checkpoint.h5").write_bytes(b"\x89HDF\r\n\x1a\n" + os.urandom(200))
    with pytest.raises(ChuteflowError, match="unreadable or corrupt"):
        resume_case(tmp_path / "bad")


def test_resume_refuses_physics_changes(tmp_path):
    run_case(small(run={"duration": 0.01}), tmp_path / "r", quiet=True)
    with pytest.raises(ChuteflowError, match="contact.friction.*cannot be changed on resume"):
        resume_case(tmp_path / "r", ["contact.friction=0.9"], quiet=True)


def test_sigterm_leaves_a_checkpoint_that_resumes(tmp_path):
    out = tmp_path / "sig"
    cmd = [sys.executable, "-m", "chuteflow.cli", "run", "--out", str(out), "--quiet",
           "--set", "particles.per_area=2", "--set", "chute.length=0.005", "--set", "chute.width=0.005",
           "--set", "run.duration=5", "--set", "output.checkpoint_interval=100", "--set", "output.plots=false"]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    t0 = time.time()
    while not (out / "timeseries.nc").exists() and not (out / "snapshots").exists() and time.time() - t0 < 120:
        time.sleep(0.2)
    time.sleep(2.0)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "checkpoint written" in err and "Traceback" not in err
    sim, _, _ = load_checkpoint(out / "checkpoint.h5")
    assert 0 < sim.step
    s = resume_case(out, ["run.duration=" + repr(sim.time + 0.01)], quiet=True)
    assert s["steps"] > sim.step


def test_run_directory_holds_the_files_users_open(tmp_path):
    cfg = small(run={"duration": 0.02}, output={"plots": True, "order": True})
    s = run_case(cfg, tmp_path / "files", quiet=True)
    d = tmp_path / "files"
    for name in ("summary.json", "profiles.nc", "timeseries.nc", "checkpoint.h5", "particles.pvd",
                 "fig1.png", "timeseries.png", "config.toml"):
        assert (d / name).exists(), name
    frame = read_dump_frame(sorted((d / "snapshots").glob("dump.*"))[-1])
    sim, _, _ = load_checkpoint(d / "checkpoint.h5")
    order = np.argsort(sim.ids)
    np.testing.assert_array_equal(frame.positions, sim.state.positions[order])
    for key in ("regime", "steady_from", "mean_velocity", "mass_flux", "flow_height", "energy", "reduced",
                "provenance", "config"):
        assert key in s
    assert Config.from_toml(d / "config.toml") == cfg


def test_the_summary_says_where_the_wall_clock_went(tmp_path, capsys):
    """``timing``: stepping, rebuilds, measurements, output and the rest of this invocation, each timed where it
    happens, adding up to the total measured around the run; the CLI's last line gives the shares."""
    from rich.console import Console

    cfg = small(run={"duration": 0.05, "stop_early": False}, output={"snapshot_interval": 0.01})
    console = Console(stderr=True, width=200)
    t0 = time.perf_counter()
    s = run_case(cfg, tmp_path / "t", console=console)
    wall = time.perf_counter() - t0
    tm = s["timing"]
    parts = [tm[k] for k in ("stepping", "rebuilds", "measurements", "output", "other")]
    assert all(v > 0 for v in parts[:4]) and tm["other"] > -1e-6
    assert sum(parts) == pytest.approx(tm["total"], rel=1e-9) and tm["total"] < wall
    assert tm["stepping"] + tm["rebuilds"] == pytest.approx(s["stepping_time"], rel=1e-9)  # one invocation
    assert s["wall_time"] == pytest.approx(tm["total"], rel=1e-9) and s["wall_time"] > s["stepping_time"]
    assert sum(tm["share"].values()) == pytest.approx(1.0)
    err = capsys.readouterr().err
    assert "time: stepping" in err and "measurements" in err and "(summary.json: timing)" in err


def _looked(t, u, min_duration, every=10):
    """``runner.look`` shown a mean velocity series every ``every`` samples as a run shows it (stop_early, the
    default averaging), with ``run.min_duration``: (stop_reason, regime, last time looked, events)."""
    import types

    from chuteflow.measure.steady import RegimeDetector
    from chuteflow.runner import look, look_state

    run = types.SimpleNamespace(steady_window=0.5, averaging=2.0, averaging_samples=10, stop_early=True,
                                min_duration=min_duration)
    det = RegimeDetector(0.5, diameter=1e-3, mass=1.492e-6, gravity=9.8, angle=17.0)
    st, events = look_state(), []
    k = 0.5 * 500 * 1.492e-6 * u * u * 1.2
    for end in range(every, t.size + 1, every):
        e = look(det, st, t[:end], u[:end], k[:end], 500, None, step=end, time=float(t[end - 1]), dt=0.01,
                 run=run, averaging_steps=200)
        if e:
            events.append((e, float(t[end - 1])))
        if st.finished:
            break
    return st.stop_reason, st.regime, float(t[end - 1]), events


def test_min_duration_follows_a_steady_bed_to_it_and_still_stops_at_an_arrest():
    """A stationary 0.8 m/s series (AR(1), sd 3 %, tau_int 0.15 s) is averaged and ends at ~11 s; with
    run.min_duration = 30 s it is still steady and running at 30 s.  The same bed stopping at 18 s
    (U x exp(-(t - 18 s) / 0.3 s)) is declared steady, revoked, and ends arrested before 21 s."""
    from scipy.signal import lfilter

    rng = np.random.default_rng(3)
    t = np.arange(1, 3001) * 0.01
    phi = 29.0 / 31.0
    u = 0.8 + lfilter([1.0], [1.0, -phi], rng.standard_normal(t.size) * 0.024 * np.sqrt(1 - phi * phi))
    reason, regime, end, events = _looked(t, u, None)
    assert reason == "averaged" and end < 20.0
    reason, regime, end, events = _looked(t, u, 30.0)
    assert reason is None and regime == "steady" and end == pytest.approx(30.0)
    assert all(e != "averaged" for e, _ in events) and any(e == "declared" and at < 20 for e, at in events)
    stops = np.where(t > 18.0, u * np.exp(-(t - 18.0) / 0.3), u)
    reason, regime, end, events = _looked(t, stops, 30.0)
    assert reason == "arrested" and regime == "arrested" and 18.0 < end < 21.0
    assert [e for e, _ in events][:1] == ["declared"] and "revoked" in [e for e, _ in events]
    with pytest.raises(ChuteflowError, match="run.min_duration = 50.0 s: must be at most"):
        small(run={"duration": 40.0, "min_duration": 50.0})


def test_resume_of_a_finished_run_continues_or_says_why_not(tmp_path):
    from chuteflow.runner import Runner, _reopen

    d = tmp_path / "done"
    run_case(small(run={"duration": 0.02}), d, quiet=True)
    with pytest.raises(ChuteflowError, match="run.duration = 0.02 s leaves nothing to continue"):
        resume_case(d, quiet=True)
    with pytest.raises(ChuteflowError, match="run.duration = 0.01 s leaves nothing"):
        resume_case(d, ["run.duration=0.01"], quiet=True)
    assert "duration = 0.02" in (d / "config.toml").read_text()  # a refused resume changes no file

    def runner(overrides, **state):
        sim, obs, meta = load_checkpoint(d / "checkpoint.h5", overrides)
        st = Runner.state_from_checkpoint(sim, obs, meta, "x")
        st.update(**state)
        return Runner(sim, d, st)

    steady = {"finished": True, "regime": "steady", "stop_reason": "averaged", "steady_from": 0.0,
              "detected_at": 0.0}
    r = runner(["run.duration=1", "run.averaging=1"], detected_step=0, **steady)
    _reopen(r, "x")  # a longer run.averaging averages the same steady state for longer
    assert not r.state.finished
    r = runner(["run.duration=1", "run.averaging=0.01"], detected_step=0, **steady)
    with pytest.raises(ChuteflowError, match="after averaging its steady state for 0.02 s.*longer run.averaging"):
        _reopen(r, "x")
    # a run averaged for run.averaging, but whose slowest series (tau_int 0.01 s) asks for 2 x 10 x 0.01 s
    r = runner(["run.duration=1", "run.averaging=0.01"], detected_step=0, **steady)
    r._confirm = lambda: {"verdict": True, "slowest_correlation_time": 0.01}
    _reopen(r, "x")
    assert not r.state.finished and r.state.averaging_until == pytest.approx(0.2)
    r = runner(["run.duration=1", "run.averaging=0.01", "run.averaging_samples=1"], detected_step=0, **steady)
    r._confirm = lambda: {"verdict": True, "slowest_correlation_time": 0.01}
    with pytest.raises(ChuteflowError, match="run.averaging_samples = 1 ask for no more"):
        _reopen(r, "x")
    r = runner(["run.duration=1"], stop_reason="accelerating", regime="accelerating")
    with pytest.raises(ChuteflowError, match="as accelerating.*stop_early"):
        _reopen(r, "x")
    resume_case(d, ["run.duration=0.03"], quiet=True)
    assert "duration = 0.03" in (d / "config.toml").read_text()  # config.toml says what was run
    assert json.loads((d / "summary.json").read_text())["config"]["run"]["duration"] == 0.03


def test_the_averaging_windows_profile_blocks_merge_in_pairs_and_stay_equal(tmp_path):
    """Blocks of run.averaging / 8 s at first; at 32 blocks pairs merge and the length doubles, so a window
    of any length keeps 16-32 blocks of equal length (here 100 samples 0.01 s apart: 25 blocks of 4)."""
    from chuteflow.measure.snapshot import Snapshot
    from chuteflow.runner import Runner

    sim = Simulation(small(run={"averaging": 0.08}))
    r = Runner(sim, tmp_path)
    r.state.update(detected_at=0.0, steady_from=0.0, detected_step=0)
    r._profile(Snapshot.from_simulation(sim))
    for k in range(100):
        r._add_block(0.001 + 0.01 * k)
    blocks = r.state.profile_blocks
    assert r.state.profile_block_length == pytest.approx(0.04)
    assert [b.samples for b in blocks] == [4] * 25
    assert [b.t_start for b in blocks] == pytest.approx([0.001 + 0.04 * j for j in range(25)])


def test_thermo_lines_and_a_readable_timeseries_while_running(tmp_path):
    from chuteflow.io.netcdf import read_dataset
    from chuteflow.runner import THERMO_HEADER

    out = tmp_path / "live"
    cmd = [sys.executable, "-m", "chuteflow.cli", "run", "--out", str(out), "--quiet",
           "--set", "particles.per_area=2", "--set", "chute.length=0.005", "--set", "chute.width=0.005",
           "--set", "run.duration=5", "--set", "output.checkpoint_interval=0.01", "--set", "output.plots=false",
           "--set", "output.timeseries_interval=0.001"]
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    try:
        t0 = time.time()
        while not (out / "timeseries.nc").exists() and time.time() - t0 < 300:
            time.sleep(0.2)
        ds = read_dataset(out / "timeseries.nc")  # mid-run: written atomically at each checkpoint
        assert ds.attrs["running"] == 1 and ds.sizes["time"] >= 10
        while len((out / "log.txt").read_text().splitlines()) < 4 and time.time() - t0 < 300:
            time.sleep(0.2)
        lines = (out / "log.txt").read_text().splitlines()
        assert lines[0].startswith("# chuteflow") and lines[1] == THERMO_HEADER
        t, v, k, contacts, overlap, rate = (float(x) for x in lines[2].split()[:6])
        assert t == pytest.approx(0.01, abs=1e-9) and k > 0 and rate > 0 and contacts >= 0 and overlap >= 0
        plot = subprocess.run([sys.executable, "-m", "chuteflow.cli", "plot", str(out)], capture_output=True,
                              text=True, timeout=300)
        assert plot.returncode == 0 and "timeseries.png" in plot.stderr, plot.stderr
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=120)


def test_a_run_in_a_thread_stops_on_request_stop_with_a_checkpoint_and_resumes(tmp_path):
    """Signal handlers belong to the main thread: a case thread of an ensemble process (``python -m
    chuteflow.sweep --ensemble``) installs none and stops when the main thread's handler calls
    ``runner.request_stop``: at its next chunk's end, with a checkpoint, raising Interrupted."""
    import threading

    from chuteflow import runner
    from chuteflow.runner import Interrupted

    out = tmp_path / "run"
    caught = []

    def body():
        try:
            run_case(small(run={"duration": 0.2}), out, quiet=True)
        except Interrupted as exc:
            caught.append(exc)

    runner.request_stop(signal.SIGTERM)
    try:
        t = threading.Thread(target=body)
        t.start()
        t.join(300)
    finally:
        runner._STOP[0] = None
    assert caught and caught[0].signum == signal.SIGTERM and "stopped by SIGTERM" in str(caught[0])
    assert (out / "checkpoint.h5").is_file() and not (out / "summary.json").is_file()
    s = resume_case(out, quiet=True)
    assert s["simulated_time"] == pytest.approx(0.2, abs=1e-5)  # whole steps of dt = 2.5e-6 s


@pytest.mark.parametrize("stop_early", [True, False])
def test_stop_early_false_runs_on_past_an_averaged_steady_state(tmp_path, stop_early):
    """A steady state averaged long enough ends the run only with ``run.stop_early``; without it the run goes
    on (its next look at the steady span scheduled 25 % later) to ``run.duration``."""
    from chuteflow.runner import Runner

    sim = Simulation(small(run={"duration": 1.0, "averaging": 0.01, "stop_early": stop_early}))
    r = Runner(sim, tmp_path)
    sim.run(steps=r.averaging_steps + 1)
    r.state.update(regime="steady", steady_from=0.0, detected_at=0.0, detected_step=0)
    r._confirm = lambda: {"verdict": True, "slowest_correlation_time": 1e-4}
    r._decide()
    assert r.state.finished is stop_early
    assert r.state.stop_reason == ("averaged" if stop_early else None)
    if not stop_early:
        assert r.state.averaging_until == pytest.approx(1.25 * sim.time)


@pytest.mark.skipif(__import__("numba").config.NUMBA_NUM_THREADS < 2, reason="needs 2 numba threads")
def test_threads_above_the_idle_cores_warn_with_the_measured_cost(tmp_path, monkeypatch):
    """An explicit run.threads above the idle cores: the first steps are timed on those threads and on one,
    the warning gives both costs, and the run's bits are those of a run on one thread."""
    import chuteflow.threads

    monkeypatch.setattr(chuteflow.threads, "idle_cores", lambda *a, **k: 1)
    cfg = small(run={"steps": 100, "threads": 2})
    run_case(cfg, tmp_path / "two", quiet=True)
    log = (tmp_path / "two" / "log.txt").read_text()
    assert "warning: run.threads = 2 on 1 idle core: a step took" in log and "ms on 1 (" in log
    run_case(small(run={"steps": 100, "threads": 1}), tmp_path / "one", quiet=True)
    a, _, _ = load_checkpoint(tmp_path / "two" / "checkpoint.h5")
    b, _, _ = load_checkpoint(tmp_path / "one" / "checkpoint.h5")
    assert a.step == b.step and np.array_equal(a.pos, b.pos) and np.array_equal(a.vel, b.vel)
    assert "warning" not in (tmp_path / "one" / "log.txt").read_text()


def test_the_state_column_says_what_is_known_and_the_eta_is_an_upper_bound(tmp_path):
    from chuteflow.runner import Runner

    sim = Simulation(small(run={"duration": 1.0}))
    r = Runner(sim, tmp_path)
    assert r.state_text() == "undecided" and r.time_left() is None
    r.state.evidence = {"steady": {"from": 0.42}}
    assert r.state_text() == "testing the window from 0.42 s"
    r.state.update(steady_from=0.42, detected_at=8.61, regime="steady")
    assert r.state_text() == "steady from 0.42 s: shown at 8.61 s, averaging"
    r.state.update(finished=True, stop_reason="averaged")
    assert r.state_text() == "steady from 0.42 s: shown at 8.61 s (stop: averaged)"
    sim.run(steps=100)
    left = r.time_left()
    spent = time.perf_counter() - r._clock["start"]
    assert left == pytest.approx((r.max_steps - 100) * spent / 100, rel=0.2)


def test_console_lines_are_not_wrapped_through_a_pipe(tmp_path):
    """Through a pipe (CI, nohup) rich has no width: no line of the run may be cut at 80 columns."""
    out = subprocess.run([sys.executable, "-m", "chuteflow", "run", "--out", str(tmp_path / "r"), "--set",
                          "run.duration=0.01", "--set", "particles.per_area=1", "--set", "chute.length=0.005",
                          "--set", "chute.width=0.005", "--set", "output.plots=false"],
                         capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr
    lines = out.stderr.splitlines()
    banner = [ln for ln in lines if ln.startswith("chuteflow ") and " run: " in ln]
    assert len(banner) == 1 and len(banner[0]) > 80 and banner[0].rstrip().endswith("thread")
    done = [ln for ln in lines if ln.startswith("done: ")]
    assert len(done) == 1 and done[0].rstrip().endswith(str(tmp_path / "r"))
    assert lines[0].startswith("placing 25 spheres and loading the kernels")
