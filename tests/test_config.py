"""Bad input gets one clear line naming the field, the value and what is allowed; nothing is written."""

import math
import tomllib

import numpy as np
import pytest

from chuteflow import ChuteflowError, Config, Simulation
from chuteflow.cli import main


def run_cli(monkeypatch, capsys, *args):
    monkeypatch.setattr("sys.argv", ["chuteflow", *args])
    with pytest.raises(SystemExit) as exc:
        main()
    return exc.value.code, capsys.readouterr().err


BAD = [
    ("particles.diameter=0", "particles.diameter", "greater than 0"),
    ("particles.mass=-1e-6", "particles.mass", "greater than 0"),
    ("particles.per_area=0", "particles.per_area", "greater than 0"),
    ("particles.per_area=0.001", "particles.per_area", "need >= 1"),
    ("chute.length=0", "chute.length", "greater than 0"),
    ("contact.restitution=0", "contact.restitution", "greater than 0"),
    ("contact.restitution=1.2", "contact.restitution", "less than or equal to 1"),
    ("contact.friction=-0.1", "contact.friction", "greater than or equal to 0"),
    ("base.friction=-1", "base.friction", "greater than or equal to 0"),
    ("chute.angle=90", "chute.angle", "less than 90"),
    ("chute.angle=-5", "chute.angle", "greater than or equal to 0"),
    ("chute.width=0.0015", "chute.width", "at least 2 of the largest diameters"),
    ("contact.stiffness=5", "contact.stiffness", "unknown key"),
    ("gravity.g=1", "gravity", "unknown key"),
    ("contact.friction=abc", "contact.friction", "valid number"),
    ("init.seed=1.5", "init.seed", "valid integer"),
    ("contact.normal=jkr", "contact.normal", "walton-braun"),  # not a registered law
    ("contact.normal=hertz", "contact.tangential", "works only with contact.tangential = 'mindlin'"),
    ("walls.friction=0.3", "walls.friction", "only with walls.kind = 'flat'"),

    ("contact.k_load=-5", "contact.k_load", "> 0"),
    ("contact.k_load=12Q", "contact.k_load", "K*"),
    ("run.dt=1e-3", "run.dt", "safe bound"),
    ("run.steady_window=0.1", "run.steady_window", "at least 40 time-series samples"),
    ("init.solids_fraction=0.5", "init.solids_fraction", "less than or equal to 0.4"),
]


