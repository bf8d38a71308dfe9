"""The GPU engine against the CPU engine from one start: their largest differences after the same steps.

    NUMBA_ENABLE_CUDASIM=1 python -m chuteflow.gpu.agreement walton 300     # without a GPU: the CUDA simulator
    python -m chuteflow.gpu.agreement linear-rolling-walls 300              # on a GPU

Prints one JSON object: for each array (positions, velocities, angular velocities, orientations, forces,
torques, energies, pair and wall histories, pair and wall forces) the largest absolute difference and the
largest magnitude, and the number of touching pairs and wall contacts (so a check cannot pass on a bed with
nothing to compare).  Used by ``tests/gpu/test_engine.py`` and ``benchmarks/gpu.py``.

The beds (:func:`bed`) are small and start in collision: spheres on a lattice a few per cent of a diameter
apart, moving at random at ~sqrt(g d) over a frozen base or the flat plane, so pairs, the plane, frozen
spheres, the side walls and the rolling springs all load and unload within a few contact times.
"""

from __future__ import annotations

import json
import sys

import numpy as np

from ..config import Config
from ..simulation import Simulation

D = 1e-3
#: the model cases: contact laws and boundaries
CASES = {
    "walton": {"base": {"kind": "frozen"}},
    "linear-rolling-walls": {"contact": {"normal": "linear", "tangential": "linear-history", "rolling": "sds",
                                         "rolling_friction": 0.1},
                             "walls": {"kind": "flat", "friction": 0.3}, "base": {"kind": "frozen"}},
    "hertz-mindlin": {"contact": {"normal": "hertz", "tangential": "mindlin", "youngs_modulus": 1e7,
                                  "poisson": 0.3}},
}


def bed(case: str, engine: str, n_side: int = 3, layers: int = 2, seed: int = 0, angle: float = 25.0,
        skin: float = 0.1, friction: float | None = None) -> Simulation:
    """``n_side`` x ``n_side`` x ``layers`` spheres 1.005 d apart in a 3.2 d cell (spread across it, 0.005 d
    from each side wall, with walls), 0.005 d above the base, at random velocities: contacts within ~50 steps.
    ``skin``: the Verlet skin in d; ``friction``: the spheres' and the base's, else the case's."""
    data = {"chute": {"length": 3.2 * D, "width": 3.2 * D, "angle": angle}, "run": {"engine": engine},
            "particles": {"per_area": 1.0}, "neighbors": {"skin": skin * D}}
    for section, fields in CASES[case].items():
        data.setdefault(section, {}).update(fields)
    if friction is not None:
        data.setdefault("contact", {})["friction"] = friction
        data.setdefault("base", {})["friction"] = friction
    cfg = Config.from_dict(data)
    p = cfg.resolved()
    rng = np.random.default_rng(seed)
    g = np.arange(n_side) * 1.005 * D + 0.55 * D
    gy = np.linspace(0.505 * D, p.width - 0.505 * D, n_side) if cfg.walls.kind != "none" else g  # at the walls
    floor = p.base_diameter if cfg.base.kind == "frozen" else 0.0
    z = floor + 0.505 * D + np.arange(layers) * 1.005 * D
    pos = np.array([(x, y, zz) for zz in z for y in gy for x in g])
    vel = rng.normal(0.0, np.sqrt(9.81 * D), pos.shape)
    omg = rng.normal(0.0, 30.0, pos.shape)
    frozen = np.zeros(len(pos), dtype=bool)
    if cfg.base.kind == "frozen":  # a square frozen layer under the lattice, sphere for sphere
        base = np.array([(x, y, 0.5 * p.base_diameter) for y in gy for x in g])
        pos = np.concatenate([base, pos])
        vel = np.concatenate([np.zeros_like(base), vel])
        omg = np.concatenate([np.zeros_like(base), omg])
        frozen = np.concatenate([np.ones(len(base), dtype=bool), frozen])
    radii = np.where(frozen, 0.5 * p.base_diameter, 0.5 * D)
    return Simulation.from_arrays(cfg, pos, vel, omg, frozen=frozen, radii=radii)


