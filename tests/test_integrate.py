"""Leap-frog and quaternion integration against closed forms (Walton 1993, section 2)."""

import math

import numpy as np
import pytest

from chuteflow import Config, Simulation

from .conftest import box_config


def test_free_fall_follows_leapfrog_closed_form():
    # leap-frog with v^(-1/2) = v0 - g dt/2 is exact for constant acceleration: x = x0 + v0 t + g t^2 / 2
    cfg = box_config(chute={"angle": 25.0, "gravity": 9.8})
    x0 = np.array([[0.004, 0.005, 0.5]])
    v0 = np.array([[0.1, -0.05, 0.3]])
    sim = Simulation.from_arrays(cfg, x0, v0)
    g = np.array(sim.params.gravity)
    for n in (1, 10, 1000):
        sim.run(steps=n - sim.step)
        t = sim.step * sim.dt
        expect = x0[0] + v0[0] * t + 0.5 * g * t * t
        unwrapped = sim.state.unwrapped_positions[0]
        np.testing.assert_allclose(unwrapped, expect, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(sim.state.velocities[0], v0[0] + g * t, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("scale", [1.0, None])
def test_spinning_sphere_quaternion_turns_by_omega_t(scale):
    """|w| dt / 2 small (the series of integrate.rotate) and >= 0.01 (its trigonometric branch, taken by
    the second loop of integrate.turn_block); the norm is kept at 1 by the renormalisation every 32 steps."""
    cfg = box_config()
    w = np.array([3.0, -4.0, 12.0])  # rad/s, |w| = 13
    if scale is None:
        dt = Simulation(cfg).dt
        w *= 0.03 / (13.0 * dt)  # |w| dt / 2 = 0.015
    sim = Simulation.from_arrays(cfg, [[0.005, 0.005, 0.003]], [[0.0, 0.0, 0.0]], [w])
    sim.run(steps=5001)
    t = sim.time
    wn = np.linalg.norm(w)
    angle = wn * t
    expect = np.concatenate([[math.cos(angle / 2)], math.sin(angle / 2) * w / wn])
    q = sim.state.orientations[0]
    if q[0] * expect[0] < 0:
        q = -q
    np.testing.assert_allclose(q, expect, atol=1e-10)
    assert abs(np.linalg.norm(q) - 1.0) < 1e-14
    np.testing.assert_allclose(sim.state.angular_velocities[0], w, rtol=0, atol=0)


def test_orientations_off_changes_nothing_but_the_orientations():
    """A sphere's motion does not depend on its orientation: run.orientations = false gives the same
    trajectory bit for bit and leaves every quaternion at the identity."""
    def run(on):
        sim = Simulation(Config.from_dict({"particles": {"per_area": 3.0}, "init": {"seed": 2},
                                           "run": {"orientations": on}}))
        sim.run(steps=600)
        return sim

    a, b = run(True), run(False)
    assert a.contact_count() > 0
    for name in ("pos", "vel", "omg", "force", "torque", "energy"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert np.all(b.quat == np.array([1.0, 0.0, 0.0, 0.0]))
    assert np.abs(a.quat[~a.frozen, 1:]).max() > 1e-6  # a's spheres did turn
    np.testing.assert_allclose(np.linalg.norm(a.quat, axis=1), 1.0, rtol=0, atol=1e-13)
