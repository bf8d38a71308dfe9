"""Local rheology: mu, I and phi of profiles built from a known mu(I) and phi(I), and the fits that recover them."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from chuteflow import Config
from chuteflow.errors import ChuteflowError
from chuteflow.measure.rheology import Rheology, fit_mu_of_i, fit_phi_of_i, gather, mu_of_i, phi_of_i

D = 1e-3
RHO_P = 2850.0  # kg/m^3 (Walton's mass and diameter: 1.492e-6 kg / (pi/6 1e-9 m^3))
TRUE_MU = (0.38, 0.64, 0.28)  # mu_s, mu_2, I_0 (Jop et al. 2006, glass beads)
TRUE_PHI = (0.60, 0.20)  # phi_max, b (da Cruz et al. 2005)
H = 24 * D  # flow top
BIN = D / 10


def _profile(noise: float = 0.0, rng=None, scale: float = 1.0) -> xr.Dataset:
    """One profile (bins of d/10 up to H + 4 d) whose 1 d slabs have exactly mu(I) and phi(I).

    u = a z^2 + b z with a uniform density, so the central difference of slab means is u'(z_c) exactly;
    P = sigma_zz linear in z (slab mean = value at the centre); sigma_xz and phi constant inside a slab."""
    z = (np.arange(int(round((H + 4 * D) / BIN))) + 0.5) * BIN
    zc = (np.floor(z / D) + 0.5) * D  # each bin's slab centre
    # 1/(m s), 1/s: gamma_dot = 2 a z + b from 8 to ~0.8 1/s over the bed, times ``scale``
    a, b = -150.0 * scale, 8.0 * scale
    p_of = lambda zz: 1000.0 * (H - zz) + 5.0  # noqa: E731  (Pa)
    inertial = (2 * a * zc + b) * D / np.sqrt(p_of(zc) / RHO_P)
    inside = z < H
    ux = np.where(inside, a * z**2 + b * z, 0.0)
    stress = np.zeros((z.size, 3, 3))
    stress[:, 2, 2] = np.where(inside, p_of(z), 0.0)
    stress[:, 0, 2] = np.where(inside, -mu_of_i(inertial, *TRUE_MU) * p_of(zc), 0.0)
    phi = np.where(inside, phi_of_i(inertial, *TRUE_PHI), 0.0)
    if noise:
        stress[:, 0, 2] *= 1 + noise * rng.standard_normal(z.size // 10).repeat(10)
        phi = phi * (1 + 0.1 * noise * rng.standard_normal(z.size // 10).repeat(10))
    vel = np.zeros((z.size, 3))
    vel[:, 0] = ux
    return xr.Dataset({"solids_fraction": ("z", phi), "density": ("z", np.where(inside, 1000.0, 0.0)),
                       "velocity": (("z", "axis"), vel), "stress": (("z", "i", "j"), stress)},
                      coords={"z": z, "axis": ["x", "y", "z"], "i": ["x", "y", "z"], "j": ["x", "y", "z"]})


def _blocks(n=8, noise=0.0, seed=3, scale=1.0):
    rng = np.random.default_rng(seed)
    return xr.concat([_profile(noise, rng, scale) for _ in range(n)], dim="block")


#: shear-rate scales of the runs of a fit: I from ~0.005 to ~2 over them (one bed spans a factor ~3 in I)
SCALES = (0.2, 1.0, 4.0, 15.0, 60.0)


def _true_points():
    zc = (np.arange(24) + 0.5) * D
    inertial = (2 * -150.0 * zc + 8.0) * D / np.sqrt((1000.0 * (H - zc) + 5.0) / RHO_P)
    return zc, inertial


def test_slabs_of_an_exact_profile_give_mu_i_and_phi_exactly():
    r = Rheology(base_margin=2.0, top_margin=2.0).compute(_profile(), _blocks(), D, RHO_P)
    pts = r.points
    zc, inertial = _true_points()
    keep = (zc >= 2 * D) & (zc <= r.flow_top - 2 * D)
    np.testing.assert_allclose(pts["z"], zc[keep], rtol=1e-12)
    np.testing.assert_allclose(pts["inertial_number"], inertial[keep], rtol=1e-9)
    np.testing.assert_allclose(pts["mu"], mu_of_i(inertial[keep], *TRUE_MU), rtol=1e-9)
    np.testing.assert_allclose(pts["solids_fraction"], phi_of_i(inertial[keep], *TRUE_PHI), rtol=1e-9)
    assert (pts["mu_se"] < 1e-12).all()  # identical blocks
    assert pts["z"].min() >= 2 * D and pts["z"].max() <= H - 2 * D + 1e-12
    with pytest.raises(ValueError):
        pts["mu"][0] = 1.0  # read-only results
    fit = fit_mu_of_i(pts["inertial_number"], pts["mu"], np.full(len(pts["mu"]), 1e-3))
    np.testing.assert_allclose(fit.values, TRUE_MU, rtol=1e-6)
    fphi = fit_phi_of_i(pts["inertial_number"], pts["solids_fraction"], np.full(len(pts["mu"]), 1e-3))
    np.testing.assert_allclose(fphi.values, TRUE_PHI, rtol=1e-8)


def test_noisy_blocks_give_intervals_that_cover_the_truth():
    runs = [Rheology().compute(_profile(scale=s), _blocks(n=8, noise=0.05, seed=k, scale=s), D, RHO_P).points
            for k, s in enumerate(SCALES)]
    pts = {k: np.concatenate([r[k] for r in runs]) for k in runs[0]}
    inside = (pts["mu_low"] <= mu_of_i(pts["inertial_number"], *TRUE_MU)) & \
             (mu_of_i(pts["inertial_number"], *TRUE_MU) <= pts["mu_high"])
    assert inside.mean() >= 0.85  # 95 % intervals of ~100 points
    assert pts["inertial_number"].min() < 0.01 and pts["inertial_number"].max() > 1.0
    fit = fit_mu_of_i(pts["inertial_number"], pts["mu"], pts["mu_se"])
    for name, true, lo, hi in zip(fit.names, TRUE_MU, fit.low, fit.high, strict=True):
        assert lo <= true <= hi, (name, lo, true, hi)
    assert all(hi - lo < 0.25 * v for v, lo, hi in zip(fit.values, fit.low, fit.high, strict=True))  # informative
    assert 0.2 < fit.chi2_reduced < 3.0


def test_margins_and_plugs_leave_the_bulk():
    prof = _profile()
    blocks = _blocks()
    wide = Rheology(base_margin=0.0, top_margin=0.0).compute(prof, blocks, D, RHO_P).points
    narrow = Rheology(base_margin=5.0, top_margin=5.0).compute(prof, blocks, D, RHO_P).points
    assert len(wide["z"]) > len(narrow["z"]) and narrow["z"].min() >= 5 * D
    # a plug: no shear above 12 d; those slabs have no measured I and are left out
    plug = blocks.copy(deep=True)
    u = plug["velocity"].values
    z = plug["z"].values
    u[:, z > 12 * D, 0] = (-150.0 * (12 * D) ** 2 + 8.0 * 12 * D) * (z[z > 12 * D] < H)
    pts = Rheology().compute(prof, plug, D, RHO_P).points
    # the slab centred at 12.5 d still straddles the shear (its central difference reaches 11.5 d)
    assert pts["z"].max() < 13 * D and (pts["shear_rate_low"] > 0).all()
    with pytest.raises(ChuteflowError, match="blocks"):
        Rheology().compute(prof, _blocks(n=2), D, RHO_P)
    with pytest.raises(ChuteflowError, match="compute"):
        Rheology().points  # noqa: B018
    with pytest.raises(ChuteflowError, match="margins must be >= 0"):
        gather(["/nonexistent"], base_margin=-1.0)


def _run_dir(path, regime="steady", noise=0.03, seed=0, scale=1.0):
    path.mkdir(parents=True)
    (path / "config.toml").write_text(Config().to_toml())
    (path / "summary.json").write_text(json.dumps({"regime": regime}))
    _profile(scale=scale).expand_dims(kind=["instantaneous", "cumulative"]).to_netcdf(path / "profiles.nc",
                                                                                      engine="h5netcdf")
    _blocks(noise=noise, seed=seed, scale=scale).to_netcdf(path / "profile_blocks.nc", engine="h5netcdf")
    return path


def test_cli_gathers_runs_fits_and_writes_netcdf_and_figure(tmp_path):
    dirs = [_run_dir(tmp_path / f"r{k}", seed=k, scale=s) for k, s in enumerate(SCALES)]
    dirs.append(_run_dir(tmp_path / "u", "undecided"))
    out = tmp_path / "rh.nc"
    proc = subprocess.run([sys.executable, "-m", "chuteflow.cli", "rheology", *map(str, dirs), "--out", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "left out" in proc.stderr and "undecided" in proc.stderr and "mu(I): mu_s = " in proc.stderr
    ds = xr.open_dataset(out, engine="h5netcdf")
    assert set(ds["run"].values) == {str(d) for d in dirs[:-1]}
    for name, true in zip(("mu_s", "mu_2", "I_0"), TRUE_MU, strict=True):
        assert ds.attrs[f"mu_fit_{name}_low"] <= true <= ds.attrs[f"mu_fit_{name}_high"]
    assert math.isfinite(ds.attrs["phi_fit_phi_max"]) and ds["mu"].attrs["units"] == "1"
    assert (tmp_path / "rh.png").stat().st_size > 10_000
