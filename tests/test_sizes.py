"""Size distributions (chuteflow.sizes): the draws follow the stated laws, masses follow the sizes, the
time step follows the smallest pair, the packing and the profiles handle unequal radii exactly."""

import math

import numpy as np
import pytest
from scipy import stats

from chuteflow import Config, Simulation, initial, sizes
from chuteflow.errors import ChuteflowError
from chuteflow.measure import Profiles

D = 1e-3


def _particles(**kw):
    return Config.from_dict({"particles": kw}).particles


@pytest.mark.parametrize("spread", [0.1, 0.4])
def test_uniform_draws_follow_the_uniform_law(spread):
    p = _particles(distribution="uniform", spread=spread)
    d = sizes.draw(p, 20_000, np.random.default_rng(3))
    lo, hi = D * (1 - spread), D * (1 + spread)
    assert d.min() >= lo and d.max() <= hi
    # Kolmogorov-Smirnov against U[lo, hi] (fixed seed: the p-value is a fixed number, far from rejection)
    assert stats.kstest(d, stats.uniform(loc=lo, scale=hi - lo).cdf).pvalue > 0.01
    assert sizes.extremes(p) == pytest.approx((lo, hi), rel=1e-15)


@pytest.mark.parametrize("spread", [0.1, 0.5])
def test_lognormal_draws_follow_the_truncated_lognormal_law(spread):
    p = _particles(distribution="lognormal", spread=spread)
    d = sizes.draw(p, 20_000, np.random.default_rng(4))
    z = np.log(d / D) / spread
    cut = sizes.LOGNORMAL_CUT
    assert np.abs(z).max() <= cut
    assert stats.kstest(z, stats.truncnorm(-cut, cut).cdf).pvalue > 0.01
    assert np.median(d) == pytest.approx(D, rel=4 * spread / math.sqrt(20_000) * 1.3)


@pytest.mark.parametrize("by", ["number", "volume"])
@pytest.mark.parametrize("n", [7, 500, 1001])
def test_mixture_counts_add_up_and_meet_the_fractions(by, n):
    sz, fr = [1e-3, 1.5e-3, 2e-3], [0.5, 0.3, 0.2]
    p = _particles(distribution="mixture", sizes=sz, fractions=fr, by=by)
    d = sizes.draw(p, n, np.random.default_rng(5))
    counts = np.array([(d == s).sum() for s in sz])
    assert counts.sum() == n and np.array_equal(counts, sizes.mixture_counts(p, n))
    if by == "number":
        assert np.all(np.abs(counts - n * np.array(fr)) < 1)  # largest remainder: within one sphere
    else:  # number shares (f_k / d_k^3) / sum, rounded: within one sphere of each
        share = np.array(fr) / np.array(sz) ** 3
        assert np.all(np.abs(counts - n * share / share.sum()) < 1)
        if n >= 500:  # then the volume shares are within two spheres' volume of the fractions
            vol = counts * np.array(sz) ** 3
            assert np.all(np.abs(vol / vol.sum() - fr) <= 2 * np.array(sz) ** 3 / vol.sum())
    idx, names = sizes.species(p, d)
    assert names == ["d=0.001", "d=0.0015", "d=0.002"] and np.array_equal(np.array(sz)[idx], d)
    # drawn in a random order, not sorted by size
    if n >= 500:
        assert not np.all(np.diff(d) >= 0)


def test_masses_follow_the_sizes_of_one_material():
    p = _particles(distribution="uniform", spread=0.3)
    d = np.array([0.7e-3, 1e-3, 1.3e-3])
    m = sizes.masses(p, d)
    assert m[1] == p.mass  # exactly the reference mass at d
    np.testing.assert_allclose(m, p.mass * (d / D) ** 3, rtol=1e-15)
    q = _particles(distribution="uniform", spread=0.3, density=2500.0)
    np.testing.assert_allclose(sizes.masses(q, d), 2500.0 * math.pi / 6 * d**3, rtol=1e-15)
    assert q.reference_mass == pytest.approx(2500.0 * math.pi / 6 * D**3, rel=1e-15)


