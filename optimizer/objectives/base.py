"""The contract every objective kind fulfils, and the registry that names them.

An objective kind is a class with its name, the directions it takes, its units, which solvers and
drivers take it, its symbolic value in the log form an NLP maximises, and its numeric value. Each
lives in one module of :mod:`optimizer.objectives` and is registered there by :func:`register`;
everything else (the problem's builders, the NLPs, the multi-start, ``track``, the ``Resolver``,
the design, the schema, the CLI and the service) asks the registry, never compares a name.
"""

from __future__ import annotations

from typing import ClassVar

import casadi as ca
import numpy as np

from ..exceptions import ProblemError
from ..io.objective_kinds import declare_objective

__all__ = ["ObjectiveKind", "objective_kind", "objective_names", "register"]

_REGISTRY: dict[str, ObjectiveKind] = {}


class ObjectiveKind:
    """An objective kind (subclass it in a module of its own, then :func:`register` it).

    Attributes:
        name: its name in problems, documents, the schema, the CLI and the service.
        directions: how many task directions it takes: ``"one"``, ``"some"`` (one or more: the
            smallest value over them is maximised) or ``"none"``.
        units: the units of its value.
        summary: one line for the schema and ``--help``.
        on_ellipsoid: a function of the manipulability matrix ``A`` alone (the configuration
            NLP's form, :meth:`log_values`); else it carries variables of its own.
        compiled: the compiled SQP multi-start takes it.
        tracks: ``track`` takes it.
        realtime: the ``Resolver`` takes it.
        designs: ``optimize_design`` and design sweeps take it.
    """

    name: ClassVar[str]
    directions: ClassVar[str]
    units: ClassVar[str]
    summary: ClassVar[str]
    on_ellipsoid: ClassVar[bool] = True
    compiled: ClassVar[bool] = True
    tracks: ClassVar[bool] = True
    realtime: ClassVar[bool] = True
    designs: ClassVar[bool] = False

    def log_values(self, A: ca.SX, U: ca.SX) -> list[ca.SX]:
        """The logs of its value, one per direction (columns of ``U``), on CasADi types.

        The NLP maximises the first, or the smallest of several in epigraph form.

        Args:
            A: the manipulability matrix (eq 31) on symbols.
            U: the task directions as columns (unit vectors).

        Returns:
            The log values.

        Raises:
            ProblemError: a kind that is not a function of ``A``.
        """
        raise ProblemError(f"objective: {self.name} is not a function of the ellipsoid alone")

    def value(self, ellipsoid, U: np.ndarray) -> float:
        """Its numeric value on a numeric ellipsoid along the columns of ``U`` (the smallest).

        Args:
            ellipsoid: an :class:`~optimizer.dynamics.ellipsoid.Ellipsoid`.
            U: the directions as columns.

        Returns:
            The value.
        """
        raise NotImplementedError

    def defined(self, ellipsoid, U: np.ndarray) -> bool:
        """Whether its NLP form is defined at this ellipsoid (not singular along ``U``).

        Args:
            ellipsoid: an :class:`~optimizer.dynamics.ellipsoid.Ellipsoid`.
            U: the directions as columns.

        Returns:
            True where the log form and its gradient are finite.
        """
        return True

    def refuse(self, what: str, able: str, advice: str = "") -> ProblemError:
        """The error of a solver or driver that does not take this kind, naming those that do.

        Args:
            what: the solver or driver (``"track"``, ``"resolver"``, …).
            able: the attribute that says which kinds it takes.
            advice: what to do instead.

        Returns:
            The error to raise (before any build).
        """
        takers = [n for n, k in _REGISTRY.items() if getattr(k, able)]
        return ProblemError(
            f"{what}: the {self.name} objective is not taken here yet; {what} takes {takers}"
            + (f": {advice}" if advice else "")
        )


def register(kind: type[ObjectiveKind]) -> type[ObjectiveKind]:
    """Register an objective kind by its name (a class decorator).

    Args:
        kind: the class.

    Returns:
        The class.

    Raises:
        ProblemError: a name registered twice, or a bad ``directions``.
    """
    if kind.name in _REGISTRY:
        raise ProblemError(f"objective {kind.name!r} is registered twice")
    if kind.directions not in ("one", "some", "none"):
        raise ProblemError(f"objective {kind.name!r}: directions is 'one', 'some' or 'none'")
    _REGISTRY[kind.name] = kind()
    declare_objective(kind.name, kind.directions, kind.summary)
    return kind


def objective_kind(name: str) -> ObjectiveKind:
    """The registered kind called ``name``.

    Args:
        name: its name.

    Returns:
        The kind.

    Raises:
        ProblemError: no such kind, naming those there are.
    """
    kind = _REGISTRY.get(name) if isinstance(name, str) else None
    if kind is None:
        raise ProblemError(f"objective: unknown kind {name!r}; give one of {objective_names()}")
    return kind


def objective_names() -> list[str]:
    """The registered kinds' names, in the order they were registered."""
    return list(_REGISTRY)
