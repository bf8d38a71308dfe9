"""The configuration resolved: the derived SI parameters of a run (:class:`Resolved`: species, materials and
their mixing, contact duration, time step, cell, particle count), from a validated
:class:`~chuteflow.config.schema.Config`.  Nothing below the config resolves again: it is handed ``Resolved``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..contact.registry import NORMAL, TANGENTIAL, Law, no_damping
from ..errors import ConfigError
from ..sizes import extremes, masses
from .constants import DT_FRACTION, DT_SAFE_FRACTION
from .files import _not_finite

if TYPE_CHECKING:  # types only: the schema imports this module, never the other way
    from .schema import Base, Config, Contact, Output, Particles


def _parse_stiffness(value: float | str, field: str, mass: float, diameter: float, gravity: float) -> float:
    """Return a stiffness in N/m from a number (N/m) or a string ``"<K*> K*"`` (K* = K d/(m g))."""
    if isinstance(value, str):
        text = value.strip()
        if not text.endswith("K*"):
            raise ConfigError(field, value, "give a number in N/m or a reduced stiffness like '6840 K*'")
        try:
            k_star = float(text[:-2])
        except ValueError:
            raise ConfigError(field, value, "give a number in N/m or a reduced stiffness like '6840 K*'") from None
        k = k_star * mass * gravity / diameter
    else:
        k = float(value)
    if not math.isfinite(k):
        raise ConfigError(field, value, f"{_not_finite(k)}; give a finite stiffness > 0 (N/m, or a reduced one like "
                          "'6840 K*')")
    if not k > 0:
        raise ConfigError(field, value, "must be a finite stiffness > 0")
    return k




# ---- derived parameters ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Species:
    """Parameters of one kind of contact (sphere-sphere or sphere-base), in SI units."""

    k_load: float
    k_unload: float
    k_tangential: float
    friction: float
    gamma: float
    damping_normal: float
    damping_tangential: float
    restitution: float
    k_rolling: float = 0.0
    rolling_friction: float = 0.0
    damping_rolling: float = 0.0
    #: hertz: the normal dashpot, "tsuji" (damping_normal = c) or "viscoelastic" (damping_normal = eta_0)
    damping_kind: str = "tsuji"


@dataclass(frozen=True)
class Resolved:
    diameter: float
    radius: float
    mass: float
    inertia: float
    count: int
    length: float
    width: float
    gravity: tuple[float, float, float]
    skin: float
    pair: Species
    base: Species
    contact_time: float
    dt: float
    base_diameter: float
    #: hertz: the collision speed (m/s) whose contact time set contact_time; 0 for the other laws
    impact_speed: float = 0.0
    #: the side walls' contact parameters ([walls]); None without side walls
    walls: Species | None = None
    #: the period in y of every minimum image and of the neighbour cells (m): the width, or inf between side
    #: walls (y is then not periodic: :mod:`chuteflow.geometry`)
    period_y: float = 0.0
    #: the spheres' materials (``particles.materials``, each name once, in order; ("contact",) without them)
    material_names: tuple[str, ...] = ("contact",)
    #: the kernels' parameter rows and their table: ``rows[mix[a][b]]`` are the parameters of a contact of
    #: partners of species a and b, where a material is its index, the base (plane and frozen spheres) is
    #: ``len(material_names)`` and the side walls that plus one.  One material: rows = (pair, base[, walls])
    rows: tuple[Species, ...] = ()
    mix: tuple[tuple[int, ...], ...] = ()
    #: the material of each size of a mixture (else of every sphere), as an index of material_names
    material_of_size: tuple[int, ...] = (0,)
    #: each material's density (kg/m^3), None where [particles]' masses apply
    densities: tuple[float | None, ...] = (None,)
    #: per-sphere skins (neighbors.adaptive) and the smallest a sphere gets (m; = skin without adaptive)
    adaptive: bool = False
    skin_min: float = 0.0
    #: the longest the run may go, in steps: run.steps, else run.duration in steps (:func:`step_count`)
    steps: int = 0

    @property
    def periodic(self) -> tuple[bool, bool, bool]:
        """Which axes of the cell are periodic: x always, y unless side walls bound it, z never (the free
        surface); the dumps' boundary flags follow it."""
        return True, self.walls is None, False

    @property
    def base_species(self) -> int:
        """The species index of the base (frozen spheres, the plane) in :attr:`mix`."""
        return len(self.material_names)

    def contact_table(self) -> list[dict]:
        """Every kind of contact with its parameters (SI), for the summary: each pair of materials, then each
        material with the base and with the walls (where the run has them)."""
        names = list(self.material_names)
        n = len(names)
        partners = [(a, b) for a in range(n) for b in range(a, n)] + [(a, n) for a in range(n)]
        if self.walls is not None:
            partners += [(a, n + 1) for a in range(n)]
        label = names + ["base", "walls"]
        return [{"partners": [label[a], label[b]], **dataclasses.asdict(self.rows[self.mix[a][b]])}
                for a, b in partners]


