"""HDF5 checkpoints: the full state of a run, written atomically, from which a run continues bit-identically.

A checkpoint holds every particle array (positions, half-step velocities, forces of the current step, ...),
the whole contact table (pairs and their history, the base-contact history), the Verlet-list reference
positions, the step, the random-generator state, the config as run, and any observer state the runner adds
under ``/observers``.  It is written to ``NAME.tmp`` and renamed, so a crash leaves the previous one intact.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np

from ..config import Config
from ..errors import ChuteflowError
from ..simulation import Simulation

FORMAT = "chuteflow-checkpoint"
VERSION = 1

PARTICLE_ARRAYS = ("pos", "vel", "omg", "quat", "force", "torque", "radius", "mass", "inertia", "frozen", "ids",
                   "image", "energy", "base_hist", "x_ref", "drift", "since")
PAIR_ARRAYS = ("pair_i", "pair_j", "history", "pair_force", "block_start")


def save(sim: Simulation, path: str | Path, observers: dict[str, np.ndarray] | None = None,
         meta: dict | None = None) -> Path:
    """Write ``sim`` (and ``observers``: name -> array, ``meta``: JSON-able dict) to ``path`` atomically."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with h5py.File(tmp, "w") as f:
        f.attrs["format"] = FORMAT
        f.attrs["version"] = VERSION
        f.attrs["config"] = json.dumps(sim.config.model_dump(mode="json"))
        f.attrs["step"] = sim.step
        f.attrs["rebuilds"] = sim.rebuilds
        f.attrs["wall_time"] = sim.wall_time
        f.attrs["dt"] = sim.dt
        f.attrs["rng"] = json.dumps(sim.rng.bit_generator.state)
        f.attrs["meta"] = json.dumps(meta or {})
        g = f.create_group("particles")
        for name in PARTICLE_ARRAYS:
            g.create_dataset(name, data=getattr(sim, name))
        c = f.create_group("contacts")
        for name in PAIR_ARRAYS:
            c.create_dataset(name, data=getattr(sim.pairs, name))
        o = f.create_group("observers")
        for name, value in (observers or {}).items():
            o.create_dataset(name, data=np.asarray(value))
        f.flush()
    os.replace(tmp, path)
    return path


def load(path: str | Path, overrides: list[str] | None = None) -> tuple[Simulation, dict[str, np.ndarray], dict]:
    """Read a checkpoint; returns (simulation, observer arrays, meta).

    ``overrides`` (``section.key=value``) may change run-control fields such as ``run.duration``; fields
    that change the physics of the saved state are refused.
    """
    path = Path(path)
    if not path.is_file():
        raise ChuteflowError(f"checkpoint {str(path)!r} does not exist")
    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("format") != FORMAT:
                raise ChuteflowError(f"checkpoint {str(path)!r} is not a chuteflow checkpoint")
            config = Config.from_dict(json.loads(f.attrs["config"]))
            if overrides:
                new = config.with_overrides(overrides)
                _check_compatible(config, new)
                config = new
            particles = {name: f["particles"][name][()] for name in PARTICLE_ARRAYS}
            contacts = {name: f["contacts"][name][()] for name in PAIR_ARRAYS if name in f["contacts"]}
            observers = {name: f["observers"][name][()] for name in f["observers"]}
            state = dict(step=int(f.attrs["step"]), rebuilds=int(f.attrs["rebuilds"]),
                         wall_time=float(f.attrs["wall_time"]), dt=float(f.attrs["dt"]),
                         rng=json.loads(f.attrs["rng"]))
            meta = json.loads(f.attrs["meta"])
    except ChuteflowError:
        raise
    except (OSError, KeyError, ValueError, json.JSONDecodeError) as exc:
        raise ChuteflowError(f"checkpoint {str(path)!r} is unreadable or corrupt ({type(exc).__name__}: {exc})") \
            from None
    sim = Simulation.restore(config, particles, contacts, state)
    return sim, observers, meta


_RUN_CONTROL = {"run.duration", "run.steps", "run.threads", "run.averaging"}


def _check_compatible(old: Config, new: Config) -> None:
    a, b = old.model_dump(), new.model_dump()
    for section in a:
        for key in a[section]:
            if a[section][key] != b[section][key] and f"{section}.{key}" not in _RUN_CONTROL \
                    and section != "output":
                raise ChuteflowError(
                    f"{section}.{key} = {b[section][key]!r}: cannot be changed on resume (the saved state was "
                    f"made with {a[section][key]!r}); only run.duration, run.steps, run.averaging, run.threads "
                    "and [output] may change")
