"""chuteflow.reproduce.silbert2001: the fits against synthetic profiles with known constants, the claims'
verdicts on synthetic tables, the study's cases and budget."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from chuteflow import ChuteflowError
from chuteflow.reproduce.evidence import FAILS, HOLDS, INCONCLUSIVE
from chuteflow.reproduce.silbert2001 import (
    FULL,
    QUICK,
    bagnold,
    fit_exponent,
    fit_flow_rule,
    fit_forms,
    fit_hstop,
    h_stop,
    pouliquen_tan,
    profile_measures,
    study_spec,
)
from chuteflow.reproduce.silbert2001.claims import (
    c_exponent,
    c_flow_rule,
    c_hstop,
    c_phi_angle,
    c_phi_depth,
    c_velocity_height,
)
from chuteflow.sweep import Profile

H, VB, A = 14.0, 0.3, 0.25


def _profile(alpha: float = 1.5, phi_slope: float = 0.0, noise: float = 0.0, seed: int = 0,
             base_top: float = 1.0, height: float = H) -> Profile:
    """A profile in reduced units (d = 1): bins of d/10 from the plane, the bed from base_top to base_top + H,
    v = VB + A (H^alpha - (H - zeta)^alpha), phi = 0.57 + phi_slope zeta in the bed."""
    rng = np.random.default_rng(seed)
    z = np.arange(0.05, base_top + H + 4.0, 0.1)
    zeta = z - base_top
    inside = (zeta >= 0) & (zeta <= height)
    v = np.where(inside, bagnold(np.clip(zeta, 0, height), height, VB, A, alpha), np.nan)
    v = v + noise * rng.standard_normal(z.size)
    phi = np.where(inside, 0.57 + phi_slope * zeta, 0.0)
    return Profile(z, v, phi, 1.0, True)


def test_bagnold_and_linear_fits_recover_their_own_profiles():
    z = np.linspace(2.0, 12.0, 21)
    se = np.full(z.size, 0.01)
    f = fit_forms(z, bagnold(z, H, VB, A), se, H)
    assert f["v_b"] == pytest.approx(VB, abs=1e-10) and f["A"] == pytest.approx(A, rel=1e-10)
    assert f["chi2_bagnold"] < 1e-15 < f["chi2_linear"]
    lin = fit_forms(z, 0.5 + 0.2 * z, se, H)
    assert lin["lin_b"] == pytest.approx(0.2, rel=1e-12) and lin["chi2_linear"] < 1e-15 < lin["chi2_bagnold"]


@pytest.mark.parametrize("alpha", [1.0, 1.5, 2.0])
def test_free_exponent_is_recovered(alpha):
    z = np.linspace(2.0, 12.0, 21)
    assert fit_exponent(z, bagnold(z, H, VB, A, alpha), np.full(z.size, 0.01), H) == pytest.approx(alpha, abs=1e-6)


def test_profile_measures_with_blocks_give_intervals_around_the_truth():
    avg = _profile()
    blocks = [_profile(noise=0.01, seed=s) for s in range(8)]
    m = profile_measures(avg, blocks, 1.0)
    # the flow height from the 99 % solids top (bins of d/10): within one bin and the 1 % cut of H
    assert m["h"] == pytest.approx(H, abs=0.25)
    assert m["chi2_bagnold"] < m["chi2_linear"] and m["bagnold_blocks"] == 1.0
    assert m["alpha_lo"] < 1.5 < m["alpha_hi"] and m["alpha_hi"] - m["alpha_lo"] < 0.2
    assert m["phi_bulk"] == pytest.approx(0.57, abs=1e-12) and abs(m["phi_drift"]) < 1e-12
    # blocks whose free surface moves (heights H - 0.6 ... H + 0.6 d): each is cut into the average's slabs
    moving = [_profile(noise=0.01, seed=s, height=H + 0.2 * (s - 3)) for s in range(7)]
    m2 = profile_measures(avg, moving, 1.0)
    assert m2["bulk_slabs"] == m["bulk_slabs"] and m2["alpha_lo"] < m2["alpha_hi"]
    tilted = profile_measures(_profile(phi_slope=-0.004), [_profile(phi_slope=-0.004, seed=s) for s in range(4)], 1.0)
    # phi falls 0.004 per d over the bulk (2 ... h - 2 d, 1 d slabs: centres 2.5 ... 11.5)
    assert tilted["phi_drift"] == pytest.approx(-0.004 * 9.0, rel=1e-9)


def test_pouliquen_form_and_its_inverse():
    th1, th2, a = 20.0, 30.0, 3.5
    h = np.array([1.0, 3.0, 10.0, 40.0])
    tan = pouliquen_tan(h, th1, th2, a)
    assert np.all(np.diff(tan) < 0)  # thicker layers stop at lower angles
    back = h_stop(np.degrees(np.arctan(tan)), th1, th2, a)
    np.testing.assert_allclose(back, h, rtol=1e-10)
    assert np.isnan(h_stop(19.0, th1, th2, a)) and np.isnan(h_stop(31.0, th1, th2, a))


def test_hstop_fit_recovers_known_constants():
    th1, th2, a = 20.0, 29.0, 4.0
    h = np.array([2.0, 3.0, 4.5, 6.0, 9.0, 14.0, 20.0])
    rng = np.random.default_rng(1)
    theta = np.degrees(np.arctan(pouliquen_tan(h, th1, th2, a))) + 0.05 * rng.standard_normal(h.size)
    fit = fit_hstop(h, theta, np.full(h.size, 0.05))
    for true, lo, hi in zip((th1, th2, a), fit.low, fit.high, strict=True):
        assert lo < true < hi
    assert len(fit.covariance) == 3


def test_flow_rule_fit_recovers_beta():
    from chuteflow.measure.rheology import Fit

    fit = Fit(("theta_1", "theta_2", "A"), (20.0, 29.0, 4.0), (19.9, 28.8, 3.8), (20.1, 29.2, 4.2), 1.0, 7, (),
              ((0.0025, 0, 0), (0, 0.01, 0), (0, 0, 0.01)))
    h = np.array([8.0, 12.0, 16.0, 12.0, 12.0])
    theta = np.array([23.0, 23.0, 23.0, 22.0, 24.0])
    beta = 0.6
    u = beta * h ** 1.5 / h_stop(theta, *fit.values)
    res = fit_flow_rule(h, u, u * 0.98, u * 1.02, theta, fit)
    assert res["beta"] == pytest.approx(beta, rel=1e-12)
    assert res["beta_low"] < beta < res["beta_high"] and res["points"] == 5


def test_hstop_bootstrap_intervals_cover_the_truth_at_about_95_percent():
    """Parametric bootstrap of 500 refits (``fit_curve``): over 40 synthetic stop-angle sets of known theta_1,
    theta_2, A, each parameter's interval covers its truth in >= 85 % (binomial: 95 % gives >= 34 of 40 with
    probability 0.99), and beta's interval from the refits covers the true beta of synthetic flows."""
    th1, th2, a = 20.0, 29.0, 4.0
    h = np.array([2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0, 24.0])
    rng = np.random.default_rng(3)
    hits = np.zeros(3)
    beta_hits, runs = 0, 40
    hf = np.array([8.0, 12.0, 16.0, 12.0, 12.0])
    thf = np.array([23.0, 23.0, 23.0, 22.0, 24.0])
    for k in range(runs):
        theta = np.degrees(np.arctan(pouliquen_tan(h, th1, th2, a))) + 0.2 * rng.standard_normal(h.size)
        fit = fit_hstop(h, theta, np.full(h.size, 0.2))
        assert len(fit.replicates) >= 450 and fit.tried == 500
        hits += [lo <= true <= hi for true, lo, hi in zip((th1, th2, a), fit.low, fit.high, strict=True)]
        u = 0.6 * hf ** 1.5 / h_stop(thf, th1, th2, a)
        res = fit_flow_rule(hf, u, u * 0.98, u * 1.02, thf, fit, seed=k)
        beta_hits += res["beta_low"] <= 0.6 <= res["beta_high"]
    assert np.all(hits >= 0.85 * runs), hits
    assert beta_hits >= 0.85 * runs, beta_hits


