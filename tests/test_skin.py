"""The skin check in its moving, shearing frame (chuteflow.skin): the bound, the fit, and runs that miss
no contact while rebuilding less often than in the frame of the mean velocity."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from chuteflow import Config, Simulation, skin

from .test_neighbors import _brute


def test_limit_without_gradient_is_half_the_skin_exactly():
    assert skin.skin_limit2(0.0, 0.0, 0.0, 1e-3, 2e-4, (0.5 * 2e-4) ** 2) == (0.5 * 2e-4) ** 2


@pytest.mark.parametrize("a", [(0.01, 0.0, 0.0), (0.0, -0.02, 0.0), (0.0, 0.0, -0.03), (0.01, 0.01, 0.02)])
def test_limit_is_the_closed_form(a):
    """R_lim = ((rho + s) / f - rho) / 2, f = 1 + |a| / (1 + a_z)."""
    rho, s = 1e-3, 2e-4
    f = 1.0 + math.sqrt(sum(x * x for x in a)) / (1.0 + a[2])
    want = 0.5 * ((rho + s) / f - rho)
    assert skin.skin_limit2(*a, rho, s, 0.25 * s * s) == pytest.approx(want * want, rel=1e-14)


def test_limit_refuses_a_strain_the_skin_cannot_cover():
    assert skin.skin_limit2(0.5, 0.0, 0.0, 1e-3, 2e-4, 1e-8) == -1.0  # f (rho + 0) > rho + s
    assert skin.skin_limit2(0.0, 0.0, -1.0, 1e-3, 2e-4, 1e-8) == -1.0  # the column squashed flat


@settings(max_examples=300, deadline=None)
@given(direction=st.tuples(*[st.floats(-1, 1)] * 3).filter(lambda v: sum(x * x for x in v) > 1e-4),
       gap=st.floats(0.0, 3.0), a=st.tuples(*[st.floats(-0.05, 0.05)] * 3),
       ei=st.tuples(*[st.floats(-1, 1)] * 3), ej=st.tuples(*[st.floats(-1, 1)] * 3))
def test_an_unlisted_pair_cannot_touch_while_within_the_limit(direction, gap, a, ei, ej):
    """The theorem of the module: a pair beyond rho + s at the build, carried by the affine frame and then
    displaced by residuals no longer than R_lim each, is still apart."""
    rho, s = 1.0, 0.2
    lim2 = skin.skin_limit2(*a, rho, s, 0.25 * s * s)
    if lim2 < 0:
        return
    u = np.array(direction) / np.linalg.norm(direction)
    r0 = u * (rho + s) * (1.0 + gap)
    a = np.array(a)
    lim = math.sqrt(lim2)

    def residual(e):
        e = np.array(e)
        n = np.linalg.norm(e)
        return e * (lim / n) if n > 0 else e

    r = r0 + a * r0[2] + residual(ej) - residual(ei)
    assert np.linalg.norm(r) >= rho * (1.0 - 1e-12)


def _cloud(rng, n=2000, u=(3.0, 0.1, -0.2), g=(90.0, -5.0, 12.0), noise=0.0, frozen_below=None):
    pos = rng.uniform([0, 0, 0], [0.01, 0.01, 0.04], (n, 3))
    z0 = pos[:, 2].mean()
    vel = np.array(u) + np.outer(pos[:, 2] - z0, g) + noise * rng.standard_normal((n, 3))
    frozen = np.zeros(n, dtype=np.bool_) if frozen_below is None else pos[:, 2] < frozen_below
    vel[frozen] = 0.0
    return pos, vel, frozen, z0


def test_frame_fits_a_linear_profile_exactly(rng):
    pos, vel, frozen, z0 = _cloud(rng)
    f = skin.skin_frame(pos, vel, frozen, 1e-3)
    np.testing.assert_allclose(f[:3], [3.0, 0.1, -0.2], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(f[3:6], [90.0, -5.0, 12.0], rtol=1e-10)
    assert f[6] == pytest.approx(z0, rel=1e-14)


def test_frame_of_a_plug_translates_and_a_bed_at_rest_keeps_still(rng):
    """Ties go to the simpler frame: a plug translates (no gradient), a bed at rest keeps the frame at rest."""
    pos, vel, frozen, _ = _cloud(rng, g=(0.0, 0.0, 0.0))
    f = skin.skin_frame(pos, vel, frozen, 1e-3)
    assert f[3:] == (0.0, 0.0, 0.0, 0.0) and f[0] == pytest.approx(3.0, rel=1e-12)
    pos, vel, frozen, _ = _cloud(rng, u=(0.0, 0.0, 0.0), g=(0.0, 0.0, 0.0))
    assert skin.skin_frame(pos, vel, frozen, 1e-3) == (0.0,) * 7


def test_a_noisy_plug_gets_a_frame_no_worse_than_translating(rng):
    """With noise the fitted gradient is tiny and kept only where it lowers the predicted approach."""
    pos, vel, frozen, _ = _cloud(rng, g=(0.0, 0.0, 0.0), noise=0.01)
    f = skin.skin_frame(pos, vel, frozen, 1e-3)
    h = pos[:, 2] - f[6]
    resid = np.linalg.norm(vel - np.array(f[:3]) - np.outer(h, f[3:6]), axis=1).max()
    plain = np.linalg.norm(vel - vel.mean(axis=0), axis=1).max()
    assert 2 * resid + np.linalg.norm(f[3:6]) * 1e-3 <= 2 * plain * (1 + 1e-12)


def test_a_frozen_base_under_a_plug_keeps_the_frame_at_rest(rng):
    """A plug sliding over frozen spheres: in a moving frame the base would count as moving."""
    pos, vel, frozen, _ = _cloud(rng, g=(0.0, 0.0, 0.0), noise=0.01, frozen_below=0.002)
    vel[~frozen] = [0.3, 0.0, 0.0]
    assert skin.skin_frame(pos, vel, frozen, 1e-3) == (0.0,) * 7


def _missed_contacts(sim) -> int:
    """Touching pairs (brute force, ``test_neighbors._brute`` at zero skin) that the contact table lacks."""
    touching = _brute(sim.pos, sim.radius, sim.frozen, 0.0, sim.params.length, sim.params.period_y)
    listed = set(zip(np.minimum(sim.pairs.pair_i, sim.pairs.pair_j).tolist(),
                     np.maximum(sim.pairs.pair_i, sim.pairs.pair_j).tolist(), strict=True))
    return len(touching - listed)


def _translating(monkeypatch):
    """Fit the frames as before the affine one: the mean velocity of an all-mobile bed, else at rest."""
    def frame(pos, vel, frozen, reach):
        if frozen.any():
            return (0.0,) * 7
        u = vel.mean(axis=0)
        return (u[0], u[1], u[2], 0.0, 0.0, 0.0, 0.0)
    monkeypatch.setattr(skin, "skin_frame", frame)


@pytest.mark.parametrize("case", ["sheared", "collapsing", "rough base"])
def test_runs_miss_no_contact_and_rebuild_less_often(case, monkeypatch):
    """A deep fast flow on the plane (its shear), the study's loose column falling onto the plane (its
    compaction), and a layer on frozen spheres: no touching pair is ever missing from the table, and the
    affine frame rebuilds no more often than the translating one (less often in the two flows)."""
    data = {"particles": {"per_area": 10.0}, "chute": {"length": 0.005, "width": 0.005}, "init": {"seed": 4},
            "run": {"threads": 1}}
    if case == "sheared":
        data["init"]["mean_velocity"] = 3.0
    if case == "rough base":
        data["base"] = {"kind": "frozen"}
        data["init"]["mean_velocity"] = 1.0
    cfg = Config.from_dict(data)
    counts = {}
    for frame in ("affine", "translating"):
        with monkeypatch.context() as m:
            if frame == "translating":
                _translating(m)
            sim = Simulation(cfg)
            if case != "collapsing":
                sim.run(steps=20000)  # past the collapse of the loose start
            r0 = sim.rebuilds
            for _ in range(20):
                sim.run(steps=100)
                assert _missed_contacts(sim) == 0
            counts[frame] = sim.rebuilds - r0
    assert counts["affine"] <= counts["translating"], counts
    if case != "collapsing":  # (measured: 68 against 99, 59 against 113; the collapse's spread is random)
        assert counts["affine"] < counts["translating"], counts
