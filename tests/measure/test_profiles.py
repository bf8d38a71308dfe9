"""Profiles against closed forms: slab volumes, lattice solids fractions, temperatures, static stress."""

import math

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

from chuteflow.measure import FIELDS, ProfileAccumulator, Profiles, slab_volumes

from .lattices import fcc, simple_cubic

D = 1e-3  # sphere diameter (m)
R = 0.5 * D
M = 1.492e-6  # kg


def _compute(prof, pos, box, vel=None, omg=None, rad=None, mass=None, frozen=None, **kw):
    n = len(pos)
    zero = np.zeros((n, 3))
    return prof.compute(pos, zero if vel is None else vel, zero if omg is None else omg,
                        np.full(n, R) if rad is None else rad, np.full(n, M) if mass is None else mass,
                        np.zeros(n, bool) if frozen is None else frozen, box, **kw)


# ---- slab volumes ------------------------------------------------------------------------------------
@settings(max_examples=60, deadline=None)
@given(zc=st.floats(-1.5, 6.0), r=st.floats(0.05, 1.0), width=st.floats(0.013, 2.0))
def test_slab_volumes_of_a_sphere_sum_to_its_volume_inside_the_range(zc, r, width):
    """Sum over slabs = exact volume of the sphere between 0 and z_top (4/3 pi r^3 when inside); rel 1e-11."""
    prof = Profiles(5.0, width, order=False)
    _compute(prof, np.array([[0.3, 0.4, zc]]), (2.0, 2.0), rad=np.array([r]), mass=np.array([1.0]))
    got = prof.solids_fraction.sum() * prof.slab_volume
    top = prof.edges[-1]

    def below(h):
        t = min(max(h - (zc - r), 0.0), 2 * r)
        return math.pi * t * t * (3 * r - t) / 3

    want = below(top) - below(0.0)
    assert got == pytest.approx(want, rel=1e-11, abs=1e-14 * r**3)
    if zc - r >= 0 and zc + r <= top:
        assert got == pytest.approx(4 / 3 * math.pi * r**3, rel=1e-11)
        assert prof.mass_outside == pytest.approx(0.0, abs=1e-11)


@settings(max_examples=40, deadline=None)
@given(zc=st.floats(-1.0, 1.0), r=st.floats(0.1, 1.0),
       cuts=st.lists(st.floats(-1.5, 1.5), min_size=2, max_size=12, unique=True))
def test_slab_volumes_for_any_edges_match_quadrature_of_the_cross_section(zc, r, cuts):
    """Each slab: integral of pi (r^2 - (z - zc)^2) over the slab (Gauss-Legendre, exact for a quadratic)."""
    edges = np.sort(np.array(cuts))
    v = slab_volumes([zc], [r], edges)[0]
    x, w = np.polynomial.legendre.leggauss(4)
    for k in range(len(edges) - 1):
        a, b = max(edges[k], zc - r), min(edges[k + 1], zc + r)
        want = 0.0
        if b > a:
            z = 0.5 * (b - a) * x + 0.5 * (a + b)
            want = 0.5 * (b - a) * np.sum(w * np.pi * (r * r - (z - zc) ** 2))
        assert v[k] == pytest.approx(want, rel=1e-9, abs=1e-13)
    if edges[0] <= zc - r and edges[-1] >= zc + r:
        assert v.sum() == pytest.approx(4 / 3 * math.pi * r**3, rel=1e-12)


# ---- solids fraction ---------------------------------------------------------------------------------
def test_simple_cubic_solids_fraction_profile_is_the_closed_form():
    """phi(slab) = sum over layers of the integral of pi (R^2 - s^2) / a^2 over the slab / dz; mean pi/6."""
    nz = 4
    pos, box = simple_cubic(3, 3, nz, D)
    prof = _compute(Profiles(nz * D, diameter=D, order=False), pos, box)
    dz = prof.bin_width

    def prim(s):
        s = np.clip(s, -R, R)
        return np.pi * (R * R * s - s**3 / 3)

    want = np.zeros(prof.nbins)
    for layer in range(nz):
        zl = (layer + 0.5) * D
        want += (prim(prof.edges[1:] - zl) - prim(prof.edges[:-1] - zl)) / (D * D * dz)
    np.testing.assert_allclose(prof.solids_fraction, want, rtol=1e-10, atol=1e-12)
    assert prof.solids_fraction.mean() == pytest.approx(np.pi / 6, rel=1e-12)
    # density is the same profile times the sphere material density
    rho_s = M / (4 / 3 * np.pi * R**3)
    np.testing.assert_allclose(prof.density, rho_s * prof.solids_fraction, rtol=1e-12)