def contact_duration(model: str, sp: Species, m_eff: float, r_eff: float = 0.0, speed: float = 0.0) -> float:
    """Binary contact duration t_c (s) of the normal law ``model`` (its registry entry's ``contact_time``:
    ``contact.walton_braun``, ``contact.linear``, ``contact.hertz``, each with its closed form), for a
    pair of reduced mass ``m_eff`` (kg) and radius ``r_eff`` (m) meeting at ``speed`` (m/s)."""
    return NORMAL[model].contact_time(sp, m_eff, r_eff, speed)


def _species(c: Contact | Base, parent: Contact | None, model: Contact, p: Particles, g: float,
             prefix: str, m_eff: float) -> Species:
    def pick(name):
        v = getattr(c, name, None)
        if v is None and parent is not None:
            v = getattr(parent, name)
        return v

    def stiff(name):
        v = pick(name)
        field = f"{prefix}.{name}" if getattr(c, name, None) is not None else f"contact.{name}"
        return None if v is None else _parse_stiffness(v, field, p.reference_mass, p.diameter, max(g, 1e-300))

    def rolling(k_default):
        """(k_r, mu_r, gamma_r) of contact.rolling; k_rolling defaults to ``k_default``."""
        if model.rolling == "none":
            return 0.0, 0.0, 0.0
        return stiff("k_rolling") or k_default, float(pick("rolling_friction")), float(model.damping_rolling or 0.0)

    # the laws' own defaults and restitution (contact.registry: each law declares them)
    normal, tangential = NORMAL[model.normal], TANGENTIAL[model.tangential]
    if normal.moduli is not None:  # (k_rolling is required there: the law's check_config refuses it unset)
        return _material_species(model, normal, tangential, pick, rolling(None), m_eff)

    e = pick("restitution")
    k1 = stiff("k_load")
    k2 = stiff("k_unload")
    if k2 is None:
        k2 = k1 / e**2
    if k2 < k1:
        raise ConfigError(f"{prefix}.k_unload", pick("k_unload"), f"must be >= k_load ({k1} N/m)")
    kt = stiff("k_tangential")
    if kt is None:
        kt = 2.0 / 7.0 * k1
    gamma = pick("gamma")
    dn, dtan = _dashpots(model, normal, tangential, e, k1, m_eff)
    return Species(k1, k2, kt, float(pick("friction")), float(gamma), dn, dtan,
                   normal.restitution(e, k1, k2) if normal.restitution is not None else e, *rolling(kt))


def _dashpots(model: Contact, normal: Law, tangential: Law, e: float, k_load: float, m_eff: float):
    """(damping_normal, damping_tangential): contact's, or where unset the laws' defaults (the normal law's from
    the restitution e, k_load (N/m, or Pa for a law with moduli) and m_eff (kg); the tangential law's from the
    normal damping)."""
    dn = model.damping_normal
    if dn is None:
        dn = normal.default_damping(e, k_load, m_eff)
    dtan = model.damping_tangential
    if dtan is None:
        dtan = tangential.default_damping(dn)
    return dn, dtan


#: the Poisson ratio of a material that gives none
DEFAULT_POISSON = 0.3


def _poisson(v) -> float:
    return DEFAULT_POISSON if v is None else float(v)