#: the state arrays :func:`differences` compares: the spheres' (attributes of a Simulation), then the contact
#: tables' (pair and wall histories and forces)
SPHERE_ARRAYS = ("pos", "vel", "omg", "quat", "force", "torque", "energy")
ARRAYS = SPHERE_ARRAYS + ("history", "pair_force", "wall_hist", "wall_force")


def differences(a: Simulation, b: Simulation) -> dict:
    """Largest |a - b| and largest |a| of every state array (:data:`ARRAYS`) of two runs of one bed."""
    out = {}
    arrays = {name: (getattr(a, name), getattr(b, name)) for name in SPHERE_ARRAYS}
    arrays.update(history=(a.pairs.history, b.pairs.history), pair_force=(a.pairs.pair_force, b.pairs.pair_force),
                  wall_hist=(a.walls.hist, b.walls.hist), wall_force=(a.walls.force, b.walls.force))
    for name, (x, y) in arrays.items():
        same = x.shape == y.shape
        out[name] = {"diff": float(np.abs(x - y).max()) if same and x.size else (0.0 if same else None),
                     "scale": float(np.abs(x).max()) if x.size else 0.0}
    out["touching_pairs"] = int(np.count_nonzero(np.any(a.pairs.pair_force != 0.0, axis=1)))
    out["wall_contacts"] = np.count_nonzero(np.any(a.walls.force != 0.0, axis=2), axis=1).tolist()  # per wall
    return out


def compare(case: str, steps: int, chunk: int | None = None) -> dict:
    """Both engines ``steps`` steps from the same start (in chunks of ``chunk``, default one), and the
    differences; also the most pairs in contact and wall contacts seen at any chunk's end."""
    a, b = bed(case, "cpu"), bed(case, "gpu")
    most_pairs, most_walls = 0, [0] * a.walls.count
    left = steps
    while left > 0:
        k = min(left, chunk or steps)
        a.run(steps=k)
        b.run(steps=k)
        d = differences(a, b)
        most_pairs = max(most_pairs, d["touching_pairs"])
        most_walls = [max(m, c) for m, c in zip(most_walls, d["wall_contacts"], strict=True)]
        left -= k
    d.update(case=case, steps=steps, spheres=int(a.pos.shape[0]), rebuilds=[a.rebuilds, b.rebuilds],
             most_touching_pairs=most_pairs, most_wall_contacts=most_walls, device=b._gpu.device)
    return d


#: the ensemble check's systems: (n_side, layers, seed, angle, skin / d, friction, steps); different sizes,
#: starts, angles, skins (the thin ones rebuild within the run), materials (each system's parameter rows must be
#: its own: a wrong offset into another system's would show) and step counts
SYSTEMS = ((3, 2, 0, 25.0, 0.01, 0.4, 50), (2, 2, 1, 20.0, 0.1, 0.15, 40), (3, 1, 2, 30.0, 0.005, 0.8, 30))


def ensemble(case: str, threads: bool = False, tight: bool = False) -> dict:
    """The :data:`SYSTEMS` beds of one case, each stepped alone by the GPU engine and all together as one
    ensemble (``threads``: through a :class:`chuteflow.gpu.ensemble.Coordinator`, each system's run in its own
    thread, in chunks; ``tight``: every rebuild repacks the whole ensemble, the fallback path); the largest
    difference of every state array between the two (0.0: the same bits), the rebuilds of each and the
    ensemble's repacks."""
    import threading

    from . import ensemble as ens

    if tight:
        ens.SEGMENTS = False
    alone = [bed(case, "gpu", *spec[:-1]) for spec in SYSTEMS]
    together = [bed(case, "gpu", *spec[:-1]) for spec in SYSTEMS]
    Coordinator, Ensemble, member_of = ens.Coordinator, ens.Ensemble, ens.member_of
    for sim, spec in zip(alone, SYSTEMS, strict=True):
        sim.run(steps=spec[-1])
    repacks = ens.REPACKS[0]  # the ensemble's own from here (the systems alone repacked too)
    if threads:
        coordinator = Coordinator()

        def body(sim, steps):
            member_of(coordinator)
            try:
                sim.run(steps=steps, interval=7)
            finally:
                coordinator.leave()

        workers = []
        for sim, spec in zip(together, SYSTEMS, strict=True):
            coordinator.join()
            workers.append(threading.Thread(target=body, args=(sim, spec[-1])))
        for w in workers:
            w.start()
        for w in workers:
            w.join()
        coordinator.close()
        batches = coordinator.batches
    else:
        Ensemble(together).advance([spec[-1] for spec in SYSTEMS])
        batches = 1
    worst = {}
    for a, b in zip(alone, together, strict=True):
        for name, v in differences(a, b).items():
            if isinstance(v, dict):
                worst[name] = max(worst.get(name, 0.0), v["diff"] if v["diff"] is not None else float("inf"))
    return {"case": case, "threads": threads, "largest_difference": worst, "batches": batches,
            "rebuilds": [[a.rebuilds, b.rebuilds] for a, b in zip(alone, together, strict=True)],
            "steps": [[a.step, b.step] for a, b in zip(alone, together, strict=True)],
            "touching_pairs": [differences(a, a)["touching_pairs"] for a in alone], "repacks": ens.REPACKS[0] - repacks}