def test_fcc_solids_fraction_over_one_period_is_pi_over_3_sqrt2():
    pos, box, a = fcc(3, 4, D)
    dz = a / 20
    prof = _compute(Profiles(5 * a, dz, order=False), pos, box)
    k0 = 40  # interior: slabs 40..59 span z in [2a, 3a), one full period
    assert prof.solids_fraction[k0:k0 + 20].mean() == pytest.approx(np.pi / (3 * np.sqrt(2)), rel=1e-10)


def test_mass_outside_the_range_is_reported():
    pos = np.array([[0.5 * D, 0.5 * D, 2 * D]])
    prof = _compute(Profiles(2 * D, diameter=D, order=False), pos, (3 * D, 3 * D))
    assert prof.mass_outside == pytest.approx(0.5 * M, rel=1e-10)


# ---- kinematics --------------------------------------------------------------------------------------
def test_rigid_translation_and_uniform_spin_have_zero_temperatures(rng):
    n = 300
    pos = np.column_stack([rng.uniform(0, 5 * D, n), rng.uniform(0, 5 * D, n), rng.uniform(R, 6 * D, n)])
    u = np.array([0.7, -0.1, 0.05])
    w = np.array([30.0, -80.0, 5.0])
    prof = _compute(Profiles(8 * D, diameter=D, order=False), pos, (5 * D, 5 * D),
                    vel=np.tile(u, (n, 1)), omg=np.tile(w, (n, 1)))
    have = prof._s("mass") > 0
    np.testing.assert_allclose(prof.velocity[have], np.tile(u, (have.sum(), 1)), rtol=1e-12)
    np.testing.assert_allclose(prof.spin[have], np.tile(w, (have.sum(), 1)), rtol=1e-12)
    assert np.all(np.isnan(prof.velocity[~have]))
    scale_t = np.sum(u * u)
    np.testing.assert_allclose(prof.temperature[have], 0.0, atol=1e-12 * scale_t)
    np.testing.assert_allclose(prof.rotational_temperature[have], 0.0, atol=1e-12 * np.sum(w * w) * R * R)
    np.testing.assert_allclose(prof.stress_kinetic[have], 0.0, atol=1e-12 * scale_t * 1e3)


def test_linear_shear_is_not_temperature():
    """v_x = gdot z_i on a cubic lattice: u = gdot z at the layers and T = 0 (fluctuations about u(z_i))."""
    pos, box = simple_cubic(3, 3, 5, D)
    gdot = 50.0
    vel = np.zeros_like(pos)
    vel[:, 0] = gdot * pos[:, 2]
    prof = _compute(Profiles(5 * D, diameter=D, order=False), pos, box, vel=vel)
    for layer in range(5):
        zl = (layer + 0.5) * D
        k = int(round(zl / prof.bin_width))  # slabs k-1 and k meet at the layer's centres
        assert prof.velocity[k - 1, 0] == pytest.approx(gdot * zl, rel=1e-12)
        assert prof.velocity[k, 0] == pytest.approx(gdot * zl, rel=1e-12)
    np.testing.assert_allclose(prof.temperature, 0.0, atol=1e-24)


def test_gaussian_velocities_give_their_variance_as_temperature(rng):
    """iid v ~ U + N(0, s^2): mass-weighted T = s^2 within 10% (3000 samples; local-mean bias 1/100)."""
    pos, box = simple_cubic(10, 10, 10, D)
    s = 0.03
    vel = np.array([0.5, 0.0, 0.0]) + rng.normal(0, s, pos.shape)
    omg = rng.normal(0, 40.0, pos.shape)
    prof = _compute(Profiles(10 * D, diameter=D, order=False), pos, box, vel=vel, omg=omg)
    m = prof._s("mass")
    t_mean = np.nansum(m * prof.temperature) / m.sum()
    assert t_mean == pytest.approx(s * s, rel=0.1)
    tr_mean = np.nansum(m * prof.rotational_temperature) / m.sum()
    assert tr_mean == pytest.approx(0.4 * R * R * 40.0**2, rel=0.1)
    # identity: trace of the kinetic stress = 3 rho_mobile T
    ok = m > 0
    np.testing.assert_allclose(np.trace(prof.stress_kinetic, axis1=1, axis2=2)[ok],
                               3 * m[ok] / prof.slab_volume * prof.temperature[ok], rtol=1e-12)


