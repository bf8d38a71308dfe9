"""The sweep file: its cases (base config x grid x cases x seeds), each keyed by a hash of its config."""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import os
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..config import Config
from ..errors import ChuteflowError


def flatten(data: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": 1}, "c.d": 2}`` -> ``{"a.b": 1, "c.d": 2}``."""
    out: dict[str, Any] = {}
    for k, v in data.items():
        key = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, dict):
            out.update(flatten(v, key))
        else:
            out[key] = v
    return out


#: config fields added after case keys were first issued: left out of the hash while at their defaults, so that
#: a sweep begun before they existed keeps its keys (and resumes) under a newer chuteflow
LATER_FIELDS = {"output": {"dump_columns": [], "contact_dump": False}, "run": {"engine": "cpu", "min_duration": None},
                "chute": {"tilt_rate": None, "tilt_step": None, "tilt_every": None, "tilt_to": None},
                "base": {"coverage": 1.0, "rolling_friction": None},
                "neighbors": {"adaptive": False, "skin_min": None},
                "contact": {"rolling": "none", "k_rolling": None, "damping_rolling": None, "rolling_friction": None},
                "particles": {"density": None, "distribution": "monodisperse", "spread": 0.0, "sizes": [],
                              "fractions": [], "by": "number", "materials": []}}
#: whole sections added later, left out of the hash while empty
LATER_SECTIONS = {"materials": {}, "mixed": []}


