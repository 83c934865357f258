"""The vocabularies of cgopt as Python enums: one per C++ enumeration with a name table
(cpp/include/cgopt/core/enum_names.hpp), made from those tables, so every name is written once.

Each member is a ``str`` equal to its name, so a member goes wherever a name does
(``cgopt.ModelParams(toe_extension=cgopt.ToeExtension.at_vertical)``), and a field that holds a
name compares equal to its member (``model.toe_extension == cgopt.ToeExtension.when_clear``)::

    >>> list(cgopt.ToeExtension)
    [<ToeExtension.at_vertical: 'at_vertical'>, <ToeExtension.when_clear: 'when_clear'>]
    >>> cgopt.ToeExtension.names()
    ['at_vertical', 'when_clear']

Deprecated names are accepted where a name is taken, with a DeprecationWarning
(``SolverMethod``: ``mpi`` for ``modified_pi``); they are not members.
"""

from __future__ import annotations

import enum

from ._core import VOCABULARIES, VOCABULARY_ALIASES


class Vocabulary(str, enum.Enum):
    """A C++ enumeration's names (a ``str`` enum: each member equals its name)."""

    __str__ = str.__str__
    __format__ = str.__format__

    @classmethod
    def names(cls) -> list[str]:
        """The names, in the C++ table's order."""
        return [m.value for m in cls]

    @classmethod
    def aliases(cls) -> dict[str, str]:
        """Deprecated name -> the name that replaced it."""
        return dict(VOCABULARY_ALIASES.get(cls.__name__, {}))


def _make(name: str) -> type[Vocabulary]:
    return Vocabulary(name, [(n, n) for n in VOCABULARIES[name]], module=__name__)


ToeExtension = _make("ToeExtension")
ToeOffModel = _make("ToeOffModel")
LegMass = _make("LegMass")
HipTorqueForces = _make("HipTorqueForces")
ToeOffTiming = _make("ToeOffTiming")
CollisionModel = _make("CollisionModel")
TorqueWindow = _make("TorqueWindow")
TerrainType = _make("TerrainType")
TerrainFamily = _make("TerrainFamily")
StochasticModel = _make("StochasticModel")
TerrainQuadrature = _make("TerrainQuadrature")
StochasticObjective = _make("StochasticObjective")
SolverMethod = _make("SolverMethod")
WalkingRule = _make("WalkingRule")
ControllerKind = _make("ControllerKind")
IntegratorKind = _make("IntegratorKind")
StepFailure = _make("StepFailure")
WalkerKind = _make("WalkerKind")
ChainSolver = _make("ChainSolver")

__all__ = ["Vocabulary", *VOCABULARIES]