@pytest.mark.parametrize("override,field,allowed", BAD, ids=[b[0] for b in BAD])
def test_bad_value_gets_one_clear_line(monkeypatch, capsys, tmp_path, override, field, allowed):
    out = tmp_path / "out"
    code, err = run_cli(monkeypatch, capsys, "run", "--set", override, "--out", str(out), "--quiet")
    assert code != 0
    lines = [x for x in err.strip().splitlines() if x.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    assert field in lines[0] and allowed in lines[0], lines[0]
    if allowed != "unknown key":
        raw = override.split("=", 1)[1]
        try:
            value = tomllib.loads(f"v = {raw}")["v"]
        except tomllib.TOMLDecodeError:
            value = raw
        assert repr(value) in lines[0], lines[0]
    assert not out.exists()


def test_missing_config_file(monkeypatch, capsys, tmp_path):
    code, err = run_cli(monkeypatch, capsys, "run", str(tmp_path / "nope.toml"), "--out", str(tmp_path / "o"))
    assert code == 2 and "does not exist" in err and "Traceback" not in err


def test_toml_file_with_unknown_key(monkeypatch, capsys, tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("[contact]\nfriction = 0.5\nfrictoin = 0.3\n")
    code, err = run_cli(monkeypatch, capsys, "run", str(f), "--out", str(tmp_path / "o"))
    assert code == 2 and "contact.frictoin" in err and "unknown key" in err


def test_reduced_stiffness_and_defaults():
    cfg = Config.from_dict({"contact": {"k_load": "6840 K*"}})
    p = cfg.resolved()
    assert math.isclose(p.pair.k_load, 6840 * 1.492e-6 * 9.8 / 1e-3, rel_tol=1e-12)
    assert math.isclose(p.pair.k_unload, p.pair.k_load / 0.85**2, rel_tol=1e-12)
    assert math.isclose(p.pair.k_tangential, 2 / 7 * p.pair.k_load, rel_tol=1e-12)
    d = Config().resolved()
    assert d.count == 500 and d.length == d.width == 0.01
    tc = 0.5 * math.pi * (math.sqrt(0.5 * 1.492e-6 / 100) + math.sqrt(0.5 * 1.492e-6 * 0.85**2 / 100))
    assert math.isclose(d.contact_time, tc, rel_tol=1e-12) and math.isclose(d.dt, tc / 100, rel_tol=1e-12)


def test_from_toml_round_trip(tmp_path):
    cfg = Config.from_dict({"contact": {"friction": 0.5}, "chute": {"angle": 20.0}})
    f = tmp_path / "c.toml"
    f.write_text(cfg.to_toml())
    assert Config.from_toml(f) == cfg
    assert Config.from_toml(f, ["contact.friction=0.6"]).contact.friction == 0.6


def test_hand_made_state_with_overlap_is_refused():
    cfg = Config()
    with pytest.raises(ChuteflowError, match=r"positions\[0\] and positions\[1\] overlap"):
        Simulation.from_arrays(cfg, [[0.003, 0.003, 0.002], [0.0035, 0.003, 0.002]], np.zeros((2, 3)))


@pytest.mark.parametrize("pos,what", [([0.011, 0.003, 0.002], "outside the cell"),
                                      ([0.003, -0.001, 0.002], "outside the cell"),
                                      ([0.003, 0.003, 0.0001], "overlaps the base plane")])
def test_hand_made_state_outside_the_cell_is_refused(pos, what):
    with pytest.raises(ChuteflowError, match=what):
        Simulation.from_arrays(Config(), [pos], np.zeros((1, 3)))


def test_hand_made_state_with_wrong_shape_is_refused():
    with pytest.raises(ChuteflowError, match=r"velocities: shape \(2, 2\)"):
        Simulation.from_arrays(Config(), [[0.003, 0.003, 0.002], [0.006, 0.003, 0.002]], np.zeros((2, 2)))


def test_config_files_that_are_not_text_or_not_files(monkeypatch, capsys, tmp_path):
    bad = tmp_path / "latin1.toml"
    bad.write_bytes(b"[contact]\nfriction = 0.4 # \xe9\n")
    code, err = run_cli(monkeypatch, capsys, "run", str(bad), "--out", str(tmp_path / "o"))
    assert code == 2 and "is not UTF-8 text" in err and len(err.strip().splitlines()) == 1
    code, err = run_cli(monkeypatch, capsys, "run", str(tmp_path), "--out", str(tmp_path / "o"))
    assert code == 2 and "is a directory, not a TOML file" in err
    assert not (tmp_path / "o").exists()


def test_union_fields_do_not_leak_pydantic_names(monkeypatch, capsys, tmp_path):
    code, err = run_cli(monkeypatch, capsys, "run", "--set", "run.dt=-1", "--out", str(tmp_path / "o"))
    assert code == 2 and "run.dt = -1" in err and "constrained" not in err and "float" not in err


def test_adaptive_skins_resolve_and_bad_ones_are_refused():
    d = 1e-3
    p = Config.from_dict({"neighbors": {"adaptive": True}}).resolved()
    assert p.adaptive and p.skin == pytest.approx(0.4 * d) and p.skin_min == pytest.approx(0.05 * d)
    p = Config().resolved()
    assert not p.adaptive and p.skin == p.skin_min == pytest.approx(0.1 * d)
    p = Config.from_dict({"neighbors": {"adaptive": True, "skin": 3e-4, "skin_min": 1e-4}}).resolved()
    assert (p.skin, p.skin_min) == (3e-4, 1e-4)
    for data, match in (({"skin_min": 1e-5}, r"neighbors.skin_min = 1e-05: only with neighbors.adaptive = true"),
                        ({"adaptive": True, "skin": 1e-4, "skin_min": 2e-4}, r"skin_min = 0.0002: must be <= "
                         r"neighbors.skin = 0.0001"),
                        ({"adaptive": True, "skin_min": 5e-4}, r"neighbors.skin_min = 0.0005: must be <= "
                         r"neighbors.skin = 0.0004")):
        with pytest.raises(ChuteflowError, match=match):
            Config.from_dict({"neighbors": data}).resolved()
    with pytest.raises(ChuteflowError, match=r"neighbors.adaptive = true: the GPU engine"):
        Config.from_dict({"neighbors": {"adaptive": True}, "run": {"engine": "gpu"}})


NOT_FINITE = [
    ("chute.angle=nan", "chute.angle = nan", "not a number (NaN)", "give a finite number >= 0 and < 90"),
    ("chute.angle=inf", "chute.angle = inf", "not finite", "give a finite number >= 0 and < 90"),
    ("contact.restitution=-inf", "contact.restitution = -inf", "not finite", "give a finite number > 0 and <= 1"),
    ("contact.friction=nan", "contact.friction = nan", "not a number (NaN)", "give a finite number >= 0"),
    ("run.dt=nan", "run.dt = nan", "not a number (NaN)", "give a finite number > 0 (or 'auto')"),
    ("init.seed=nan", "init.seed = nan", "not a number (NaN)", "an integer >= 0"),
    ("contact.k_load=nan", "contact.k_load = nan", "not a number (NaN)", "finite stiffness > 0"),
]


@pytest.mark.parametrize("override,field,what,allowed", NOT_FINITE, ids=[b[0] for b in NOT_FINITE])
def test_nan_and_inf_are_named_as_such(monkeypatch, capsys, tmp_path, override, field, what, allowed):
    """A NaN fails a bound first in pydantic ("less than 90"): the line says it is not a number instead."""
    code, err = run_cli(monkeypatch, capsys, "run", "--set", override, "--out", str(tmp_path / "o"), "--quiet")
    lines = [x for x in err.strip().splitlines() if x.strip()]
    assert code == 2 and len(lines) == 1, err
    assert field in lines[0] and what in lines[0] and allowed in lines[0], lines[0]
    assert "less than" not in lines[0] and "greater than" not in lines[0], lines[0]
    assert not (tmp_path / "o").exists()


def test_nan_in_a_toml_file_is_named_as_such(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("[chute]\nangle = nan\n[particles]\nsizes = [inf]\n")
    with pytest.raises(ChuteflowError) as exc:
        Config.from_toml(f)
    assert "chute.angle = nan: not a number (NaN); give a finite number >= 0 and < 90" in str(exc.value)
    f.write_text("[particles]\ndistribution = 'mixture'\nsizes = [inf]\nfractions = [1.0]\n")
    with pytest.raises(ChuteflowError, match=r"particles.sizes\[0\] = inf: not finite \(inf\); give a finite number "
                                             r"> 0$"):
        Config.from_toml(f)


def test_mistyped_key_gets_a_did_you_mean(monkeypatch, capsys, tmp_path):
    code, err = run_cli(monkeypatch, capsys, "run", "--set", "contact.fricton=0.5", "--out", str(tmp_path / "o"))
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1, err
    assert "contact.fricton: unknown key; did you mean contact.friction" in lines[0]
    assert "keys of [contact]: normal, tangential," in lines[0] and "restitution" in lines[0]
    code, err = run_cli(monkeypatch, capsys, "run", "--set", "contact.angle=20", "--out", str(tmp_path / "o"))
    assert code == 2 and "contact.angle: unknown key; did you mean chute.angle?" in err  # another section's key
    code, err = run_cli(monkeypatch, capsys, "run", "--set", "contcat.friction=0.5", "--out", str(tmp_path / "o"))
    assert code == 2 and "contcat: unknown key (not a section); did you mean contact?" in err
    assert "sections: particles, contact, base," in err
    assert not (tmp_path / "o").exists()


def test_mistyped_keys_and_sections_in_a_toml_file(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text("[contcat]\nfriction = 0.5\n")
    with pytest.raises(ChuteflowError, match=r"^contcat: unknown key \(not a section\); did you mean contact\? "
                                             r"\(sections: particles, contact, "):
        Config.from_toml(f)
    f.write_text("[chute]\nangel = 20.0\n")
    with pytest.raises(ChuteflowError, match=r"^chute.angel: unknown key; did you mean chute.angle\? \(keys of "
                                             r"\[chute\]: angle, length, width, gravity, "):
        Config.from_toml(f)
    f.write_text("[particles]\nmaterials = ['a']\n[materials.a]\nfricton = 0.3\n")
    with pytest.raises(ChuteflowError, match=r"materials.a.fricton: unknown key; did you mean materials.a.friction"):
        Config.from_toml(f)
    f.write_text("[particles]\nmaterials = ['a', 'b']\n[materials.a]\n[materials.b]\n[[mixed]]\n"
                 "materials = ['a', 'b']\nfricton = 0.3\n")
    with pytest.raises(ChuteflowError, match=r"mixed\[0\].fricton: unknown key; did you mean mixed\[0\].friction.* "
                                             r"\(keys of \[\[mixed\]\]: friction, "):
        Config.from_toml(f)


INTERVALS = ("timeseries_interval", "profile_interval", "snapshot_interval", "checkpoint_interval")


@pytest.mark.parametrize("name", INTERVALS)
def test_sampling_intervals_below_dt_are_refused(name):
    dt = Config().resolved().dt  # run.dt = "auto": t_c/100
    cfg = Config.from_dict({"output": {name: 1e-9}})  # (run.steady_window follows timeseries_interval: fine)
    with pytest.raises(ChuteflowError) as exc:
        cfg.resolved()
    line = str(exc.value)
    assert line.startswith(f"output.{name} = 1e-09: shorter than the time step dt = {dt:.4g} s (run.dt = 'auto'")
    assert "\n" not in line
    given = Config.from_dict({"run": {"dt": 2e-6}, "output": {name: 1.5e-6}})
    with pytest.raises(ChuteflowError, match=rf"output.{name} = 1.5e-06: shorter than the time step dt = 2e-06 s "
                                             r"\(run.dt\)"):
        given.resolved()
    assert Config.from_dict({"run": {"dt": 2e-6}, "output": {name: 2e-6}}).resolved().dt == 2e-6  # one step: fine


def test_sampling_interval_below_dt_on_the_command_line(monkeypatch, capsys, tmp_path):
    code, err = run_cli(monkeypatch, capsys, "run", "--set", "output.timeseries_interval=1e-9", "--out",
                        str(tmp_path / "o"), "--quiet")
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and "output.timeseries_interval = 1e-09" in lines[0] and "dt = " in lines[0]
    assert not (tmp_path / "o").exists()


def test_the_base_takes_the_contact_friction_unless_it_sets_its_own():
    """base.friction defaults to contact.friction, as the base's other contact fields do (it had a default of
    its own, 0.4: --set contact.friction=0.5 left the plane at 0.4)."""
    assert Config().resolved().base.friction == 0.4  # the paper's base case: mu = 0.4 for both
    both = Config.from_dict({"contact": {"friction": 0.5}}).resolved()
    assert both.pair.friction == both.base.friction == 0.5
    own = Config.from_dict({"contact": {"friction": 0.5}, "base": {"friction": 0.3}}).resolved()
    assert (own.pair.friction, own.base.friction) == (0.5, 0.3)


def test_a_duration_becomes_steps_in_one_place():
    """Resolved.steps: run.steps when given, else run.duration / dt to the nearest step (step_count), which the
    runner's and the resource checks' step counts are."""
    from chuteflow.config import step_count

    p = Config.from_dict({"run": {"duration": 0.5}}).resolved()
    assert p.steps == step_count(0.5, p.dt) == round(0.5 / p.dt)
    assert Config.from_dict({"run": {"steps": 1234}}).resolved().steps == 1234
    assert step_count(2.5e-6 * 3.6, 2.5e-6) == 4  # the nearest, not the floor


def test_none_is_written_and_read_as_the_word_none_where_the_default_is_not_none(tmp_path):
    """TOML has no null: a field that may be None but defaults to something else (no snapshots, no
    checkpoints, a run of ``run.steps``) is written as "none" and read back as None, from a file or --set."""
    from chuteflow.config.schema import NONE_WORD

    cfg = Config.from_dict({"output": {"snapshot_interval": None, "checkpoint_interval": None},
                            "run": {"duration": None, "steps": 100}})
    text = cfg.to_toml()
    assert f'snapshot_interval = "{NONE_WORD}"' in text and f'duration = "{NONE_WORD}"' in text
    path = tmp_path / "c.toml"
    path.write_text(text)
    back = Config.from_toml(path)
    assert back == cfg and back.output.snapshot_interval is None and back.run.duration is None
    assert Config.from_toml(path, ["output.checkpoint_interval=0.25"]).output.checkpoint_interval == 0.25
    default = Config().to_toml()
    assert "snapshot_interval = 0.5" in default and "checkpoint_interval = 0.5" in default
    assert "duration = 40.0" in default
    # --set takes the word too; another word is refused with the field named
    assert Config.from_dict({"output": {"snapshot_interval": "None"}}).output.snapshot_interval is None
    with pytest.raises(ChuteflowError, match="output.snapshot_interval = 'never'"):
        Config.from_dict({"output": {"snapshot_interval": "never"}})
    # a field whose default is None takes the word too, so --set can unset what a file sets
    path.write_text('[run]\nmin_duration = 20.0\n')
    assert Config.from_toml(path).run.min_duration == 20.0
    assert Config.from_toml(path, ["run.min_duration=none"]).run.min_duration is None
    assert "min_duration" not in Config().to_toml()
