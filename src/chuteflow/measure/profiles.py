"""Profiles in z (height above the base plane), averaged over the periodic x and y directions.

Slabs: ``nbins`` slabs of width ``bin_width`` (m) from z = 0 up to ``z_top`` (rounded up to whole slabs),
slab volume V_k = L_x L_y dz.  Coarse-graining: sphere i belongs to slab k with the weight

    f_ik = V_ik / V_i,   V_ik = exact volume of sphere i inside slab k,

from the spherical-cap volume below a plane at height t above the sphere's bottom,
V(t) = pi t^2 (3r - t) / 3 for 0 <= t <= 2r (Archimedes), so sum_k f_ik = 1 for a sphere inside the
slabs.  This is a Goldhirsch-style coarse-graining (Goldhirsch, Granular Matter 12, 239 (2010)) whose
kernel is the sphere's own cross-section, so the solids fraction is exact rather than a centre count.

With M_k = sum_i f_ik m_i over mobile spheres (frozen base spheres count for the solids fraction, density
and contact stress, not for the kinematic fields):

- solids fraction phi_k = sum_i V_ik / V_k (1); density rho_k = sum_i f_ik m_i / V_k (kg/m^3);
- velocity u_k = sum_i f_ik m_i v_i / M_k (m/s), spin Omega_k = sum_i f_ik m_i omega_i / M_k (rad/s):
  mass-weighted by each sphere's volume share in the slab;
- granular temperature T_k = sum_i f_ik m_i |v_i - u(z_i)|^2 / (3 M_k) (m^2/s^2), fluctuations about
  the local mean velocity at the sphere's centre (u linearly interpolated between slab centres);
  rotational temperature T_rot,k = sum_i f_ik I_i |omega_i - Omega(z_i)|^2 / (3 M_k) (m^2/s^2;
  Lun, J. Fluid Mech. 233, 539 (1991));
- coordination Z_k (sphere-sphere contacts per sphere, base-plane contacts excluded), Steinhardt q6 and
  the crystal-like fraction (``order.py``), each mass-weighted like u;
- stress (Pa, compression positive), sigma = sigma_kin + sigma_c.  Kinetic part (Irving & Kirkwood,
  J. Chem. Phys. 18, 817 (1950), with the volume-share kernel):
  sigma_kin,k = sum_i f_ik m_i (v_i - u(z_i)) (x) (v_i - u(z_i)) / V_k.
  Contact part (Irving-Kirkwood / Todd-Evans-Daivis method of planes, Phys. Rev. E 52, 1627 (1995)):
  sigma_c,k[a, b] = sum_contacts g_k f_a l_b / V_k with f the force on i from j, l = x_i - x_j (branch
  vector, minimum image) and g_k the fraction of the branch's z-extent lying in slab k.  A base-plane
  contact has l = x_i - x_contact = (0, 0, z_i), spread over [0, z_i].  Row a is the force component,
  column b the branch (plane-normal) component, so sigma[:, 0, 2] is the x-force per area across z planes
  (the one in d sigma_xz/dz = rho g_x; it is negative down a chute with g_x > 0); the tensor is
  symmetric only on average (instantaneous torque imbalance).  Static balance:
  sigma_zz(z) = weight above z per unit area.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import xarray as xr
from numba import njit

from ..geometry import minimum_image
from .contacts import contact_counts
from .order import Steinhardt

VOIGT = ("xx", "yy", "zz", "yz", "xz", "xy")
_VOIGT_IDX = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))
AXES = ("x", "y", "z")

#: name -> (units, description) of every profile
FIELDS: dict[str, tuple[str, str]] = {
    "solids_fraction": ("1", "exact sphere volume in the slab (spherical caps) / slab volume"),
    "density": ("kg m-3", "sphere mass in the slab (by volume share) / slab volume"),
    "velocity": ("m s-1", "mean velocity of mobile spheres, mass-weighted by volume share in the slab"),
    "spin": ("rad s-1", "mean angular velocity of mobile spheres, mass-weighted (y: about cross-slope axis)"),
    "temperature": ("m2 s-2", "translational granular temperature <|v - u(z_i)|^2>/3, mass-weighted"),
    "rotational_temperature": ("m2 s-2", "rotational temperature <I |omega - Omega(z_i)|^2>/(3 m)"),
    "coordination": ("1", "sphere-sphere contacts per mobile sphere (base plane excluded), mass-weighted"),
    "q6": ("1", "Steinhardt (1983) q6 of mobile spheres, mass-weighted; spheres without neighbours skipped"),
    "crystalline_fraction": ("1", "mass fraction of mobile spheres that are crystal-like (ten Wolde 1996)"),
    "stress": ("Pa", "stress (kinetic + contact), compression positive; [i, j]: force i across planes "
                     "normal to j"),
    "stress_kinetic": ("Pa", "kinetic (streaming) stress sum f m dv dv / V_slab"),
    "stress_contact": ("Pa", "contact stress sum f (x) l over branch vectors spread across slabs / V_slab"),
    "mass_outside": ("kg", "sphere mass outside [0, z_top], e.g. overlap into the base, spheres flung high"),
}

#: fields of a polydisperse bed (``compute(..., species=...)``): segregation by size
SPECIES_FIELDS: dict[str, tuple[str, str]] = {
    "concentration": ("1", "volume share of each species among the mobile spheres in the slab "
                           "(sum over species = 1 where there are mobile spheres)"),
    "mean_diameter": ("m", "volume-weighted mean diameter sum V_ik d_i / sum V_ik of the mobile spheres"),
}


# ---- kernels ------------------------------------------------------------------------------------------
@njit(cache=True)
def _below(t, r):
    """Volume (m^3) of a sphere of radius r below a plane at height t above the sphere's lowest point."""
    if t <= 0.0:
        return 0.0
    if t >= 2.0 * r:
        return 4.0 / 3.0 * math.pi * r * r * r
    return math.pi * t * t * (3.0 * r - t) / 3.0