def _flows(u_power: float = 1.5, phi_trend: float = -0.01) -> pd.DataFrame:
    rows = []
    for n, angle in ((8.0, 23.0), (12.0, 23.0), (16.0, 23.0), (12.0, 21.0), (12.0, 22.0), (12.0, 24.0)):
        h = n / 1.09
        u = 0.05 * h**u_power * (1 + 0.2 * (angle - 23.0))
        phi = 0.58 + phi_trend * (angle - 23.0)
        rows.append(dict(kind="flow", status="done", regime="steady", N=n, angle=angle, h=h, u=u, u_lo=u * 0.99,
                         u_hi=u * 1.01, phi_bulk=phi, phi_bulk_lo=phi - 0.002, phi_bulk_hi=phi + 0.002,
                         phi_drift=0.001, phi_drift_lo=-0.005, phi_drift_hi=0.007, alpha=1.52, alpha_lo=1.4,
                         alpha_hi=1.64))
    return pd.DataFrame(rows)


def test_claims_on_synthetic_tables():
    assert c_velocity_height(_flows(1.5)).verdict == HOLDS
    assert c_velocity_height(_flows(0.5)).verdict == FAILS
    assert c_phi_angle(_flows(phi_trend=-0.01)).verdict == HOLDS
    assert c_phi_angle(_flows(phi_trend=+0.01)).verdict == FAILS
    assert c_phi_depth(_flows()).verdict == HOLDS
    assert c_exponent(_flows()).verdict == HOLDS
    wide = _flows().assign(alpha_lo=0.9, alpha_hi=2.1)
    assert c_exponent(wide).verdict == INCONCLUSIVE
    off = _flows().assign(alpha=1.0, alpha_lo=0.95, alpha_hi=1.05)
    assert c_exponent(off).verdict == FAILS


