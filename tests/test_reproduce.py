"""chuteflow reproduce walton1993: the study's cases, the profile measures and the claim tests, on synthetic data."""

import math
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from chuteflow.reproduce import walton1993 as w
from chuteflow.sweep import Profile, estimate_seconds

D = 1e-3


def row(N, regime="steady", v=None, e=0.85, mu=0.4, angle=17.0, k=1.0, hw=0.02, **extra):
    """A study-table row; v defaults to a speed growing with depth (95 % half-width ``hw``), profile measures
    to plain values whose blocks agree with the average (intervals +-5 %, properties in every block)."""
    r = {"case": f"c{N}-{e}-{mu}-{angle}-{k}", "dir": "", "label": "", "status": "done", "regime": regime,
         "error": "", "N": N, "e": e, "mu": mu, "mu_base": mu, "angle": angle, "k_factor": k, "designated": True,
         "v": 0.4 + 0.3 * math.sqrt(N) if v is None else v, "steady_from": 0.5, "simulated_time": 1.0,
         "wall_time": 1.0, "particles": 25 * N, "overlap_d": 0.004, "normal_fraction": 0.2,
         "tangential_fraction": 0.8, "velocity_monotonic": True, "shear_thickness_d": 1.0 + 0.1 * N,
         "top_d": 1.5 + N / 1.6, "density_shape": "other", "plug": N >= 10, "plug_spread": 0.05,
         "upper_shear": 0.3 if N < 10 else 0.02}
    r.update(extra)
    r.setdefault("v_final", r["v"])
    r.setdefault("shear_fraction", r["shear_thickness_d"] / r["top_d"])
    r.setdefault("v_lo", r["v"] - hw)
    r.setdefault("v_hi", r["v"] + hw)
    r.setdefault("overlap99_d", 0.6 * r["overlap_d"])
    r.setdefault("overlapmax_d", 1.5 * r["overlap_d"])
    for name in ("overlap_d", "overlap99_d", "overlapmax_d", "normal_fraction", "tangential_fraction",
                 "shear_thickness_d", "shear_fraction", "upper_shear"):
        r.setdefault(f"{name}_lo", 0.95 * r[name])
        r.setdefault(f"{name}_hi", 1.05 * r[name])
    r.setdefault("velocity_monotonic_blocks", float(bool(r["velocity_monotonic"])))
    r.setdefault("plug_blocks", float(bool(r["plug"])))
    r.setdefault("density_decreasing", r["density_shape"] == "decreasing")
    r.setdefault("density_interior_maximum", r["density_shape"] == "interior maximum")
    r.setdefault("density_decreasing_blocks", float(r["density_shape"] == "decreasing"))
    r.setdefault("density_interior_maximum_blocks", float(r["density_shape"] == "interior maximum"))
    return r


def table(*rows):
    return pd.DataFrame(list(rows))


def verdict(claim_fn, t):
    return claim_fn(t).verdict


# ---- claims -------------------------------------------------------------------------------------------
def test_regime_claims():
    t = table(row(2.5, "accelerating", mu=0.2), row(0.5, "accelerating"))
    assert verdict(w.c_low_friction, t) == w.HOLDS
    assert verdict(w.c_sparse, t) == w.HOLDS
    t = table(row(2.5, "steady", mu=0.2), row(0.5, "steady"))
    assert verdict(w.c_low_friction, t) == w.FAILS
    assert verdict(w.c_sparse, t) == w.FAILS
    out = w.c_low_friction(table(row(2.5, "undecided", mu=0.2), row(5, "accelerating", mu=0.2)))
    assert out.verdict == w.INCONCLUSIVE and "undecided" in out.note
    # mu < tan(theta) at another angle counts too (tan 25 deg = 0.47 > 0.4)
    assert verdict(w.c_low_friction, table(row(5, "steady", angle=25.0))) == w.FAILS


