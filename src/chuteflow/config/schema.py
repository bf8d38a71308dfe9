"""The configuration's schema: the pydantic models of the TOML file's sections and of :class:`Config`, with
their defaults, units and allowed ranges, and the checks across sections.

All inputs are SI (m, kg, s, N/m).  A stiffness may also be given in the paper's reduced form
``"6840 K*"`` with K* = K d / (m g) (Walton 1993, section 3).  Reading files and overrides is
:mod:`.files`' job, the derived parameters :mod:`.resolve`'s.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal, get_args

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from ..errors import ChuteflowError
from ..sizes import extremes
from .constants import DEFAULT_K_LOAD
from .files import _toml_value, apply_override, format_validation_error
from .resolve import Resolved, resolve

Stiffness = float | str
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]


#: the word for None (``output.snapshot_interval = "none"``: no snapshots), as TOML has no null; a file or
#: ``--set`` may give it to any field that may be None, and ``Config.to_toml`` writes it for a field whose
#: default is not None
NONE_WORD = "none"


def _nullable_with_default(model: type[BaseModel]) -> tuple[str, ...]:
    """The fields of ``model`` that may be None but default to something else."""
    return tuple(name for name, f in model.model_fields.items()
                 if f.default is not None and type(None) in get_args(f.annotation))


def _nullable(model: type[BaseModel]) -> tuple[str, ...]:
    """The fields of ``model`` that may be None."""
    return tuple(name for name, f in model.model_fields.items() if type(None) in get_args(f.annotation))


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", validate_assignment=True)

    @model_validator(mode="before")
    @classmethod
    def _none_word(cls, data: Any) -> Any:
        if isinstance(data, dict):
            for name in _nullable(cls):
                v = data.get(name)
                if isinstance(v, str) and v.strip().lower() == NONE_WORD:
                    data = {**data, name: None}
        return data


class Particles(_Section):
    """The spheres: diameter d (m), mass (kg) of a sphere of diameter d, number per d^2 of base (``per_area``).

    ``diameter`` is the reference size: per_area, the cell (10 d), the reduced units (K* = K d/(m g),
    v / sqrt(g d)) and the skin use it.  A size distribution (:mod:`chuteflow.sizes`) draws each sphere's
    diameter d_i: ``monodisperse`` (d_i = d, the paper's case), ``uniform`` in [d (1 - spread), d (1 + spread)],
    ``lognormal`` with ln(d_i / d) ~ N(0, spread^2) truncated at 3 spread, or a ``mixture`` of ``sizes`` (m)
    in ``fractions`` by number or by volume (``by``).  Masses: rho pi d_i^3 / 6 with ``density`` (kg/m^3),
    else ``mass`` (d_i / d)^3 (one material; set one of the two).
    """

    diameter: Positive = 1e-3
    mass: Positive = 1.492e-6
    density: Positive | None = None
    per_area: Positive = 5.0
    distribution: Literal["monodisperse", "uniform", "lognormal", "mixture"] = "monodisperse"
    spread: float = Field(0.0, ge=0, allow_inf_nan=False)
    sizes: list[Positive] = Field(default_factory=list)
    fractions: list[Positive] = Field(default_factory=list)
    by: Literal["number", "volume"] = "number"
    #: the material of the spheres (names of [materials] tables): one name for every sphere, or with a
    #: mixture one per size (a name may repeat); empty: one material, [contact]'s
    materials: list[str] = Field(default_factory=list)

    @model_validator(mode="after")
    def _check_sizes(self) -> Particles:
        if self.density is not None and "mass" in self.model_fields_set:
            raise ValueError(f"particles.density = {self.density!r}: give particles.mass or particles.density, "
                             "not both (the mass of a sphere of diameter d follows from the density)")
        kind, w = self.distribution, self.spread
        if kind == "uniform" and not 0 < w < 1:
            raise ValueError(f"particles.spread = {w!r}: a uniform distribution needs 0 < spread < 1 "
                             "(diameters in [d (1 - spread), d (1 + spread)])")
        if kind == "lognormal" and not 0 < w <= 1:
            raise ValueError(f"particles.spread = {w!r}: a lognormal distribution needs 0 < spread <= 1 "
                             "(the standard deviation of ln(d_i / d))")
        if kind in ("monodisperse", "mixture") and w != 0:
            raise ValueError(f"particles.spread = {w!r}: only for a uniform or lognormal distribution")
        if kind == "mixture":
            if not self.sizes or len(self.sizes) != len(self.fractions):
                raise ValueError(f"particles.sizes = {self.sizes!r}, particles.fractions = {self.fractions!r}: a "
                                 "mixture needs one fraction per size (at least one size)")
            if abs(sum(self.fractions) - 1.0) > 1e-9:
                raise ValueError(f"particles.fractions = {self.fractions!r}: must add up to 1 "
                                 f"(they add up to {sum(self.fractions)!r})")
            if len(set(self.sizes)) != len(self.sizes):
                raise ValueError(f"particles.sizes = {self.sizes!r}: each size at most once")
        elif self.sizes or self.fractions:
            raise ValueError(f"particles.sizes = {self.sizes!r}: only for distribution = 'mixture'")
        elif self.by != "number":
            raise ValueError(f"particles.by = {self.by!r}: only for distribution = 'mixture'")
        return self

    @property
    def polydisperse(self) -> bool:
        return self.distribution != "monodisperse"

    @property
    def reference_mass(self) -> float:
        """Mass (kg) of a sphere of diameter d."""
        if self.density is not None:
            return self.density * math.pi / 6.0 * self.diameter**3
        return self.mass


class Contact(_Section):
    """Sphere-sphere contact laws and their parameters (Walton 1993, sections 2.1-2.2)."""

    normal: str = "walton-braun"  # a name of contact.registry.NORMAL (the one list of laws)
    tangential: str = "walton"  # a name of contact.registry.TANGENTIAL
    k_load: Stiffness = DEFAULT_K_LOAD
    k_unload: Stiffness | None = None
    restitution: float = Field(0.85, gt=0, le=1)
    k_tangential: Stiffness | None = None
    friction: float = Field(0.4, ge=0, allow_inf_nan=False)
    gamma: float = Field(1.0 / 3.0, ge=0, allow_inf_nan=False)
    damping_normal: float | None = Field(None, ge=0, allow_inf_nan=False)
    damping_tangential: float | None = Field(None, ge=0, allow_inf_nan=False)
    #: rolling resistance (LAMMPS ``rolling sds``, :mod:`chuteflow.contact.rolling`): "none" or "sds", with
    #: k_rolling (N/m; default k_tangential), damping_rolling (N s/m; default 0), rolling_friction (mu_r)
    rolling: str = "none"
    k_rolling: Stiffness | None = None
    damping_rolling: float | None = Field(None, ge=0, allow_inf_nan=False)
    rolling_friction: float | None = Field(None, ge=0, allow_inf_nan=False)
    #: Hertz-Mindlin (contact.normal = "hertz", contact.tangential = "mindlin", :mod:`chuteflow.contact.hertz`):
    #: the spheres' Young's modulus (Pa) and Poisson ratio (default 0.3); the dashpot "tsuji" (eta =
    #: c sqrt(m* k_h a), c from contact.restitution unless damping_normal gives it) or "viscoelastic" (eta =
    #: eta_0 m* a, eta_0 = damping_normal in 1/(m s)); damping_tangential is x_t, the tangential dashpot as a
    #: fraction of the normal one (default 0); impact_speed (m/s, default 10 sqrt(g d)) is the collision
    #: speed whose Hertz contact time sets the auto dt (t_c ~ v^(-1/5): faster impacts are shorter)
    youngs_modulus: Positive | None = None
    poisson: float | None = Field(None, gt=-1, le=0.5, allow_inf_nan=False)
    damping_model: Literal["tsuji", "viscoelastic"] | None = None
    impact_speed: Positive | None = None

    @field_validator("normal", "tangential", "rolling")
    @classmethod
    def _registered(cls, v: str, info) -> str:
        from ..contact import registry

        laws = {"normal": registry.NORMAL, "tangential": registry.TANGENTIAL,
                "rolling": registry.ROLLING}[info.field_name]
        if v not in laws:
            raise ValueError(f"must be one of {', '.join(repr(k) for k in laws)} (the registered laws)")
        return v

    @model_validator(mode="after")
    def _check_rolling(self) -> Contact:
        given = [n for n in ("k_rolling", "damping_rolling", "rolling_friction") if getattr(self, n) is not None]
        if self.rolling == "none" and given:
            raise ValueError(f"contact.{given[0]} = {getattr(self, given[0])!r}: only with contact.rolling = 'sds'")
        if self.rolling != "none" and self.rolling_friction is None:
            raise ValueError(f"contact.rolling = {self.rolling!r}: needs contact.rolling_friction (mu_r >= 0, the "
                             "rolling torque's cap mu_r |F_N| R*)")
        return self

    @model_validator(mode="after")
    def _check_laws(self) -> Contact:
        """The laws together, and the fields each reads (``contact.registry``: ``partner``, ``config_fields``,
        ``moduli``, ``unused``, ``check_config``)."""
        from ..contact import registry

        if not registry.compatible(self.normal, self.tangential):
            n, t = registry.NORMAL[self.normal], registry.TANGENTIAL[self.tangential]
            law = n if n.partner not in (None, t.name) else t
            other = "tangential" if law is n else "normal"
            raise ValueError(f"contact.{other} = {getattr(self, other)!r}: the law {law.name!r} works only with "
                             f"contact.{other} = {law.partner!r}")
        law = registry.NORMAL[self.normal]
        foreign = [n for n in _law_fields() if n not in law.config_fields and getattr(self, n) is not None]
        if foreign:
            raise ValueError(f"contact.{foreign[0]} = {getattr(self, foreign[0])!r}: only with "
                             f"{_laws_with(lambda other: foreign[0] in other.config_fields)}")
        if law.moduli is not None and self.youngs_modulus is None:
            raise ValueError(f"contact.normal = {self.normal!r}: needs contact.youngs_modulus (Pa), the spheres' "
                             "Young's modulus (the law's stiffnesses follow from it and contact.poisson)")
        # (against the defaults, not the fields set: a run's config.toml writes every field out)
        unused = [n for n in law.unused if getattr(self, n) != type(self).model_fields[n].default]
        if unused:
            raise ValueError(f"contact.{unused[0]} = {getattr(self, unused[0])!r}: not used by contact.normal = "
                             f"{self.normal!r} (its stiffnesses follow from contact.youngs_modulus and "
                             "contact.poisson)")
        if law.check_config is not None:
            law.check_config(self)
        return self


def _law_fields() -> tuple[str, ...]:
    """The [contact] fields that only some normal laws read (``Law.config_fields``), in registry order."""
    from ..contact import registry

    return tuple(dict.fromkeys(f for law in registry.NORMAL.values() for f in law.config_fields))


def _laws_with(test) -> str:
    """``contact.normal = 'a'`` (or ``... 'a' or 'b'``) for the normal laws that pass ``test``."""
    from ..contact import registry

    return " or ".join(f"contact.normal = {name!r}" for name, law in registry.NORMAL.items() if test(law))


class Base(_Section):
    """The chute floor: a flat frictional plane at z = 0 (``flat``, Walton 1993), or a monolayer of frozen
    spheres glued onto that plane (``frozen``, the rough base of Silbert et al. 2001; ``layout`` random or
    ordered hexagonal).  Contacts with the plane and with frozen spheres use these parameters; unset
    stiffness, restitution and gamma values are taken from [contact].

    Roughness: ``diameter`` (m; default d) sets the size ratio d_base / d, and ``coverage`` keeps that
    fraction of the monolayer's spheres (chosen at random; 1 = the saturated monolayer, towards 0 the flat
    plane shows through the holes).  The summary states the measure: d_base / d and the areal fraction
    N_base pi (d_base/2)^2 / (L W) of the plane covered (0 flat; ~0.55 a saturated random layer; the ordered
    layer's rows fit the periodic cell: 0.79 at d_base = d in a 10 d cell, at most 0.907, hexagonal).

    Every contact field here defaults to [contact]'s, ``friction`` included (it had a default of its own, 0.4,
    so that ``--set contact.friction=0.5`` left the plane at 0.4; the paper's base case, mu = 0.4 for both,
    is unchanged).
    """

    kind: Literal["flat", "frozen"] = "flat"
    friction: float | None = Field(None, ge=0, allow_inf_nan=False)
    restitution: float | None = Field(None, gt=0, le=1)
    k_load: Stiffness | None = None
    k_unload: Stiffness | None = None
    k_tangential: Stiffness | None = None
    gamma: float | None = Field(None, ge=0, allow_inf_nan=False)
    layout: Literal["random", "ordered"] = "random"
    diameter: Positive | None = None
    coverage: float = Field(1.0, gt=0, le=1)
    #: the plane's rolling friction (with contact.rolling = "sds"; default contact.rolling_friction)
    rolling_friction: float | None = Field(None, ge=0, allow_inf_nan=False)
    #: the base's material with contact.normal = "hertz" (Pa, and its Poisson ratio; default the spheres')
    youngs_modulus: Positive | None = None
    poisson: float | None = Field(None, gt=-1, le=0.5, allow_inf_nan=False)


class _Partner(_Section):
    """The contact parameters a table may set for its own contacts; unset ones are inherited (each table says
    from where)."""

    friction: float | None = Field(None, ge=0, allow_inf_nan=False)
    restitution: float | None = Field(None, gt=0, le=1)
    k_load: Stiffness | None = None
    k_unload: Stiffness | None = None
    k_tangential: Stiffness | None = None
    gamma: float | None = Field(None, ge=0, allow_inf_nan=False)


class Walls(_Partner):
    """Side walls: flat frictional planes at y = 0 and y = W (W = chute.width), the cell then periodic in x
    only (Walton 1993, sec. 1: his model was validated against chute flows "between two vertical walls,
    one particle diameter apart", Drake 1988, 1992).  The spheres touch them through the same contact laws
    as the base plane (a partner at rest, of infinite mass and radius), with these parameters; unset ones
    are taken from [contact].  Each sphere keeps one contact history per wall; the walls' forces are
    recorded directly (``timeseries.nc``: wall_force_x, wall_force_y, wall_force_z).
    """

    kind: Literal["none", "flat"] = "none"
    rolling_friction: float | None = Field(None, ge=0, allow_inf_nan=False)
    youngs_modulus: Positive | None = None
    poisson: float | None = Field(None, gt=-1, le=0.5, allow_inf_nan=False)


class Material(_Partner):
    """A material of the spheres (MercuryDPM's species), ``[materials.NAME]``: contact parameters of two
    spheres of it, and its density.  Unset fields are [contact]'s (and the mass rule of [particles]).

    Two spheres of different materials a, b meet with mixed parameters, as LAMMPS ``pair granular`` mixes
    its coefficients (its docs, "Mixing, shift, table, tail correction"): the geometric mean
    x_ab = sqrt(x_a x_b) of every coefficient (k_load, k_unload, k_tangential, friction, gamma,
    damping_normal, damping_tangential and the rolling ones; so walton-braun's e_ab = sqrt(K1/K2) =
    sqrt(e_a e_b)), except Hertz's moduli, mixed as the contact of two elastic bodies (Johnson 1985):
    1/E* = (1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b, 1/G* = 2 (2 - nu_a)(1 + nu_a)/E_a + 2 (2 - nu_b)(1 + nu_b)/E_b.
    A ``[[mixed]]`` entry sets a pair's values instead (LAMMPS ``pair_coeff a b``).  The base and the side
    walls meet every material with the [base] and [walls] values given there, the rest the sphere's
    material's (as LAMMPS ``fix wall/gran`` takes its own coefficients).
    """

    damping_normal: float | None = Field(None, ge=0, allow_inf_nan=False)
    damping_tangential: float | None = Field(None, ge=0, allow_inf_nan=False)
    k_rolling: Stiffness | None = None
    damping_rolling: float | None = Field(None, ge=0, allow_inf_nan=False)
    rolling_friction: float | None = Field(None, ge=0, allow_inf_nan=False)
    youngs_modulus: Positive | None = None
    poisson: float | None = Field(None, gt=-1, le=0.5, allow_inf_nan=False)
    #: kg/m^3: spheres of this material weigh rho pi d_i^3 / 6 (default: [particles]' masses)
    density: Positive | None = None


class Mixed(_Partner):
    """``[[mixed]]``: the contact of two materials with values of its own (LAMMPS ``pair_coeff a b``); unset
    fields are mixed from the two materials (:class:`Material`)."""

    materials: list[str]
    rolling_friction: float | None = Field(None, ge=0, allow_inf_nan=False)

    @field_validator("materials")
    @classmethod
    def _two(cls, v: list[str]) -> list[str]:
        if len(v) != 2 or v[0] == v[1]:
            raise ValueError("name two different materials")
        return v


class Chute(_Section):
    """Inclination (degrees), periodic cell size (m; default 10 d each) and gravity (m/s^2).

    A tilt protocol changes the angle with time from ``angle`` towards ``tilt_to`` (degrees), then holds it:
    a ramp at ``tilt_rate`` (deg/s), or steps of ``tilt_step`` (deg) every ``tilt_every`` (s).  The angle is
    piecewise constant over ``output.timeseries_interval``: on the steps [k c, (k + 1) c) it is
    ``angle_at(k c dt)``, c the interval's steps (the same steps on a resumed run).
    Lowering it finds theta_stop (the angle at which the flow stops), raising it from a bed at rest finds
    theta_start (the runner records the angle of the change: :mod:`chuteflow.tilt`).
    """

    angle: float = Field(17.0, ge=0, lt=90)
    length: Positive | None = None
    width: Positive | None = None
    gravity: float = Field(9.8, ge=0, allow_inf_nan=False)
    tilt_rate: float | None = Field(None, allow_inf_nan=False)
    tilt_step: float | None = Field(None, allow_inf_nan=False)
    tilt_every: Positive | None = None
    tilt_to: float | None = Field(None, ge=0, lt=90)

    @model_validator(mode="after")
    def _check_tilt(self) -> Chute:
        rate, step = self.tilt_rate, self.tilt_step
        if rate is None and step is None:
            for name in ("tilt_every", "tilt_to"):
                if getattr(self, name) is not None:
                    raise ValueError(f"chute.{name} = {getattr(self, name)!r}: needs chute.tilt_rate or "
                                     "chute.tilt_step")
            return self
        if rate is not None and step is not None:
            raise ValueError("chute.tilt_rate and chute.tilt_step: give one of them (a ramp or steps)")
        if step is not None and self.tilt_every is None:
            raise ValueError(f"chute.tilt_step = {step!r}: needs chute.tilt_every (s between steps)")
        if rate is not None and self.tilt_every is not None:
            raise ValueError("chute.tilt_every: only with chute.tilt_step (a ramp has a rate)")
        change = rate if rate is not None else step
        if change == 0:
            raise ValueError(f"chute.tilt_{'rate' if rate is not None else 'step'} = 0: must be non-zero")
        if self.tilt_to is None:
            raise ValueError("chute.tilt_to: a tilt needs the angle it ends at (degrees, 0 <= angle < 90)")
        if (self.tilt_to - self.angle) * change <= 0:
            raise ValueError(f"chute.tilt_to = {self.tilt_to!r}: a tilt of sign {change:+g} from chute.angle = "
                             f"{self.angle!r} never reaches it")
        return self

    @property
    def tilted(self) -> bool:
        return self.tilt_rate is not None or self.tilt_step is not None

    @property
    def lowering(self) -> bool:
        """A tilt towards a lower angle (it looks for theta_stop)."""
        return self.tilted and self.tilt_to < self.angle

    def angle_at(self, t: float) -> float:
        """The inclination (degrees) at time ``t`` (s)."""
        if not self.tilted:
            return self.angle
        if self.tilt_rate is not None:
            a = self.angle + self.tilt_rate * t
        else:
            a = self.angle + self.tilt_step * math.floor(t / self.tilt_every + 1e-9)
        lo, hi = sorted((self.angle, self.tilt_to))
        return min(max(a, lo), hi)


class Init(_Section):
    """Random initial packing (Walton 1993, section 1)."""

    solids_fraction: float = Field(0.3, gt=0, le=0.4)
    mean_velocity: float = Field(1.0, allow_inf_nan=False)
    velocity_spread: float = Field(0.05, ge=0, allow_inf_nan=False)
    seed: int = Field(0, ge=0)


class Run(_Section):
    """Run control.

    ``duration`` (s) or ``steps`` is the longest the run may go (``steps``, when given, decides and
    ``duration`` is ignored; the banner says so); with ``stop_early`` it ends earlier once steady state has
    been found (automatically) and averaged, or once the regime is clearly accelerating or arrested;
    ``stop_early = false`` runs to the end whatever the verdict (the steady span is still tested and may be
    revoked), so that a long study can decide afterwards from its whole record.  The averaging window after
    the verdict lasts at least ``averaging`` (s) and holds at
    least ``averaging_samples`` effective samples of the slowest tested series: its length is
    max(averaging, 2 averaging_samples tau_int), with tau_int the integrated correlation time measured over
    the whole steady span (``measure.steady``), so a deep flow whose mean velocity decorrelates over seconds
    averages for tens of seconds, and every interval rests on blocks of about two effective samples each.
    ``steady_window`` (s) is the shortest window of the steady-state test
    (``measure.steady``: the window tested is [t_0, now], t_0 from the series itself).  The defaults let
    the base case show its steady state: at 5 spheres per d^2 in a 10 d cell its mean velocity wanders by
    ~3 % with a correlation time of ~0.37 s, which a window measures once it spans 30 of its inefficiencies
    (``measure.correlation``: ~22 s), and its averaging window is ~7.4 s (2 x 10 x 0.37 s): a duration of 40 s
    (the run ends once averaged, ~32 s).
    ``dt`` is ``"auto"`` (t_c/100) or seconds (at most t_c/10).  ``orientations`` integrates every sphere's
    orientation quaternion (the paper's integrator); a sphere's motion does not depend on it, so ``false``
    only leaves the orientations at their start (as LAMMPS's ``fix nve/sphere``) and saves their update's
    share of a step (``benchmarks/README.md``).
    ``engine`` is ``"cpu"`` (numba threads) or ``"gpu"`` (one NVIDIA GPU through numba.cuda, :mod:`chuteflow.gpu`:
    the same laws and outputs, results equal to the CPU engine's to round-off; it may change on resume).
    ``min_duration`` (s; default none): the shortest the run goes with ``stop_early``: a steady state averaged
    before it does not end the run (its steady span goes on being confirmed, and revoked if the bed changes),
    while an accelerating or arrested verdict still does; so realisations are followed to a common time, as
    an arrest hazard by that time needs (``chuteflow reproduce walton1993``'s arrest realisations).
    """

    duration: Positive | None = 40.0
    min_duration: Positive | None = None
    steps: int | None = Field(None, gt=0)
    dt: Literal["auto"] | Positive = "auto"
    threads: int | None = Field(None, gt=0)
    averaging: Positive = 2.0
    averaging_samples: int = Field(10, ge=1)
    steady_window: Positive = 0.5
    stop_early: bool = True
    orientations: bool = True
    engine: Literal["cpu", "gpu"] = "cpu"

    @model_validator(mode="after")
    def _check_min_duration(self) -> Run:
        if self.min_duration is not None and self.steps is None and self.duration is not None \
                and self.min_duration > self.duration * (1 + 1e-12):
            raise ValueError(f"run.min_duration = {self.min_duration!r} s: must be at most run.duration = "
                             f"{self.duration!r} s (the run ends there)")
        return self


class Output(_Section):
    """What a run writes, at which simulated-time intervals (s)."""

    timeseries_interval: Positive = 0.01
    profile_interval: Positive = 0.02
    snapshot_interval: Positive | None = 0.5
    checkpoint_interval: Positive | None = 0.5
    bin_width: Positive | None = None
    order: bool = True
    plots: bool = True
    dump: bool = True
    vtu: bool = True
    #: optional per-sphere snapshot columns (dump and VTU): "force", "torque", "coordination"
    dump_columns: list[Literal["force", "torque", "coordination"]] = Field(default_factory=list)
    #: a contact dump (pairs, overlap, normal and tangential force) beside each snapshot
    contact_dump: bool = False

    @field_validator("dump_columns")
    @classmethod
    def _no_repeats(cls, v: list[str]) -> list[str]:
        if len(set(v)) != len(v):
            raise ValueError("each column at most once")
        return v


class Neighbors(_Section):
    """Verlet list: ``skin`` (m; default 0.1 d, with ``adaptive`` 0.4 d).

    ``adaptive``: each sphere gets a skin of its own at every rebuild, in proportion to the largest speed
    relative to the skin check's frame in its layer, ``skin`` for the fastest layer and at least ``skin_min``
    (m; default skin / 8) (:mod:`chuteflow.skin`): a flow whose fast layer is thin (a basal shear layer under a
    plug) lists fewer pairs and rebuilds less often.  CPU engine only."""

    skin: Positive | None = None
    adaptive: bool = False
    skin_min: Positive | None = None

    @model_validator(mode="after")
    def _check_skins(self) -> Neighbors:
        if self.skin_min is None:
            return self
        if not self.adaptive:
            raise ValueError(f"neighbors.skin_min = {self.skin_min!r}: only with neighbors.adaptive = true")
        return self  # skin_min <= skin: checked by resolve(), where the default skin is known


class Config(_Section):
    """A chuteflow run.  ``Config()`` is the paper's base case; ``Config.from_toml(path)`` reads a file."""

    particles: Particles = Field(default_factory=Particles)
    contact: Contact = Field(default_factory=Contact)
    base: Base = Field(default_factory=Base)
    walls: Walls = Field(default_factory=Walls)
    chute: Chute = Field(default_factory=Chute)
    init: Init = Field(default_factory=Init)
    run: Run = Field(default_factory=Run)
    neighbors: Neighbors = Field(default_factory=Neighbors)
    output: Output = Field(default_factory=Output)
    materials: dict[str, Material] = Field(default_factory=dict)
    mixed: list[Mixed] = Field(default_factory=list)

    @model_validator(mode="after")
    def _check_adaptive_engine(self) -> Config:
        if self.neighbors.adaptive and self.run.engine == "gpu":
            raise ValueError("neighbors.adaptive = true: the GPU engine (run.engine = 'gpu') builds its lists with "
                             "one skin; set neighbors.adaptive = false or run.engine = 'cpu'")
        return self

    @model_validator(mode="after")
    def _check_window(self) -> Config:
        need = 40 * self.output.timeseries_interval
        if self.run.steady_window < need * (1 - 1e-9):
            raise ValueError(
                f"run.steady_window = {self.run.steady_window!r}: must hold at least 40 time-series samples, "
                f"i.e. be >= {need:.4g} s with output.timeseries_interval = {self.output.timeseries_interval!r} s")
        return self

    def _partners(self) -> list[tuple[str, BaseModel, str]]:
        """Every table that sets contact parameters of its own besides [contact] (name, table, where a
        Hertz law's stiffness comes from instead)."""
        own = [("base", self.base), ("walls", self.walls)] + [(f"materials.{k}", m) for k, m in self.materials.items()]
        return [(n, s, f"set {n}.youngs_modulus and {n}.poisson") for n, s in own] + \
            [(f"mixed[{i}]", mx, "its moduli mix from the materials'") for i, mx in enumerate(self.mixed)]

    @model_validator(mode="after")
    def _check_base_material(self) -> Config:
        """The base's, the walls', each material's and each mixed pair's parameters: moduli only with a law whose
        stiffnesses follow from them (``Law.moduli``: Hertz), the stiffnesses such a law does not read
        (``Law.unused``) not with it."""
        from ..contact import registry

        law = registry.NORMAL[self.contact.normal]
        for name, sec, hint in self._partners():
            if law.moduli is None:
                for field in ("youngs_modulus", "poisson"):
                    if getattr(sec, field, None) is not None:
                        raise ValueError(f"{name}.{field} = {getattr(sec, field)!r}: only with "
                                         f"{_laws_with(lambda other: other.moduli is not None)}")
            else:
                unused = [n for n in law.unused if getattr(sec, n) is not None]
                if unused:
                    raise ValueError(f"{name}.{unused[0]} = {getattr(sec, unused[0])!r}: not used by contact.normal "
                                     f"= {self.contact.normal!r} ({hint})")
        return self

    @model_validator(mode="after")
    def _check_base_rolling(self) -> Config:
        """Rolling parameters outside [contact] only with a rolling law."""
        if self.contact.rolling != "none":
            return self
        for name, sec, _ in self._partners():
            for field in ("k_rolling", "damping_rolling", "rolling_friction"):
                if getattr(sec, field, None) is not None:
                    raise ValueError(f"{name}.{field} = {getattr(sec, field)!r}: only with contact.rolling = 'sds'")
        return self

    @model_validator(mode="after")
    def _check_materials(self) -> Config:
        names, mats, part = self.particles.materials, self.materials, self.particles
        if not names:
            if mats or self.mixed:
                what = f"materials.{next(iter(mats))}" if mats else "mixed"
                raise ValueError(f"{what}: defined but unused; name the spheres' materials in particles.materials")
            return self
        want = len(part.sizes) if part.distribution == "mixture" else 1
        if len(names) not in {1, want}:
            raise ValueError(f"particles.materials = {names!r}: give one material for every sphere"
                             + (f", or one per size ({want})" if want > 1 else ""))
        for n in names:
            if n not in mats:
                raise ValueError(f"particles.materials = {names!r}: {n!r} is not defined (a [materials.{n}] table; "
                                 f"defined: {', '.join(repr(k) for k in mats) or 'none'})")
        unused = [k for k in mats if k not in names]
        if unused:
            raise ValueError(f"materials.{unused[0]}: defined but not in particles.materials = {names!r}")
        seen = set()
        for i, mx in enumerate(self.mixed):
            for n in mx.materials:
                if n not in mats:
                    raise ValueError(f"mixed[{i}].materials = {mx.materials!r}: {n!r} is not a material of "
                                     f"particles.materials = {names!r}")
            pair = frozenset(mx.materials)
            if pair in seen:
                raise ValueError(f"mixed[{i}].materials = {mx.materials!r}: that pair is given twice")
            seen.add(pair)
        return self

    @model_validator(mode="after")
    def _check_cell(self) -> Config:
        d = extremes(self.particles)[1]
        walls = self.walls.kind != "none"
        for name in ("length", "width"):
            value = getattr(self.chute, name)
            if name == "width" and walls:
                if value is not None and value <= d:
                    raise ValueError(f"chute.width = {value!r}: the side walls must stand more than the largest "
                                     f"diameter ({d!r} m) apart")
            elif value is not None and value < 2 * d:
                raise ValueError(
                    f"chute.{name} = {value!r}: the periodic cell must be at least 2 of the largest diameters "
                    f"({2 * d!r} m) wide"
                )
        if not walls:
            given = [n for n in type(self.walls).model_fields if n != "kind" and getattr(self.walls, n) is not None]
            if given:
                raise ValueError(f"walls.{given[0]} = {getattr(self.walls, given[0])!r}: only with walls.kind = "
                                 "'flat'")
        return self

    # ---- construction -------------------------------------------------------------------------
    @classmethod
    def from_toml(cls, path: str | Path, overrides: list[str] | None = None) -> Config:
        """Read a TOML file (``path`` may be None for the default) and apply ``section.key=value`` strings."""
        data: dict[str, Any] = {}
        if path is not None:
            p = Path(path)
            if p.is_dir():
                raise ChuteflowError(f"config file {str(p)!r} is a directory, not a TOML file")
            if not p.is_file():
                raise ChuteflowError(f"config file {str(p)!r} does not exist")
            try:
                data = tomllib.loads(p.read_text(encoding="utf-8"))
            except UnicodeDecodeError as exc:
                raise ChuteflowError(f"config file {str(p)!r} is not UTF-8 text (byte {exc.start}: "
                                     f"{exc.object[exc.start:exc.start + 1]!r}); TOML files are UTF-8") from None
            except OSError as exc:
                raise ChuteflowError(f"config file {str(p)!r} cannot be read ({exc.strerror})") from None
            except tomllib.TOMLDecodeError as exc:
                raise ChuteflowError(f"config file {str(p)!r} is not valid TOML: {exc}") from None
        for item in overrides or []:
            apply_override(data, item)
        return cls.from_dict(data)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Config:
        """Validate a nested dict; a bad value raises :class:`ChuteflowError` with one clear line."""
        try:
            return cls.model_validate(data)
        except ValidationError as exc:
            raise ChuteflowError(format_validation_error(exc, cls)) from None

    def with_overrides(self, overrides: list[str]) -> Config:
        data = self.model_dump(exclude_none=True)
        for item in overrides:
            apply_override(data, item)
        return Config.from_dict(data)

    def to_toml(self) -> str:
        """The config as TOML text, readable by :meth:`from_toml`: None values omitted, but for a field whose
        default is not None, which gets ``"none"`` (:data:`NONE_WORD`), so that the text reads back as the
        same config."""
        lines = []

        def table(header, values):
            lines.append(header)
            lines.extend(f"{key} = {_toml_value(value)}" for key, value in values.items())
            lines.append("")

        for section, values in self.model_dump(exclude_none=True).items():
            part = getattr(self, section)
            if isinstance(part, _Section):  # None where the default is not: the word for it
                values.update({name: NONE_WORD for name in _nullable_with_default(type(part))
                               if getattr(part, name) is None})
            if section == "materials":
                for name, fields in values.items():
                    table(f"[materials.{_toml_value(name)}]", fields)
            elif section == "mixed":
                for fields in values:
                    table("[[mixed]]", fields)
            else:
                table(f"[{section}]", values)
        return "\n".join(lines)

    def resolved(self) -> Resolved:
        """Derived SI parameters of the run (stiffnesses in N/m, dt, cell size, particle count)."""
        return resolve(self)
