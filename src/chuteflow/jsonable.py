"""Strict JSON from measurement results: plain Python numbers, None where a float is not finite."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def strict(x: Any) -> Any:
    """``x`` with numpy scalars made Python numbers and non-finite floats None (dicts and lists copied)."""
    if isinstance(x, dict):
        return {k: strict(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [strict(v) for v in x]
    if isinstance(x, bool | np.bool_):
        return bool(x)
    if isinstance(x, int | np.integer):
        return int(x)
    if isinstance(x, float | np.floating):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, np.ndarray):
        return strict(x.tolist())
    return x


def default(x: Any) -> Any:
    """``json.dumps(default=...)`` for numpy scalars and arrays (values kept as they are, NaN included)."""
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(type(x).__name__)
