"""Initial states: no overlaps, inside the cell, above the base, at any areal density (Walton 1993, section 1)."""

import numpy as np
import pytest

from chuteflow import Config, Simulation, initial


def _min_distance(pos, lx, ly):
    d = pos[:, None, :] - pos[None, :, :]
    d[..., 0] -= lx * np.rint(d[..., 0] / lx)
    d[..., 1] -= ly * np.rint(d[..., 1] / ly)
    r = np.sqrt((d * d).sum(-1))
    r[np.diag_indices(len(pos))] = np.inf
    return r.min()


@pytest.mark.parametrize("per_area", [0.5, 1.0, 2.0, 5.0])
@pytest.mark.parametrize("solids_fraction", [0.2, 0.4])
def test_random_packing_never_overlaps(per_area, solids_fraction):
    """1 sphere per d^2 in a 10 d cell fills a 10 x 10 lattice layer exactly: its sites must still be apart."""
    d, lx, ly = 1e-3, 1e-2, 1e-2
    n = int(per_area * 100)
    pos = initial.random_packing(np.full(n, d), lx, ly, 0.0, solids_fraction, np.random.default_rng(1))
    assert pos.shape == (n, 3)
    assert _min_distance(pos, lx, ly) >= d
    assert np.all(pos[:, 2] >= 0.5 * d) and np.all((pos[:, :2] >= 0) & (pos[:, :2] < [lx, ly]))
    # the layer's solids fraction is at most the requested one, and not far below it: n (pi/6) d^3 over the
    # column from the base to max(H, top sphere), H = n (pi/6) d^3 / (L_x L_y phi) the column it was asked
    # to fill (Walton 1993, section 1; the lattice fallback for phi > 0.3 may need a taller column)
    height = max(n * np.pi / 6 * d**3 / (lx * ly * solids_fraction), d)
    column = max(height, pos[:, 2].max() + 0.5 * d)
    phi = n * np.pi / 6 * d**3 / (lx * ly * column)
    assert phi <= solids_fraction * (1 + 1e-9) and (phi >= 0.5 * solids_fraction or height == d)
    if n >= 200:  # placed at random: filling the column, and spread evenly over the base (chi-square)
        assert pos[:, 2].max() - pos[:, 2].min() > 0.6 * (height - d)
        counts = np.histogram2d(pos[:, 0], pos[:, 1], bins=4, range=[[0, lx], [0, ly]])[0].ravel()
        chi2 = ((counts - n / 16) ** 2 / (n / 16)).sum()
        assert chi2 < 37.7  # the 99.9 % point of chi-square with 15 degrees of freedom


@pytest.mark.parametrize("per_area", [1.0, 2.0])
def test_sparse_beds_start(per_area):
    """The paper's 1-2 spheres per d^2 (section 3) start and run."""
    sim = Simulation(Config.from_dict({"particles": {"per_area": per_area}}))
    assert sim.n_mobile == int(per_area * 100)
    v0, _ = sim.synchronous_velocities()
    n = sim.n_mobile
    # initial velocities: mean down-slope speed 1 m/s, spread 0.05 m/s per component (init defaults), to
    # 4 standard errors
    assert abs(v0[:, 0].mean() - 1.0) < 4 * 0.05 / np.sqrt(n) + 1e-3
    assert abs(v0[:, 1:].mean()) < 4 * 0.05 / np.sqrt(2 * n) + 1e-3
    assert 0.8 * 0.05 < v0[:, 1:].std() < 1.2 * 0.05
    sim.run(steps=10)
    assert np.isfinite(sim.pos).all() and (sim.pos[:, 2] > 0).all()


@pytest.mark.parametrize("layout", ["random", "ordered"])
@pytest.mark.parametrize("ratio", [0.5, 1.0, 2.0])
def test_base_roughness_by_size_ratio_and_coverage(layout, ratio):
    """base.diameter sets d_base/d, base.coverage keeps that fraction of the monolayer (at random); coverage 1
    draws nothing more from the generator, so the default rough base and the bed above it are unchanged."""
    d, lx, ly = 1e-3, 1e-2, 1e-2
    full = initial.frozen_base(ratio * d, lx, ly, layout, np.random.default_rng(5))
    same = initial.frozen_base(ratio * d, lx, ly, layout, np.random.default_rng(5), coverage=1.0)
    assert np.array_equal(full, same)
    half = initial.frozen_base(ratio * d, lx, ly, layout, np.random.default_rng(5), coverage=0.5)
    assert len(half) == round(0.5 * len(full))
    # a subset of the full layer's sites, spread over the cell (each quarter of the cell keeps some)
    assert {tuple(p) for p in half.tolist()} <= {tuple(p) for p in full.tolist()}
    quarters = np.histogram2d(half[:, 0], half[:, 1], bins=2, range=[[0, lx], [0, ly]])[0]
    assert (quarters > 0).all()
    areal = len(full) * np.pi * (0.5 * ratio * d) ** 2 / (lx * ly)
    # saturated random sequential addition of discs: ~0.547 (Feder 1980); the ordered layer's rows must fit
    # the periodic cell (0.79 at d_base = d in a 10 d cell), never denser than hexagonal, pi / (2 sqrt 3)
    assert (0.5 < areal < 0.6) if layout == "random" else (0.6 < areal <= np.pi / (2 * np.sqrt(3)))


def test_summary_states_the_base_roughness(tmp_path):
    from chuteflow.runner import run_case

    cfg = Config.from_dict({"particles": {"per_area": 2.0}, "chute": {"length": 0.005, "width": 0.005},
                            "base": {"kind": "frozen", "diameter": 0.5e-3, "coverage": 0.6},
                            "run": {"duration": 0.02},
                            "output": {"plots": False, "order": False, "snapshot_interval": None}})
    s = run_case(cfg, tmp_path / "r", quiet=True)
    b = s["base"]
    full = initial.frozen_base(0.5e-3, 0.005, 0.005, "random", np.random.default_rng(0))
    assert b["kind"] == "frozen" and b["diameter_ratio"] == 0.5 and b["coverage"] == 0.6
    assert b["spheres"] == s["frozen_particles"] == round(0.6 * len(full))
    assert b["areal_fraction"] == pytest.approx(b["spheres"] * np.pi * 0.25e-3**2 / 0.005**2, rel=1e-12)
    flat = run_case(Config.from_dict({**cfg.model_dump(), "base": {"kind": "flat"}}), tmp_path / "f", quiet=True)
    assert flat["base"]["areal_fraction"] == 0.0 and flat["base"]["spheres"] == 0
