"""``chuteflow verify``: the closed forms themselves, every check through the engine, and the command."""

from __future__ import annotations

import json
import math

import numba
import numpy as np
import pytest
from typer.testing import CliRunner

import chuteflow.verify as verify_pkg
from chuteflow.cli import app
from chuteflow.config import linear_damping_for_restitution
from chuteflow.verify import GROUPS, Check, Report, run_all
from chuteflow.verify import closed_forms as cf
from chuteflow.verify.core import worst_case
from chuteflow.verify.report import PLOTS, to_json

# ---- the closed forms, against an independent integration of Eq. (1) as printed -------------------------


def _eq1_rk4(t_star: float, direction: int, x_end: float, gamma: float, n: int = 20000) -> float:
    """Integrate dT/dx of Eq. (1) (1-D, signed T, L = K0 = 1) from T* over a distance x_end with RK4."""

    def rate(t):
        if direction > 0:  # "T increasing" line of Eq. (1)
            base = 1.0 - (t - t_star) / (1.0 - t_star)
        else:  # "T decreasing" line, T moving towards -mu F_N
            base = 1.0 - (t_star - t) / (1.0 + t_star)
        return direction * (base**gamma if base > 0.0 else 0.0)

    h = x_end / n
    t = t_star
    for _ in range(n):
        k1 = rate(t)
        k2 = rate(t + 0.5 * h * k1)
        k3 = rate(t + 0.5 * h * k2)
        k4 = rate(t + h * k3)
        t += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        t = max(-1.0, min(1.0, t))
    return t


@pytest.mark.parametrize("gamma", [0.0, 1.0 / 3.0, 1.0, 2.0])
@pytest.mark.parametrize(("t_star", "direction", "x"), [(0.0, 1, 0.8), (0.6, -1, 1.2), (-0.4, 1, 0.9),
                                                        (0.3, 1, 3.0), (-0.7, -1, 0.2)])
def test_eq1_branch_is_the_integral_of_eq1(gamma, t_star, direction, x):
    expected = _eq1_rk4(t_star, direction, x, gamma)
    got = float(cf.eq1_branch(x, t_star, direction, 1.0, 1.0, gamma))
    assert got == pytest.approx(expected, abs=2e-5)


@pytest.mark.parametrize("gamma", [0.0, 1.0 / 3.0, 1.0, 2.0])
def test_eq1_branch_distance_inverts_the_branch(gamma):
    for t_star, d, x in [(0.2, 1, 0.3), (0.5, -1, 0.7), (-0.3, 1, 0.4)]:
        t = float(cf.eq1_branch(x, t_star, d, 2.0, 3.0, gamma))
        assert cf.eq1_branch_distance(t, t_star, d, 2.0, 3.0, gamma) == pytest.approx(x, rel=1e-12)


def test_first_loading_slides_at_three_halves_for_gamma_one_third_and_is_linear_for_gamma_zero():
    onset = cf.sliding_onset(2.0, 4.0, 1.0 / 3.0)
    assert onset == pytest.approx(1.5 * 2.0 / 4.0)
    assert float(cf.first_loading(onset, 2.0, 4.0, 1.0 / 3.0)) == pytest.approx(2.0)
    assert float(cf.first_loading(2 * onset, 2.0, 4.0, 1.0 / 3.0)) == pytest.approx(2.0)
    assert float(cf.first_loading(0.25, 2.0, 4.0, 0.0)) == pytest.approx(1.0)
    assert float(cf.first_loading(5.0, 2.0, 4.0, 1.0)) < 2.0
    # slope K0 at the origin, for every gamma
    for gamma in (1.0 / 3.0, 1.0, 2.0):
        assert float(cf.first_loading(1e-9, 2.0, 4.0, gamma)) == pytest.approx(4e-9, rel=1e-6)


def test_piecewise_path_is_continuous_at_its_turning_points():
    way = [0.0, 0.6, 0.2, 1.0, -1.2, 3.0]
    ends = [[k, way[k + 1]] for k in range(len(way) - 1)]
    starts = [[k + 1, way[k + 1]] for k in range(3)]
    samples = np.array(ends + starts)
    t, turning = cf.piecewise_path(way, samples, 1.0, 1.0, 1.0 / 3.0)
    assert t[: len(way) - 1] == pytest.approx(turning[1:])
    assert t[len(way) - 1:] == pytest.approx(turning[1:4])


def test_impact_closed_forms():
    wb = cf.walton_braun_impact(100.0, 100.0 / 0.85**2, 1e-6, 0.1)
    assert wb.restitution == pytest.approx(0.85)
    assert wb.energy_lost == pytest.approx(0.5 * 1e-6 * 0.01 * (1 - 0.85**2))
    gamma_n = linear_damping_for_restitution(0.7, 100.0, 1e-6)
    lin = cf.linear_impact(100.0, gamma_n, 1e-6, 0.1)
    assert lin.restitution == pytest.approx(0.7)


def test_rigid_body_closed_forms_are_consistent():
    g, th, mu, r, v0 = 9.8, math.radians(17.0), 0.4, 5e-4, 0.1
    t_star, v_star = cf.rolling_onset(v0, g, th, mu)
    a = cf.sliding_acceleration(g, th, mu)
    assert v_star == pytest.approx(v0 + a * t_star)
    assert v_star == pytest.approx(cf.sliding_spin_up(g, th, mu, r) * t_star * r)
    assert cf.rolls(math.atan(3.5 * mu) - 1e-9, mu) and not cf.rolls(math.atan(3.5 * mu) + 1e-9, mu)
    # oblique sliding: the frictional work is the tangential + rotational kinetic energy lost
    m, e = 1.5e-6, 0.85
    ob = cf.oblique_sliding(0.1, 80.0, e, mu, m, r)
    vt = 0.1 * math.sin(math.radians(80.0))
    lost = 0.5 * m * (vt**2 - ob.tangential_velocity**2) - 0.5 * 0.4 * m * r * r * ob.spin**2
    assert ob.frictional_work == pytest.approx(lost)


