"""Local bond-orientational order: Steinhardt q_l per particle and crystal-like particles.

Steinhardt, Nelson & Ronchetti, Phys. Rev. B 28, 784 (1983):

    q_lm(i) = (1/N_b(i)) sum_{j in nb(i)} Y_lm(r_ij / |r_ij|),
    q_l(i)  = sqrt( 4 pi / (2l + 1) sum_{m=-l..l} |q_lm(i)|^2 )          (dimensionless)

with the neighbours nb(i) all spheres whose centres lie within ``r_max`` of i's.  Reference values for
l = 6 with nearest neighbours only: fcc 0.57452, hcp 0.48476, bcc (8 neighbours) 0.62854, simple cubic
0.35355; a dense random packing gives about 0.35-0.45.

Crystal-like particles (ten Wolde, Ruiz-Montero & Frenkel, J. Chem. Phys. 104, 9932 (1996)): the bond
i-j is solid-like when the normalised correlation

    s_ij = Re sum_m q_lm(i) q_lm(j)* / (|q_l(i)| |q_l(j)|)

exceeds ``bond_threshold`` (0.7), and i is crystal-like with at least ``min_bonds`` (7) such bonds.

Periodic in x and y (minimum image, so the cell must be at least 2 r_max long in each), open in z: unlike
a freud box, no image is taken across z.  Y_lm is evaluated without trigonometry as
N_lm P~_l^m(u_z) (u_x + i u_y)^m, with P~_l^m = P_l^m / sin^m(theta) from the standard three-term
recursion (phases cancel in q_l and s_ij).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..geometry import separation, wrapped
from ..neighbors import within


@njit(cache=True, parallel=True)
def _qlm(pos, lx, ly, l, norm, start, nbr, qre, qim, nnb):
    """q_lm(i) for m = 0..l (real and imaginary parts) and the neighbour count of every i (full CSR list)."""
    n = pos.shape[0]
    ptl = np.empty((n, l + 1))  # scratch: P~_l^m per particle (one row each: thread safe)
    for i in prange(n):
        for m in range(l + 1):
            qre[i, m] = 0.0
            qim[i, m] = 0.0
        k = 0
        for q in range(start[i], start[i + 1]):
            dx, dy, dz = separation(pos, i, nbr[q], lx, ly)
            r2 = dx * dx + dy * dy + dz * dz
            if r2 == 0.0:
                continue
            r = math.sqrt(r2)
            ux = dx / r
            uy = dy / r
            uz = dz / r
            _reduced_legendre(l, uz, ptl[i])
            # (ux + i uy)^m, built up m by m
            pr = 1.0
            pi_ = 0.0
            for m in range(l + 1):
                c = norm[m] * ptl[i, m]
                qre[i, m] += c * pr
                qim[i, m] += c * pi_
                pr, pi_ = pr * ux - pi_ * uy, pr * uy + pi_ * ux
            k += 1
        nnb[i] = k
        if k > 0:
            for m in range(l + 1):
                qre[i, m] /= k
                qim[i, m] /= k


@njit(cache=True)
def _reduced_legendre(l, x, out):
    """out[m] = P_l^m(x) / (1 - x^2)^(m/2) for m = 0..l (Condon-Shortley phase), by recursion in l."""
    for m in range(l + 1):
        # P~_m^m = (-1)^m (2m-1)!!
        pmm = 1.0
        for k in range(1, m + 1):
            pmm *= -(2.0 * k - 1.0)
        if m == l:
            out[m] = pmm
            continue
        p1 = x * (2.0 * m + 1.0) * pmm  # P~_{m+1}^m
        if m + 1 == l:
            out[m] = p1
            continue
        p0 = pmm
        for ll in range(m + 2, l + 1):
            p2 = ((2.0 * ll - 1.0) * x * p1 - (ll + m - 1.0) * p0) / (ll - m)
            p0 = p1
            p1 = p2
        out[m] = p1


@njit(cache=True, parallel=True)
def _bonds(pos, lx, ly, qre, qim, ql, threshold, start, nbr, nbond):
    """Number of solid-like bonds (s_ij > threshold) of every particle (full CSR list)."""
    n = pos.shape[0]
    lmax = qre.shape[1]
    for i in prange(n):
        k = 0
        if ql[i] > 0.0:
            for q in range(start[i], start[i + 1]):
                j = nbr[q]
                if ql[j] <= 0.0:
                    continue
                dx, dy, dz = separation(pos, i, j, lx, ly)
                if dx * dx + dy * dy + dz * dz == 0.0:
                    continue
                s = qre[i, 0] * qre[j, 0] + qim[i, 0] * qim[j, 0]
                for m in range(1, lmax):
                    s += 2.0 * (qre[i, m] * qre[j, m] + qim[i, m] * qim[j, m])
                if s > threshold * ql[i] * ql[j]:
                    k += 1
        nbond[i] = k


def _norms(l: int) -> np.ndarray:
    """N_lm = sqrt((2l+1)/(4 pi) (l-m)!/(l+m)!) for m = 0..l."""
    return np.array([math.sqrt((2 * l + 1) / (4 * math.pi) * math.factorial(l - m) / math.factorial(l + m))
                     for m in range(l + 1)])


class Steinhardt:
    """Steinhardt q_l of every particle and its crystal-like flag (freud-style: settings, compute, results).

    Parameters
    ----------
    r_max : neighbour cutoff between centres (m); 1.2 d separates the first shell of fcc/hcp (at d) from
        the second (at 1.41 d).
    l : order of the harmonics (6 detects fcc/hcp order).
    bond_threshold, min_bonds : ten Wolde et al. (1996) criterion for crystal-like particles.

    After ``compute(positions, box)``: ``ql`` (N,) (NaN where a particle has no neighbour),
    ``num_neighbors`` (N,) int, ``solid_bonds`` (N,) int, ``crystalline`` (N,) bool, ``qlm`` (N, l+1)
    complex (m = 0..l; q_l,-m = (-1)^m conj(q_lm)).
    """

    def __init__(self, r_max: float, l: int = 6, bond_threshold: float = 0.7, min_bonds: int = 7):
        if not (r_max > 0 and math.isfinite(r_max)):
            raise ValueError(f"r_max = {r_max!r}: must be a finite length > 0 (m)")
        if l < 0:
            raise ValueError(f"l = {l}: must be >= 0")
        self.r_max = float(r_max)
        self.l = int(l)
        self.bond_threshold = float(bond_threshold)
        self.min_bonds = int(min_bonds)
        self._norm = _norms(self.l)
        self._ql = self._nnb = self._bonds = self._qlm = None

    def compute(self, positions: np.ndarray, box: tuple[float, float]) -> Steinhardt:
        """Evaluate for (N, 3) positions (m) in a cell periodic over box = (lx, ly) (m)."""
        pos = np.ascontiguousarray(positions, dtype=float)
        lx, ly = float(box[0]), float(box[1])
        if min(lx, ly) < 2.0 * self.r_max:
            raise ValueError(f"box {lx, ly}: each side must be >= 2 r_max = {2 * self.r_max} m")
        n = pos.shape[0]
        qre = np.zeros((n, self.l + 1))
        qim = np.zeros((n, self.l + 1))
        nnb = np.zeros(n, dtype=np.int64)
        nbond = np.zeros(n, dtype=np.int64)
        if n:
            inside = wrapped(pos, lx, ly)
            start, nbr = within(inside, self.r_max, lx, ly)
            _qlm(inside, lx, ly, self.l, self._norm, start, nbr, qre, qim, nnb)
            mag2 = qre[:, 0] ** 2 + qim[:, 0] ** 2 + 2.0 * np.sum(qre[:, 1:] ** 2 + qim[:, 1:] ** 2, axis=1)
            qlmag = np.sqrt(mag2)  # |q_l| in the normalisation of s_ij
            _bonds(inside, lx, ly, qre, qim, qlmag, self.bond_threshold, start, nbr, nbond)
            ql = np.sqrt(4.0 * math.pi / (2 * self.l + 1) * mag2)
        else:
            ql = np.zeros(0)
        ql[nnb == 0] = np.nan
        self._ql = _ro(ql)
        self._nnb = _ro(nnb)
        self._bonds = _ro(nbond)
        self._qlm = _ro(qre + 1j * qim)
        return self

    def _need(self, value):
        if value is None:
            raise RuntimeError("Steinhardt: call compute() first")
        return value

    @property
    def ql(self) -> np.ndarray:
        return self._need(self._ql)

    @property
    def num_neighbors(self) -> np.ndarray:
        return self._need(self._nnb)

    @property
    def solid_bonds(self) -> np.ndarray:
        return self._need(self._bonds)

    @property
    def crystalline(self) -> np.ndarray:
        return _ro(self._need(self._bonds) >= self.min_bonds)

    @property
    def qlm(self) -> np.ndarray:
        return self._need(self._qlm)


def _ro(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a