def test_arrest_is_a_hazard_decided_by_the_kaplan_meier_probability_by_30_s():
    arrest = [row(5.0, "arrested", mu=1.0, seed=s, simulated_time=1.0 + s) for s in range(8)]
    out = w.c_high_friction(table(*arrest))
    assert out.verdict == w.HOLDS and "8 of 8 arrested" in out.measured and "median arrest 4 s" in out.measured
    flowing = [row(5.0, "steady", mu=1.0, v=0.12, seed=s, simulated_time=30.0) for s in range(10)]
    out = w.c_high_friction(table(*flowing))
    assert out.verdict == w.FAILS and "0 of 10" in out.measured  # P(arrest by 30 s) in [0, 0.31]
    # why 30 s is long enough, from the distribution: the arrests all early, the flows left at 30 s settled
    assert "of the 10 flowing at 30 s, 10 steady: 30 s spans the arrests" in out.measured
    assert "the last arrest at 8 s, none in the 22 s after it" in w.c_high_friction(table(*arrest)).measured
    # undecided flows: far from rest when the fastest slowing their drift allows (95 %) cannot stop them within
    # another 30 s (0.45 m/s at 0.002 m/s^2: 225 s), else not shown far, and 30 s may be short
    far = [row(5.0, "undecided", mu=1.0, seed=s, simulated_time=30.0, v_final=0.45, slowing_bound=0.002)
           for s in range(3, 9)]
    out = w.c_high_friction(table(*arrest[:3], *far))
    assert "6 of the 6 undecided slowing at most 0.002 m/s^2 at 95 %, at least 225 s from rest: 30 s spans" \
        in out.measured
    near = [dict(r, slowing_bound=0.1) for r in far[:3]]  # 0.45 m/s at 0.1 m/s^2: 4.5 s from rest
    out = w.c_high_friction(table(*arrest[:3], *far[3:], *near))
    assert "3 of the 6 undecided" in out.measured and "30 s may be short" in out.measured
    # a probability below 1/2 by 30 s fails the claim only where 30 s is shown to span the arrests
    still = [row(5.0, "undecided", mu=1.0, seed=s, simulated_time=30.0, v_final=0.45, slowing_bound=b)
             for s, b in zip(range(10), [0.002] * 9 + [0.1], strict=True)]
    out = w.c_high_friction(table(*still))
    assert out.verdict == w.INCONCLUSIVE and "not shown to span the arrests" in out.note
    assert verdict(w.c_high_friction, table(*[dict(r, slowing_bound=0.002) for r in still])) == w.FAILS
    unknown = [dict(r, slowing_bound=math.nan) for r in far]  # the velocity not tested: not shown far
    assert "6 undecided: 30 s may be short" in w.c_high_friction(table(*arrest[:3], *unknown)).measured
    # fewer than 8 seeds, or runs that ended before 30 s still flowing: not decided
    out = w.c_high_friction(table(*arrest[:6]))  # 6 of 6: P >= 0.54, decided but on too few seeds
    assert out.verdict == w.INCONCLUSIVE and ">= 8 realisations" in out.note
    out = w.c_high_friction(table(*arrest[:5]))  # 5 of 5: P in [0.48, 1], undecided by the interval itself
    assert out.verdict == w.INCONCLUSIVE and "[0.478, 1]" in out.measured
    short = [row(5.0, "undecided", mu=1.0, v=0.12, seed=s, simulated_time=4.0) for s in range(10)]
    assert verdict(w.c_high_friction, table(*short)) == w.INCONCLUSIVE
    half = arrest[:4] + flowing[:4]
    assert verdict(w.c_high_friction, table(*half)) == w.INCONCLUSIVE  # 1/2 inside its interval
    assert verdict(w.c_high_friction, table(row(5))) == w.UNTESTED
    # a case of another series with mu > 2 tan theta (0.4 at 10 deg, 3 seeds, averaged and stopped before
    # 30 s) is reported beside and neither decides nor blocks the hazard of the 8-seed sets
    bystanders = [row(5.0, "steady", mu=0.4, angle=10.0, seed=s, simulated_time=29.9) for s in range(3)]
    out = w.c_high_friction(table(*arrest, *bystanders))
    assert out.verdict == w.HOLDS and "not a set of the hazard" in out.measured
    assert verdict(w.c_high_friction, table(*bystanders)) == w.INCONCLUSIVE
    pending = [dict(r, status="pending", regime="pending") for r in arrest]
    out = w.c_high_friction(table(*pending, *bystanders))
    assert out.verdict == w.INCONCLUSIVE and "none of the 1 sets of >= 8 realisations has a finished one" in out.note


def test_kaplan_meier_closed_form_with_censoring():
    """Times 1, 2+, 3, 4+, 5 (+: censored): S(1) = 4/5, S(3) = 4/5 x 2/3 = 8/15, S(5) = 0; Greenwood at 3:
    S^2 (1 / (5 x 4) + 1 / (3 x 2))."""
    from chuteflow.reproduce.evidence import kaplan_meier

    t, e = [1, 2, 3, 4, 5], [True, False, True, False, True]
    km = kaplan_meier(t, e, 3.5)
    assert km["probability"] == pytest.approx(1 - 8 / 15) and km["events"] == 2 and km["at_risk"] == 2
    s = 8 / 15
    se = math.sqrt(1 / 20 + 1 / 6) / abs(math.log(s))
    c = math.log(-math.log(s))
    assert km["low"] == pytest.approx(1 - math.exp(-math.exp(c - 1.959964 * se)))
    assert km["high"] == pytest.approx(1 - math.exp(-math.exp(c + 1.959964 * se)))
    assert km["median"] == 5.0  # S(3) = 0.53 > 1/2, S(5) = 0
    assert kaplan_meier(t, e, 6.0)["probability"] == pytest.approx(1.0)


