"""The tilt protocol's verdict: the angle at which a flow stops (lowering) or a bed at rest starts (raising).

A bed is *at rest* when its kinetic energy per sphere stays below ``REST`` m g d for ``HOLD`` sqrt(d/g)
(the arrest threshold of :mod:`chuteflow.measure.steady`: ~0.045 sqrt(g d) per sphere), and *flowing* when
it stays above it as long.  Lowering the angle (``chute.tilt_rate`` or ``tilt_step`` < 0), theta_stop is the
angle at the first record of the rest that lasted; raising it, theta_start is the angle at the first record
of the flow that lasted, counted only after the bed has been at rest (so the settling of the initial column
is not taken for a start).  This is the protocol of the h_stop / theta_start measurements of Pouliquen (1999)
and of MercuryDPM's h_stop drivers, in a periodic cell.  The angle is the one of :meth:`Chute.angle_at`
during the interval that ended at the record.
"""

from __future__ import annotations

import math
from typing import Any

from .measure.steady import ARREST_ENERGY

#: kinetic energy per sphere (in m g d) below which a bed is at rest: the regime detector's arrest threshold
REST = ARREST_ENERGY
#: how long (in sqrt(d/g)) a state must last to count
HOLD = 20.0


def watch(state: dict[str, Any], *, time: float, angle: float, kinetic: float, n: int, mass: float,
          diameter: float, gravity: float, lowering: bool) -> dict[str, Any]:
    """Update the protocol's ``state`` (a JSON-able dict, kept in checkpoints) with one record: ``time`` (s),
    the ``angle`` (deg) over the interval it ends, the bed's ``kinetic`` energy (J) of ``n`` spheres of
    ``mass`` (kg) and ``diameter`` (m).  Sets ``state["event"]`` ("stopped" or "started"), ``state["angle"]``
    and ``state["time"]`` when the verdict is reached; returns ``state``."""
    if state.get("event"):
        return state
    per = kinetic / max(n, 1) / (mass * gravity * diameter) if gravity > 0 else math.inf
    at_rest = per < REST
    hold = HOLD * math.sqrt(diameter / gravity) if gravity > 0 else math.inf
    want_rest = lowering
    if not lowering and not state.get("armed"):
        # a start counts only from a bed that has been at rest
        if at_rest:
            since = state.setdefault("rest_since", [time, angle])
            if time - since[0] >= hold:
                state["armed"] = True
                state.pop("rest_since", None)
        else:
            state.pop("rest_since", None)
        return state
    if at_rest == want_rest:
        since = state.setdefault("since", [time, angle])
        if time - since[0] >= hold:
            state.update(event="stopped" if lowering else "started", time=since[0], angle=since[1])
            state.pop("since", None)
    else:
        state.pop("since", None)
    return state