@njit(cache=True)
def _deposit(z, r, lo, dz, nb, q, out):
    """out[k, c] += f_ik q[i, c] with f_ik the exact share of sphere i's volume inside slab k."""
    n = z.shape[0]
    nq = q.shape[1]
    for i in range(n):
        ri = r[i]
        bottom = z[i] - ri
        k0 = int(math.floor((bottom - lo) / dz))
        k1 = int(math.floor((z[i] + ri - lo) / dz))
        if k1 < 0 or k0 >= nb:
            continue
        k0 = max(k0, 0)
        k1 = min(k1, nb - 1)
        inv = 1.0 / (4.0 / 3.0 * math.pi * ri * ri * ri)
        prev = _below(lo + k0 * dz - bottom, ri)
        for k in range(k0, k1 + 1):
            cur = _below(lo + (k + 1) * dz - bottom, ri)
            f = (cur - prev) * inv
            prev = cur
            if f != 0.0:
                for c in range(nq):
                    out[k, c] += f * q[i, c]


@njit(cache=True)
def _spread(za, zb, lo, dz, nb, t, out):
    """Add t (3x3) to the slabs crossed by the segment [za, zb], each by its share of the z-extent."""
    z0 = min(za, zb)
    z1 = max(za, zb)
    length = z1 - z0
    if length == 0.0:
        k = int(math.floor((z0 - lo) / dz))
        if 0 <= k < nb:
            for a in range(3):
                for b in range(3):
                    out[k, a, b] += t[a, b]
        return
    k0 = max(int(math.floor((z0 - lo) / dz)), 0)
    k1 = min(int(math.floor((z1 - lo) / dz)), nb - 1)
    for k in range(k0, k1 + 1):
        seg = min(z1, lo + (k + 1) * dz) - max(z0, lo + k * dz)
        if seg > 0.0:
            g = seg / length
            for a in range(3):
                for b in range(3):
                    out[k, a, b] += g * t[a, b]