def test_kaplan_meier_edges_take_the_exact_binomial_bound():
    """No event by ``at`` among n followed past it: P in [0, 1 - 0.025^(1/n)] (Clopper-Pearson; 0.369 at n = 8,
    0.708 at n = 3, where the rule of three said 1); all n had it: P in [0.025^(1/n), 1].  A realisation
    censored before ``at`` does not count as followed."""
    from chuteflow.reproduce.evidence import kaplan_meier

    none = kaplan_meier([30.0] * 8, [False] * 8, 30.0)
    assert none["probability"] == 0.0 and none["low"] == 0.0
    assert none["high"] == pytest.approx(1 - 0.025 ** (1 / 8), rel=1e-6)
    assert kaplan_meier([30.0] * 3, [False] * 3, 30.0)["high"] == pytest.approx(0.7076, abs=1e-4)
    early = kaplan_meier([30.0] * 3 + [2.0] * 5, [False] * 8, 30.0)  # 5 censored at 2 s
    assert early["high"] == pytest.approx(1 - 0.025 ** (1 / 3), rel=1e-6)
    every = kaplan_meier([1.0 + i for i in range(8)], [True] * 8, 30.0)
    assert every["probability"] == 1.0 and every["high"] == 1.0
    assert every["low"] == pytest.approx(0.025 ** (1 / 8), rel=1e-6)
    assert 0.5 < every["low"] < 1.0


def test_depth_series_speed_claims():
    series = [row(n) for n in (1.24, 2.5, 5.0, 10.0)]
    assert verdict(w.c_depth_speed, table(*series)) == w.HOLDS
    assert verdict(w.c_one_two, table(*series)) == w.HOLDS
    slower_deep = [row(n, v=2.0 - 0.1 * n) for n in (1.24, 2.5, 5.0, 10.0)]
    assert verdict(w.c_depth_speed, table(*slower_deep)) == w.FAILS
    assert verdict(w.c_one_two, table(*slower_deep)) == w.FAILS
    assert verdict(w.c_one_two, table(row(1.24, "undecided"), *series[1:])) == w.INCONCLUSIVE
    assert verdict(w.c_depth_speed, table(*series[:2])) == w.UNTESTED
    # the same means with intervals wider than their differences: could flip between realisations
    noisy = [row(n, hw=0.5) for n in (1.24, 2.5, 5.0, 10.0)]
    assert verdict(w.c_depth_speed, table(*noisy)) == w.INCONCLUSIVE  # no pair resolved
    assert verdict(w.c_one_two, table(*noisy)) == w.INCONCLUSIVE
    mixed = [row(1.24), row(2.5), row(5.0, hw=0.5), row(10.0)]
    assert verdict(w.c_depth_speed, table(*mixed)) == w.INCONCLUSIVE


def test_profile_shape_claims():
    t = table(row(1.24, density_shape="decreasing"), row(2.5, density_shape="interior maximum"),
              row(5.0, density_shape="interior maximum"), row(10.0, plug=True), row(20.0, plug=True))
    for fn in (w.c_shallow_monotonic, w.c_shallow_density, w.c_intermediate_density, w.c_deep_plug):
        assert verdict(fn, t) == w.HOLDS, fn.__name__
    t = table(row(1.24, density_shape="other", velocity_monotonic=False), row(2.0, velocity_monotonic=False),
              row(2.5, density_shape="decreasing"), row(10.0, plug=False), row(20.0, plug=False))
    for fn in (w.c_shallow_monotonic, w.c_shallow_density, w.c_intermediate_density, w.c_deep_plug):
        assert verdict(fn, t) == w.FAILS, fn.__name__
    # non-steady cases are not judged on their profiles: undecided ones leave the claim open
    assert verdict(w.c_deep_plug, table(row(20.0, "undecided", plug=False))) == w.INCONCLUSIVE
    assert verdict(w.c_deep_plug, table(row(20.0, "accelerating", plug=False))) == w.UNTESTED
    # a plug in the average but in only half of the blocks is not robust either way
    t = table(row(10.0, plug=True, plug_blocks=0.5), row(20.0, plug=False, plug_blocks=0.5))
    assert verdict(w.c_deep_plug, t) == w.INCONCLUSIVE


def test_shear_layer_claims():
    depths = (1.24, 2.5, 5.0, 10.0, 20.0)
    thin = [row(n, shear_thickness_d=1.0, top_d=1.0 + n, upper_shear=0.01) for n in depths]
    assert verdict(w.c_shear_thinner, table(*thin)) == w.HOLDS
    thick = [row(n, shear_thickness_d=(0.7 + 0.02 * n) * (1.0 + n), top_d=1.0 + n) for n in depths]
    assert verdict(w.c_shear_thinner, table(*thick)) == w.FAILS
    # claim 13's scope is 5 per d^2 and deeper: below, the whole bed shears, whatever it does there
    shallow_thick = [row(n, shear_thickness_d=(1.0 + n) if n < 5 else 1.0, top_d=1.0 + n) for n in depths]
    assert verdict(w.c_shear_thinner, table(*shallow_thick)) == w.HOLDS
    assert verdict(w.c_shear_thinner, table(*thin[:3])) == w.UNTESTED
    assert verdict(w.c_slowest_shear_throughout, table(*thick)) == w.HOLDS
    assert verdict(w.c_slowest_shear_throughout, table(*thin)) == w.FAILS