@pytest.mark.parametrize("normal", ["walton-braun", "linear"])
def test_time_step_follows_the_smallest_pair(normal):
    """t_c grows as sqrt(m*) (both laws; the linear law's gamma_n is fixed with m*, so its t_c is
    pi / sqrt(k/m* - gamma_n^2/4)): the auto dt is that of the two smallest spheres."""
    mono = Config.from_dict({"contact": {"normal": normal}}).resolved()
    poly = Config.from_dict({"contact": {"normal": normal},
                             "particles": {"distribution": "uniform", "spread": 0.2}}).resolved()
    m_min = mono.mass * 0.8**3
    if normal == "walton-braun":
        assert poly.dt == pytest.approx(mono.dt * 0.8**1.5, rel=1e-12)
    else:
        sp = poly.pair
        tc = math.pi / math.sqrt(sp.k_load / (0.5 * m_min) - 0.25 * sp.damping_normal**2)
        assert poly.dt == pytest.approx(tc / 100, rel=1e-12)
    # the base contact (m* = m) lasts longer than the pair's (m* = m/2): the pair decides
    assert poly.mass == mono.mass and poly.pair == mono.pair


@pytest.mark.parametrize("values, field", [
    ({"distribution": "uniform"}, "particles.spread"),
    ({"distribution": "uniform", "spread": 1.0}, "particles.spread"),
    ({"distribution": "lognormal", "spread": 1.5}, "particles.spread"),
    ({"spread": 0.1}, "particles.spread"),
    ({"distribution": "mixture", "sizes": [1e-3, 2e-3], "fractions": [0.5]}, "particles.sizes"),
    ({"distribution": "mixture", "sizes": [1e-3, 2e-3], "fractions": [0.5, 0.6]}, "particles.fractions"),
    ({"distribution": "mixture", "sizes": [1e-3, 1e-3], "fractions": [0.5, 0.5]}, "particles.sizes"),
    ({"sizes": [1e-3], "fractions": [1.0]}, "particles.sizes"),
    ({"by": "volume"}, "particles.by"),
    ({"density": 2500.0, "mass": 1e-6}, "particles.density"),
    ({"distribution": "mixture", "sizes": [1e-3, 6e-3], "fractions": [0.5, 0.5]}, "chute.length"),
])
def test_bad_size_settings_name_the_field(values, field):
    with pytest.raises(ChuteflowError) as err:
        Config.from_dict({"particles": values, "chute": {"length": 1e-2, "width": 1e-2}})
    assert field in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("kind", [{"distribution": "uniform", "spread": 0.4},
                                  {"distribution": "mixture", "sizes": [1e-3, 2e-3], "fractions": [0.5, 0.5],
                                   "by": "volume"}])
def test_packing_of_unequal_spheres_never_overlaps(kind):
    p = _particles(**kind)
    rng = np.random.default_rng(7)
    diam = sizes.draw(p, 400, rng)
    lx = ly = 1e-2
    pos = initial.random_packing(diam, lx, ly, 0.0, 0.3, rng)
    r = 0.5 * diam
    dx = pos[:, None, :] - pos[None, :, :]
    dx[..., 0] -= lx * np.rint(dx[..., 0] / lx)
    dx[..., 1] -= ly * np.rint(dx[..., 1] / ly)
    gap = np.sqrt((dx * dx).sum(-1)) - (r[:, None] + r[None, :])
    gap[np.diag_indices(len(r))] = np.inf
    assert gap.min() >= 0
    assert np.all(pos[:, 2] >= r) and np.all((pos[:, :2] >= 0) & (pos[:, :2] < [lx, ly]))
    # the column it was asked to fill, H = V / (L_x L_y phi), or up to the highest top: no denser than asked
    volume = (np.pi / 6 * diam**3).sum()
    column = max(volume / (lx * ly * 0.3), (pos[:, 2] + r).max())
    assert 0.2 < volume / (lx * ly * column) <= 0.3 * (1 + 1e-9)
    # large and small spheres are mixed through the column (placed largest first, then not sorted)
    big = diam > np.median(diam)
    assert abs(pos[big, 2].mean() - pos[~big, 2].mean()) < 0.25 * np.ptp(pos[:, 2])


