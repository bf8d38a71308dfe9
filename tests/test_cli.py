"""The main job: ``chuteflow run`` on the built-in default (the paper's base case), run once per session
(the ``default_run`` fixture of ``conftest.py``)."""

import math


def test_default_run_finishes_with_positive_mean_velocity(default_run):
    """Its speed is a benchmark's business (benchmarks/), not a unit test's: on a shared 2-core machine the
    run took 150-300 s."""
    out, summary, wall = default_run
    for key in ("particles", "steps", "simulated_time", "wall_time", "particle_steps_per_second",
                "mean_velocity", "config"):
        assert key in summary
    assert summary["particles"] == 500
    assert math.isfinite(summary["mean_velocity"]) and summary["mean_velocity"] > 0
    assert summary["config"]["contact"]["normal"] == "walton-braun"


def test_default_case_is_steady(default_run):
    _, summary, _ = default_run
    assert summary["regime"] == "steady", summary["evidence"]
    assert summary["stop_reason"] == "averaged"
    assert 0 < summary["steady_from"] < summary["simulated_time"]


def test_energy_balance_closes_in_steady_run(default_run):
    """Work by gravity = normal + tangential dissipation + change of kinetic and elastic energy, to 1 %."""
    _, summary, _ = default_run
    e = summary["energy"]
    assert e["gravity_work"] > 0 and e["dissipation_normal"] > 0 and e["dissipation_tangential"] > 0
    assert abs(e["residual_relative"]) < 0.01


def test_default_run_writes_figures_and_data(default_run):
    out, _, _ = default_run
    for name in ("fig1.png", "timeseries.png", "profiles.nc", "timeseries.nc", "checkpoint.h5", "particles.pvd"):
        assert (out / name).stat().st_size > 0, name