def test_check_error_and_verdict():
    assert Check("g", "n", 2.0, 2.01, 0.01).passed
    assert not Check("g", "n", 2.0, 2.03, 0.01).passed
    assert Check("g", "n", 0.0, 1e-13, 1e-12, scale=1.0).passed
    assert not Check("g", "n", 1.0, math.nan, 0.1).passed  # a measurement that failed is a failure
    assert Check("g", "n", math.nan, 3.0, math.nan, info=True).status == "info"
    cases = [{"expected": 1.0, "measured": 1.001}, {"expected": 2.0, "measured": 2.1}]
    row = worst_case("g", "n", cases, 0.01)
    assert row.measured == 2.1 and not row.passed and len(row.cases) == 2


# ---- every check through the engine ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def report() -> Report:
    before = numba.get_num_threads()
    rep = run_all()
    assert numba.get_num_threads() == before  # the one-thread checks restore the caller's setting
    return rep


@pytest.mark.parametrize("suite", GROUPS)
def test_every_check_passes(report, suite):
    rows = [c for c in report.checks if c.suite == suite]
    assert rows
    failed = [f"{c.group}: {c.name}: expected {c.expected:.6g}, measured {c.measured:.6g}, "
              f"error {c.error:.3g} > {c.tolerance:.3g}" for c in rows if not c.passed]
    assert not failed, "\n".join(failed)


def test_the_issue_list_is_covered(report):
    names = [f"{c.group} | {c.name}" for c in report.checks if not c.info]

    def has(*words):
        return any(all(w in n for w in words) for n in names)

    for geometry in ("sphere-sphere", "sphere-plane"):
        for what in ("restitution", "contact duration", "peak overlap", "zero-force overlap", "loop"):
            assert has("walton-braun", geometry, what), (geometry, what)
        for what in ("restitution", "contact duration"):
            assert has("linear", geometry, what), (geometry, what)
    for gamma in ("1/3", "1", "2"):
        assert has("first loading", "Eq.(1)", f"gamma = {gamma},"), gamma
        assert has("unload-reload", "T* branches", f"gamma = {gamma},"), gamma
        assert any("turning points" in n and n.endswith(f"gamma = {gamma}") for n in names), gamma
    assert has("full sliding")
    assert has("90-degree", "K0")
    assert has("F_N change", "x 1.5") and has("F_N change", "x 0.7")
    assert has("gamma = 0", "1-D") and has("gamma = 0", "2-D")
    assert has("rolls from rest", "5/7") and has("slides from rest", "mu cos")
    assert has("launched", "slides") and has("launched", "then rolls")
    assert has("oblique", "gamma = 1/3", "tangential velocity") and has("oblique", "gamma = 0", "spin")
    assert has("oblique", "rebound angle") and has("oblique", "frictional work")
    assert has("incline", "dissipation") and has("booked normal dissipation")
    # the oblique sweep spans 5..85 degrees
    sweep = [c for c in report.checks if c.group.startswith("rigid body: oblique") and c.info]
    assert [case["incidence"] for case in sweep[0].cases] == list(range(5, 90, 5))


def test_report_json_is_strict_json(report):
    data = json.loads(json.dumps(to_json(report), allow_nan=False))
    assert data["passed"] is True
    assert data["checks_failed"] == 0
    assert data["checks_run"] == sum(1 for c in report.checks if not c.info)
    assert {"suite", "group", "name", "expected", "measured", "error", "tolerance", "status"} <= set(
        data["checks"][0])


# ---- the command ----------------------------------------------------------------------------------------


def test_verify_command_prints_the_table_and_writes_json_and_plots(report, tmp_path, monkeypatch):
    monkeypatch.setattr(verify_pkg, "run_all", lambda **kw: report)
    out = tmp_path / "v.json"
    res = CliRunner().invoke(app, ["verify", "--json", str(out), "--plots", str(tmp_path / "plots")])
    assert res.exit_code == 0, res.output
    for header in ("check", "expected", "measured", "rel. error", "tolerance", "result"):
        assert header in res.output
    assert "checks passed" in res.output
    assert json.loads(out.read_text())["passed"] is True
    for name in PLOTS:
        png = tmp_path / "plots" / name
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name


def test_verify_command_exits_nonzero_when_a_check_fails(report, tmp_path, monkeypatch):
    bad = Report(checks=list(report.checks) + [Check("normal: injected", "a wrong law", 1.0, 1.5, 0.01)],
                 curves=report.curves)
    monkeypatch.setattr(verify_pkg, "run_all", lambda **kw: bad)
    out = tmp_path / "v.json"
    res = CliRunner().invoke(app, ["verify", "--json", str(out)])
    assert res.exit_code == 1
    assert "FAIL" in res.output and "1 of" in res.output
    assert json.loads(out.read_text())["passed"] is False
    # and through the installed entry point, which runs the app with standalone_mode=False
    from chuteflow import cli

    monkeypatch.setattr("sys.argv", ["chuteflow", "verify"])
    with pytest.raises(SystemExit) as exc:
        cli.main()
    assert exc.value.code == 1