@njit(cache=True)
def _contact_stress(pos, pair_i, pair_j, pf, base_force, lx, ly, lo, dz, nb, out):
    """sum over contacts of f (x) l spread along each branch vector (N m per slab, before / V_slab)."""
    t = np.empty((3, 3))
    l = np.empty(3)
    for p in range(pair_i.shape[0]):
        if pf[p, 0] == 0.0 and pf[p, 1] == 0.0 and pf[p, 2] == 0.0:
            continue
        i = pair_i[p]
        j = pair_j[p]
        dx, dy = minimum_image(pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1], lx, ly)
        l[0] = dx
        l[1] = dy
        l[2] = pos[i, 2] - pos[j, 2]
        for a in range(3):
            for b in range(3):
                t[a, b] = pf[p, a] * l[b]
        _spread(pos[i, 2], pos[j, 2], lo, dz, nb, t, out)
    for a in range(base_force.shape[0]):
        if base_force[a, 0] == 0.0 and base_force[a, 1] == 0.0 and base_force[a, 2] == 0.0:
            continue
        for c in range(3):
            t[c, 0] = 0.0
            t[c, 1] = 0.0
            t[c, 2] = base_force[a, c] * pos[a, 2]
        _spread(0.0, pos[a, 2], lo, dz, nb, t, out)


def flow_top(z, phi, fraction: float = 0.99) -> float:
    """Height (m) below which ``fraction`` of the solids of a solids-fraction profile lie: the top edge of
    the bin where the cumulative sum of ``phi`` (bins of equal width centred at ``z``, m) reaches it.  The
    one profile-based flow top (the study's measures, the figures' axis limits)."""
    z = np.asarray(z, dtype=float)
    phi = np.nan_to_num(np.asarray(phi, dtype=float))
    c = np.cumsum(phi)
    if not c.size:
        return math.nan
    if c[-1] <= 0:
        return float(z[-1])
    k = int(np.searchsorted(c, fraction * c[-1]))
    w = float(z[1] - z[0]) if len(z) > 1 else 0.0
    return float(z[min(k, len(z) - 1)] + 0.5 * w)