def test_restitution_claims():
    rows = [row(n, e=e, v=1.0 + 0.1 * n - e, shear_thickness_d=e * n) for n in (2.5, 5.0) for e in (0.75, 0.85, 0.95)]
    assert verdict(w.c_elastic_slower, table(*rows)) == w.HOLDS
    assert verdict(w.c_elastic_shear, table(*rows)) == w.HOLDS
    rows = [row(n, e=e, v=1.0 + e, shear_thickness_d=2.0 - e) for n in (2.5, 5.0) for e in (0.75, 0.95)]
    assert verdict(w.c_elastic_slower, table(*rows)) == w.FAILS
    assert verdict(w.c_elastic_shear, table(*rows)) == w.FAILS
    assert verdict(w.c_elastic_slower, table(row(5.0))) == w.UNTESTED


def test_angle_range_and_energy_and_overlap_claims():
    angles = [row(5.0, r, angle=a) for a, r in ((12.0, "arrested"), (15.0, "steady"), (17.0, "steady"),
                                                (20.0, "steady"), (23.0, "accelerating"))]
    out = w.c_angle_range(table(*angles))
    assert out.verdict == w.HOLDS and "from 15 to 20 deg" in out.measured
    assert verdict(w.c_angle_range, table(row(5.0, angle=17.0), row(5.0, "arrested", angle=15.0))) == w.FAILS
    assert verdict(w.c_energy_split, table(row(5.0))) == w.HOLDS
    assert verdict(w.c_energy_split, table(row(5.0, normal_fraction=0.02, tangential_fraction=0.98))) == w.FAILS
    assert verdict(w.c_energy_split, table(row(5.0, normal_fraction=0.1, tangential_fraction=0.9))) == w.INCONCLUSIVE
    assert verdict(w.c_overlap_shallow, table(row(2.5))) == w.HOLDS
    assert verdict(w.c_overlap_shallow, table(row(2.5, overlap_d=0.02))) == w.FAILS
    assert verdict(w.c_overlap_deep, table(row(40.0, overlap_d=0.04))) == w.HOLDS
    assert verdict(w.c_overlap_deep, table(row(40.0, overlap_d=0.005))) == w.FAILS
    assert verdict(w.c_overlap_deep, table(row(20.0))) == w.UNTESTED


def test_stiffness_claims():
    deep = [row(20.0, k=k, v=2.0 / (1 + 0.2 * math.log10(k)), shear_thickness_d=2 + math.log10(k))
            for k in (1.0, 10.0, 100.0)]
    shallow = [row(2.5, k=k, v=0.9 + 0.01 * math.log10(k)) for k in (1.0, 10.0, 100.0)]
    t = table(*deep, *shallow)
    assert verdict(w.c_stiff_deep_slower, t) == w.HOLDS
    assert verdict(w.c_stiff_deep_shear, t) == w.HOLDS
    assert verdict(w.c_stiff_shallow, t) == w.HOLDS
    faster = [row(20.0, k=k, v=2.0 * k ** 0.1, shear_thickness_d=2.0 / k ** 0.3) for k in (1.0, 10.0)]
    sensitive = [row(2.5, k=k, v=0.9 * k ** 0.2) for k in (1.0, 10.0)]
    t = table(*faster, *sensitive)
    for fn in (w.c_stiff_deep_slower, w.c_stiff_deep_shear, w.c_stiff_shallow):
        assert verdict(fn, t) == w.FAILS, fn.__name__
    # the same delta within the intervals: not shown thicker, not shown thinner
    same = [row(20.0, k=k, v=2.0, shear_thickness_d=2.0) for k in (1.0, 10.0)]
    assert verdict(w.c_stiff_deep_shear, table(*same)) == w.INCONCLUSIVE
    assert verdict(w.c_stiff_deep_slower, table(row(20.0, k=1.0), row(20.0, "undecided", k=10.0))) == w.INCONCLUSIVE
    assert verdict(w.c_stiff_deep_slower, table(*shallow)) == w.UNTESTED


def test_every_claim_gives_a_verdict_and_a_broken_test_is_reported():
    full = table(*[row(n) for n in (0.5, 1.24, 2.5, 5.0, 10.0, 20.0, 40.0)])
    for t in (full, full.iloc[0:0]):
        results = w.evaluate_claims(t)
        assert len(results) == len(w.CLAIMS) >= 20
        assert all(o.verdict in (w.HOLDS, w.FAILS, w.INCONCLUSIVE, w.UNTESTED) and o.measured for _, o in results)
    broken = w.Claim("broken", "text", "test", lambda t: 1 / 0)
    (_, o), = w.evaluate_claims(full, [broken])
    assert o.verdict == w.UNTESTED and "ZeroDivisionError" in o.measured


# ---- profile measures ----------------------------------------------------------------------------------
def profile(vx, phi, top=20.0):
    z = (np.arange(int(top * 10) + 20) + 0.5) * 0.1 * D
    zd = z / D
    return Profile(z, np.asarray(vx(zd), dtype=float), np.where(zd < top, phi(zd), 0.0), D, True)


