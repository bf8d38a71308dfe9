"""The deep beds as cases of the Walton study (chuteflow.reproduce.walton1993.deep): their verdict shown again
on a record, the profiles of a window's snapshots, the export, and the claims decided for each start."""

import json
import re
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from chuteflow import ChuteflowError, Simulation
from chuteflow.io.dump import write_dump
from chuteflow.measure.profiles import Profiles
from chuteflow.measure.snapshot import Snapshot
from chuteflow.reproduce import walton1993 as w
from chuteflow.reproduce.walton1993 import deep
from chuteflow.runner import run_case

from .test_reproduce import row, table
from .test_runner import small


def test_a_runs_verdict_shown_again_on_its_longer_record_is_the_runs_own(tmp_path):
    """A bed that accelerates (mu < tan theta) stops its run at its verdict; the same run with
    run.stop_early = false goes on, and ``deep.verdict`` on that longer record reaches the same verdict at the
    same look, as ``runner.look`` reached it in the first run."""
    over = dict(contact={"friction": 0.2}, base={"friction": 0.2}, init={"mean_velocity": 0.2})
    first = run_case(small(run={"duration": 2.0, "steady_window": 0.4}, **over), tmp_path / "stops", quiet=True)
    assert first["stop_reason"] == "accelerating"
    t_stop = first["simulated_time"]
    cfg = small(run={"duration": t_stop + 0.2, "steady_window": 0.4, "stop_early": False}, **over)
    run_case(cfg, tmp_path / "on", quiet=True)
    (tmp_path / "on" / "config.toml").write_text(cfg.to_toml())
    v = deep.verdict(tmp_path / "on")
    assert v["regime"] == "accelerating" and v["stop_reason"] == "accelerating"
    assert v["record"] == pytest.approx(t_stop + 0.2, abs=0.006)
    assert v["end"] == pytest.approx(t_stop, abs=1e-9)
    assert v["final_mean_velocity"] == pytest.approx(first["final_mean_velocity"], rel=1e-12)


def _surge_record(path, ramp: float, u_inf=2.0, tau=0.8, duration=40.0, seed=3, decline=0.0):
    """A synthetic deep-run record: a bed that accelerates at 0.9 g sin(17 deg) from 1 m/s for ``ramp`` s (a
    crystal sliding on a rolling layer), then relaxes to ``u_inf`` as U_inf + A exp(-(t - ramp) / tau), with
    AR(1) noise (sd 3 % of U, tau_int 0.15 s; layers 1 %); sampled every 0.01 s as the runs record.  Returns
    (t, the noiseless U)."""
    import xarray as xr
    from scipy.signal import lfilter

    rng = np.random.default_rng(seed)
    t = np.arange(1, int(round(duration / 0.01)) + 1) * 0.01
    top = 1.0 + 0.9 * 9.8 * np.sin(np.radians(17.0)) * ramp
    clean = np.where(t < ramp, 1.0 + (top - 1.0) * t / ramp, u_inf + (top - u_inf) * np.exp(-(t - ramp) / tau))
    clean = clean - decline * np.clip(t - ramp, 0.0, None)  # a bed still slowing (m/s^2)
    phi = 29.0 / 31.0

    def noise():
        return lfilter([1.0], [1.0, -phi], rng.standard_normal(t.size) * np.sqrt(1 - phi * phi))

    u = clean * (1 + 0.03 * noise())
    data = {"mean_velocity": u, "kinetic": 0.5 * 500 * 1.492e-6 * u * u * 1.2 * (1 + 0.02 * noise())}
    for j in range(4):
        data[f"velocity_layer_{j + 1}"] = u * (0.8 + 0.1 * j) * (1 + 0.01 * noise())
        data[f"solids_fraction_layer_{j + 1}"] = 0.58 - 0.05 * j + 0.005 * noise()
    path.mkdir(parents=True)
    cfg = small(run={"duration": duration, "steady_window": 0.5, "averaging": 2.0, "stop_early": False})
    (path / "config.toml").write_text(cfg.to_toml())
    (path / "summary.json").write_text(json.dumps({"particles": 500}))
    xr.Dataset({k: ("time", v) for k, v in data.items()}, coords={"time": t}).to_netcdf(
        path / "timeseries.nc", engine="h5netcdf")
    return t, clean