def slab_volumes(z: np.ndarray, radii: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Exact volume (m^3) of each sphere (centre height z, radius r) inside each slab [e_k, e_k+1): (N, K).

    For any sorted edges (not only uniform ones); used by the tests and for one-off analyses.
    """
    z = np.asarray(z, dtype=float)[:, None]
    r = np.asarray(radii, dtype=float)[:, None]
    t = np.clip(np.asarray(edges, dtype=float)[None, :] - (z - r), 0.0, 2.0 * r)
    below = np.pi * t * t * (3.0 * r - t) / 3.0
    return np.diff(below, axis=1)


# ---- results ------------------------------------------------------------------------------------------
class _ProfileFields:
    """Read-only profiles derived from extensive per-slab sums (shared by instantaneous and averages)."""

    _sums: dict | None = None

    def __init__(self, edges: np.ndarray, area: float):
        self._edges = edges
        self._area = float(area)

    # geometry
    @property
    def edges(self) -> np.ndarray:
        """Slab edges (m), (nbins + 1,)."""
        return self._edges

    @property
    def z(self) -> np.ndarray:
        """Slab centres (m), (nbins,)."""
        return _ro(0.5 * (self._edges[1:] + self._edges[:-1]))

    @property
    def bin_width(self) -> float:
        return float(self._edges[1] - self._edges[0])

    @property
    def slab_volume(self) -> float:
        """L_x L_y dz (m^3)."""
        return self._area * self.bin_width

    def _s(self, name):
        if self._sums is None:
            raise RuntimeError(f"{type(self).__name__}: nothing computed yet")
        return self._sums[name]

    def _per_mass(self, name, mass="mass"):
        m = self._s(mass)
        v = self._s(name)
        with np.errstate(invalid="ignore", divide="ignore"):
            out = v / m.reshape(m.shape + (1,) * (v.ndim - 1))
        out[m <= 0] = np.nan
        return _ro(out)

    # fields (see FIELDS for units)
    @property
    def solids_fraction(self) -> np.ndarray:
        return _ro(self._s("volume") / self.slab_volume)

    @property
    def density(self) -> np.ndarray:
        return _ro(self._s("mass_all") / self.slab_volume)

    @property
    def velocity(self) -> np.ndarray:
        """(nbins, 3) m/s."""
        return self._per_mass("momentum")

    @property
    def spin(self) -> np.ndarray:
        """(nbins, 3) rad/s; ``spin[:, 1]`` is the spin about the cross-slope axis."""
        return self._per_mass("spin_w")

    @property
    def temperature(self) -> np.ndarray:
        return _ro(self._per_mass("kinetic").trace(axis1=1, axis2=2) / 3.0)

    @property
    def rotational_temperature(self) -> np.ndarray:
        return _ro(self._per_mass("rot_kin") / 3.0)

    @property
    def coordination(self) -> np.ndarray:
        return self._per_mass("coord_w", "coord_mass")

    @property
    def q6(self) -> np.ndarray:
        return self._per_mass("q6_w", "q6_mass")

    @property
    def crystalline_fraction(self) -> np.ndarray:
        return self._per_mass("cryst_w", "q6_mass")

    @property
    def stress_kinetic(self) -> np.ndarray:
        """(nbins, 3, 3) Pa."""
        return _ro(self._s("kinetic") / self.slab_volume)

    @property
    def stress_contact(self) -> np.ndarray:
        """(nbins, 3, 3) Pa; [k, a, b] = force component a across planes normal to b."""
        return _ro(self._s("contact") / self.slab_volume)

    @property
    def stress(self) -> np.ndarray:
        """(nbins, 3, 3) Pa, kinetic + contact, compression positive."""
        return _ro((self._s("kinetic") + self._s("contact")) / self.slab_volume)

    @property
    def stress_voigt(self) -> np.ndarray:
        """(nbins, 6) Pa: symmetric part of ``stress`` in the order ``VOIGT`` = (xx, yy, zz, yz, xz, xy)."""
        s = self.stress
        return _ro(np.stack([0.5 * (s[:, a, b] + s[:, b, a]) for a, b in _VOIGT_IDX], axis=1))

    @property
    def concentration(self) -> np.ndarray:
        """(nbins, K): volume share of each species among the mobile spheres (NaN where there are none)."""
        v = self._s("species_volume")
        tot = v.sum(axis=1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            out = v / tot
        out[tot[:, 0] <= 0] = np.nan
        return _ro(out)

    @property
    def mean_diameter(self) -> np.ndarray:
        """(nbins,) m: volume-weighted mean diameter of the mobile spheres (NaN where there are none)."""
        v = self._s("species_volume").sum(axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            out = self._s("diameter_w") / v
        out[v <= 0] = np.nan
        return _ro(out)

    @property
    def mass_outside(self) -> float:
        """Mass (kg) of sphere volume outside [0, z_top] (spheres flung above the profiled range)."""
        return float(self._s("outside"))

    def to_dataset(self) -> xr.Dataset:
        """The profiles as an xarray Dataset on coordinate ``z`` (units, descriptions as attributes)."""
        z = xr.DataArray(self.z, dims="z", attrs={"units": "m", "long_name": "slab centre height above base"})
        coords = {"z": z, "axis": ("axis", list(AXES)), "i": ("i", list(AXES)), "j": ("j", list(AXES))}
        data = {}
        fields = dict(FIELDS)
        if "species_volume" in self._sums:
            fields.update(SPECIES_FIELDS)
            coords["species"] = ("species", np.arange(self._sums["species_volume"].shape[1]))
        for name, (units, desc) in fields.items():
            v = np.asarray(getattr(self, name))
            dims = ((), ("z",), ("z", "species" if name == "concentration" else "axis"), ("z", "i", "j"))[v.ndim]
            data[name] = xr.Variable(dims, np.asarray(v), {"units": units, "description": desc})
        ds = xr.Dataset(data, coords=coords)
        ds.attrs.update(bin_width_m=self.bin_width, z_top_m=float(self._edges[-1]),
                        slab_volume_m3=self.slab_volume)
        return ds


class Profiles(_ProfileFields):
    """Instantaneous profiles in z (freud-style: settings here, ``compute(...)``, read-only results).

    Parameters
    ----------
    z_top : top of the profiled range (m), rounded up to a whole number of slabs.
    bin_width : slab width (m); default ``diameter / 10`` (resolves layering).
    diameter : sphere diameter (m); sets the defaults.
    q6_cutoff : Steinhardt neighbour cutoff between centres (m); default ``1.2 * diameter``.
    order : compute q6 and the crystal-like fraction (the costliest part); False leaves them NaN.
    bond_threshold, min_bonds : crystal-like criterion (``order.Steinhardt``).

    Results (after ``compute``): ``z``, ``edges``, the fields of ``FIELDS`` as arrays over slabs,
    ``stress_voigt``, ``mass_outside``, per-particle ``particle_q6``, ``particle_crystalline``,
    ``particle_coordination``; ``to_dataset()``.
    """

    def __init__(self, z_top: float, bin_width: float | None = None, *, diameter: float | None = None,
                 q6_cutoff: float | None = None, order: bool = True, bond_threshold: float = 0.7,
                 min_bonds: int = 7):
        if bin_width is None:
            if diameter is None:
                raise ValueError("Profiles: give bin_width (m) or diameter (m)")
            bin_width = diameter / 10.0
        if not (bin_width > 0 and math.isfinite(bin_width)):
            raise ValueError(f"bin_width = {bin_width!r}: must be a finite length > 0 (m)")
        if not (z_top > 0 and math.isfinite(z_top)):
            raise ValueError(f"z_top = {z_top!r}: must be a finite height > 0 (m)")
        nb = max(1, math.ceil(z_top / bin_width - 1e-9))
        super().__init__(_ro(np.arange(nb + 1) * float(bin_width)), 0.0)
        self.nbins = nb
        self.diameter = diameter
        self.order = bool(order)
        if self.order:
            if q6_cutoff is None:
                if diameter is None:
                    raise ValueError("Profiles: give q6_cutoff (m) or diameter (m), or order=False")
                q6_cutoff = 1.2 * diameter
            self._steinhardt = Steinhardt(q6_cutoff, 6, bond_threshold, min_bonds)
        else:
            self._steinhardt = None
        self._particle: dict = {}

    @property
    def settings(self) -> dict:
        return dict(z_top=float(self._edges[-1]), bin_width=self.bin_width, nbins=self.nbins,
                    q6_cutoff=None if self._steinhardt is None else self._steinhardt.r_max, order=self.order)

    def compute(self, positions, velocities, angular_velocities, radii, masses, frozen, box,
                pair_i=None, pair_j=None, pair_force=None, base_force=None, inertia=None,
                species=None, species_count=None, area=None) -> Profiles:
        """Profiles of one state (``area``: the base's area in m^2, default L_x L_y; with side walls the
        width times L_x, the y period being wider).

        positions (N, 3) m (x, y wrapped or not; z above the base plane); velocities (N, 3) m/s and
        angular_velocities (N, 3) rad/s synchronous with the positions; radii (N,) m; masses (N,) kg;
        frozen (N,) bool; box = (L_x, L_y) m; pair_i, pair_j (P,) int and pair_force (P, 3) N = force on
        i, zero where not in contact (the engine's contact table); base_force (N, 3) N = force of the base
        plane on each sphere (``contacts.plane_forces``; None: no plane contacts); inertia (N,) kg m^2,
        default 2/5 m r^2; species (N,) int in [0, species_count): per-species ``concentration`` and the
        ``mean_diameter`` (polydisperse beds; None leaves them out).
        """
        pos = np.ascontiguousarray(positions, dtype=float)
        n = pos.shape[0]
        vel = np.asarray(velocities, dtype=float)
        omg = np.asarray(angular_velocities, dtype=float)
        rad = np.asarray(radii, dtype=float)
        mass = np.asarray(masses, dtype=float)
        frz = np.asarray(frozen, dtype=np.bool_)
        inert = 0.4 * mass * rad**2 if inertia is None else np.asarray(inertia, dtype=float)
        lx, ly = float(box[0]), float(box[1])
        self._area = lx * ly if area is None else float(area)
        nb, dz = self.nbins, self.bin_width
        mob = ~frz
        zc = pos[:, 2].copy()

        have_pairs = pair_i is not None
        if have_pairs:
            pi_ = np.ascontiguousarray(pair_i)
            pj_ = np.ascontiguousarray(pair_j)
            pf = np.ascontiguousarray(pair_force, dtype=float)
            coord = contact_counts(n, pi_, pj_, pf).astype(float)
        else:
            pi_ = pj_ = np.zeros(0, dtype=np.int32)
            pf = np.zeros((0, 3))
            coord = np.full(n, np.nan)
        if self._steinhardt is not None and n:
            st = self._steinhardt.compute(pos, (lx, ly))
            q6 = np.array(st.ql)
            cryst = np.array(st.crystalline, dtype=float)
        else:
            q6 = np.full(n, np.nan)
            cryst = np.zeros(n)
        q6ok = np.isfinite(q6)

        # pass 1: volume and mass of all spheres; mass, momentum, spin, coordination, order of mobile ones
        mm = np.where(mob, mass, 0.0)
        cols = np.zeros((n, 13))
        cols[:, 0] = 4.0 / 3.0 * np.pi * rad**3
        cols[:, 1] = mass
        cols[:, 2] = mm
        cols[:, 3:6] = mm[:, None] * vel
        cols[:, 6:9] = mm[:, None] * omg
        ok_c = np.isfinite(coord)
        cols[:, 9] = np.where(ok_c, mm * np.nan_to_num(coord), 0.0)
        cols[:, 10] = np.where(ok_c, mm, 0.0)
        cols[:, 11] = np.where(q6ok, mm * np.nan_to_num(q6), 0.0)
        cols[:, 12] = np.where(q6ok, mm, 0.0)
        out1 = np.zeros((nb, 13))
        _deposit(zc, rad, 0.0, dz, nb, cols, out1)
        cryst_w = np.zeros((nb, 1))
        _deposit(zc, rad, 0.0, dz, nb, np.where(q6ok, mm * cryst, 0.0)[:, None], cryst_w)

        # pass 2: fluctuations about the local means at each centre
        m_k = out1[:, 2]
        filled = m_k > 0
        centres = self.z
        dv = np.zeros((n, 3))
        dw = np.zeros((n, 3))
        if filled.any():
            u = out1[filled, 3:6] / m_k[filled, None]
            w = out1[filled, 6:9] / m_k[filled, None]
            for c in range(3):
                dv[:, c] = vel[:, c] - np.interp(zc, centres[filled], u[:, c])
                dw[:, c] = omg[:, c] - np.interp(zc, centres[filled], w[:, c])
        cols2 = np.zeros((n, 10))
        cols2[:, :9] = (mm[:, None, None] * dv[:, :, None] * dv[:, None, :]).reshape(n, 9)
        cols2[:, 9] = np.where(mob, inert, 0.0) * np.sum(dw * dw, axis=1)
        out2 = np.zeros((nb, 10))
        _deposit(zc, rad, 0.0, dz, nb, cols2, out2)

        contact = np.zeros((nb, 3, 3))
        bf = np.zeros((0, 3)) if base_force is None else np.ascontiguousarray(base_force, dtype=float)
        _contact_stress(pos, pi_, pj_, pf, bf, lx, ly, 0.0, dz, nb, contact)

        self._sums = dict(
            volume=out1[:, 0], mass_all=out1[:, 1], mass=out1[:, 2], momentum=out1[:, 3:6],
            spin_w=out1[:, 6:9], coord_w=out1[:, 9], coord_mass=out1[:, 10], q6_w=out1[:, 11],
            q6_mass=out1[:, 12], cryst_w=cryst_w[:, 0], kinetic=out2[:, :9].reshape(nb, 3, 3),
            rot_kin=out2[:, 9], contact=contact,
            outside=np.array(float(mass.sum() - out1[:, 1].sum())),
        )
        if species is not None:
            k = int(species_count) if species_count is not None else int(np.max(species)) + 1
            sp = np.asarray(species, dtype=np.int64)
            cols3 = np.zeros((n, k + 1))
            vol_m = np.where(mob, cols[:, 0], 0.0)
            cols3[np.arange(n), sp] = vol_m
            cols3[:, k] = vol_m * 2.0 * rad
            out3 = np.zeros((nb, k + 1))
            _deposit(zc, rad, 0.0, dz, nb, cols3, out3)
            self._sums.update(species_volume=out3[:, :k], diameter_w=out3[:, k])
        self._particle = dict(q6=_ro(q6), crystalline=_ro(cryst.astype(bool)), coordination=_ro(coord))
        return self

    @property
    def particle_q6(self) -> np.ndarray:
        """(N,) Steinhardt q6 of every sphere (NaN: no neighbour within the cutoff, or order=False)."""
        return self._particle["q6"]

    @property
    def particle_crystalline(self) -> np.ndarray:
        return self._particle["crystalline"]

    @property
    def particle_coordination(self) -> np.ndarray:
        return self._particle["coordination"]

    def sums(self) -> dict:
        """The extensive per-slab sums of the last compute (what ``ProfileAccumulator`` adds up)."""
        self._s("mass")
        return {k: v.copy() for k, v in self._sums.items()}


class ProfileAverage(_ProfileFields):
    """Time-averaged profiles (the same fields as ``Profiles``), made by ``ProfileAccumulator``."""

    def __init__(self, edges, area, sums, samples, t_start, t_end):
        super().__init__(edges, area)
        self._sums = sums
        self.samples = samples
        self.t_start = t_start
        self.t_end = t_end


class ProfileAccumulator:
    """Instantaneous and cumulative time-averaged profiles (Walton 1993, Fig. 1: solid and dotted lines).

    ``add(profiles, time)`` after each ``profiles.compute(...)`` from the start of steady state.  The
    average sums the extensive per-slab quantities (volume, mass, momentum, m dv dv, contact virial, ...)
    over samples and divides once, so u = <sum f m v> / <sum f m> (mass-weighted, i.e. all particle samples
    pooled), T is the mass-weighted mean of the instantaneous temperatures, and phi, rho and the stresses
    are plain time means.  Samples are weighted by ``weight`` (default 1: equal intervals).

    Results: ``instantaneous`` (the last added ``Profiles`` state, as a ``ProfileAverage`` of one sample),
    ``average`` (``ProfileAverage``), ``samples``, ``t_start``, ``t_end``; ``reset()``;
    ``to_dataset()`` with both on a dimension ``kind`` = ("instantaneous", "cumulative").
    """

    def __init__(self):
        self.reset()

    def reset(self) -> None:
        self._total: dict | None = None
        self._last: dict | None = None
        self._weight = 0.0
        self._edges = None
        self._area = None
        self.samples = 0
        self.t_start = math.nan
        self.t_end = math.nan

    def add(self, profiles: Profiles, time: float = math.nan, weight: float = 1.0) -> None:
        profiles._s("mass")  # raises if nothing was computed
        sums = profiles._sums
        if self._edges is None:
            self._edges, self._area = profiles.edges, profiles._area
            self._total = {k: np.zeros_like(v, dtype=float) for k, v in sums.items()}
            self.t_start = float(time)
        elif profiles.edges.shape != self._edges.shape or not np.array_equal(profiles.edges, self._edges) \
                or profiles._area != self._area:
            raise ValueError("ProfileAccumulator.add: the profiles' slabs or box changed; reset() first")
        for k, v in sums.items():
            self._total[k] += weight * v
        self._last = {k: np.array(v, dtype=float, copy=True) for k, v in sums.items()}
        self._weight += weight
        self.samples += 1
        self.t_end = float(time)

    def state(self) -> dict[str, Any]:
        """The accumulated sums as float arrays (checkpoints): {} when nothing was added."""
        if self._total is None:
            return {}
        return {"total": dict(self._total), "last": dict(self._last), "edges": np.asarray(self._edges),
                "scalars": np.array([self._weight, self._area, self.samples, self.t_start, self.t_end],
                                    dtype=np.float64)}

    @classmethod
    def from_state(cls, state: dict[str, Any]) -> ProfileAccumulator:
        """The accumulator that :meth:`state` saved, bit for bit."""
        acc = cls()
        if not state:
            return acc
        weight, area, samples, t0, t1 = (float(x) for x in state["scalars"])
        acc._total = {k: np.asarray(v, dtype=float) for k, v in state["total"].items()}
        acc._last = {k: np.asarray(v, dtype=float) for k, v in state["last"].items()}
        acc._edges = np.asarray(state["edges"])
        acc._area, acc._weight, acc.samples, acc.t_start, acc.t_end = area, weight, int(samples), t0, t1
        return acc

    @classmethod
    def merged(cls, parts) -> ProfileAccumulator:
        """One accumulator holding every sample of ``parts`` (consecutive in time; empty ones are skipped):
        the sums add, ``instantaneous`` is the last part's."""
        acc = cls()
        for part in parts:
            if part._total is None:
                continue
            if acc._total is None:
                acc._edges, acc._area, acc.t_start = part._edges, part._area, part.t_start
                acc._total = {k: np.zeros_like(v) for k, v in part._total.items()}
            elif part._edges.shape != acc._edges.shape or not np.array_equal(part._edges, acc._edges) \
                    or part._area != acc._area:
                raise ValueError("ProfileAccumulator.merged: the parts' slabs or box differ")
            for k, v in part._total.items():
                acc._total[k] += v
            acc._last = {k: np.array(v, copy=True) for k, v in part._last.items()}
            acc._weight += part._weight
            acc.samples += part.samples
            acc.t_end = part.t_end
        return acc

    @property
    def average(self) -> ProfileAverage:
        if self._total is None:
            raise RuntimeError("ProfileAccumulator: nothing added yet")
        sums = {k: v / self._weight for k, v in self._total.items()}
        return ProfileAverage(self._edges, self._area, sums, self.samples, self.t_start, self.t_end)

    @property
    def instantaneous(self) -> ProfileAverage:
        if self._last is None:
            raise RuntimeError("ProfileAccumulator: nothing added yet")
        return ProfileAverage(self._edges, self._area, self._last, 1, self.t_end, self.t_end)

    def to_dataset(self) -> xr.Dataset:
        kinds = ["instantaneous", "cumulative"]
        ds = xr.concat([self.instantaneous.to_dataset(), self.average.to_dataset()],
                       dim=xr.DataArray(kinds, dims="kind", name="kind"), combine_attrs="override")
        ds["kind"].attrs["description"] = "instantaneous: last sample; cumulative: average since t_start"
        ds.attrs.update(samples=self.samples, t_start_s=self.t_start, t_end_s=self.t_end)
        return ds


def blocks_dataset(blocks, fields=None) -> xr.Dataset:
    """The averages of consecutive blocks (each a ``ProfileAccumulator``) on a dimension ``block``, each with its
    ``t_start``, ``t_end`` and ``samples``; ``fields``: the variables kept (default all)."""
    parts = [b.average.to_dataset() for b in blocks]
    if fields is not None:
        parts = [ds[[name for name in fields if name in ds]] for ds in parts]
    ds = xr.concat(parts, dim="block", combine_attrs="drop")
    return ds.assign_coords(t_start=("block", [b.t_start for b in blocks]),
                            t_end=("block", [b.t_end for b in blocks]),
                            samples=("block", [b.samples for b in blocks]))


def _ro(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a).view()
    a.setflags(write=False)
    return a