def test_plug_over_a_thin_shear_layer():
    p = profile(lambda z: 1.0 + 0.9 * np.minimum(z / 3.0, 1.0), lambda z: 0.6 + 0 * z)
    m = w.profile_metrics(p)
    assert m["plug"] and m["velocity_monotonic"] and m["upper_shear"] < 0.01
    assert 2.0 < m["shear_thickness_d"] < 3.0 and m["shear_fraction"] < 0.2
    assert abs(m["top_d"] - 20) < 0.5 and m["plug_phi_cv"] < 0.01


def test_shear_throughout_and_non_monotonic_profiles():
    m = w.profile_metrics(profile(lambda z: 0.3 + 0.05 * z, lambda z: 0.5 + 0 * z, top=6.0))
    assert not m["plug"] and m["shear_fraction"] > 0.7 and m["velocity_monotonic"] and m["upper_shear"] > 0.2
    m = w.profile_metrics(profile(lambda z: 1.0 - 0.5 * ((z > 2) & (z < 3)) + 0.01 * z, lambda z: 0.5 + 0 * z,
                                  top=6.0))
    assert m["velocity_monotonic"] is False


def test_density_shapes():
    dec = w.profile_metrics(profile(lambda z: 0.5 + 0.1 * z, lambda z: 0.5 - 0.12 * z, top=3.5))
    assert dec["density_shape"] == "decreasing"
    bump = w.profile_metrics(profile(lambda z: 0.5 + 0.1 * z, lambda z: 0.3 + 0.25 * np.exp(-((z - 2.5) ** 2)),
                                     top=5.0))
    assert bump["density_shape"] == "interior maximum"
    uniform = w.profile_metrics(profile(lambda z: 1 + 0 * z, lambda z: 0.55 + 0 * z, top=5.0))
    assert uniform["density_shape"] == "other"


# ---- the study and the report ---------------------------------------------------------------------------
def test_study_cases_cover_the_paper():
    for s in (w.QUICK, w.FULL):
        cases = w.study_spec(s).expand()
        assert all(c.ok for c in cases) and len({c.key for c in cases}) == len(cases)
        got = {(c.config.particles.per_area, c.config.contact.restitution, c.config.contact.friction,
                c.config.chute.angle, round(c.config.resolved().pair.k_load / 100.0)) for c in cases}
        top = s.deep_duration_from - 1e-9 if s.deep_elsewhere else math.inf  # deeper: the deep study's
        for n in s.depths:
            assert ((n, 0.85, 0.4, 17.0, 1) in got) == (n < top)
        for e, mu in s.fig2_materials:
            assert all((n, e, mu, 17.0, 1) in got for n in s.fig2_depths)
        assert all(((n, 0.85, 0.4, 17.0, k) in got) == (n < top) for n, ks in s.stiffness.items() for k in ks)
        assert (0.5, 0.85, 0.4, 17.0, 1) in got
        assert any(mu < math.tan(math.radians(17)) for _, _, mu, _, _ in got)
        assert any(mu > 2 * math.tan(math.radians(17)) for _, _, mu, _, _ in got)
        assert all(c.config.base.friction == c.config.contact.friction for c in cases)
    assert w.FULL.depths == (1.24, 2.5, 5.0, 10.0, 20.0, 40.0)
    # the full study's deep beds (and its stiffer ones at 20 per d^2) are the deep study's, both starts each
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location(
        "make_cases", Path(__file__).resolve().parent.parent / "docs" / "walton1993" / "deep" / "make_cases.py")
    make_cases = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make_cases)
    runs = {(n, k, start, spread) for _, n, k, start, spread in make_cases.RUNS}
    for n in (10.0, 20.0, 40.0):
        assert {(n, 1.0, None, 0.0), (n, 1.0, 1.0, 0.0)} <= runs
    # K1 x 100 from 1 m/s: the start in which K1 x 1 and K1 x 10 are both decided (make_cases.py)
    assert {(20.0, 10.0, None, 0.0), (20.0, 10.0, 1.0, 0.0), (20.0, 100.0, 1.0, 0.0)} <= runs
    # stiffness at a depth "deeper than 10 per unit area" and at a shallow one
    assert set(w.FULL.stiffness) == {20.0, 2.5} and all(ks == (10.0,) for ks in w.FULL.stiffness.values())
    quick = w.study_spec(w.QUICK).expand()
    assert all(abs(c.config.run.dt / c.config.resolved().contact_time - 1 / 25) < 1e-9 for c in quick)
    # the upper bound of the quick study fits 15 minutes of 2 cores
    assert sum(estimate_seconds(c.config) for c in quick) < 2 * 15 * 60
    # the full study: every case but the start pair and the arrest realisations starts above its expected
    # speed; its upper bound fits 2 hours 30 minutes of 2 cores at the rate measured on this machine (issue 11:
    # at most 4 hours), with runs long enough to average each steady case over 10 effective samples
    full = w.study_spec(w.FULL).expand()
    for c in full:  # 10 d cells; the beds of >= 10 per d^2 are the deep study's (5 d cells at 20 and 40 per d^2)
        assert c.config.particles.per_area < w.FULL.deep_duration_from
        assert c.config.chute.length == c.config.chute.width == pytest.approx(10.0e-3)
        assert c.config.neighbors.skin == pytest.approx(0.2e-3)
    assert w.study_case(w.FULL, 20.0)[1]["chute.length"] == pytest.approx(5.0e-3)  # as the deep study makes them
    probes = [c for c in full if c.config.init.mean_velocity != w.start_velocity(c.config.particles.per_area)]
    assert {(c.config.particles.per_area, c.config.contact.friction) for c in probes} == \
        {(5.0, mu) for mu in w.FULL.arrest_friction}
    # three realisations of every case below 10 per d^2 but those with mu < tan(theta), which accelerate whatever
    # their start; 8 arrest seeds per friction to 30 s
    seeds = {}
    for c in full:
        k = (c.config.particles.per_area, c.config.contact.restitution, c.config.contact.friction,
             c.config.chute.angle, c.config.contact.k_load, c.config.init.mean_velocity)
        seeds.setdefault(k, set()).add(c.config.init.seed)
    for (n, _, mu, angle, _, v0), got_seeds in seeds.items():
        forced = mu < math.tan(math.radians(angle))
        want = set(w.FULL.arrest_seeds) if v0 == 1.0 and mu in w.FULL.arrest_friction else \
            {0} if n >= 10 or forced else {0, *w.FULL.seeds}
        assert got_seeds == want, (n, mu, angle)
    assert len(w.FULL.seeds) >= 2
    # the arrest realisations are followed to 30 s unless arrested (a steady flow averaged earlier goes on),
    # so that each either arrests or is seen flowing at the hazard's horizon; no other case is held
    for c in full:
        arrest = c.config.init.mean_velocity == 1.0 and c.config.contact.friction in w.FULL.arrest_friction
        assert c.config.run.min_duration == (w.FULL.arrest_duration if arrest else None)
        assert not arrest or c.config.run.duration == w.FULL.arrest_duration == 30.0
    # its upper bound (every case to its run.duration; they end once averaged, accelerating or arrested)
    # fits 10.5 h of both cores
    assert sum(estimate_seconds(c.config) for c in full) < 2 * 10.5 * 3600