def test_a_partial_study_decides_nothing_its_pending_cases_could_change():
    """A report on the finished cases (``--report-only`` while the study runs): with one flow of six done, the
    claims over "the steady flows" and the h_stop fit's are inconclusive, and decided once all are done."""
    from chuteflow.reproduce.silbert2001 import evaluate_claims

    t = pd.concat([_flows(), _stops()], ignore_index=True)
    t["chi2_bagnold"], t["chi2_linear"], t["bagnold_blocks"] = 1.0, 10.0, 1.0
    done = {c.id: o.verdict for c, o in evaluate_claims(t)}
    assert done["exponent"] == done["phi_depth"] == done["bagnold_profile"] == done["hstop"] == HOLDS
    part = t.copy()
    flows = part.index[part["kind"] == "flow"][1:]
    part.loc[flows, ["status", "regime"]] = ["pending", "pending: "]
    part.loc[part.index[part["kind"] == "stop"][0], "status"] = "pending"
    partial = {c.id: o for c, o in evaluate_claims(part)}
    for claim in ("exponent", "phi_depth", "bagnold_profile", "hstop", "steady_range"):
        assert partial[claim].verdict == INCONCLUSIVE, claim
    assert "5 of its cases still to run (holds on those finished)" in partial["exponent"].measured


def _stops(th1=20.0, th2=29.0, a=4.0, noise=0.05, heights=(2.0, 3.0, 4.5, 6.0, 9.0, 14.0), seeds=2
           ) -> pd.DataFrame:
    """Tilt runs stopped on Pouliquen's curve, ``seeds`` realisations per height scattered by ``noise`` deg."""
    rng = np.random.default_rng(2)
    rows = []
    for h in heights:
        for seed in range(seeds):
            th = float(np.degrees(np.arctan(pouliquen_tan(h, th1, th2, a)))) + noise * rng.standard_normal()
            rows.append(dict(kind="stop", status="done", regime="stopped", N=h * 1.09, angle=27.0, h_stop=h,
                             theta_stop=th, theta_stop_se=0.01, seed=seed))
    return pd.DataFrame(rows)


