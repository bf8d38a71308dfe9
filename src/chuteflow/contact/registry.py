"""Contact laws by the names users type (LAMMPS-style registry of granular sub-models).

Each law is a module of pure numba functions of scalars: parameters, geometry and history in; force,
dissipated energy and new history out (the signatures differ by law and are documented there).  Each
declares its history size and which history columns are vectors (they change sign when the roles of
spheres i and j swap), its parameters by name (the order of its row, :mod:`chuteflow.contact.rows`, and the
index constants the kernels read it by), its defaults, contact time and what config must check;
``dispatch.contact`` reads and writes the history table and calls the laws by id.  Config and the engines
know a law through its entry here (docs/architecture.md: adding a contact law).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import dispatch, hertz, linear, rolling, walton, walton_braun


def no_damping(*args: float) -> float:
    """The default damping of a law without a dashpot of its own (its dissipation is elsewhere, or none)."""
    return 0.0


@dataclass(frozen=True)
class Law:
    id: int
    name: str
    force: Callable
    energy: Callable
    history: int
    vector_columns: tuple[int, ...]
    parameters: Callable
    #: normal laws: whether F_N >= 0 at every step (no cohesion, no pulling dashpot)
    repulsive: bool = True
    #: the one law of the other kind this law works with (Mindlin's k_t a needs Hertz's contact radius, and
    #: Hertz's stiffness in Pa has no meaning for a tangential spring in N/m); None: any law without one
    partner: str | None = None
    #: normal laws: the binary contact duration t_c (s), ``contact_time(species, m_eff, r_eff, speed)``, which
    #: sets the automatic time step (config.resolve)
    contact_time: Callable | None = None
    #: the damping when ``contact.damping_normal`` / ``damping_tangential`` is unset: normal laws
    #: ``default_damping(e, k_load, m_eff)``, tangential laws ``default_damping(damping_normal)``
    default_damping: Callable = no_damping
    #: normal laws: the restitution the law gives, ``restitution(e, k_load, k_unload)``; None: ``e`` as given
    restitution: Callable | None = None
    #: normal laws: the parameter a pair's restitution e sets, ``from_restitution(e, k_load, m_eff)`` ->
    #: (field name, value) (``[[mixed]]`` restitution)
    from_restitution: Callable | None = None
    #: the names of the law's parameter row, in its order (the law module's index constants say where each is)
    parameter_names: tuple[str, ...] = ()
    #: normal laws whose stiffnesses follow from the partners' materials: ``moduli(E_i, nu_i, E_j, nu_j)`` ->
    #: (k_load, k_tangential) (Young's moduli E (Pa), Poisson ratios nu; Hertz's 4/3 E* and Mindlin's 8 G*), and
    #: config then reads youngs_modulus and poisson; None: stiffnesses in N/m (k_load, k_unload, k_tangential)
    moduli: Callable | None = None
    #: normal laws: the [contact] fields only this law reads (config refuses them with a law that does not list
    #: them)
    config_fields: tuple[str, ...] = ()
    #: normal laws with ``moduli``: the fields of [contact] and of the tables with parameters of their own that
    #: the law does not read (config refuses them where set)
    unused: tuple[str, ...] = ()
    #: normal laws: whether ``contact_time`` depends on the impact speed (config then sets contact.impact_speed,
    #: default 10 sqrt(g d))
    speed_dependent: bool = False
    #: normal laws: their own checks of [contact], ``check_config(contact)`` raising a one-line ValueError
    check_config: Callable | None = None


NORMAL: dict[str, Law] = {
    walton_braun.NAME: Law(dispatch.WALTON_BRAUN, walton_braun.NAME, walton_braun.force, walton_braun.energy,
                           walton_braun.HISTORY, walton_braun.VECTOR_COLUMNS, walton_braun.parameters,
                           walton_braun.REPULSIVE, contact_time=walton_braun.contact_time,
                           default_damping=walton_braun.default_damping, restitution=walton_braun.restitution,
                           from_restitution=walton_braun.from_restitution, parameter_names=walton_braun.PARAMETERS),
    linear.NORMAL_NAME: Law(dispatch.LINEAR, linear.NORMAL_NAME, linear.normal_force, linear.normal_energy,
                            linear.NORMAL_HISTORY, (), linear.normal_parameters, linear.NORMAL_REPULSIVE,
                            contact_time=linear.contact_time, default_damping=linear.default_normal_damping,
                            from_restitution=linear.from_restitution, parameter_names=linear.NORMAL_PARAMETERS),
    hertz.NORMAL_NAME: Law(dispatch.HERTZ, hertz.NORMAL_NAME, hertz.normal_force, hertz.normal_energy,
                           hertz.NORMAL_HISTORY, (), hertz.normal_parameters, hertz.NORMAL_REPULSIVE,
                           partner=hertz.TANGENTIAL_NAME, contact_time=hertz.contact_time,
                           default_damping=hertz.default_damping, from_restitution=hertz.from_restitution,
                           parameter_names=hertz.NORMAL_PARAMETERS, moduli=hertz.moduli,
                           config_fields=hertz.CONFIG_FIELDS, unused=hertz.UNUSED_FIELDS, speed_dependent=True,
                           check_config=hertz.check_config),
}

TANGENTIAL: dict[str, Law] = {
    walton.NAME: Law(dispatch.WALTON, walton.NAME, walton.force, walton.energy, walton.HISTORY, walton.VECTOR_COLUMNS,
                     walton.parameters, parameter_names=walton.PARAMETERS),
    linear.TANGENTIAL_NAME: Law(dispatch.LINEAR_HISTORY, linear.TANGENTIAL_NAME, linear.tangential_force,
                                linear.tangential_energy,
                                linear.TANGENTIAL_HISTORY, linear.TANGENTIAL_VECTOR_COLUMNS,
                                linear.tangential_parameters, default_damping=linear.default_tangential_damping,
                                parameter_names=linear.TANGENTIAL_PARAMETERS),
    hertz.TANGENTIAL_NAME: Law(dispatch.MINDLIN, hertz.TANGENTIAL_NAME, hertz.tangential_force,
                               hertz.tangential_energy, hertz.TANGENTIAL_HISTORY, hertz.TANGENTIAL_VECTOR_COLUMNS,
                               hertz.tangential_parameters, partner=hertz.NORMAL_NAME,
                               parameter_names=hertz.TANGENTIAL_PARAMETERS),
}


def compatible(normal: str, tangential: str) -> bool:
    """Whether a normal and a tangential law work together (each law's ``partner``, if it names one)."""
    n, t = NORMAL[normal], TANGENTIAL[tangential]
    return n.partner in (None, t.name) and t.partner in (None, n.name)


#: every (normal, tangential) pair of laws that works together, sorted
PAIRS: list[tuple[str, str]] = sorted((n, t) for n in NORMAL for t in TANGENTIAL if compatible(n, t))


#: rolling resistance (torque-only sub-models, as LAMMPS's ``rolling``); its history columns come last, its
#: parameters after the tangential law's in the tangential row (from ``rows.ROLLING_OFFSET``)
ROLLING: dict[str, Law] = {
    rolling.NONE_NAME: Law(dispatch.ROLLING_NONE, rolling.NONE_NAME, None, None, 0, (), rolling.none_parameters,
                           parameter_names=rolling.NONE_PARAMETERS),
    rolling.SDS_NAME: Law(dispatch.ROLLING_SDS, rolling.SDS_NAME, rolling.sds_torque, rolling.sds_energy,
                          rolling.HISTORY, rolling.VECTOR_COLUMNS, rolling.sds_parameters,
                          parameter_names=rolling.SDS_PARAMETERS),
}


@dataclass(frozen=True)
class ContactModel:
    """A (normal, tangential, rolling) set of laws and the layout of their history columns: the normal
    law's, then the tangential law's (from ``normal.history``), then the rolling law's (the last
    ``rolling.history``)."""

    normal: Law
    tangential: Law
    rolling: Law = ROLLING[rolling.NONE_NAME]

    @property
    def history(self) -> int:
        return self.normal.history + self.tangential.history + self.rolling.history

    @property
    def vector_columns(self) -> tuple[int, ...]:
        off = self.normal.history
        return tuple(self.normal.vector_columns) + tuple(off + c for c in self.tangential.vector_columns)

    @property
    def ids(self) -> tuple[int, int, int, int, int]:
        """What the kernels take first: (normal id, tangential id, tangential column, history width, rolling id)."""
        return (self.normal.id, self.tangential.id, self.normal.history, self.history, self.rolling.id)

    @property
    def key(self) -> tuple[str, str, str]:
        return (self.normal.name, self.tangential.name, self.rolling.name)

    def parameters(self, species) -> tuple[np.ndarray, np.ndarray]:
        """The kernels' parameter rows of one species (:mod:`chuteflow.contact.rows`): normal
        (``rows.NORMAL_WIDTH``), tangential (``rows.TANGENTIAL_WIDTH``) + rolling (``rows.ROLLING_WIDTH``)."""
        return (np.asarray(self.normal.parameters(species), dtype=float),
                np.concatenate([self.tangential.parameters(species), self.rolling.parameters(species)]))


def get_model(normal: str, tangential: str, rolling_law: str = rolling.NONE_NAME) -> ContactModel:
    return ContactModel(NORMAL[normal], TANGENTIAL[tangential], ROLLING[rolling_law])