def _material_species(model: Contact, normal: Law, tangential: Law, pick, rolling: tuple[float, float, float],
                      m_eff: float) -> Species:
    """The parameters of a pair of materials for a normal law whose stiffnesses follow from them
    (``Law.moduli``; Hertz's k_h = 4/3 E* and Mindlin's k_t = 8 G* (Pa), mixed as LAMMPS's mix_stiffnessE /
    mix_stiffnessG: :mod:`chuteflow.contact.hertz`): the spheres' (contact.youngs_modulus, contact.poisson)
    with themselves, or with the base's or the walls' (default the spheres'); unset dashpots the laws'
    defaults."""
    e1, nu1 = float(model.youngs_modulus), _poisson(model.poisson)
    e2, nu2 = float(pick("youngs_modulus")), _poisson(pick("poisson"))
    k_n, k_t = normal.moduli(e1, nu1, e2, nu2)
    e = float(pick("restitution"))
    kind = model.damping_model or Species.damping_kind
    dn, dtan = _dashpots(model, normal, tangential, e, k_n, m_eff)
    return Species(k_n, k_n, k_t, float(pick("friction")), 0.0, float(dn), float(dtan), e, *rolling, kind)


def resolve(cfg: Config) -> Resolved:
    p, ch = cfg.particles, cfg.chute
    d = p.diameter
    r = 0.5 * d
    length = ch.length if ch.length is not None else 10 * d
    width = ch.width if ch.width is not None else 10 * d
    count = int(round(p.per_area * length * width / d**2))
    if count < 1:
        raise ConfigError("particles.per_area", p.per_area, f"gives {count} spheres in the cell; need >= 1")
    th = math.radians(ch.angle)
    g = ch.gravity
    gvec = (g * math.sin(th), 0.0, -g * math.cos(th))

    m = p.reference_mass
    speed = impact_speed(cfg)
    nb = cfg.neighbors
    skin = nb.skin if nb.skin is not None else (0.4 if nb.adaptive else 0.1) * d
    skin_min = (nb.skin_min if nb.skin_min is not None else skin / 8) if nb.adaptive else skin
    if skin_min > skin:
        raise ConfigError("neighbors.skin_min", skin_min, f"must be <= neighbors.skin = {skin!r} m (the fastest "
                          "layer's skin; 0.4 d by default with adaptive)")
    mats = _materials(cfg, g, speed)
    pair, base, walls = mats.rows[0], mats.rows[1], (mats.rows[2] if cfg.walls.kind != "none" else None)
    tc = mats.contact_time
    period_y = width if walls is None else math.inf
    if cfg.run.dt == "auto":
        dt = DT_FRACTION * tc
    else:
        dt = float(cfg.run.dt)
        bound = DT_SAFE_FRACTION * tc
        if dt > bound:
            raise ConfigError("run.dt", dt, f"exceeds the safe bound t_c/10 = {bound:.4g} s (t_c = {tc:.4g} s)")
    _check_intervals(cfg.output, dt, "run.dt = 'auto': t_c/100" if cfg.run.dt == "auto" else "run.dt")
    bd = cfg.base.diameter if cfg.base.diameter is not None else d
    return Resolved(
        diameter=d, radius=r, mass=m, inertia=0.4 * m * r * r, count=count,
        length=length, width=width, gravity=gvec, skin=skin, adaptive=nb.adaptive, skin_min=skin_min, pair=pair,
        base=base,
        contact_time=tc, dt=dt, base_diameter=bd, impact_speed=speed, walls=walls, period_y=period_y,
        material_names=mats.names, rows=mats.rows, mix=mats.mix, material_of_size=mats.of_size,
        densities=mats.densities,
        steps=cfg.run.steps if cfg.run.steps is not None else step_count(cfg.run.duration or 0.0, dt),
    )


def step_count(duration: float, dt: float) -> int:
    """A duration (s) in steps of dt (s): the nearest whole number.  The one conversion of a time into steps
    (``Resolved.steps``, ``Simulation.run``, the runner's averaging)."""
    return int(round(duration / dt))


#: the sampling intervals (s) of [output]: none may be shorter than a time step
INTERVALS = ("timeseries_interval", "profile_interval", "snapshot_interval", "checkpoint_interval")


def _check_intervals(out: Output, dt: float, source: str) -> None:
    """Refuse a sampling interval shorter than the time step ``dt`` (s; ``source`` says where it comes from):
    a run samples at most once a step, so it would silently sample every step instead."""
    for name in INTERVALS:
        value = getattr(out, name)
        if value is not None and value < dt * (1 - 1e-9):
            raise ConfigError(f"output.{name}", value, f"shorter than the time step dt = {dt:.4g} s ({source}); "
                              "give at least dt (a run samples at most once a step)")


