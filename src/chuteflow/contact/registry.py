"""Contact laws by the names users type (LAMMPS-style registry of granular sub-models).

Each law is a module of pure numba functions of scalars: parameters, geometry and history in; force,
dissipated energy and new history out (the signatures differ by law and are documented there).  Each
declares its history size and which history columns are vectors (they change sign when the roles of
spheres i and j swap); ``dispatch.contact`` reads and writes the history table and calls the laws by id.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from . import dispatch, linear, walton, walton_braun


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


NORMAL: dict[str, Law] = {
    walton_braun.NAME: Law(dispatch.WALTON_BRAUN, walton_braun.NAME, walton_braun.force, walton_braun.energy,
                           walton_braun.HISTORY, walton_braun.VECTOR_COLUMNS, walton_braun.parameters,
                           walton_braun.REPULSIVE),
    linear.NORMAL_NAME: Law(dispatch.LINEAR, linear.NORMAL_NAME, linear.normal_force, linear.normal_energy,
                            linear.NORMAL_HISTORY, (), linear.normal_parameters, linear.NORMAL_REPULSIVE),
}

TANGENTIAL: dict[str, Law] = {
    walton.NAME: Law(dispatch.WALTON, walton.NAME, walton.force, walton.energy, walton.HISTORY, walton.VECTOR_COLUMNS,
                     walton.parameters),
    linear.TANGENTIAL_NAME: Law(dispatch.LINEAR_HISTORY, linear.TANGENTIAL_NAME, linear.tangential_force,
                                linear.tangential_energy,
                                linear.TANGENTIAL_HISTORY, linear.TANGENTIAL_VECTOR_COLUMNS,
                                linear.tangential_parameters),
}


@dataclass(frozen=True)
class ContactModel:
    """A (normal, tangential) pair of laws and the layout of their history columns."""

    normal: Law
    tangential: Law

    @property
    def history(self) -> int:
        return self.normal.history + self.tangential.history

    @property
    def vector_columns(self) -> tuple[int, ...]:
        off = self.normal.history
        return tuple(self.normal.vector_columns) + tuple(off + c for c in self.tangential.vector_columns)

    @property
    def key(self) -> tuple[str, str]:
        return (self.normal.name, self.tangential.name)


def get_model(normal: str, tangential: str) -> ContactModel:
    return ContactModel(NORMAL[normal], TANGENTIAL[tangential])
