"""Reduced units of Walton (1993, section 3): t* = t sqrt(g/d), l* = l/d, m* = m/m_p,
v* = v / sqrt(g d), K* = K d / (m g).  The summary's times are t* (:func:`reduced_time`); a stiffness given
as "6840 K*" is read by ``config``; velocities are reported in sqrt(g d) where they are reported reduced."""

from __future__ import annotations

import math


def reduced_time(t: float, diameter: float, gravity: float) -> float:
    """t* = t sqrt(g / d) (t in s, d in m, g in m/s^2)."""
    return t * math.sqrt(gravity / diameter)