def test_hstop_and_flow_rule_claims():
    t = pd.concat([_flows(), _stops()], ignore_index=True)
    assert c_hstop(t).verdict == HOLDS
    # stops off the form by 16 times the replicates' scatter make it fail
    bad = _stops()
    bad["theta_stop"] += np.repeat([1, -1, 1, -1, 1, -1], 2) * 0.8
    assert c_hstop(pd.concat([_flows(), bad], ignore_index=True)).verdict == FAILS
    # one realisation per height: the scatter is unmeasured, no verdict either way
    single = _stops(seeds=1)
    single["theta_stop"] += np.array([1, -1, 1, -1, 1, -1]) * 0.8
    out = c_hstop(pd.concat([_flows(), single], ignore_index=True))
    assert out.verdict == INCONCLUSIVE and "unmeasured" in out.measured
    # a straight line in h is the form's limit theta_1 -> 0: a parameter on its bound, no verdict
    line = _stops().assign(theta_stop=lambda s: 26.0 - 0.3 * s["h_stop"])
    assert c_hstop(pd.concat([_flows(), line], ignore_index=True)).verdict == INCONCLUSIVE
    # flows built on the flow rule with the stops' h_stop: the rule holds
    fl = _flows()
    hs = h_stop(fl["angle"], 20.0, 29.0, 4.0)
    fl["u"] = 0.5 * fl["h"] ** 1.5 / hs
    fl["u_lo"], fl["u_hi"] = fl["u"] * 0.995, fl["u"] * 1.005
    assert c_flow_rule(pd.concat([fl, _stops(noise=0.01)], ignore_index=True)).verdict == HOLDS
    # flows whose speed ignores h_stop (u ~ h^1.5 only, angle-independent) are apart from one beta
    fl2 = fl.assign(u=lambda s: 0.05 * s["h"] ** 1.5)
    fl2["u_lo"], fl2["u_hi"] = fl2["u"] * 0.995, fl2["u"] * 1.005
    assert c_flow_rule(pd.concat([fl2, _stops(noise=0.01)], ignore_index=True)).verdict == FAILS


@pytest.mark.parametrize("settings", [QUICK, FULL], ids=["quick", "full"])
def test_study_cases_are_valid_and_the_model_is_silberts(settings):
    spec = study_spec(settings)
    cases = spec.expand()
    assert all(c.ok for c in cases), [c.error for c in cases if not c.ok]
    kinds = {"flow": 0, "stop": 0, "hold": 0, "check": 0}
    for c in cases:
        cfg = c.config
        assert cfg.contact.k_load == 2e5 and cfg.contact.k_tangential == pytest.approx(2e5 * 2 / 7)
        assert cfg.contact.damping_normal == 50.0 and cfg.contact.friction == 0.5
        assert cfg.run.dt == settings.dt and cfg.base.kind == "frozen" and cfg.chute.gravity == 1.0
        kinds["stop" if cfg.chute.tilted else "hold" if c.label.startswith("hold ") else
              "check" if " cell=" in c.label else "flow"] += 1
        assert cfg.contact.damping_tangential == 0.0  # Silbert et al.'s Table I; in.chute's dampflag 0
        if c.label.startswith("hold "):
            assert cfg.run.duration == settings.hold_duration and cfg.init.mean_velocity > 0
        if cfg.chute.tilted:
            assert cfg.chute.lowering and cfg.chute.angle == settings.tilt_from
    assert kinds["flow"] == len({(n, settings.angle) for n in settings.heights}
                                | {(settings.angle_height, a) for a in settings.angles})
    assert kinds["stop"] == len(settings.tilt_heights) * len(settings.tilt_seeds)
    assert kinds["hold"] == len(settings.hold_angles) * len(settings.hold_heights) * len(settings.hold_seeds)
    if settings is FULL:  # issue 39: >= 5 angles, >= 2 seeds per height; the cell check in the paper's cell
        assert len(FULL.hold_angles) >= 5 and len(FULL.hold_seeds) >= 2
        assert kinds["check"] == len(FULL.check_heights) >= 2 and FULL.check_cell == (20.0, 10.0)
        # the steady flows (and the cell check's) may be continued past 2000 sqrt(d/g); the tilt and hold runs
        # end where their protocols do
        assert FULL.extend == 2.0
        assert {c.label.split()[0] for c in cases if FULL.extendable(c)} == {"flow"}
        assert sum(FULL.extendable(c) for c in cases) == kinds["flow"] + kinds["check"]


