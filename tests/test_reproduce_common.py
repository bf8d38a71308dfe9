"""A study's two passes: the realisations that ran out of time continue from their checkpoints."""

import json
import types

import numpy as np
from rich.console import Console

from chuteflow import Config
from chuteflow.reproduce.common import continuations, run_study, superseded
from chuteflow.runner import run_case
from chuteflow.simulation import load_checkpoint
from chuteflow.sweep import SweepSpec

#: ~50 spheres for 0.02 s: undecided at the end (a verdict needs far longer)
TINY = {"particles": {"per_area": 2.0}, "chute": {"length": 0.005, "width": 0.005},
        "run": {"duration": 0.02, "steady_window": 0.02},
        "output": {"timeseries_interval": 0.0005, "plots": False, "order": False, "snapshot_interval": 1.0,
                   "checkpoint_interval": 1.0, "vtu": False}}


def _same_as_a_direct_run(case_dir, duration: float, direct):
    """Assert that the continued run in ``case_dir`` ended in the state of a run of ``duration`` s from the start
    (run into ``direct``, returned)."""
    run_case(Config.from_dict({**TINY, "run": {**TINY["run"], "duration": duration}}), direct, quiet=True)
    a, _, _ = load_checkpoint(case_dir / "checkpoint.h5")
    b, _, _ = load_checkpoint(direct / "checkpoint.h5")
    assert a.step == b.step > 0
    for name in ("pos", "vel", "omg", "force"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    return direct


def test_a_study_continues_the_realisations_that_ran_out_of_time_bit_for_bit(tmp_path):
    """With ``extend`` = 2, a realisation undecided at 0.02 s continues from its checkpoint to 0.04 s and takes
    its row; its state then equals a run of 0.04 s from the start.  One held to a run.min_duration is not
    continued; a report without running gives the same rows."""
    spec = SweepSpec(base=TINY, cases=[{"label": "a", "contact.friction": 0.4},
                                       {"label": "held", "contact.friction": 0.45, "run.min_duration": 0.02}],
                     name="two-pass")
    out, seen = tmp_path / "study", {}

    def report(out_, settings, table, wall, console):
        seen["table"] = table
        return out_ / "report.md"

    settings = types.SimpleNamespace(name="t", extend=2.0)
    run_study("T", settings, spec, out, report, workers=1, console=Console(quiet=True), quiet=True)
    t = seen["table"]
    assert sorted(t["label"]) == ["a to 0.04 s", "held"]  # one row per realisation
    rows = t.set_index("label")
    assert rows.loc["a to 0.04 s", "simulated_time"] > 0.0399
    assert rows.loc["held", "simulated_time"] < 0.0201
    entries, continues = continuations(spec, out, 2.0)
    assert len(entries) == 1 and entries[0]["run.duration"] == 0.04 and len(continues) == 1
    new, old = next(iter(continues.items()))
    s_new = json.loads((out / "cases" / new / "summary.json").read_text())
    assert s_new["config"]["run"]["duration"] == 0.04 and s_new["stop_reason"] == "duration"
    direct = _same_as_a_direct_run(out / "cases" / new, 0.04, tmp_path / "direct")
    s_direct = json.loads((direct / "summary.json").read_text())
    assert s_new["final_mean_velocity"] == s_direct["final_mean_velocity"]
    # the run it continues is left as it was
    assert json.loads((out / "cases" / old / "summary.json").read_text())["simulated_time"] < 0.0201
    run_study("T", settings, spec, out, report, console=Console(quiet=True), quiet=True, report_only=True)
    assert sorted(seen["table"]["label"]) == ["a to 0.04 s", "held"]
    # without extend, or for a case the study's ``extendable`` refuses, nothing is continued
    assert continuations(spec, out, None) == ([], {})
    assert continuations(spec, out, 2.0, lambda case: case.label != "a") == ([], {})


def test_superseded_keeps_one_row_per_realisation():
    import pandas as pd

    t = pd.DataFrame({"case": ["a", "a2", "b", "b2", "c"],
                      "status": ["done", "done", "done", "pending", "done"]})
    kept = superseded(t, {"a2": "a", "b2": "b"})
    assert list(kept["case"]) == ["a2", "b", "c"]  # a continued run once finished; else the run it continues


def test_a_study_continues_a_continued_run_that_ran_out_of_time_again_up_to_its_passes(tmp_path):
    """With ``extend`` = 2 and ``passes`` = 2, a realisation undecided at 0.02 s goes on to 0.04 s, undecided
    again to 0.08 s, and that run takes its row: its state equals a run of 0.08 s from the start.  The chain
    is listed as far as its runs have finished, and a report without running gives the same rows."""
    spec = SweepSpec(base=TINY, cases=[{"label": "a", "contact.friction": 0.4}], name="three-pass")
    out, seen = tmp_path / "study", {}

    def report(out_, settings, table, wall, console):
        seen["table"] = table
        return out_ / "report.md"

    assert continuations(spec, out, 2.0, passes=2) == ([], {})  # nothing has run: nothing ran out of time
    settings = types.SimpleNamespace(name="t", extend=2.0, passes=2)
    run_study("T", settings, spec, out, report, workers=1, console=Console(quiet=True), quiet=True)
    assert list(seen["table"]["label"]) == ["a to 0.08 s"]
    entries, continues = continuations(spec, out, 2.0, passes=2)
    assert [e["label"] for e in entries] == ["a to 0.04 s", "a to 0.08 s"]
    assert [e["run.duration"] for e in entries] == [0.04, 0.08] and len(continues) == 2
    last = next(k for k, v in continues.items() if v in continues)  # the link whose run continues a continuation
    _same_as_a_direct_run(out / "cases" / last, 0.08, tmp_path / "direct")
    # one pass lists the first link only; a report without running keeps the chain's last finished run
    assert [e["label"] for e in continuations(spec, out, 2.0, passes=1)[0]] == ["a to 0.04 s"]
    run_study("T", settings, spec, out, report, console=Console(quiet=True), quiet=True, report_only=True)
    assert list(seen["table"]["label"]) == ["a to 0.08 s"]


def test_superseded_keeps_the_last_finished_run_of_a_chain():
    import pandas as pd

    t = pd.DataFrame({"case": ["a", "a2", "a4"], "status": ["done", "done", "pending"]})
    assert list(superseded(t, {"a2": "a", "a4": "a2"})["case"]) == ["a2"]
    t["status"] = "done"
    assert list(superseded(t, {"a2": "a", "a4": "a2"})["case"]) == ["a4"]
