"""The engine's state as numba-compatible named tuples of arrays: what the kernels take instead of argument lists.

Five groups, each built by :class:`chuteflow.simulation.Simulation` from its arrays (they share memory: a kernel
writes through them) whenever a kernel is called, since a rebuild or a re-ordering replaces the arrays:

- :class:`Spheres`: the per-sphere state and accumulators (SI units; leap-frog: x^n, v^(n-1/2), F^n);
- :class:`Table`: the contact table (pairs CSR by i, their history, touch flags, recorded pair forces), which
  any engine can use as it is;
- :class:`Plan`: the CPU engine's summation plan over that table (particle blocks, each pair's accumulator
  row, the cross slots, the scratch list of contacts, the accumulators): how this engine sums each sphere's
  forces in one fixed order without atomics (:mod:`chuteflow.neighbors`);
- :class:`Walls`: the wall table, every flat wall as a contact partner (the base plane first, then the side
  walls), with its per-sphere histories and recorded forces;
- :class:`Parameters`: the contact parameter rows, their table by species (``config.Resolved.mix``) and the
  periodic cell.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Spheres(NamedTuple):
    pos: np.ndarray  # (N, 3) m
    vel: np.ndarray  # (N, 3) m/s, v^(n-1/2)
    omg: np.ndarray  # (N, 3) rad/s
    quat: np.ndarray  # (N, 4) orientation quaternions
    rad: np.ndarray  # (N,) m
    mass: np.ndarray  # (N,) kg
    reciprocal: np.ndarray  # (N, 2) 1/m, 1/I
    frozen: np.ndarray  # (N,) bool
    spc: np.ndarray  # (N,) int32 species: the material, or the base's for a frozen sphere
    force: np.ndarray  # (N, 3) N, contact force F^n
    torque: np.ndarray  # (N, 3) N m
    energy: np.ndarray  # (N, 3) J: work by gravity, normal and tangential dissipation
    x_ref: np.ndarray  # (N, 3) m, positions at the last rebuild (skin check)


class Table(NamedTuple):
    row_start: np.ndarray  # (N + 1,) CSR row starts by i
    pair_i: np.ndarray
    pair_j: np.ndarray
    hist: np.ndarray  # (P, H) contact history
    touch: np.ndarray  # (P,) in contact at the last step
    pf: np.ndarray  # (P, 3) N, force on i of each pair at the last recorded step


class Plan(NamedTuple):
    block_start: np.ndarray  # particle blocks (index ranges)
    pair_dest: np.ndarray  # each pair's accumulator row for j: j itself or its cross slot
    contact_pair: np.ndarray  # scratch: the pairs in contact, block by block
    cross_target_start: np.ndarray  # each sphere's cross slots
    acc: np.ndarray  # (N + cross slots, 8) accumulators


class Walls(NamedTuple):
    """The wall table: W flat walls at rest, each a plane normal to a coordinate axis.  Wall w lies at
    x[axis[w]] = at[w], on the side[w] of the spheres along that axis, so the unit vector from a sphere's
    centre towards it is k = side[w] e_axis[w], and a sphere of radius r at x overlaps it by
    alpha = (side x[axis] + r) - side at (m; ``forces.gather``).  Row 0 is the base plane z = 0 (axis 2,
    side -1, at 0); with side walls rows 1 and 2 are y = 0 (side -1) and y = W (side +1)."""

    axis: np.ndarray  # (W,) int64: the axis of the wall's normal, 0 x, 1 y, 2 z
    side: np.ndarray  # (W,) float64: -1 the wall is below the spheres on its axis, +1 above
    at: np.ndarray  # (W,) m: the wall's coordinate on its axis
    normal: np.ndarray  # (W, 3): k = side e_axis
    column: np.ndarray  # (W,) int64: the wall's species: a sphere of species s meets it with row mix[s, column]
    hist: np.ndarray  # (W * N, H): the contact history of sphere a with wall w, at row w N + a
    force: np.ndarray  # (W, N, 3) N: each wall's force on each sphere, at the kept (non-kick) steps


class Parameters(NamedTuple):
    pn: np.ndarray  # (rows, 4) normal law parameters
    pt: np.ndarray  # (rows, 8) tangential (and rolling) law parameters
    mix: np.ndarray  # (species, species) int64: the row of a contact of two species
    lx: float  # m, the periodic cell's length
    ly: float  # m, its period in y
    m_uniform: float  # kg, the mass of every sphere when all are equal (frozen ones too), else 0