def rebuild_check(case: str, steps: int = 60, skin: float = 0.01) -> dict:
    """One bed with a thin skin (rebuilds every few steps), stepped by the GPU engine with its neighbour list
    rebuilt on the device and on the host (``ensemble.DEVICE_REBUILD``), in chunks of 10: the largest
    difference of every state array (0.0: the same bits), whether the contact tables hold the same pairs with
    the same histories, and the rebuilds of each (the bed is too small for the host's re-ordering)."""
    from . import ensemble as ens
    from . import rebuild as reb

    runs = {}
    for where in ("device", "host"):
        ens.DEVICE_REBUILD = where == "device"
        sim = bed(case, "gpu", skin=skin)
        before = reb.REBUILDS[0]
        sim.run(steps=steps, interval=10)
        runs[where] = (sim, reb.REBUILDS[0] - before)
    a, b = runs["device"][0], runs["host"][0]
    diff = {name: v["diff"] for name, v in differences(a, b).items() if isinstance(v, dict)}

    def pairs(sim):
        t = sim.pairs
        order = np.lexsort((t.pair_j, t.pair_i))
        return t.pair_i[order], t.pair_j[order], t.history[order], t.touch[order], t.pair_force[order]

    same_table = all(np.array_equal(x, y) for x, y in zip(pairs(a), pairs(b), strict=True))
    # the wrap into the cell, on positions a run this short never moves across it
    from numba import cuda

    from ..neighbors import wrap_positions

    rng = np.random.default_rng(1)
    lx, ly = 3.2 * D, 3.2 * D
    pos = rng.uniform(-1.5, 2.5, (64, 3)) * lx
    pos[:3, 0] = (-lx, lx, 2 * lx)  # on the seams
    image = rng.integers(-3, 3, (64, 2))
    want_pos, want_image = pos.copy(), image.copy()
    wrap_positions(want_pos, want_image, lx, ly)
    dp, di = cuda.to_device(pos), cuda.to_device(image)
    reb._wrap[1, 64](64, dp, di, lx, ly)
    wrap_same = bool(np.array_equal(dp.copy_to_host(), want_pos) and np.array_equal(di.copy_to_host(), want_image))
    return {"wrap_same": wrap_same, "case": case, "largest_difference": diff, "same_table": bool(same_table),
            "same_rows": bool(np.array_equal(a.pairs.row_start, b.pairs.row_start)),
            "rebuilds": [a.rebuilds, b.rebuilds], "device_rebuilds": [runs["device"][1], runs["host"][1]],
            "pairs": int(a.pairs.size), "image_shifts": int(np.abs(a.image).sum()),
            "same_image": bool(np.array_equal(a.image, b.image))}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "rebuild":  # python -m chuteflow.gpu.agreement rebuild CASE
        print(json.dumps(rebuild_check(argv[1] if len(argv) > 1 else "walton")))
        return 0
    if argv and argv[0] == "ensemble":  # python -m chuteflow.gpu.agreement ensemble CASE [threads]
        print(json.dumps(ensemble(argv[1] if len(argv) > 1 else "walton", threads="threads" in argv[2:],
                                  tight="tight" in argv[2:])))
        return 0
    case = argv[0] if argv else "walton"
    steps = int(argv[1]) if len(argv) > 1 else 300
    chunk = int(argv[2]) if len(argv) > 2 else 25
    print(json.dumps(compare(case, steps, chunk)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
