"""The shipped example configs stay valid."""

from pathlib import Path

import pytest

from chuteflow import Config

EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("*.toml"))


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_config_is_valid(path):
    cfg = Config.from_toml(path)
    p = cfg.resolved()
    assert p.count > 0 and 0 < p.dt <= p.contact_time / 10


def test_base_case_example_is_the_default():
    base = Config.from_toml(Path(__file__).parent.parent / "examples" / "base_case.toml")
    # the default case but for how long it runs (Resolved.steps)
    assert base.resolved() == Config.from_dict({"run": base.run.model_dump()}).resolved()
    assert base.resolved().steps != Config().resolved().steps


SWEEPS = sorted((Path(__file__).parent.parent / "examples" / "sweeps").glob("*.toml"))


@pytest.mark.parametrize("path", SWEEPS, ids=[p.name for p in SWEEPS])
def test_example_sweeps_expand_to_valid_cases(path):
    from chuteflow.sweep import SweepSpec

    cases = SweepSpec.from_toml(path).expand()
    assert len(cases) > 1 and all(c.ok for c in cases)
    assert len({c.key for c in cases}) == len(cases)
