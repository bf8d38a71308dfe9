"""Dense chute beds for the benchmarks, built fast: settle one small periodic tile, then tile it.

All beds are in reduced units (d = 1, m = 1, g = 1) with the parameters of LAMMPS's chute benchmark
(``bench/in.chute``; Silbert et al. 2001): kn = 2e5, kt = 2/7 kn, gamma_n = 50, gamma_t = 25, mu = 0.5 (pairs
and base), dt = 1e-4, skin = 0.1, 26 degrees.  The ``walton`` model uses K1 = kn, the restitution of the linear
model's dashpot (e = 0.88), K0 = kt and the same mu and dt, so both models run the same bed at the same dt.

Building a settled 10^5 or 10^6 bed from chuteflow's random initial state would take hours (the bed falls
tens of diameters).  Instead one periodic tile (default 10 d x 5 d) is filled with a jittered lattice just
above the base, settled and run down the slope for a few time units (``develop``), and cached in
``benchmarks/.cache``; a bed of any size is a grid of copies of the tile.  The copies are exact periodic
images, so the tiled state is as settled as the tile (same overlaps, same contacts across the tile edges as
across the tile's own seams); round-off makes the copies drift apart within a few hundred steps.

``Simulation.from_arrays`` refuses a start with overlapping spheres (a settled bed has tiny overlaps), so the
benchmarks start from such states through :class:`BenchSimulation`, which skips those checks and nothing else.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np

from chuteflow import Config, Simulation
from chuteflow import initial as cf_initial

CACHE = Path(__file__).resolve().parent / ".cache"

KN = 2.0e5
GAMMA_N = 50.0
MU = 0.5
DT = 1.0e-4
SKIN = 0.1
ANGLE = 26.0
MODELS = {"linear": ("linear", "linear-history"), "walton": ("walton-braun", "walton"), "hertz": ("hertz", "mindlin")}
#: Hertz-Mindlin on the same bed: the modulus for which k_h = 4/3 E* equals kn (nu = 0.3), the linear model's
#: restitution (tsuji dashpot), x_t = 0.5; dt = 1e-4 is t_c/150 of an impact at 10 sqrt(g d)
HERTZ_POISSON = 0.3
HERTZ_YOUNG = KN * 0.75 * 2.0 * (1.0 - HERTZ_POISSON**2)


def linear_restitution(kn: float = KN, gamma_n: float = GAMMA_N, m_eff: float = 0.5) -> float:
    """Restitution of the linear spring-dashpot m* x'' + m* gamma_n x' + kn x = 0."""
    w = math.sqrt(kn / m_eff - 0.25 * gamma_n**2)
    return math.exp(-0.5 * gamma_n * math.pi / w)


def config(lx: float, ly: float, count: int, *, model: str = "linear", base: str = "frozen", angle: float = ANGLE,
           dt: float = DT, threads: int | None = None, seed: int = 0, skin: float = SKIN,
           orientations: bool = True) -> Config:
    """The benchmark chute: reduced units, in.chute parameters, ``count`` mobile spheres on lx x ly."""
    normal, tangential = MODELS[model]
    contact = dict(normal=normal, tangential=tangential, k_load=KN, k_tangential=KN * 2.0 / 7.0, friction=MU)
    if model == "hertz":
        contact = dict(normal=normal, tangential=tangential, youngs_modulus=HERTZ_YOUNG, poisson=HERTZ_POISSON,
                       friction=MU, restitution=round(linear_restitution(), 4), damping_tangential=0.5)
    elif model == "linear":
        contact.update(damping_normal=GAMMA_N, damping_tangential=0.5 * GAMMA_N)
    else:
        contact.update(restitution=round(linear_restitution(), 4))
    data = dict(
        particles=dict(diameter=1.0, mass=1.0, per_area=count / (lx * ly)),
        contact=contact,
        base=dict(kind=base, friction=MU),
        chute=dict(angle=angle, length=lx, width=ly, gravity=1.0),
        init=dict(seed=seed),
        run=dict(dt=dt, threads=threads, orientations=orientations),
        neighbors=dict(skin=skin),
    )
    return Config.from_dict(data)