def test_quick_study_fits_its_budget():
    """--quick: under 15 minutes on 2 cores with every case run to its end, at the 3.5e6 particle-steps/s per
    core that its 300-800-sphere cells ran at on the 2-core development machine (1 numba thread each), with 2.5
    minutes for the first compilation of the kernels."""
    from chuteflow.sweep import estimate_seconds

    seconds = sum(estimate_seconds(c.config, 3.5e6) for c in study_spec(QUICK).expand())
    assert seconds / 2 + 150 < 15 * 60
    assert math.isfinite(seconds)
    assert FULL.dt == 1e-4  # the paper's; only the smoke test takes t_c/25


def test_report_on_a_synthetic_study(tmp_path):
    from chuteflow.reproduce.silbert2001 import evaluate_claims, write_report

    t = pd.concat([_flows(), _stops()], ignore_index=True)
    for col, v in (("case", "c"), ("dir", ""), ("label", ""), ("error", ""), ("seed", 0), ("steady_from", 50.0),
                   ("simulated_time", 100.0), ("wall_time", 1.0), ("slip", 0.1), ("basal_phi", 0.55)):
        t[col] = v
    results = evaluate_claims(t)
    md = write_report(tmp_path, QUICK, t, results, [], None, wall=3.0)
    text = md.read_text()
    for c, o in results:
        assert c.paper in text and o.verdict in text and c.published in text
    h = (tmp_path / "report.html").read_text()
    assert h.startswith("<!DOCTYPE html>") and 'class="holds"' in h


def test_the_pipeline_on_a_tiny_real_study(tmp_path):
    """Reduced but real: a 4 d cell, one flow at 24 deg for 30 sqrt(d/g), one thin layer lowered fast until
    it stops and one held at 18 deg, run as the study's sweep, then the report: every claim has a verdict, the
    stop is recorded, the held layer stopped and its bracket is in the report."""
    from dataclasses import replace

    from chuteflow.reproduce.silbert2001 import report
    from chuteflow.sweep import run_sweep

    tiny = replace(QUICK, name="tiny", cell=4.0, heights=(6.0,), angles=(), angle_height=6.0, tilt_heights=(3.0,),
                   tilt_from=20.0, tilt_to=14.0, tilt_rate=-0.5, tilt_margin=40.0, duration=30.0,
                   steady_window=10.0, averaging=5.0, hold_angles=(18.0,), hold_heights=(3.0,), hold_duration=40.0)
    out = tmp_path / "tiny"
    res = run_sweep(study_spec(tiny), out, workers=1, quiet=True, figures=False, show_table=False)
    md = report(out, tiny, res.table)
    text = md.read_text()
    section = text.split("## Claims")[1].split("\n## ")[0]
    rows = [line for line in section.splitlines() if line.startswith("| ") and line.split("|")[1].strip().isdigit()]
    assert len(rows) == 10
    assert all(any(v in r for v in ("| holds |", "| does not hold |", "| inconclusive |", "| not tested |"))
               for r in rows)
    cases = pd.read_csv(out / "cases.csv")
    stop = cases[cases["kind"] == "stop"].iloc[0]
    assert stop["regime"].startswith("stopped at") and 14.0 <= stop["theta_stop"] <= 20.0
    assert 1.0 < stop["h_stop"] < 5.0  # 3 spheres per d^2: a deposit about 3 d deep
    flow = cases[cases["kind"] == "flow"].iloc[0]
    assert flow["status"] == "done" and flow["u_final"] > 0
    hold = cases[cases["kind"] == "hold"].iloc[0]
    assert hold["outcome"] == "stopped" and 1.0 < hold["h_final"] < 5.0, hold.to_dict()
    assert "## h_stop at fixed angles" in text and "| 18 | 3: stopped |" in text
    if flow["regime"] != "steady":  # the mean velocity with its interval is a steady flow's only
        assert np.isnan(flow["u"])