@dataclass(frozen=True)
class _Materials:
    names: tuple[str, ...]
    rows: tuple[Species, ...]
    mix: tuple[tuple[int, ...], ...]
    of_size: tuple[int, ...]
    densities: tuple[float | None, ...]
    contact_time: float


def _material_contact(cfg: Config, name: str) -> Contact:
    """[contact] with material ``name``'s fields in place of its own (the laws and their settings stay)."""
    fields = cfg.materials[name].model_dump(exclude_none=True)
    fields.pop("density", None)
    return cfg.contact.model_copy(update=fields)


def _materials(cfg: Config, g: float, speed: float) -> _Materials:
    """Every contact's parameters, by the partners' species (:class:`Material` states the mixing rules), and
    the shortest contact duration t_c (s) among them: that of the two smallest spheres of each pair of
    materials (t_c grows as sqrt(m*)), or of one on the base or a wall."""
    p, model = cfg.particles, cfg.contact
    listed = p.materials
    names = tuple(dict.fromkeys(listed)) if listed else ("contact",)
    n = len(names)
    if listed and len(listed) > 1:
        of_size = tuple(names.index(k) for k in listed)
        d_min = [min(s for s, k in zip(p.sizes, of_size, strict=True) if k == a) for a in range(n)]
    else:
        of_size = (0,) * max(1, len(p.sizes))
        d_min = [extremes(p)[0]]
    densities = tuple(cfg.materials[k].density if listed else None for k in names)

    def mass(a, diameter):
        rho = densities[a]
        return float(masses(p, diameter)) if rho is None else rho * math.pi / 6.0 * diameter**3

    sections = [cfg.contact if not listed else cfg.materials[k] for k in names]
    merged = [cfg.contact if not listed else _material_contact(cfg, k) for k in names]
    prefix = ["contact" if not listed else f"materials.{k}" for k in names]
    m_ref = [mass(a, p.diameter) for a in range(n)]  # a sphere of diameter d of each material
    m_min = [mass(a, d_min[a]) for a in range(n)]
    walls = cfg.walls.kind != "none"
    nl = model.normal
    rows: list[Species] = []
    base_of, wall_of, pair_of = [], [], {}
    tc = math.inf
    for a in range(n):  # the default layout first: pair, base, walls of material 0
        pair_of[a, a] = len(rows)
        rows.append(_species(sections[a], None if not listed else cfg.contact, merged[a], p, g, prefix[a],
                             0.5 * m_ref[a]))
        tc = min(tc, contact_duration(nl, rows[-1], 0.5 * m_min[a], 0.25 * d_min[a], speed))
        base_of.append(len(rows))
        rows.append(_species(cfg.base, merged[a], merged[a], p, g, "base", m_ref[a]))
        tc = min(tc, contact_duration(nl, rows[-1], m_min[a], 0.5 * d_min[a], speed))
        if walls:
            wall_of.append(len(rows))
            rows.append(_species(cfg.walls, merged[a], merged[a], p, g, "walls", m_ref[a]))
            tc = min(tc, contact_duration(nl, rows[-1], m_min[a], 0.5 * d_min[a], speed))
        else:
            wall_of.append(base_of[-1])  # never read: no sphere meets a wall
    given = {frozenset(mx.materials): (i, mx) for i, mx in enumerate(cfg.mixed)}
    for a in range(n):
        for b in range(a + 1, n):
            entry = given.get(frozenset((names[a], names[b])))
            m_eff = m_ref[a] * m_ref[b] / (m_ref[a] + m_ref[b])
            row = _mixed(rows[pair_of[a, a]], rows[pair_of[b, b]], merged[a], merged[b], entry, cfg, g, m_eff)
            pair_of[a, b] = pair_of[b, a] = len(rows)
            rows.append(row)
            mm = m_min[a] * m_min[b] / (m_min[a] + m_min[b])
            rr = 0.5 * d_min[a] * d_min[b] / (d_min[a] + d_min[b])
            tc = min(tc, contact_duration(nl, row, mm, rr, speed))
    base, wall = n, n + 1
    mix = [[0] * (n + 2) for _ in range(n + 2)]
    for a in range(n):
        for b in range(n):
            mix[a][b] = pair_of[a, b]
        mix[a][base] = mix[base][a] = base_of[a]
        mix[a][wall] = mix[wall][a] = wall_of[a]
    mix[base][base] = mix[wall][wall] = mix[base][wall] = mix[wall][base] = base_of[0]  # never met
    return _Materials(names, tuple(rows), tuple(tuple(r) for r in mix), of_size, densities, tc)