def test_a_bed_that_surges_then_settles_is_decided_on_the_record_after_the_stop(tmp_path):
    """A record that accelerates for 6 s, then relaxes to 2 m/s (tau 0.8 s): the runner's look stops it as
    accelerating during the surge; the record after the stop, looked at as a run from there, is steady, its
    window starting where the relaxation left is below the reported half-width, its interval covering 2 m/s.
    The verdict is that phase's, and ``early`` and the report's note name the stop.  A bed that accelerates
    throughout keeps the runner's verdict, each phase after the stop accelerating again."""
    t, clean = _surge_record(tmp_path / "surge", ramp=6.0)
    v = deep.verdict(tmp_path / "surge")
    first, *later = v["phases"]
    assert first["regime"] == "accelerating" and 1.0 < first["at"] < 6.0
    assert later and later[0]["from"] == pytest.approx(first["at"] + 0.01, abs=1e-9)
    assert v["regime"] == "steady" and v["stop_reason"] == "averaged" and later[-1]["stop_reason"] == "averaged"
    assert v["early"] == {"regime": "accelerating", "at": first["at"]} and v["record"] == pytest.approx(40.0)
    iv = v["averages"]["intervals"]["mean_velocity"]
    assert iv["low"] < 2.0 < iv["high"]
    left = (clean[t < 6.0].max() - 2.0) * np.exp(-(v["steady_from"] - 6.0) / 0.8)
    assert v["steady_from"] > 6.0 and left < iv["half_width"]
    (tmp_path / "runs" / "N40-v1").mkdir(parents=True)
    (tmp_path / "runs" / "N40-v1" / "summary.json").write_text(json.dumps(
        {"early": v["early"], "regime": "steady", "steady_from": v["steady_from"],
         "steady_detected_at": v["detected_at"]}))
    note = deep.early_note(tmp_path / "runs")
    assert note is not None and f"N40-v1 was accelerating at {first['at']:.4g} s" in note
    assert f"steady from {v['steady_from']:.4g} s" in note
    _surge_record(tmp_path / "runaway", ramp=41.0, duration=20.0)
    v = deep.verdict(tmp_path / "runaway")
    assert v["regime"] == "accelerating" and v["early"] is None and v["end"] < 6.0
    assert len(v["phases"]) >= 2 and all(ph["regime"] == "accelerating" for ph in v["phases"][:-1])
    # how fast it went: over the later half of the whole record, not of the part before the first stop
    assert v["late"]["window"][0] == pytest.approx(10.0, abs=0.01) and v["late"]["window"][1] == pytest.approx(20.0)
    assert v["late"]["mean_velocity"]["mean"] > v["final_mean_velocity"]
    assert deep.early_note(tmp_path / "none") is None
    # a surge, then a bed that slows all along (neither steady nor accelerating over the 34 s after the stop):
    # the record contradicts the accelerating verdict, so the case is undecided, the early stop named
    _surge_record(tmp_path / "wanders", ramp=6.0, decline=0.02)
    v = deep.verdict(tmp_path / "wanders")
    first, *later = v["phases"]
    assert first["regime"] == "accelerating" and later[-1]["regime"] == "undecided"
    assert v["regime"] == "undecided" and v["stop_reason"] is None and v["early"]["regime"] == "accelerating"
    assert v["late"]["window"][0] == pytest.approx(20.0, abs=0.01)
    (tmp_path / "runs" / "N40-v1" / "summary.json").write_text(json.dumps(
        {"early": v["early"], "regime": v["regime"], "record": v["record"]}))
    assert "is undecided to its end (40 s), and so is the case" in deep.early_note(tmp_path / "runs")