@pytest.mark.slow
def test_a_real_rough_base_flow_has_a_bagnold_bulk_profile():
    """Reduced but real (issue 14): Silbert et al.'s chute (the study's MODEL: k_n = 2e5, gamma_n = 50, mu = 0.5,
    a frozen base of the flow's size) with 13 spheres per d^2 (h ~ 12 d) at 24 deg in an 8 d cell, dt = 2e-4
    (t_c/25, the quick study's), started as the study starts its flows (a plug near its expected speed).  Its
    profile, averaged over 100-150 sqrt(d/g) (80 instants in 8 blocks), is fitted better in the bulk by
    Bagnold's v_b + A (h^(3/2) - (h - z)^(3/2)) than by a straight line, in the average and in at least 75 % of
    the blocks (claim 2's criterion), at a dense flow's bulk solids fraction.  (Measured on this machine: the
    line's weighted residual 10x the Bagnold form's, in 8 of 8 blocks, free exponent 1.63 [1.51, 1.76], bulk
    phi 0.567; with init.seed = 1 9x, 7 of 8, 1.39 [1.29, 1.50]; over 60-100 sqrt(d/g) that flow was still
    developing, 2x and 5 of 8.)  ~40 s of one core."""
    from chuteflow import Simulation
    from chuteflow.config import Config
    from chuteflow.measure.profiles import ProfileAccumulator, Profiles
    from chuteflow.measure.snapshot import Snapshot
    from chuteflow.reproduce.silbert2001.study import MODEL, start_velocity

    n = 13.0
    cfg = {sec: dict(v) for sec, v in MODEL.items()}
    cfg["particles"]["per_area"] = n
    cfg["chute"].update(angle=24.0, length=8.0, width=8.0)
    cfg["init"]["mean_velocity"] = start_velocity(n)
    cfg["run"] = {"dt": 2e-4}
    sim = Simulation(Config.from_dict(cfg))
    sim.run(duration=100.0)
    profiles = Profiles(z_top=2.0 * n, diameter=1.0, order=False)
    blocks = []
    for _ in range(8):
        acc = ProfileAccumulator()
        for _ in range(10):
            sim.run(duration=0.625)
            profiles.compute(**Snapshot.from_simulation(sim).profile_args())
            acc.add(profiles, sim.time)
        blocks.append(acc)

    def profile(acc: ProfileAccumulator) -> Profile:
        av = acc.average
        return Profile(z=np.asarray(av.z), vx=np.asarray(av.velocity)[:, 0], phi=np.asarray(av.solids_fraction),
                       diameter=1.0, averaged=True)

    m = profile_measures(profile(ProfileAccumulator.merged(blocks)), [profile(b) for b in blocks], 1.0)
    assert m["bulk_slabs"] >= 8
    assert m["chi2_bagnold"] < m["chi2_linear"] and m["bagnold_blocks"] >= 0.75
    assert 0.54 < m["phi_bulk"] < 0.60


def _holds(th1=17.0, th2=32.0, a=4.5, angles=(22.0, 23.0, 24.0, 26.0, 28.0), heights=(2.0, 3.0, 4.5, 6.5, 9.0, 13.0),
           seeds=2, per_n=0.9) -> pd.DataFrame:
    """Layers held at fixed angles: stopped where their height (N x per_n) is below Pouliquen's h_stop."""
    rows = []
    for angle in angles:
        hs = float(h_stop(angle, th1, th2, a))
        for n in heights:
            for seed in range(seeds):
                stopped = n * per_n < hs
                rows.append(dict(kind="hold", status="done", regime="arrested" if stopped else "steady", N=n,
                                 angle=angle, seed=seed, outcome="stopped" if stopped else "flowed",
                                 h_final=n * per_n if stopped else n * per_n * 1.1))
    return pd.DataFrame(rows)