class BenchSimulation(Simulation):
    """A :class:`chuteflow.Simulation` that starts from a settled bed, overlaps and all.

    ``Simulation.from_arrays`` refuses overlapping spheres and spheres below z = r (a settled bed has small
    overlaps, and a sphere that found a hole in the frozen layer rests on the plane with a small overlap), so
    this class builds the simulation the way ``from_arrays`` does after its checks.
    """

    def _check_overlaps(self) -> None:
        return None

    @classmethod
    def from_bed(cls, config: Config, bed: dict) -> BenchSimulation:
        frozen = np.asarray(bed["frozen"], dtype=np.bool_).copy()
        vel = np.array(bed["vel"], dtype=float, copy=True)
        omg = np.array(bed["omg"], dtype=float, copy=True)
        vel[frozen] = 0.0
        omg[frozen] = 0.0
        arrays = dict(pos=np.array(bed["pos"], dtype=float, copy=True), vel=vel, omg=omg, frozen=frozen)
        return cls(config, _arrays=arrays)


def start(cfg: Config, bed: dict) -> BenchSimulation:
    """A simulation of ``cfg`` from a bed dict (pos, vel, omg, frozen), history-free, like a fresh run."""
    return BenchSimulation.from_bed(cfg, bed)


def _lattice_fill(n: int, lx: float, ly: float, z0: float, rng: np.random.Generator, gap: float = 0.04) -> np.ndarray:
    """n centres on a jittered simple-cubic lattice (spacing >= 1 + gap) from height z0 up; no overlaps."""
    nx = max(1, int(lx / (1.0 + gap)))
    ny = max(1, int(ly / (1.0 + gap)))
    ax, ay, az = lx / nx, ly / ny, 1.0 + gap
    nz = math.ceil(n / (nx * ny))
    sites = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), -1).reshape(-1, 3)
    sites = sites[np.lexsort((sites[:, 0], sites[:, 1], sites[:, 2]))][:n]  # fill from the bottom up
    jit = 0.5 * (np.array([ax, ay, az]) - 1.0) * 0.98
    pos = (sites + 0.5) * np.array([ax, ay, az]) + rng.uniform(-1.0, 1.0, (n, 3)) * jit
    pos[:, 2] += z0 - 0.5 * az
    return pos


def tile_key(lx: float, ly: float, per_area: float, base: str, develop: float, seed: int) -> str:
    text = json.dumps(dict(v=2, lx=lx, ly=ly, per_area=per_area, base=base, develop=develop, seed=seed,
                           kn=KN, gn=GAMMA_N, mu=MU, angle=ANGLE), sort_keys=True)
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def developed_tile(lx: float = 10.0, ly: float = 5.0, per_area: float = 20.0, *, base: str = "frozen",
                   develop: float = 4.0, seed: int = 0, threads: int | None = None, log=print) -> dict:
    """A settled, flowing periodic tile (cached): dict of pos, vel, omg (synchronous), frozen, lx, ly, time.

    The mobile spheres start at rest on a jittered lattice (solids fraction ~0.45) just above the base;
    the bed settles and starts to flow for ``develop`` time units (sqrt(d/g)) at 26 degrees, with dt = 4e-4
    (t_c/12, inside chuteflow's t_c/10 bound: settling needs no accuracy), then 1 time unit at dt = 1e-4.
    """
    key = tile_key(lx, ly, per_area, base, develop, seed)
    path = CACHE / f"tile-{key}.npz"
    if path.exists():
        z = np.load(path)
        return {k: z[k] for k in z.files}
    rng = np.random.default_rng(seed)
    count = int(round(per_area * lx * ly))
    if base == "frozen":
        frozen_pos = cf_initial.frozen_base(1.0, lx, ly, "random", rng)
        z0 = 1.5 + 0.03  # base spheres reach z = 1; a centre at z >= 1.5 cannot touch one
    else:
        frozen_pos = np.zeros((0, 3))
        z0 = 0.5 + 0.03
    mobile = _lattice_fill(count, lx, ly, z0, rng)
    pos = np.concatenate([frozen_pos, mobile])
    frozen = np.zeros(pos.shape[0], dtype=np.bool_)
    frozen[: frozen_pos.shape[0]] = True
    vel = np.zeros_like(pos)
    vel[~frozen] = rng.normal(0.0, 0.01, (count, 3))
    omg = np.zeros_like(pos)
    log(f"  building tile {key}: {count} mobile + {frozen_pos.shape[0]} frozen spheres on {lx:g} x {ly:g} d, "
        f"settling {develop:g} + 1 time units ...")
    cfg = config(lx, ly, count, base=base, dt=4e-4, threads=threads, seed=seed)
    sim = start(cfg, dict(pos=pos, vel=vel, omg=omg, frozen=frozen))
    sim.run(steps=int(round(develop / 4e-4)))
    st = sim.state
    cfg = config(lx, ly, count, base=base, dt=DT, threads=threads, seed=seed)
    sim = start(cfg, dict(pos=st.positions, vel=st.velocities, omg=st.angular_velocities, frozen=st.frozen))
    sim.run(steps=int(round(1.0 / DT)))
    st = sim.state
    out = dict(pos=st.positions, vel=st.velocities, omg=st.angular_velocities, frozen=st.frozen,
               lx=np.float64(lx), ly=np.float64(ly), time=np.float64(develop + 1.0))
    CACHE.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    np.savez(tmp, **out)
    tmp.replace(path)
    log(f"  tile {key}: mean velocity {float(st.velocities[~st.frozen, 0].mean()):.3g} sqrt(gd), "
        f"top z {float(st.positions[:, 2].max()):.3g} d, {sim.contact_count()} contacts")
    return out