def test_a_steady_run_without_its_windows_snapshots_exports_its_averages_and_says_it_has_no_profiles(tmp_path):
    """A run carried to another machine without its snapshots (``docs/studies/state.sh``) is still a case: its
    verdict and intervals come from its time series, and its summary says why it has no profiles."""
    _surge_record(tmp_path / "N40-v1", ramp=6.0)
    (tmp_path / "runs" / "N40-v1").mkdir(parents=True)
    (tmp_path / "runs" / "N40-v1" / "profiles.nc").write_text("stale")  # an earlier export's: not kept
    deep.export(tmp_path / "N40-v1", tmp_path / "runs" / "N40-v1")
    s = json.loads((tmp_path / "runs" / "N40-v1" / "summary.json").read_text())
    assert s["regime"] == "steady" and s["intervals"]["mean_velocity"]["low"] < 2.0 < s["intervals"][
        "mean_velocity"]["high"]
    assert s["profiles"].startswith("none: ") and "0 snapshots" in s["profiles"]
    assert not (tmp_path / "runs" / "N40-v1" / "profiles.nc").exists()


def test_profiles_of_a_snapshot_equal_the_runners_own_profiles(tmp_path):
    """The profiles ``window_profiles`` computes from a dump are those the runner computes from the live
    state (``Snapshot.from_simulation``): same slabs, velocity, solids fraction and crystal-like fraction to
    round-off (the dump prints floats exactly)."""
    cfg = small(output={"order": True})
    sim = Simulation(cfg)
    sim.run(steps=200)
    snap = Snapshot.from_simulation(sim)
    p = cfg.resolved()
    top = float(np.max(snap.positions[:, 2] + snap.radii))
    live = Profiles(top + 2 * p.diameter, cfg.output.bin_width, diameter=p.diameter, order=True)
    live.compute(**snap.profile_args())
    run = tmp_path / "run"
    (run / "snapshots").mkdir(parents=True)
    (run / "config.toml").write_text(cfg.to_toml())
    write_dump(run / "snapshots" / "dump.0000000200.lammpstrj", sim.state, sim.step, p.length, p.width,
               time=sim.time)
    whole, parts = deep.window_profiles(run, sim.time - 1e-6, sim.time + 1e-6, blocks=1)
    av = whole.average
    assert whole.samples == 1 and len(parts) == 1 and parts[0].samples == 1
    assert np.array_equal(av.edges, live.edges)
    for name in ("solids_fraction", "velocity", "crystalline_fraction"):
        a, b = np.asarray(getattr(av, name)), np.asarray(getattr(live, name))
        assert np.allclose(a, b, rtol=1e-12, atol=1e-15, equal_nan=True), name
    with pytest.raises(ValueError, match="fewer than the 2 blocks"):
        deep.window_profiles(run, 0.0, sim.time + 1.0, blocks=2)
    # a window that had more snapshots than are left (a run carried without its earlier ones) is refused
    every = cfg.output.snapshot_interval
    with pytest.raises(ValueError, match=f"1 snapshots in .* of the 2 it had \\(one every {every:g} s\\)"):
        deep.window_profiles(run, sim.time - 1e-6, sim.time + 2 * every, blocks=1)


def test_state_of_names_the_start_and_refuses_others():
    assert deep.state_of("N20-K10-fast") == "fast" and deep.state_of("N40-v1") == "v1"
    with pytest.raises(ValueError, match="must end in one of -fast, -v1"):
        deep.state_of("N20")


def _deep(n, state, **kw):
    r = row(n, **kw)
    r.update(case=f"{r['case']}-{state}", state=state, v0=1.0 if state == "v1" else 2.0)
    return r