def test_start_velocity_is_above_the_expected_speed():
    """1.25 x the power law through 0.81 m/s at 5 per d^2 (and so 2.29 m/s at 20), at least 1 m/s."""
    assert w.start_velocity(20.0) == pytest.approx(1.25 * 0.81 * 4 ** 0.75, abs=1e-3)
    assert w.start_velocity(1.24) == 1.0 and w.start_velocity(40.0) > w.start_velocity(20.0) > 2.3


def test_report_on_a_synthetic_study(tmp_path):
    t = table(*[row(n) for n in (0.5, 1.24, 2.5, 5.0, 10.0)], row(2.5, "accelerating", mu=0.2))
    results = w.evaluate_claims(t)
    md, html = w.write_report(tmp_path, w.QUICK, t, results, [], wall=12.0)
    text = md.read_text()
    for c, o in results:
        assert c.paper in text and o.verdict in text
    assert "| 1 |" in text and "## Runs" in text and "No case has more than one realisation" in text
    h = html.read_text()
    assert h.startswith("<!DOCTYPE html>") and 'class="holds"' in h and "<table>" in h


def test_unknown_study_is_refused_in_one_line():
    proc = subprocess.run([sys.executable, "-m", "chuteflow.cli", "reproduce", "walton1992"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and "unknown study 'walton1992'" in proc.stderr
    assert "silbert2001" in proc.stderr and "walton1993" in proc.stderr


@pytest.mark.parametrize("n", [1.24, 40.0])
def test_study_labels_name_the_case(n):
    label, o = w.study_case(w.FULL, n, k=10.0)
    assert f"N={n:g}" in label and o["contact.k_load"] == 1000.0 and o["base.friction"] == 0.4


def test_a_threshold_verdict_stands_only_over_half_to_one_and_a_half_of_its_threshold():
    """Claim 16's measured case: one collisional share at 8.89 [8.79, 8.99] % against the 10 % line, the
    others at 20 %: it fails at 10 % but holds below 8.79 %, so across +-50 % of the line it is inconclusive
    (threshold), with the range given; a share of 2 % fails over the whole range and stays a failure."""
    claim = next(c for c in w.CLAIMS if c.id == "energy-split")
    t = table(row(5.0), row(2.5, normal_fraction=0.0889, normal_fraction_lo=0.0879, normal_fraction_hi=0.0899,
                            tangential_fraction=0.9111, tangential_fraction_lo=0.9101, tangential_fraction_hi=0.9121))
    assert claim.evaluate(t).verdict == w.FAILS
    v, lo, hi = w.threshold_range(claim, t)
    assert v == w.FAILS and 0.0879 <= lo <= 0.095 and hi >= 0.15  # the scan steps by 4.4 % of the line
    (c, o), = w.evaluate_claims(t, [claim])
    assert o.verdict == w.INCONCLUSIVE and "inconclusive (threshold)" in o.note
    t2 = table(row(5.0), row(2.5, normal_fraction=0.02, tangential_fraction=0.98))
    (c, o), = w.evaluate_claims(t2, [claim])
    assert o.verdict == w.FAILS and "the same verdict for thresholds" in o.measured


def test_the_plug_claim_stands_only_for_shear_layers_of_a_third_to_two_thirds_of_the_bed():
    """Claim 6 re-decides each deep case's plug at the scanned fraction of the flow height from its margins
    (average and blocks): a shear layer of 0.30 of the bed is a plug over 1/3-2/3 (holds, with the range it
    defends); one of 0.55 is none at 1/2 but one at 0.6, inside that range (inconclusive (threshold))."""
    claim = next(c for c in w.CLAIMS if c.id == "deep-plug")
    assert claim.threshold == 0.5 and claim.plausible == (2 / 3, 4 / 3)

    def deep(n, fraction):
        m = (fraction, 6.0, 0.04)
        return row(n, plug=w.plug_at(m), plug_each=[m], plug_margin_blocks=[m] * 8,
                   plug_blocks=float(w.plug_at(m)))

    (c, o), = w.evaluate_claims(table(row(5.0), deep(10.0, 0.30), deep(20.0, 0.25)), [claim])
    assert o.verdict == w.HOLDS and "the range its test defends: 0.333-0.667" in o.measured
    (c, o), = w.evaluate_claims(table(row(5.0), deep(10.0, 0.55), deep(20.0, 0.56)), [claim])
    assert claim.evaluate(table(row(5.0), deep(10.0, 0.55), deep(20.0, 0.56))).verdict == w.FAILS
    assert o.verdict == w.INCONCLUSIVE and "inconclusive (threshold)" in o.note
    # fewer than 2 d of bed above the shear layer: no plug at any fraction
    m = (0.3, 1.5, 0.04)
    (c, o), = w.evaluate_claims(table(row(10.0, plug=False, plug_each=[m], plug_margin_blocks=[m] * 8,
                                          plug_blocks=0.0)), [claim])
    assert o.verdict == w.FAILS


def test_an_undecided_depth_that_ran_faster_than_the_slowest_steady_flow_is_not_the_slowest():
    """Claim 12 names the slowest steady flow of the depth series; an undecided depth may be slower, unless the
    later half of its record ran faster (intervals disjoint), as a deep bed run long shows."""
    steady = [row(1.24, v=0.5, upper_shear=0.3), row(5.0, v=0.8, upper_shear=0.2)]
    unknown = row(40.0, "undecided", v=math.nan, v_lo=math.nan, v_hi=math.nan)
    assert verdict(w.c_slowest_shear_throughout, table(*steady, unknown)) == w.INCONCLUSIVE
    faster = dict(unknown, v_late=3.6, v_late_lo=3.5, v_late_hi=3.7)
    o = w.c_slowest_shear_throughout(table(*steady, faster))
    assert o.verdict == w.HOLDS and "N=40 (undecided) is not the slowest" in o.note
    slow = dict(unknown, v_late=0.5, v_late_lo=0.45, v_late_hi=0.55)
    assert verdict(w.c_slowest_shear_throughout, table(*steady, slow)) == w.INCONCLUSIVE


def test_an_undecided_case_says_why_few_samples_or_a_drift_beyond_the_tolerance():
    short = row(20.0, "undecided", v=math.nan, tau_v=4.2, n_eff=1.7, test_window=8.5, limiting="velocity",
                limiting_sampled=False)
    drift = row(20.0, "undecided", v=math.nan, tau_v=0.94, n_eff=71.9, test_window=135.0, limiting="velocity",
                limiting_drift_bound=0.35, limiting_tolerance=0.26, limiting_sampled=True)
    note = w.c_stiff_deep_slower(table(short, row(20.0, k=10.0))).note
    assert "hold 1.7-1.7 effective samples (the test needs 10)" in note
    note = w.c_stiff_deep_slower(table(drift, row(20.0, k=10.0))).note
    assert "a drift of its velocity whose 95 % bound, 0.35, exceeds the tolerance, 0.26" in note
    assert "effective samples (the test needs 10)" not in note


def test_depth_speed_counts_depths_from_2_per_d2():
    """Claim 4's scope: the 1.24 -> 2 per d^2 pair is claim 3's (1-2 per d^2 the slowest), not a depth trend."""
    rows = [row(1.24, v=0.9), row(2.0, v=0.5), row(2.5, v=0.7), row(5.0, v=1.0), row(10.0, v=1.4)]
    assert verdict(w.c_depth_speed, table(*rows)) == w.HOLDS
    assert "1.24" not in w.c_depth_speed(table(*rows)).measured


def seeded(n, seed, v, hw=0.02, **extra):
    return row(n, v=v, hw=hw, seed=seed, v0=1.0, cell=10.0, case=f"c{n}-s{seed}", **extra)


def test_realisations_make_one_case_with_their_spread_in_its_interval(tmp_path):
    """Three seeds of a case: one row, the random-effects mean, an interval wider than each realisation's
    where they differ beyond their noise; a mixed regime; properties only where every seed agrees; the
    report's table of realisations gives each one's value."""
    runs = table(seeded(5.0, 0, 0.80), seeded(5.0, 1, 0.81), seeded(5.0, 2, 0.79),
                 seeded(2.5, 0, 0.60), seeded(2.5, 1, 0.70), seeded(2.5, 2, 0.61, plug=True),
                 seeded(1.24, 0, 0.4), seeded(1.24, 1, math.nan, regime="accelerating"),
                 seeded(2.0, 0, 0.5), seeded(2.0, 1, 0.5, regime="undecided"))
    t = w.by_case(runs)
    assert len(t) == 4 and list(t["realisations"]) == [3, 3, 2, 2]
    five = t.iloc[0]
    assert five["seeds"] == "0, 1, 2" and five["regime"] == "steady"
    assert five["v"] == pytest.approx(0.80) and five["v_spread"] == pytest.approx(0.01)
    # equal own errors: Student's t on 2 degrees of freedom on the seeds' spread, as their spread (0.01) is
    # about their own noise (0.0102); never narrower than the pooled own errors' normal interval
    assert five["v_hi"] - five["v"] == pytest.approx(4.302653 * 0.01 / math.sqrt(3), rel=1e-5)
    agree = w.by_case(table(seeded(5.0, 0, 0.800), seeded(5.0, 1, 0.801), seeded(5.0, 2, 0.799))).iloc[0]
    assert agree["v_hi"] - agree["v"] == pytest.approx(0.02 / math.sqrt(3), rel=1e-6)
    two = t.iloc[1]
    assert two["v_homogeneity_p"] < 1e-6 and two["v_hi"] - two["v_lo"] > 0.1  # one seed in another state
    assert two["plug"] is None and two["plug_blocks"] == pytest.approx(1 / 3)
    assert t.iloc[2]["regime"] == "mixed" and math.isnan(t.iloc[2]["v"])
    assert t.iloc[3]["regime"] == "undecided"
    assert w.by_case(runs.iloc[[0]]).iloc[0]["v_hi"] == runs.iloc[0]["v_hi"]  # one realisation: its own
    results = w.evaluate_claims(t, runs=runs)
    md, _ = w.write_report(tmp_path, w.FULL, t, results, [], runs=runs)
    text = md.read_text()
    assert "## Realisations" in text and "0.7 [0.68, 0.72]" in text and "differ beyond their noise" in text


def test_density_claims_are_decided_at_their_tolerance_from_the_margins():
    """Claim 8 from each realisation's and block's (rise, fall, excess): an interior maximum 0.03 above the
    lowest slab holds at the 0.02 tolerance and fails at 0.04; over +-50 % of 0.02 its verdict stands; one
    0.025 above is inconclusive (threshold)."""
    def mid(excess):
        return [row(n, density_shape="interior maximum", density_each=[(0.05, 0.0, excess)],
                    density_blocks=[(0.05, 0.0, excess)] * 4) for n in (2.5, 5.0)]

    assert w.c_intermediate_density(table(*mid(0.035))).verdict == w.HOLDS
    assert w.c_intermediate_density(table(*mid(0.035)), threshold=0.04).verdict == w.FAILS
    claim = next(c for c in w.CLAIMS if c.id == "intermediate-density")
    out = dict((c.id, o) for c, o in w.evaluate_claims(table(*mid(0.035)), claims=[claim]))
    assert out["intermediate-density"].verdict == w.HOLDS
    out = dict((c.id, o) for c, o in w.evaluate_claims(table(*mid(0.025)), claims=[claim]))
    assert out["intermediate-density"].verdict == w.INCONCLUSIVE and "threshold" in out["intermediate-density"].note
    # the margins of a profile: a fall of 0.1 with rises <= 0.01 is decreasing up to a tolerance of 0.1
    m = w.density_margins(np.array([0.6, 0.59, 0.6, 0.5]))
    assert m == pytest.approx((0.01, 0.1, -math.inf))
    assert w.density_shape(m, 0.02) == "decreasing" and w.density_shape(m, 0.005) == "other"
    assert w.density_margins(np.array([0.5, 0.58, 0.52]))[2] == pytest.approx(0.08)


def test_overlap_claims_on_the_distribution_of_the_overlaps():
    """Claim 21: the 99th percentile and the blocks' largest overlap below 1 % of d: holds; the percentile
    above: does not hold; the percentile below but the maxima above: inconclusive. Claim 20: the blocks'
    largest overlap inside 2-10 % of d at 40 per d^2."""
    assert verdict(w.c_overlap_shallow, table(row(2.5, overlap99_d=0.004, overlapmax_d=0.008))) == w.HOLDS
    assert verdict(w.c_overlap_shallow, table(row(2.5, overlap99_d=0.02))) == w.FAILS
    assert verdict(w.c_overlap_shallow, table(row(2.5, overlap99_d=0.004, overlapmax_d=0.02))) == w.INCONCLUSIVE
    assert verdict(w.c_overlap_shallow, table(row(2.5, overlap99_d=math.nan))) == w.INCONCLUSIVE
    assert verdict(w.c_overlap_deep, table(row(40.0, overlapmax_d=0.05))) == w.HOLDS
    assert verdict(w.c_overlap_deep, table(row(40.0, overlapmax_d=0.005))) == w.FAILS