def tile(unit: dict, tx: int, ty: int, order: str = "random", seed: int = 0) -> dict:
    """A tx x ty grid of copies of ``unit``; ``order``: 'random' (like chuteflow's random initial state),
    'tiled' (copy after copy) or 'sorted' (by cell of ~1 d: spatial locality)."""
    lx, ly = float(unit["lx"]), float(unit["ly"])
    shifts = np.array([(i * lx, j * ly, 0.0) for j in range(ty) for i in range(tx)])
    n = unit["pos"].shape[0]
    pos = (unit["pos"][None, :, :] + shifts[:, None, :]).reshape(-1, 3)
    vel = np.tile(unit["vel"], (len(shifts), 1))
    omg = np.tile(unit["omg"], (len(shifts), 1))
    frozen = np.tile(unit["frozen"], len(shifts))
    # frozen spheres first, as in chuteflow's own initial state
    idx = np.concatenate([np.nonzero(frozen)[0], np.nonzero(~frozen)[0]])
    if order == "random":
        rng = np.random.default_rng(seed)
        nf = int(frozen.sum())
        idx = np.concatenate([rng.permutation(idx[:nf]), rng.permutation(idx[nf:])])
    elif order == "sorted":
        c = np.floor(pos[idx]).astype(np.int64)
        nf = int(frozen.sum())
        keys = (c[:, 2] * 100003 + c[:, 1]) * 100003 + c[:, 0]
        idx = np.concatenate([idx[:nf][np.argsort(keys[:nf], kind="stable")],
                              idx[nf:][np.argsort(keys[nf:], kind="stable")]])
    elif order != "tiled":
        raise ValueError(f"order {order!r}: use random, tiled or sorted")
    del n
    return dict(pos=pos[idx], vel=vel[idx], omg=omg[idx], frozen=frozen[idx], lx=tx * lx, ly=ty * ly)


def grid_for(n_target: int, unit: dict) -> tuple[int, int]:
    """Tile counts (tx, ty) for about n_target spheres: the nearest count whose cell has an aspect ratio <= 2
    (searching within 5% of n_target), then the squarest."""
    per = unit["pos"].shape[0]
    k0 = max(1, int(round(n_target / per)))
    lx, ly = float(unit["lx"]), float(unit["ly"])
    best = None
    for k in range(max(1, int(k0 * 0.95)), int(k0 * 1.05) + 2):
        for tx in range(1, k + 1):
            if k % tx:
                continue
            ty = k // tx
            aspect = max(tx * lx, ty * ly) / min(tx * lx, ty * ly)
            key = (aspect > 2.0 + 1e-9, abs(k - k0), aspect)
            if best is None or key < best[0]:
                best = (key, tx, ty)
    return best[1], best[2]


def bed_config(bed: dict, *, model: str = "linear", threads: int | None = None, base: str = "frozen",
               skin: float = SKIN, orientations: bool = True) -> Config:
    count = int((~bed["frozen"]).sum())
    return config(float(bed["lx"]), float(bed["ly"]), count, model=model, threads=threads, base=base, skin=skin,
                  orientations=orientations)