def case_hash(cfg: Config) -> str:
    """Short hash (12 hex digits) of the effective config (fields of :data:`LATER_FIELDS` that hold their
    defaults left out)."""
    dump = cfg.model_dump(mode="json")
    # base.friction defaults to contact.friction (it had a default of its own, 0.4): hashed as the value it
    # takes, so the keys of cases that set it, or ran at mu = 0.4 with it unset, are those issued before
    if dump["base"].get("friction") is None:
        dump["base"]["friction"] = dump["contact"]["friction"]
    for section, fields in LATER_FIELDS.items():
        for name, default in fields.items():
            if dump[section].get(name) == default:
                del dump[section][name]
    for section, empty in LATER_SECTIONS.items():
        if dump.get(section) == empty:
            del dump[section]
    text = json.dumps(dump, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def _load_toml(path: Path, what: str) -> dict[str, Any]:
    """A TOML file's tables, or one clear line naming ``what`` and the file."""
    if not path.is_file():
        raise ChuteflowError(f"{what} {str(path)!r} does not exist (or is not a file)")
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise ChuteflowError(f"{what} {str(path)!r} is not UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise ChuteflowError(f"{what} {str(path)!r} is not valid TOML: {exc}") from None


@dataclass
class Case:
    """One case: its overrides of the base, the validated config (None if invalid) and its error."""

    overrides: dict[str, Any]
    label: str = ""
    config: Config | None = None
    error: str | None = None
    key: str = ""

    @property
    def ok(self) -> bool:
        return self.config is not None


def make_case(base: dict[str, Any], overrides: dict[str, Any], label: str = "") -> Case:
    """Apply ``section.key`` overrides to a nested base dict and validate; an error is kept, not raised."""
    data = copy.deepcopy(base)
    case = Case(dict(overrides), label)
    try:
        for key, value in overrides.items():
            parts = key.split(".")
            if len(parts) != 2 or not all(parts):
                raise ChuteflowError(f"{key!r}: expected section.key, e.g. contact.friction")
            section = data.setdefault(parts[0], {})
            if not isinstance(section, dict):
                raise ChuteflowError(f"{key!r}: {parts[0]!r} is not a section")
            section[parts[1]] = value
        cfg = Config.from_dict(data)
        cfg.resolved()
        case.config = cfg
        case.key = case_hash(cfg)
    except ChuteflowError as exc:
        case.error = str(exc)
        text = json.dumps({"invalid": data}, sort_keys=True, default=str)
        case.key = "invalid-" + hashlib.sha256(text.encode()).hexdigest()[:8]
    return case


@dataclass
class SweepSpec:
    """A base config (nested dict), a grid (``section.key`` -> values), a list of cases and seeds."""

    base: dict[str, Any] = field(default_factory=dict)
    grid: dict[str, list] = field(default_factory=dict)
    cases: list[dict[str, Any]] = field(default_factory=list)
    seeds: list[int] | None = None
    name: str = "sweep"

    @classmethod
    def from_toml(cls, path: str | os.PathLike) -> SweepSpec:
        """Read a sweep file (see the module docstring)."""
        p = Path(path)
        data = _load_toml(p, "sweep file")
        data.setdefault("name", p.stem)
        return cls.from_dict(data, root=p.parent)

    @classmethod
    def from_dict(cls, data: dict[str, Any], root: Path | None = None) -> SweepSpec:
        """Validate the structure of a parsed sweep file (``base`` may be a path relative to ``root``)."""
        unknown = set(data) - {"name", "base", "grid", "cases", "seeds"}
        if unknown:
            raise ChuteflowError(f"sweep: unknown key(s) {', '.join(sorted(unknown))} "
                                 "(allowed: name, base, grid, cases, seeds)")
        base = data.get("base", {})
        if isinstance(base, str):
            bp = Path(base) if root is None or Path(base).is_absolute() else Path(root) / base
            base = _load_toml(bp, f"sweep base = {base!r}: config file")
        if not isinstance(base, dict):
            raise ChuteflowError("sweep base: give a config file name or tables of config sections")
        try:
            Config.from_dict(base).resolved()
        except ChuteflowError as exc:
            raise ChuteflowError(f"sweep base: {exc}") from None
        grid = data.get("grid", {})
        if not isinstance(grid, dict):
            raise ChuteflowError("sweep [grid]: expected a table of section.key = [values]")
        grid = flatten(grid)
        for k, v in grid.items():
            if not isinstance(v, list) or not v:
                raise ChuteflowError(f"sweep grid {k!r}: expected a non-empty list of values")
        cases = data.get("cases", [])
        if not isinstance(cases, list) or not all(isinstance(c, dict) for c in cases):
            raise ChuteflowError("sweep [[cases]]: expected an array of tables of section.key = value")
        cases = [flatten(c) for c in cases]
        for c in cases:
            clash = set(c) & set(grid)
            if clash:
                raise ChuteflowError(f"sweep: {', '.join(sorted(clash))} is set both in [grid] and in [[cases]]")
        seeds = data.get("seeds")
        if seeds is not None and (not isinstance(seeds, list) or not seeds
                                  or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0
                                             for s in seeds)):
            raise ChuteflowError(f"sweep seeds = {seeds!r}: expected a list of integers >= 0")
        name = str(data.get("name", "sweep"))
        if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9._-]{0,99}", name) or ".." in name:
            raise ChuteflowError(f"sweep name = {name!r}: must be a plain folder name (letters, digits, '.', "
                                 "'_', '-'; no '/', '..' or leading '.'), since the default output is out/<name>")
        return cls(base=base, grid=grid, cases=cases, seeds=seeds, name=name)

    @property
    def parameters(self) -> list[str]:
        """The swept ``section.key`` names, in order (``init.seed`` last when there are seeds)."""
        keys = list(self.grid)
        for c in self.cases:
            keys += [k for k in c if k != "label" and k not in keys]
        if self.seeds is not None and "init.seed" not in keys:
            keys.append("init.seed")
        return keys

    def expand(self) -> list[Case]:
        """Every case: each [[cases]] entry x each grid point x each seed; equal configs only once."""
        names = list(self.grid)
        points = [dict(zip(names, combo, strict=True)) for combo in itertools.product(*self.grid.values())]
        out: list[Case] = []
        seen: set[str] = set()
        for entry in self.cases or [{}]:
            label = str(entry.get("label", ""))
            over = {k: v for k, v in entry.items() if k != "label"}
            for point in points:
                for seed in self.seeds if self.seeds is not None else [None]:
                    o = {**point, **over}
                    if seed is not None:
                        o["init.seed"] = seed
                    case = make_case(self.base, o, label)
                    if case.key not in seen:
                        seen.add(case.key)
                        out.append(case)
        return out