def test_brackets_hold_the_true_hstop_and_the_fit_through_them_recovers_it():
    from chuteflow.reproduce.silbert2001.claims import brackets, c_hstop_fixed
    from chuteflow.reproduce.silbert2001.hstop import bracket, fit_hstop_fixed

    assert bracket([2, 2, 3, 3, 4.5, 4.5], ["stopped", "stopped", "stopped", "flowed", "flowed", "flowed"]) == (3, 4.5)
    # a stop above a flow: the bracket spans both
    assert bracket([2, 3, 4.5, 6.5], ["stopped", "flowed", "stopped", "flowed"]) == (4.5, 6.5)
    assert bracket([2, 3], ["flowed", "flowed"]) == (0.0, 2.0)
    assert bracket([2, 3], ["stopped", "stopped"]) == (3.0, math.inf)
    assert bracket([2, 3, 3], ["stopped", "flowed", None]) == (2.0, math.inf)  # undecided at the top
    t = _holds()
    b = brackets(t)
    assert list(b["angle"]) == [22.0, 23.0, 24.0, 26.0, 28.0]
    truth = h_stop(b["angle"], 17.0, 32.0, 4.5)
    assert np.all((b["h_low"] < truth) & (truth <= b["h_high"])) and np.allclose(b["height_per_n"], 0.9)
    # brackets of 0.1 d about the truth: the fit finds theta_1, theta_2, A inside its intervals
    ang = np.array([21.0, 22.0, 23.0, 24.0, 26.0, 28.0])
    hs = h_stop(ang, 19.0, 30.0, 3.5)
    fit = fit_hstop_fixed(ang, hs - 0.05, hs + 0.05)
    for v, lo, hi, true in zip(fit.values, fit.low, fit.high, (19.0, 30.0, 3.5), strict=True):
        assert lo <= true <= hi and abs(v - true) < 0.05 * true
    out = c_hstop_fixed(t)
    assert out.verdict == HOLDS, out
    assert "fit: theta_1" in out.measured
    assert c_hstop_fixed(_holds(seeds=1)).verdict == INCONCLUSIVE  # one seed per height
    assert c_hstop_fixed(_holds(angles=(22.0, 24.0, 26.0, 28.0))).verdict == INCONCLUSIVE  # 4 angles
    # outcomes that ignore the angle (stopped below 5 d everywhere): no curve through them
    flat = _holds()
    flat["outcome"] = np.where(flat["N"] * 0.9 < 5.0, "stopped", "flowed")
    flat.loc[flat["angle"] == 28.0, "outcome"] = np.where(flat.loc[flat["angle"] == 28.0, "N"] < 2.5, "stopped",
                                                          "flowed")
    assert c_hstop_fixed(flat).verdict != HOLDS


def test_the_cell_check_compares_bulk_phi_exponent_and_bagnold_speed():
    from chuteflow.reproduce.silbert2001.claims import c_cell_size

    def flow(kind, phi, alpha, u, case):
        return dict(kind=kind, case=case, status="done", regime="steady", N=16.5, angle=24.0, h=15.0, cell="10 x 10"
                    if kind == "flow" else "20 x 10", phi_bulk=phi, phi_bulk_lo=phi - 0.002, phi_bulk_hi=phi + 0.002,
                    alpha=alpha, alpha_lo=alpha - 0.05, alpha_hi=alpha + 0.05, u=u, u_lo=u - 0.1, u_hi=u + 0.1)

    same = pd.DataFrame([flow("flow", 0.57, 1.5, 10.0, "a"), flow("check", 0.571, 1.52, 10.05, "b")])
    out = c_cell_size(same)
    assert out.verdict == HOLDS and "20 x 10 d against 10 x 10 d" in out.measured
    denser = pd.DataFrame([flow("flow", 0.57, 1.5, 10.0, "a"), flow("check", 0.58, 1.5, 10.0, "b")])
    assert c_cell_size(denser).verdict == FAILS
    alone = pd.DataFrame([flow("check", 0.57, 1.5, 10.0, "b")])
    assert c_cell_size(alone).verdict == INCONCLUSIVE
    assert c_cell_size(pd.DataFrame([flow("flow", 0.57, 1.5, 10.0, "a")])).verdict == "not tested"