def test_profiles_of_unequal_spheres_are_exact_and_give_the_concentrations():
    """Three spheres: a large one (d = 2 mm) low, a small one (1 mm) high, one of each overlapping in z:
    the solids volume integrates to the spheres' volume exactly, the concentration is 1 of the only
    species present in a slab and sums to 1, the mean diameter is the volume-weighted one."""
    rad = np.array([1e-3, 0.5e-3, 1e-3, 0.5e-3])
    pos = np.array([[2e-3, 2e-3, 1e-3], [6e-3, 6e-3, 6e-3], [6e-3, 2e-3, 3.2e-3], [2e-3, 6e-3, 3.2e-3]])
    mass = 1000.0 * 4 / 3 * np.pi * rad**3
    z0 = np.zeros((4, 3))
    prof = Profiles(8e-3, 1e-4, order=False).compute(pos, z0, z0, rad, mass, np.zeros(4, bool), (1e-2, 1e-2),
                                                     species=(rad > 0.6e-3).astype(int), species_count=2)
    vol = (prof.solids_fraction * prof.slab_volume).sum()
    assert vol == pytest.approx((4 / 3 * np.pi * rad**3).sum(), rel=1e-12)
    c, dm, z = prof.concentration, prof.mean_diameter, prof.z
    low, high, mixed = (z > 0.2e-3) & (z < 1.8e-3), (z > 5.6e-3) & (z < 6.4e-3), np.abs(z - 3.2e-3) < 0.4e-3
    assert np.all(c[low, 1] == 1.0) and np.all(c[high, 0] == 1.0)
    np.testing.assert_allclose(dm[low], 2e-3, rtol=1e-12)
    np.testing.assert_allclose(dm[high], 1e-3, rtol=1e-12)
    filled = np.isfinite(c[:, 0])
    np.testing.assert_allclose(c[filled].sum(axis=1), 1.0, rtol=1e-12)
    # where both cut the slab: shares of the caps' volumes, the mean diameter between the two
    assert np.all((c[mixed, 1] > 0.5) & (c[mixed, 1] < 1)) and np.all((dm[mixed] > 1e-3) & (dm[mixed] < 2e-3))
    ds = prof.to_dataset()
    assert ds["concentration"].dims == ("z", "species") and "mean_diameter" in ds


def test_polydisperse_run_reports_its_sizes_and_segregation_profiles(tmp_path):
    import json

    import xarray as xr

    from chuteflow.runner import run_case

    cfg = Config.from_dict({"particles": {"distribution": "mixture", "sizes": [1e-3, 1.5e-3],
                                          "fractions": [0.5, 0.5], "by": "volume", "per_area": 3.0},
                            "run": {"duration": 0.06}, "output": {"snapshot_interval": None, "plots": False}})
    s = run_case(cfg, tmp_path / "mix", quiet=True)
    info = s["sizes"]
    assert info["distribution"] == "mixture" and info["count"] == s["particles"] == 300
    shares = [v["volume_fraction"] for v in info["species"].values()]
    assert sum(shares) == pytest.approx(1.0, rel=1e-12) and abs(shares[0] - 0.5) < 0.01
    assert info["size_ratio"] == pytest.approx(1.5, rel=1e-12)
    with xr.open_dataset(tmp_path / "mix" / "profiles.nc") as ds:
        assert list(ds["species"].values) == ["d=0.001", "d=0.0015"]
        c = ds["concentration"].sel(kind="cumulative").values
        ok = np.isfinite(c[:, 0])
        np.testing.assert_allclose(c[ok].sum(axis=1), 1.0, rtol=1e-12)
    saved = json.loads((tmp_path / "mix" / "summary.json").read_text())["config"]["particles"]
    assert saved["sizes"] == [1e-3, 1.5e-3]


def test_from_arrays_takes_radii_and_checks_them():
    cfg = Config()
    pos = np.array([[2e-3, 2e-3, 1e-3], [6e-3, 6e-3, 1e-3]])
    sim = Simulation.from_arrays(cfg, pos, np.zeros((2, 3)), radii=[0.8e-3, 0.4e-3])
    assert sim.mass[1] == pytest.approx(cfg.particles.mass * 0.8**3, rel=1e-14)
    with pytest.raises(ChuteflowError, match="radii"):
        Simulation.from_arrays(cfg, pos, np.zeros((2, 3)), radii=[0.8e-3, -1.0])
    with pytest.raises(ChuteflowError, match="overlaps the base plane"):
        Simulation.from_arrays(cfg, pos, np.zeros((2, 3)), radii=[1.2e-3, 0.4e-3])
