"""Reduced units of Walton (1993, section 3): t* = t sqrt(g/d), l* = l/d, m* = m/m_p,
v* = v / sqrt(g d), K* = K d / (m g)."""

from __future__ import annotations

import math


def reduced_time(t: float, diameter: float, gravity: float) -> float:
    return t * math.sqrt(gravity / diameter)


def reduced_velocity(v: float, diameter: float, gravity: float) -> float:
    return v / math.sqrt(gravity * diameter) if gravity > 0 else float("nan")


def reduced_stiffness(k: float, diameter: float, mass: float, gravity: float) -> float:
    return k * diameter / (mass * gravity)
