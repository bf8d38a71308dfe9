"""Shared helpers of the output-file tests."""

import numpy as np
import pytest

from chuteflow.simulation import StateView


def _make_state(n=7, seed=0):
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    frozen = np.zeros(n, dtype=bool)
    frozen[:2] = True
    pos = rng.random((n, 3)) * [0.01, 0.008, 0.005] + [0, 0, 5e-4]
    vel = rng.normal(size=(n, 3)) / 3
    vel[frozen] = 0.0
    return StateView(positions=pos, velocities=vel, angular_velocities=rng.normal(size=(n, 3)) * 100,
                     orientations=q, radii=rng.uniform(4e-4, 5e-4, n), masses=np.full(n, 1.492e-6),
                     frozen=frozen, ids=rng.permutation(n).astype(np.int64) + 10, unwrapped_positions=pos,
                     images=np.column_stack([rng.integers(-40, 40, (n, 2)), np.zeros(n, np.int64)]))


@pytest.fixture
def make_state():
    """Factory of small random :class:`StateView` objects (two frozen spheres, shuffled ids)."""
    return _make_state