def test_a_held_layer_flowed_if_steady_accelerating_or_still_moving_at_t_max():
    """MercuryDPM's SilbertHstop convention: a layer that did not subside within t_max counts as flowing; an
    arrested one stopped; a run that ended before t_max without a verdict (failed, interrupted) has none."""
    from chuteflow.reproduce.silbert2001.claims import brackets
    from chuteflow.reproduce.silbert2001.table import hold_outcome

    assert hold_outcome("arrested", 120.0, 500.0, 1e-4) == ("stopped", "arrested")
    assert hold_outcome("steady", 300.0, 500.0, 1e-4) == ("flowed", "steady")
    assert hold_outcome("accelerating", 80.0, 500.0, 1e-4) == ("flowed", "accelerating")
    assert hold_outcome("undecided", 500.0, 500.0, 1e-4) == ("flowed", "moving at t_max")
    assert hold_outcome("undecided", 499.0, 500.0, 1e-4) == (None, "undecided")
    assert hold_outcome("pending", math.nan, 500.0, 1e-4) == (None, "pending")
    t = _holds(angles=(24.0,))
    flowing = t["outcome"] == "flowed"
    t["hold_verdict"] = np.where(flowing, "moving at t_max", "arrested")
    b = brackets(t).iloc[0]
    assert b["moving"] == int(flowing.sum()) > 0 and "moving at t_max" in b["heights"]
    assert b["h_low"] < float(h_stop(24.0, 17.0, 32.0, 4.5)) <= b["h_high"]


def test_the_committed_fixed_angle_configs_are_the_studys_own_cases():
    """docs/silbert2001/hold/*.toml (make_configs.py) are the full study's fixed-angle cases, each reading back
    as the config the sweep runs (its sweep key), none missing and none stale."""
    from pathlib import Path

    from chuteflow import Config
    from chuteflow.sweep.spec import case_hash

    folder = Path(__file__).resolve().parent.parent / "docs" / "silbert2001" / "hold"
    files = sorted(folder.glob("*.toml"))
    keys = {c.key for c in study_spec(FULL).expand() if c.label.startswith("hold ")}
    got = set()
    for f in files:
        cfg = Config.from_toml(f)
        assert cfg.output.snapshot_interval is None  # "none" read back as None, as the study runs it
        got.add(case_hash(cfg))
        assert f.read_text().splitlines()[0].endswith(f"(sweep key {case_hash(cfg)}); written by make_configs.py")
    assert got == keys and len(files) == len(keys) == 60


def test_theta_r_where_the_bagnold_coefficient_extrapolates_to_zero():
    """Flows whose bulk Bagnold coefficient falls linearly to 0 at 19.4 deg (three heights at 24 deg, one
    flow at each other angle): the weighted line's zero and its bootstrap interval hold 19.4 deg; flows at one
    angle cannot give it."""
    from chuteflow.reproduce.silbert2001.claims import theta_r_bagnold

    rows = []
    for angle, n in ((22.0, 16.5), (23.0, 16.5), (24.0, 11.0), (24.0, 16.5), (24.0, 22.0), (25.0, 16.5)):
        a = 0.02 * (angle - 19.4)
        rows.append(dict(kind="flow", regime="steady", N=n, angle=angle, A=a * (1 + 0.01 * (n - 16.5) / 5.5),
                         A_lo=a - 0.004, A_hi=a + 0.004))
    fit = theta_r_bagnold(pd.DataFrame(rows))
    tr, lo, hi = fit.values[0], fit.low[0], fit.high[0]
    assert lo < 19.4 < hi and abs(tr - 19.4) < 0.3 and hi - lo < 3.0
    with pytest.raises(ChuteflowError, match="need 2 or more"):
        theta_r_bagnold(pd.DataFrame([r for r in rows if r["angle"] == 24.0]))