def test_frozen_spheres_count_for_solids_fraction_not_for_velocity():
    pos, box = simple_cubic(2, 2, 2, D)
    frozen = pos[:, 2] < D
    vel = np.where(frozen[:, None], 0.0, 1.0) * np.array([1.0, 0, 0])
    prof = _compute(Profiles(2 * D, diameter=D, order=False), pos, box, vel=vel, frozen=frozen)
    assert prof.solids_fraction.mean() == pytest.approx(np.pi / 6, rel=1e-12)
    assert np.all(np.isnan(prof.velocity[: prof.nbins // 2 - 1]))
    np.testing.assert_allclose(prof.velocity[prof.nbins // 2 + 1:, 0], 1.0, rtol=1e-12)


# ---- stress ------------------------------------------------------------------------------------------
def _stacks(n_layers, angle_deg, g=9.8):
    """3 x 3 vertical columns of touching spheres on the base plane with their static contact forces."""
    gvec = g * np.array([math.sin(math.radians(angle_deg)), 0.0, -math.cos(math.radians(angle_deg))])
    pos, pi_, pj_, pf = [], [], [], []
    base = []
    for cx in range(3):
        for cy in range(3):
            first = len(pos)
            for k in range(n_layers):
                pos.append([(cx + 0.5) * 1.5 * D, (cy + 0.5) * 1.5 * D, R + k * D])
                base.append(-n_layers * M * gvec if k == 0 else np.zeros(3))
                if k < n_layers - 1:
                    pi_.append(first + k)
                    pj_.append(first + k + 1)
                    pf.append((n_layers - 1 - k) * M * gvec)  # on the lower sphere, from the block above
    return (np.array(pos), np.array(pi_, np.int32), np.array(pj_, np.int32), np.array(pf), np.array(base),
            (4.5 * D, 4.5 * D), gvec)


def test_static_column_contact_stress_is_the_weight_above_per_area():
    """sigma[:, a, z] = -(sphere centres above z) m g_a / A: sigma_zz = weight above per area (rel 1e-12)."""
    n = 6
    pos, pi_, pj_, pf, base, box, gvec = _stacks(n, 20.0)
    area = box[0] * box[1]
    prof = _compute(Profiles(n * D + D, D / 4, order=False), pos, box, pair_i=pi_, pair_j=pj_, pair_force=pf,
                    base_force=base)
    above = np.array([np.count_nonzero(pos[:, 2] > zc) for zc in prof.z])  # centres lie on slab edges
    sc = prof.stress_contact
    for a in range(3):
        np.testing.assert_allclose(sc[:, a, 2], -above * M * gvec[a] / area, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(sc[:, a, :2], 0.0, atol=1e-15)
    assert sc[0, 2, 2] == pytest.approx(9 * n * M * 9.8 * math.cos(math.radians(20)) / area, rel=1e-12)
    # static: no kinetic part; symmetric (Voigt) xz is the mean of xz and zx
    np.testing.assert_allclose(prof.stress, sc, atol=0)
    np.testing.assert_allclose(prof.stress_voigt[:, 4], 0.5 * sc[:, 0, 2], rtol=1e-12, atol=1e-15)
    # coordination (base plane excluded): 1 for the bottom and top spheres, 2 in between
    np.testing.assert_array_equal(np.sort(prof.particle_coordination)[:18], 1)
    np.testing.assert_array_equal(np.sort(prof.particle_coordination)[18:], 2)


def test_contact_across_the_seam_uses_the_minimum_image_branch():
    lx = 5 * D
    z = 2.05 * D  # mid-slab: the horizontal branch lies in slab 20
    pos = np.array([[0.2 * D, D, z], [lx - 0.8 * D, D, z]])
    f = 3e-4
    prof = _compute(Profiles(4 * D, diameter=D, order=False), pos, (lx, 2 * D), pair_i=np.array([0]),
                    pair_j=np.array([1]), pair_force=np.array([[f, 0.0, 0.0]]))  # repulsive: on 0 along +x
    want = np.zeros((prof.nbins, 3, 3))
    want[20, 0, 0] = f * D / prof.slab_volume
    np.testing.assert_allclose(prof.stress_contact, want, rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(prof.particle_coordination, [1, 1])


def test_pairs_out_of_contact_are_ignored():
    pos, box = simple_cubic(2, 2, 2, D)
    prof = _compute(Profiles(2 * D, diameter=D, order=False), pos, box, pair_i=np.array([0, 1]),
                    pair_j=np.array([4, 5]), pair_force=np.zeros((2, 3)))
    np.testing.assert_array_equal(prof.stress_contact, 0.0)
    np.testing.assert_array_equal(prof.particle_coordination, 0)


# ---- order -------------------------------------------------------------------------------------------
def test_q6_profile_of_fcc_is_0575_inside_and_all_crystalline():
    pos, box, a = fcc(3, 4, D)
    prof = _compute(Profiles(4 * a + D, diameter=D), pos, box)
    inner = (prof.z > a) & (prof.z < 3 * a)
    np.testing.assert_allclose(prof.q6[inner], 0.57452, atol=5e-5)
    np.testing.assert_allclose(prof.crystalline_fraction[inner], 1.0)


# ---- accumulator and output --------------------------------------------------------------------------
def test_accumulator_averages_extensive_sums_and_keeps_the_last_sample(tmp_path, rng):
    pos, box = simple_cubic(3, 3, 3, D)
    prof = Profiles(3 * D, diameter=D, order=False)
    acc = ProfileAccumulator()
    v1 = np.tile([0.2, 0, 0], (len(pos), 1))
    v2 = np.tile([0.6, 0, 0], (len(pos), 1))
    _compute(prof, pos, box, vel=v1)
    acc.add(prof, time=1.0)
    _compute(prof, pos, box, vel=v2)
    acc.add(prof, time=2.0, weight=3.0)
    have = prof._s("mass") > 0
    np.testing.assert_allclose(acc.average.velocity[have, 0], (0.2 + 3 * 0.6) / 4, rtol=1e-12)
    np.testing.assert_allclose(acc.instantaneous.velocity[have, 0], 0.6, rtol=1e-12)
    np.testing.assert_allclose(acc.average.solids_fraction, prof.solids_fraction, rtol=1e-12)
    assert (acc.samples, acc.t_start, acc.t_end) == (2, 1.0, 2.0)
    ds = acc.to_dataset()
    assert list(ds["kind"].values) == ["instantaneous", "cumulative"]
    for name, (units, _desc) in FIELDS.items():
        assert ds[name].attrs["units"] == units and ds[name].attrs["description"]
    path = tmp_path / "profiles.nc"
    ds.to_netcdf(path, engine="h5netcdf")
    back = xr.load_dataset(path, engine="h5netcdf")
    np.testing.assert_allclose(back["velocity"].sel(kind="cumulative").values, ds["velocity"].values[1])
    with pytest.raises(ValueError, match="slabs or box changed"):
        acc.add(_compute(Profiles(4 * D, diameter=D, order=False), pos, box))


def test_merged_accumulators_equal_one_that_took_every_sample(rng):
    """Consecutive blocks merged (empty ones skipped) average as one accumulator fed all their samples
    (rel 1e-12: the same sums in another order), keep the first start, the last end and the last sample."""
    pos, box = simple_cubic(3, 3, 3, D)
    prof = Profiles(3 * D, diameter=D, order=False)
    whole, parts = ProfileAccumulator(), [ProfileAccumulator() for _ in range(4)]
    for k in range(7):
        vel = rng.normal(0.0, 0.3, (len(pos), 3))
        _compute(prof, pos + rng.normal(0.0, 0.05 * D, pos.shape), box, vel=vel)
        whole.add(prof, time=0.1 * k)
        parts[0 if k < 3 else 3].add(prof, time=0.1 * k)  # parts 1 and 2 stay empty
    got = ProfileAccumulator.merged(parts)
    assert (got.samples, got.t_start, got.t_end) == (7, 0.0, 0.1 * 6)
    for name in ("velocity", "solids_fraction", "temperature", "stress"):
        np.testing.assert_allclose(getattr(got.average, name), getattr(whole.average, name), rtol=1e-12,
                                   atol=1e-300, err_msg=name)
        np.testing.assert_array_equal(getattr(got.instantaneous, name), getattr(whole.instantaneous, name))
    assert ProfileAccumulator.merged([ProfileAccumulator()]).samples == 0
    with pytest.raises(ValueError, match="slabs or box differ"):
        other = ProfileAccumulator()
        other.add(_compute(Profiles(4 * D, diameter=D, order=False), pos, box))
        ProfileAccumulator.merged([whole, other])


def test_results_are_read_only_and_need_a_compute():
    prof = Profiles(2 * D, diameter=D, order=False)
    with pytest.raises(RuntimeError):
        prof.velocity  # noqa: B018
    pos, box = simple_cubic(2, 2, 2, D)
    _compute(prof, pos, box)
    with pytest.raises(ValueError):
        prof.solids_fraction[0] = 1.0
    with pytest.raises(ValueError):
        Profiles(2 * D)  # neither bin width nor diameter