def test_the_deep_runs_stand_in_for_the_studys_deep_beds_both_starts_designated():
    runs = table(row(5.0), row(10.0, "undecided"), row(20.0, "undecided"))
    runs["designated"] = [True, True, True]
    got = deep.merge(runs, table(_deep(10.0, "fast"), _deep(10.0, "v1")))
    assert sorted(got["N"]) == [5.0, 10.0, 10.0]
    assert got["designated"].all() and set(got["state"].dropna()) == {"fast", "v1"}
    assert deep.merge(runs, table()).equals(runs)


def test_claims_are_decided_for_each_start_and_joined():
    """A claim that the two starts decide alike keeps its verdict; one decided one way for one start and the
    other way for the other 'depends on the state'; one the other start leaves open is inconclusive."""
    shallow = [row(n) for n in (1.24, 2.5, 5.0)]
    plug = _deep(10.0, "fast", plug=True)
    no_plug = _deep(10.0, "v1", plug=False, plug_blocks=0.0)
    got = dict((c.id, o) for c, o in w.evaluate_by_state(table(*shallow, plug, no_plug)))
    o = got["deep-plug"]
    assert o.verdict == w.DEPENDS
    assert "started at 1.25 x the expected speed" in o.measured and "started at 1 m/s" in o.measured
    assert "(holds)" in o.measured and "(does not hold)" in o.measured
    both = dict((c.id, o) for c, o in w.evaluate_by_state(table(*shallow, plug, _deep(10.0, "v1", plug=True))))
    assert both["deep-plug"].verdict == w.HOLDS
    open_ = dict((c.id, o) for c, o in w.evaluate_by_state(table(*shallow, plug, _deep(10.0, "v1",
                                                                                      regime="undecided"))))
    assert open_["deep-plug"].verdict == w.INCONCLUSIVE
    # claims on shallow beds alone are the same for both starts: one outcome, as without the deep runs
    alone = dict((c.id, o) for c, o in w.evaluate_claims(table(*shallow)))
    assert got["shallow-velocity"] == alone["shallow-velocity"]
    # a table without two starts is evaluated once
    once = w.evaluate_by_state(table(*shallow, plug))
    assert [o for _, o in once] == [o for _, o in w.evaluate_claims(table(*shallow, plug))]


def test_export_writes_a_case_the_study_table_reads(tmp_path):
    """An exported run that is not steady: its summary says so, with no averages and no profiles, and the
    study table reads it as a case of its own config."""
    over = dict(contact={"friction": 0.2}, base={"friction": 0.2}, init={"mean_velocity": 0.2})
    cfg = small(run={"duration": 0.6, "steady_window": 0.4, "stop_early": False}, **over)
    run_case(cfg, tmp_path / "N10-fast", quiet=True)
    (tmp_path / "N10-fast" / "config.toml").write_text(cfg.to_toml())
    dest = tmp_path / "runs"
    deep.export(tmp_path / "N10-fast", dest / "N10-fast")
    s = json.loads((dest / "N10-fast" / "summary.json").read_text())
    assert s["regime"] != "steady" and s["intervals"] == {} and s["averaging"] is None
    # the later half's mean profile, for the figures: not a steady average, and not read by the claims
    from chuteflow.sweep import read_profile

    prof = read_profile(dest / "N10-fast")
    assert prof is not None and not prof.averaged and not (dest / "N10-fast" / "profile_blocks.nc").exists()
    sweep = deep.deep_sweep(dest)
    assert list(sweep["case"]) == ["N10-fast"] and list(sweep["state"]) == ["fast"]
    t = w.study_table(sweep, dest, w.FULL)
    assert t.loc[0, "N"] == cfg.particles.per_area and t.loc[0, "regime"] == s["regime"]
    assert t.loc[0, "state"] == "fast" and not np.isfinite(float(t.loc[0].get("shear_thickness_d", np.nan)))
    # how fast it went over the later half of its whole record (it goes on past the accelerating verdict at
    # simulated_time), with an interval (claim 12's "not the slowest")
    late = s["late"]["mean_velocity"]
    assert s["simulated_time"] < s["record"] and len(s["phases"]) >= 2
    assert late["low"] < late["mean"] < late["high"] and s["late"]["window"][0] == pytest.approx(
        0.5 * s["record"], abs=0.006)
    assert t.loc[0, "v_late"] == pytest.approx(late["mean"] / 1.0) and t.loc[0, "v_late_lo"] == late["low"]
    # the report with these runs in place of the study's deep beds: copied beside it, named in its account
    study = tmp_path / "study"
    study.mkdir()
    md = w.report(study, w.FULL, pd.DataFrame(columns=["case", "dir", "status", "regime"]), deep=dest)
    text = md.read_text()
    assert (study / "deep" / "N10-fast" / "summary.json").is_file()
    assert "deep study's runs" in text and "N10-fast" in (study / "cases.csv").read_text()
    with pytest.raises(ChuteflowError,
                       match="the deep runs are beds of the full study"):
        w.report(study, w.QUICK, pd.DataFrame(columns=["case", "dir", "status", "regime"]), deep=dest)


