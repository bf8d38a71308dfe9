"""Shared helpers for the tests."""

import numpy as np
import pytest

from chuteflow import Config


def box_config(**sections) -> Config:
    """A 10 d x 10 d cell with no gravity unless given; sections override as in the TOML file."""
    data = {"chute": {"angle": 0.0, "gravity": 0.0}}
    for name, values in sections.items():
        data.setdefault(name, {}).update(values)
    return Config.from_dict(data)


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
