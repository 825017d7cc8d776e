"""The contract every objective kind fulfils, and the registry that names them.

An objective kind is a class with its name, the directions it takes, its units, which solvers and
drivers take it, its symbolic value in the log form an NLP maximises, and its numeric value. Each
lives in one module of :mod:`optimizer.objectives` and is registered there by :func:`register`;
everything else (the problem's builders, the NLPs, the multi-start, ``track``, the ``Resolver``,
the design, the schema, the CLI and the service) asks the registry, never compares a name.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

import casadi as ca
import numpy as np

from ..exceptions import ProblemError
from ..io.objective_kinds import declare_objective

__all__ = ["Lift", "ObjectiveKind", "Site", "objective_kind", "objective_names", "register"]

_REGISTRY: dict[str, ObjectiveKind] = {}


def _none() -> ca.SX:
    return ca.SX(0, 1)


@dataclass(frozen=True)
class Site:
    """Where an objective is lifted into the configuration NLP: the symbols it may read.

    Attributes:
        problem: the problem (its structure only: robot, point, weighting, contacts).
        q: the configuration, a symbol.
        quantities: eqs 1–2's quantities at ``(q, 0)``
            (:class:`~optimizer.dynamics.quantities.Quantities`).
        mapping: eqs 3–13 on them (:class:`~optimizer.dynamics.mapping.Mapping`).
        U: the task directions as columns, symbols.
        manipulability: ``A`` (eq 31) of the problem's weighting, built when first asked.
        robot: whose symbolic model gives the kinematics (the problem's robot, or a design's
            robot whose model is a function of the design parameters).
    """

    problem: Any
    q: ca.SX
    quantities: Any
    mapping: Any
    U: ca.SX
    manipulability: Callable[[], ca.SX]
    robot: Any


@dataclass(frozen=True)
class Lift:
    """An objective's part of the configuration NLP, on CasADi symbols.

    Attributes:
        minimised: what the NLP minimises, one per direction (``−log d``, ``−α``, …); several are
            the max-min's epigraph rows.
        variables: the objective's own variables beside the configuration (the capability's
            torques and α), a column.
        equalities: its rows ``= 0`` in the configuration and its variables.
        inequalities: its rows ``≤ 0``.
        lower: bounds on its variables (numbers).
        upper: bounds on its variables (numbers).
        curvature: the initial Hessian approximation's diagonal on its variables.
    """

    minimised: list
    variables: ca.SX = field(default_factory=_none)
    equalities: ca.SX = field(default_factory=_none)
    inequalities: ca.SX = field(default_factory=_none)
    lower: np.ndarray = field(default_factory=lambda: np.zeros(0))
    upper: np.ndarray = field(default_factory=lambda: np.zeros(0))
    curvature: np.ndarray = field(default_factory=lambda: np.zeros(0))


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
        tracks: ``track`` takes it.
        realtime: the ``Resolver`` takes it.
        designs: ``optimize_design`` and design sweeps take it.
        local_solvers: the local solvers the multi-start's ``method="auto"`` tries in turn (the
            next only when no start converged; the first is given the screened starts).
        ipopt_options: IPOPT's options for its NLP beyond the shared ones (every result is
            rechecked whatever they are).
        logarithmic: what the NLP minimises is ``−log`` of its value (else ``−`` the value).
        screens: ``method="auto"``'s multi-start screens samples for its first local solver
            (else it starts from the seeded draws as they are).
        projects_starts: IPOPT starts from a start's projection onto the task (else from the
            start itself).
    """

    name: ClassVar[str]
    directions: ClassVar[str]
    units: ClassVar[str]
    summary: ClassVar[str]
    on_ellipsoid: ClassVar[bool] = True
    tracks: ClassVar[bool] = True
    realtime: ClassVar[bool] = True
    designs: ClassVar[bool] = False
    local_solvers: ClassVar[tuple[str, ...]] = ("sqp", "ipopt")
    ipopt_options: ClassVar[dict] = {}
    screens: ClassVar[bool] = True
    logarithmic: ClassVar[bool] = True
    projects_starts: ClassVar[bool] = True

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

    def lift(self, site: Site) -> Lift:
        """Its part of the configuration NLP: by default ``−log`` of :meth:`log_values` on ``A``.

        Args:
            site: the symbols it may read.

        Returns:
            What the NLP minimises, and any variables and rows of its own.
        """
        A = site.manipulability()
        return Lift(minimised=[-value for value in self.log_values(A, site.U)])

    def screened(self, site: Site) -> ca.SX | None:
        """What a kind with variables of its own reads at a configuration (a column of numbers).

        The compiled screening ranks samples by it (:meth:`certified`), a solve's start takes its
        variables from it (:meth:`start`), and the resolver certifies each tick by it. ``None``
        (the default, a kind without variables): the screening ranks by the minimised value.

        Args:
            site: the symbols it may read.

        Returns:
            An expression of the configuration (a column), or ``None``.
        """
        return None

    def certified(self, problem, screened: np.ndarray, U: np.ndarray) -> tuple[float, dict] | None:
        """Its value from :meth:`screened`'s numbers at a configuration, and what achieves it.

        The screening ranks samples by it; the resolver reports it at each tick's configuration.

        Args:
            problem: the problem.
            screened: the numbers.
            U: the directions as columns.

        Returns:
            ``(value, what achieves it)`` (the capability's torques and reactions), or ``None``
            where it is not defined there (the capability's stance cannot be held).
        """
        raise NotImplementedError

    def metric(self, minimised: float) -> float:
        """Its value from what the NLP minimised: ``exp(−f)`` if :attr:`logarithmic`, else ``−f``.

        Args:
            minimised: the NLP's objective at a point.

        Returns:
            The value.
        """
        if not self.logarithmic:
            return float(-minimised)
        with np.errstate(over="ignore"):
            return float(np.exp(-minimised))

    def start(self, problem, screened: np.ndarray, U: np.ndarray) -> np.ndarray | None:
        """Its own variables' values for a solve from a configuration (a kind with variables).

        Args:
            problem: the problem.
            screened: :meth:`screened`'s numbers at that configuration.
            U: the directions as columns.

        Returns:
            The values, or ``None`` where the objective is not defined there.
        """
        return np.zeros(0)

    def start_graph(self, problem, screened):
        """:meth:`start` on CasADi types: the resolver's C start of its own variables.

        Args:
            problem: the problem.
            screened: :meth:`screened`'s expressions at a configuration.

        Returns:
            The variables' expressions, or ``None`` for a kind that starts them by numbers only
            (the capability's LP): its resolver then starts them from Python, and its resolver
            cannot be exported.
        """
        return None

    def value_graph(self, problem, screened):
        """:meth:`certified`'s value on CasADi types: the resolver's C value at its ``q``.

        Args:
            problem: the problem.
            screened: :meth:`screened`'s expressions at a configuration.

        Returns:
            The value's expression, or ``None`` for a kind certified by numbers only.
        """
        return None

    def numeric(self, problem, q: np.ndarray, U: np.ndarray) -> float:
        """Its numeric value at ``q`` by the numeric core (the smallest over ``U``'s columns).

        Args:
            problem: the problem.
            q: the configuration.
            U: the directions as columns (one zero column for a kind without directions).

        Returns:
            The value (a defined one at singular states, e.g. 0 off a flat ellipsoid).

        Raises:
            DynmanipError: where the numeric core has no value (rank-deficient contacts).
        """
        from ..dynamics.snapshot import numbers

        u = U[:, 0] if self.directions != "none" and U.shape[1] else None
        n = numbers(problem.robot, problem.point, q, None, problem.weighting, u, full=False)
        return self.value(n.ellipsoid, U)

    def check(
        self, problem, q: np.ndarray, variables: np.ndarray | None, U: np.ndarray
    ) -> tuple[list[str], dict]:
        """Its own independent check of an optimum, beyond the recomputed value (none by default).

        Args:
            problem: the problem.
            q: the optimum's configuration.
            variables: the solver's values of the objective's own variables there.
            U: the directions as columns.

        Returns:
            What failed (empty when it passed), and what it measured (for the result's metrics).
        """
        return [], {}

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

    def flat(self, problem, q: np.ndarray) -> bool:
        """Whether its value is 0 at ``q`` because the point does not move along all its axes.

        A kind off the ellipsoid says so here (the ellipsoid's kinds by :meth:`defined`): one
        flat at every start is refused before any solve. None is flat by default.

        Args:
            problem: the problem.
            q: a configuration.

        Returns:
            True where the value is 0 for that reason.
        """
        return False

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
    """The registered kinds' names, in the order they were registered.

    Returns:
        The names.
    """
    return list(_REGISTRY)