#: the coefficients mixed by their geometric mean (LAMMPS pair granular; :class:`Material`)
_GEOMETRIC = ("k_load", "k_unload", "k_tangential", "friction", "gamma", "damping_normal", "damping_tangential",
              "k_rolling", "rolling_friction", "damping_rolling")


def _mixed(sa: Species, sb: Species, ca: Contact, cb: Contact, entry, cfg: Config, g: float,
           m_eff: float) -> Species:
    """The parameters of a contact of materials a and b (rules: :class:`Material`); ``entry`` = (index, a
    ``[[mixed]]`` table) sets values of its own; ``m_eff`` (kg) the reduced mass of two reference spheres,
    for a linear dashpot from a given restitution."""
    v = {f: math.sqrt(getattr(sa, f) * getattr(sb, f)) for f in _GEOMETRIC}
    model = cfg.contact
    law = NORMAL[model.normal]
    if law.moduli is not None:  # stiffnesses from the two materials' moduli (Hertz: E*, G*), not their means
        k_n, k_t = law.moduli(float(ca.youngs_modulus), _poisson(ca.poisson), float(cb.youngs_modulus),
                              _poisson(cb.poisson))
        v["k_load"] = v["k_unload"] = k_n
        v["k_tangential"] = k_t
    e = math.sqrt(sa.restitution * sb.restitution)
    if entry is not None:
        i, mx = entry
        p = cfg.particles
        for f in ("friction", "gamma", "rolling_friction"):
            if getattr(mx, f) is not None:
                v[f] = float(getattr(mx, f))
        for f in ("k_load", "k_unload", "k_tangential"):
            if getattr(mx, f) is not None:
                v[f] = _parse_stiffness(getattr(mx, f), f"mixed[{i}].{f}", p.reference_mass, p.diameter,
                                        max(g, 1e-300))
        if mx.restitution is not None:
            # the pair's restitution sets the normal law's dissipation (its own rule, contact.registry): unless
            # that parameter is given; a tangential dashpot that follows the normal one follows it
            e = float(mx.restitution)
            given = {"k_unload": mx.k_unload is not None, "damping_normal": model.damping_normal is not None}
            if law.from_restitution is not None:
                name, value = law.from_restitution(e, v["k_load"], m_eff)
                if not given[name]:
                    v[name] = value
                    if name == "damping_normal" and model.damping_tangential is None and \
                            TANGENTIAL[model.tangential].default_damping is not no_damping:
                        v["damping_tangential"] = TANGENTIAL[model.tangential].default_damping(value)
        if v["k_unload"] < v["k_load"]:
            raise ConfigError(f"mixed[{i}].k_unload", v["k_unload"], f"must be >= k_load ({v['k_load']} N/m)")
    if law.restitution is not None:  # the law's own (Walton-Braun: sqrt(K1/K2))
        e = law.restitution(e, v["k_load"], v["k_unload"])
    return Species(v["k_load"], v["k_unload"], v["k_tangential"], v["friction"], v["gamma"], v["damping_normal"],
                   v["damping_tangential"], e, v["k_rolling"], v["rolling_friction"], v["damping_rolling"],
                   sa.damping_kind)


def impact_speed(cfg: Config) -> float:
    """The collision speed (m/s) of a speed-dependent law's contact time (``Law.speed_dependent``: Hertz's):
    contact.impact_speed, else 10 sqrt(g d) (a fall of 50 d; 0 for the other laws, whose contact time does
    not depend on it)."""
    c = cfg.contact
    if not NORMAL[c.normal].speed_dependent:
        return 0.0
    if c.impact_speed is not None:
        return float(c.impact_speed)
    if cfg.chute.gravity <= 0:
        raise ConfigError("contact.impact_speed", None, f"needed with contact.normal = {c.normal!r} and no gravity "
                          "(the default is 10 sqrt(g d))")
    return 10.0 * math.sqrt(cfg.chute.gravity * cfg.particles.diameter)