def test_deep_without_exported_runs_is_one_clear_error(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "chuteflow.cli", "reproduce", "walton1993", "--report-only",
                           "--out", str(tmp_path / "study"), "--deep", str(tmp_path / "none")],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    proc = subprocess.run([sys.executable, "-m", "chuteflow.cli", "reproduce", "silbert2001", "--report-only",
                           "--out", str(tmp_path / "study"), "--deep", str(tmp_path)], capture_output=True, text=True)
    assert proc.returncode == 2 and "only the walton1993 study has deep runs" in proc.stdout + proc.stderr
    assert "Traceback" not in proc.stdout + proc.stderr


def test_the_polydisperse_control_is_kept_out_of_the_claims_and_says_what_it_changes():
    """The control's beds (sizes != monodisperse) are split from the deep runs; put in place of the equal
    spheres of their depth and start, the claims are decided again and those that change are named."""
    from chuteflow.reproduce.walton1993.report import control_note

    shallow = [dict(row(n), sizes="monodisperse") for n in (1.24, 2.5, 5.0)]
    mono = [dict(_deep(10.0, s, plug=True), sizes="monodisperse") for s in ("fast", "v1")]
    poly = [dict(_deep(10.0, s, plug=False, plug_blocks=0.0), sizes="uniform 0.1") for s in ("fast", "v1")]
    keep, control = deep.split_control(table(*mono, *poly))
    assert list(keep["sizes"]) == ["monodisperse"] * 2 and list(control["sizes"]) == ["uniform 0.1"] * 2
    runs = table(*shallow, *mono)
    swapped = deep.with_control(runs, control)
    assert len(swapped) == len(runs) and (swapped.loc[swapped["N"] == 10.0, "sizes"] == "uniform 0.1").all()
    results = w.evaluate_by_state(runs)
    assert dict((c.id, o.verdict) for c, o in results)["deep-plug"] == w.HOLDS
    note = control_note(results, swapped)
    assert "claim 6 (deep-plug): holds with equal spheres, does not hold with the polydisperse beds (it depends" \
        in note
    same = control_note(results, deep.with_control(runs, deep.split_control(table(*[
        dict(_deep(10.0, s, plug=True), sizes="uniform 0.1") for s in ("fast", "v1")]))[1]))
    kept = re.search(r"claims ([0-9, ]+) keep their verdicts", same)
    assert "claim 6 (deep-plug)" not in same and kept and "6" in kept.group(1).split(", ")
    # a claim inconclusive with both says nothing of the crystallisation
    verdicts = dict((c.id, o.verdict) for c, o in results)
    if w.INCONCLUSIVE in verdicts.values():
        assert "inconclusive (or not tested) with both, so the control tells nothing of them" in same
