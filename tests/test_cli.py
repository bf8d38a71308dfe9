"""The main job: ``chuteflow run`` on the built-in default (the paper's base case), run once per session: its
first second in the default tier (``short_default_run``), in full in the ``mainjob`` tier (``default_run``,
``python -m pytest -m mainjob``)."""

import math

import pytest


def test_the_main_jobs_first_second_flows(short_default_run):
    """Its speed is a benchmark's business (benchmarks/), not a unit test's."""
    out, summary, wall = short_default_run
    for key in ("particles", "steps", "simulated_time", "wall_time", "stepping_time", "particle_steps_per_second",
                "final_mean_velocity", "config"):
        assert key in summary
    assert summary["particles"] == 500 and summary["simulated_time"] == pytest.approx(1.0)
    assert summary["stop_reason"] == "duration" and summary["mean_velocity"] is None  # no verdict in 1 s
    assert 0.5 < summary["final_mean_velocity"] < 1.0  # falling from the 1 m/s start towards ~0.8 m/s
    assert summary["config"]["contact"]["normal"] == "walton-braun"


@pytest.mark.mainjob
def test_default_run_finishes_with_positive_mean_velocity(default_run):
    out, summary, wall = default_run
    assert summary["particles"] == 500
    assert math.isfinite(summary["mean_velocity"]) and summary["mean_velocity"] > 0


@pytest.mark.mainjob
def test_default_case_is_steady(default_run):
    _, summary, _ = default_run
    assert summary["regime"] == "steady", summary["evidence"]
    assert summary["stop_reason"] == "averaged"
    assert 0 < summary["steady_from"] < summary["simulated_time"]


def test_energy_balance_closes_over_the_main_jobs_first_second(short_default_run):
    """Work by gravity = normal + tangential dissipation + change of kinetic and elastic energy, to 1 %, over
    the whole record of timeseries.nc (the summary's balance is over a steady window, which 1 s has not)."""
    import xarray as xr

    out, _, _ = short_default_run
    ts = xr.load_dataset(out / "timeseries.nc", engine="h5netcdf")

    def change(name):
        return float(ts[name][-1] - ts[name][0])

    w, dn, dt = change("gravity_work"), change("dissipation_normal"), change("dissipation_tangential")
    dk, ds = change("kinetic"), change("stored_normal") + change("stored_tangential")
    assert w > 0 and dn > 0 and dt > 0
    assert abs(w - dn - dt - dk - ds) < 0.01 * max(abs(w), dn + dt, abs(dk) + abs(ds))


@pytest.mark.mainjob
def test_energy_balance_closes_in_steady_run(default_run):
    """Work by gravity = normal + tangential dissipation + change of kinetic and elastic energy, to 1 %."""
    _, summary, _ = default_run
    e = summary["energy"]
    assert e["gravity_work"] > 0 and e["dissipation_normal"] > 0 and e["dissipation_tangential"] > 0
    assert abs(e["residual_relative"]) < 0.01


def test_the_main_job_writes_figures_and_data(short_default_run):
    out, _, _ = short_default_run
    for name in ("fig1.png", "timeseries.png", "profiles.nc", "timeseries.nc", "checkpoint.h5", "particles.pvd"):
        assert (out / name).stat().st_size > 0, name
